//! What the skills' simulator tests share: the example scenes, the perception settings for the
//! simulator's renders, a registry bound to a simulated dVRK, and the grasp steps the pipeline
//! tests start from.

#![allow(dead_code)]

use std::sync::Arc;

use reel_engine::Registry;
use reel_perception::ReconstructConfig;
use reel_robot::SafeRobot;
use reel_sim::SimRobot;
use reel_skills::nodes::{SkillContext, register};

/// A scene of scenes/ by file name.
pub fn scene(name: &str) -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenes").join(name)
}

/// config/reconstruct-sim.yaml: perception tuned for the simulator's blue thread on pink tissue.
pub fn sim_perception() -> ReconstructConfig {
    ReconstructConfig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/reconstruct-sim.yaml")).expect("config/reconstruct-sim.yaml")
}

/// The skills bound to `sim` (through the safety filter) with the simulator's perception.
pub fn registry_on(sim: &SimRobot) -> Registry {
    let mut reg = Registry::default();
    register(&mut reg, SkillContext::new(SafeRobot::new(Arc::new(sim.clone()))).with_perception(sim_perception()));
    reg
}

/// Perceive, select, approach and close the jaw: the children of a `sequence`, writing
/// `thread`, `tissue`, `grasp`, `pre`, `grasp_index` and `arm`.
pub const GRASP_STEPS: &str = r#"
      - enable_arm: {arm: psm1}
      - enable_arm: {arm: psm2}
      # a fresh image until a safe point is found (camera noise decides how close to the
      # tissue the estimated thread comes), as trees/grasp_thread.yaml does
      - retry:
          max_attempts: 4
          child:
            sequence:
              - reconstruct: {thread: "{thread}", tissue: "{tissue}"}
              - select_grasp: {thread: "{thread}", tissue: "{tissue}", grasp: "{grasp}", pre_grasp: "{pre}", index: "{grasp_index}"}
      - closest_arm: {pose: "{grasp}", arm: "{arm}"}
      - open_jaw: {arm: "{arm}"}
      - move_arm: {arm: "{arm}", goal: "{pre}"}
      - move_arm: {arm: "{arm}", goal: "{grasp}"}
      - close_jaw: {arm: "{arm}"}
"#;

/// Collects the failure notes of a run (node path: note), for the assertion messages.
pub struct Failures(pub Arc<std::sync::Mutex<Vec<String>>>);

impl Failures {
    /// An observer for `tree`, and the notes it will collect.
    pub fn watch(tree: &mut reel_engine::Tree) -> Arc<std::sync::Mutex<Vec<String>>> {
        let notes = Arc::new(std::sync::Mutex::new(Vec::new()));
        tree.add_observer(Box::new(Failures(notes.clone())));
        notes
    }
}

impl reel_engine::Observer for Failures {
    fn on_transition(&mut self, t: &reel_engine::Transition<'_>) {
        if t.to == reel_engine::Status::Failure {
            self.0.lock().unwrap().push(format!("{}: {}", t.node.path, t.note.unwrap_or("")));
        }
    }
}
