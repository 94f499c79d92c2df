//! The perceive-and-grasp pipeline on the simulated dVRK, against ground truth: the selected
//! grasp point lies on the real thread, and closing the jaw there captures it without pinching
//! the tissue. The Easy setup (thread draped over a phantom, ≥ 10 mm above the tissue); on the
//! Medium and Hard scenes, where the thread lies on the tissue, the jaw still pinches or misses
//! (a reconstruction depth bias of about 1 mm; see the issue notes).

use std::sync::Arc;

use nalgebra::Vector3;
use reel_engine::{Registry, Status, tree_from_str};
use reel_skills::nodes::{SkillContext, register};
use reel_perception::ReconstructConfig;
use reel_robot::SafeRobot;
use reel_sim::{EventKind, SimRobot};

fn sim_perception() -> ReconstructConfig {
    ReconstructConfig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/reconstruct-sim.yaml")).expect("config/reconstruct-sim.yaml")
}

fn scene(name: &str) -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenes").join(name)
}

/// Collects the failure notes of a run, for the assertion messages.
struct Failures(Arc<std::sync::Mutex<Vec<String>>>);

impl reel_engine::Observer for Failures {
    fn on_transition(&mut self, t: &reel_engine::Transition<'_>) {
        if t.to == Status::Failure {
            self.0.lock().unwrap().push(format!("{}: {}", t.node.path, t.note.unwrap_or("")));
        }
    }
}

#[tokio::test]
async fn grasp_point_lies_on_the_true_thread_and_the_jaw_captures_it() {
    let sim = SimRobot::from_scene_file(scene("easy-7.yaml"), 0).expect("scene");
    let truth = sim.ground_truth().unwrap();
    let robot = SafeRobot::new(Arc::new(sim.clone()));
    let mut reg = Registry::default();
    register(&mut reg, SkillContext::new(robot).with_perception(sim_perception()));
    let src = r#"
trees:
  t:
    sequence:
      - enable_arm: {arm: psm1}
      - enable_arm: {arm: psm2}
      # a fresh image until a safe point is found (camera noise decides how close to the
      # tissue the estimated thread comes), as trees/grasp_thread.yaml does
      - retry:
          max_attempts: 4
          child:
            sequence:
              - reconstruct: {thread: "{thread}", tissue: "{tissue}"}
              - select_grasp: {thread: "{thread}", tissue: "{tissue}", grasp: "{grasp}", pre_grasp: "{pre}"}
      - closest_arm: {pose: "{grasp}", arm: "{arm}"}
      - open_jaw: {arm: "{arm}"}
      - move_arm: {arm: "{arm}", goal: "{pre}"}
      - move_arm: {arm: "{arm}", goal: "{grasp}"}
      - close_jaw: {arm: "{arm}"}
"#;
    let mut tree = tree_from_str(src, &reg).unwrap();
    let failures = Arc::new(std::sync::Mutex::new(Vec::new()));
    tree.add_observer(Box::new(Failures(failures.clone())));
    let out = tree.run().await.unwrap();
    assert_eq!(out.status, Status::Success, "failures: {:?}; blackboard {:?}", failures.lock().unwrap(), tree.blackboard().snapshot().iter().map(|(k, v)| format!("{k}={:?}", v).chars().take(120).collect::<String>()).collect::<Vec<_>>());
    let bb = tree.blackboard();
    let reel_engine::Value::Pose(g) = bb.get(bb.find("grasp").unwrap()).unwrap() else { panic!("grasp pose") };
    let gp = Vector3::from(g.xyz_m);
    let d = truth.centerline_camera_m.iter().map(|c| (Vector3::from(*c) - gp).norm()).fold(f64::INFINITY, f64::min);
    eprintln!("grasp point {gp:?}: {:.2} mm from the true centreline", d * 1e3);
    let events = sim.events();
    for e in &events {
        eprintln!("{e:?}");
    }
    assert!(d < 2e-3, "grasp point {:.2} mm off the thread", d * 1e3);
    assert!(events.iter().any(|e| matches!(e.kind, EventKind::Capture { .. })), "the jaw closed on nothing");
    assert!(!events.iter().any(|e| matches!(e.kind, EventKind::Pinch { .. })), "tissue pinched");
}
