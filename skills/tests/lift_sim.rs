//! The lift ablation of docs/method.md §5 on the simulated dVRK, against ground truth: after
//! the same grasp (same scene, same seed), lifting on the arc about the needle end drags the
//! needle less than lifting straight up along the tissue normal. The simulator accumulates the
//! needle's displacement while it touches the tissue (`needle_drag_m`); the lift's share is the
//! total minus what the grasp alone caused. Both figures are printed in millimetres
//! (`cargo test -p reel-skills --test lift_sim -- --nocapture`).

use reel_engine::{Status, tree_from_str};
use reel_sim::SimRobot;

mod common;
use common::{Failures, GRASP_STEPS, registry_on, scene};

/// Runs the grasp and then `lift` (a node, or nothing) on a fresh simulator; the needle drag
/// (m) at the end, and the distance from the thread estimate's needle end to the true swage.
async fn drag_after(scene_file: &str, seed: u64, lift: Option<&str>) -> (f64, f64) {
    let sim = SimRobot::from_scene_file(scene(scene_file), seed).expect("scene");
    let reg = registry_on(&sim);
    let mut src = format!("trees:\n  t:\n    sequence:\n{GRASP_STEPS}      - jaw_holds: {{arm: \"{{arm}}\"}}\n");
    if let Some(l) = lift {
        src.push_str(&format!("      - {l}\n      - jaw_holds: {{arm: \"{{arm}}\"}}\n"));
    }
    let mut tree = tree_from_str(&src, &reg).unwrap();
    let failures = Failures::watch(&mut tree);
    assert_eq!(tree.run().await.unwrap().status, Status::Success, "{lift:?}: {:?}", failures.lock().unwrap());
    let bb = tree.blackboard();
    let thread = bb.get(bb.find("thread").unwrap()).unwrap();
    let est = <reel_engine::value::Shared<reel_perception::ThreadEstimate> as reel_engine::PortValue>::from_value(&thread).unwrap();
    let p1 = est.samples[0].position * est.unit_to_m.unwrap_or(1.0);
    let swage = nalgebra::Vector3::from(sim.ground_truth().unwrap().needle.swage_camera_m);
    (sim.with_world(|w| w.needle_drag_m).unwrap(), (p1 - swage).norm())
}

#[tokio::test]
async fn circular_lift_drags_the_needle_less_than_direct_lift() {
    let (scene_file, seed) = ("easy-7.yaml", 0);
    let (grasp, p1_err) = drag_after(scene_file, seed, None).await;
    let (direct, _) = drag_after(scene_file, seed, Some("direct_lift: {arm: \"{arm}\", thread: \"{thread}\", tissue: \"{tissue}\"}")).await;
    let (circular, _) = drag_after(scene_file, seed, Some("circular_lift: {arm: \"{arm}\", thread: \"{thread}\", tissue: \"{tissue}\"}")).await;
    eprintln!(
        "{scene_file} seed {seed}: needle drag during the lift: circular {:.2} mm, direct {:.2} mm (grasp alone {:.2} mm; estimated needle end {:.2} mm from the true swage)",
        (circular - grasp) * 1e3,
        (direct - grasp) * 1e3,
        grasp * 1e3,
        p1_err * 1e3
    );
    assert!(circular - grasp < direct - grasp, "circular {circular} m, direct {direct} m, grasp alone {grasp} m");
}
