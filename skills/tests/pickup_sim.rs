//! trees/needle_pickup_open_loop.yaml (Algorithm 1, no recovery) on the simulated dVRK,
//! against ground truth: where the holding gripper ends relative to the needle's swage, what it
//! holds, how far the needle was dragged and whether tissue was pinched. The figures are printed
//! (`cargo test -p reel-skills --test pickup_sim -- --nocapture`); the test asserts the Easy
//! scene's pickup.

use std::sync::Arc;

use nalgebra::Vector3;
use reel_engine::{BuildOptions, Library, Registry, Status, Value, build};
use reel_perception::ReconstructConfig;
use reel_robot::SafeRobot;
use reel_sim::{EventKind, SimRobot};
use reel_skills::nodes::{SkillContext, register};

fn root(rel: &str) -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..").join(rel)
}

/// (status, holder, true holder-to-swage distance m, held particles nearest the needle, drag m, pinches)
pub async fn open_loop(scene: &str, seed: u64) -> (Status, String, f64, Option<usize>, f64, usize) {
    let sim = SimRobot::from_scene_file(root(scene), seed).expect("scene");
    let perception = ReconstructConfig::from_file(root("config/reconstruct-sim.yaml")).expect("config");
    let mut reg = Registry::default();
    register(&mut reg, SkillContext::new(SafeRobot::new(Arc::new(sim.clone()))).with_perception(perception));
    let lib = Library::load_files(&[root("trees/needle_pickup_open_loop.yaml")]);
    let (mut tree, _) = build(&lib, &reg, &BuildOptions::default()).expect("tree");
    let status = tree.run().await.expect("run").status;
    let bb = tree.blackboard();
    let holder = match bb.find("holder").and_then(|s| bb.get(s)) {
        Some(Value::Str(s)) => s.to_string(),
        _ => bb.find("arm").and_then(|s| bb.get(s)).map(|v| v.display()).unwrap_or_default(),
    };
    let truth = sim.ground_truth().unwrap();
    let swage = Vector3::from(truth.needle.swage_camera_m);
    let arm = truth.arms.iter().find(|a| a.name.eq_ignore_ascii_case(&holder));
    let (dist, nearest) = match arm {
        Some(a) => ((Vector3::from(a.tip_camera.translation_m) - swage).norm(), a.held_particles.iter().min().copied()),
        None => (f64::NAN, None),
    };
    let pinches = sim.events().iter().filter(|e| matches!(e.kind, EventKind::Pinch { .. })).count();
    (status, holder, dist, nearest, truth.needle.drag_m, pinches)
}

#[tokio::test]
async fn the_open_loop_pickup_brings_the_holder_within_10_mm_of_the_swage_on_the_easy_scene() {
    let (status, holder, dist, nearest, drag, pinches) = open_loop("scenes/easy-7.yaml", 0).await;
    eprintln!(
        "easy-7 seed 0: {status}; holder {holder} is {:.1} mm from the true swage, holding thread particles from #{nearest:?} (0 = swage); needle dragged {:.1} mm; tissue pinched {pinches} times",
        dist * 1e3,
        drag * 1e3
    );
    assert_eq!(status, Status::Success);
    assert!(dist < 0.01, "holder {:.1} mm from the swage", dist * 1e3);
    assert_eq!(pinches, 0);
}

#[tokio::test]
async fn on_every_example_scene_a_reported_success_is_a_pickup_in_ground_truth() {
    for scene in ["scenes/medium-7.yaml", "scenes/hard-7.yaml", "scenes/occlusion-7.yaml"] {
        let (status, holder, dist, nearest, drag, pinches) = open_loop(scene, 0).await;
        eprintln!(
            "{scene} seed 0: {status}; holder {holder} is {:.1} mm from the true swage, holding thread particles from #{nearest:?} (0 = swage); needle dragged {:.1} mm; tissue pinched {pinches} times",
            dist * 1e3,
            drag * 1e3
        );
        if status == Status::Success {
            assert!(dist < 0.01, "{scene}: the tree reports the needle reached, but the holder is {:.1} mm from the swage", dist * 1e3);
        }
    }
}
