//! The perceive-and-grasp pipeline on the simulated dVRK, against ground truth: the selected
//! grasp point lies on the real thread, and closing the jaw there captures it without pinching
//! the tissue. The Easy setup (thread draped over a phantom, ≥ 10 mm above the tissue); on the
//! Medium and Hard scenes, where the thread lies on the tissue, the jaw still pinches or misses
//! (a reconstruction depth bias of about 1 mm; see the issue notes).

use nalgebra::Vector3;
use reel_engine::{Status, tree_from_str};
use reel_sim::{EventKind, SimRobot};

mod common;
use common::{Failures, GRASP_STEPS, registry_on, scene};

#[tokio::test]
async fn grasp_point_lies_on_the_true_thread_and_the_jaw_captures_it() {
    let sim = SimRobot::from_scene_file(scene("easy-7.yaml"), 0).expect("scene");
    let truth = sim.ground_truth().unwrap();
    let reg = registry_on(&sim);
    let src = format!("trees:\n  t:\n    sequence:\n{GRASP_STEPS}");
    let mut tree = tree_from_str(&src, &reg).unwrap();
    let failures = Failures::watch(&mut tree);
    let out = tree.run().await.unwrap();
    assert_eq!(out.status, Status::Success, "failures: {:?}; blackboard {:?}", failures.lock().unwrap(), tree.blackboard().snapshot().iter().map(|(k, v)| format!("{k}={:?}", v).chars().take(120).collect::<String>()).collect::<Vec<_>>());
    let bb = tree.blackboard();
    // The grasp point is the selected sample of the thread estimate (eq. 9); the grasp pose puts
    // the tips deeper on purpose, at the sample's upper depth bound k̄ (select_grasp's
    // reach_depth_bound), so it is not the point to hold against the true thread.
    let off = |p: Vector3<f64>| truth.centerline_camera_m.iter().map(|c| (Vector3::from(*c) - p).norm()).fold(f64::INFINITY, f64::min);
    let reel_engine::Value::Int(index) = bb.get(bb.find("grasp_index").unwrap()).unwrap() else { panic!("grasp index") };
    let thread = bb.get(bb.find("thread").unwrap()).unwrap();
    let est = <reel_engine::value::Shared<reel_perception::ThreadEstimate> as reel_engine::PortValue>::from_value(&thread).unwrap();
    let gp = est.samples[index as usize].position * est.unit_to_m.unwrap_or(1.0);
    let d = off(gp);
    let reel_engine::Value::Pose(g) = bb.get(bb.find("grasp").unwrap()).unwrap() else { panic!("grasp pose") };
    eprintln!("grasp point (sample {index}) {gp:?}: {:.2} mm from the true centreline; the tips at the depth bound {:.2} mm", d * 1e3, off(Vector3::from(g.xyz_m)) * 1e3);
    let events = sim.events();
    for e in &events {
        eprintln!("{e:?}");
    }
    assert!(d < 2e-3, "grasp point {:.2} mm off the thread", d * 1e3);
    assert!(events.iter().any(|e| matches!(e.kind, EventKind::Capture { .. })), "the jaw closed on nothing");
    assert!(!events.iter().any(|e| matches!(e.kind, EventKind::Pinch { .. })), "tissue pinched");
}
