//! How to run a tree from Rust on the simulated dVRK, watching it with an observer.
//! Run with `cargo run --release --example run_tree` (from the repository root).
//!
//! The program loads `trees/idioms/parallel_arms.yaml`, starts the simulator on
//! `scenes/default.yaml` (seed 0), registers the skills with the robot behind the safety filter,
//! and prints every status change an observer receives, with the time and the failure reason.

use std::sync::Arc;

use reel_engine::{BuildOptions, Library, Observer, Registry, Status, Transition};
use reel_robot::SafeRobot;
use reel_sim::SimRobot;
use reel_skills::nodes::{SkillContext, register};

/// Prints each transition as it happens; counts failures.
#[derive(Default)]
struct Printer {
    failures: usize,
}

impl Observer for Printer {
    fn on_transition(&mut self, t: &Transition<'_>) {
        if t.from == t.to {
            return; // notes (e.g. waiting for an arm) are not status changes
        }
        if t.to == Status::Failure {
            self.failures += 1;
        }
        let why = t.note.map(|n| format!(" ({n})")).unwrap_or_default();
        println!("{:8.3} s  {:<45} {} -> {}{why}", t.time_s, &*t.node.path, t.from, t.to);
    }
}

#[tokio::main]
async fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    // The robot: the simulated dVRK, behind the safety filter every command passes.
    let sim = SimRobot::from_scene_file(root.join("scenes/default.yaml"), 0)?;
    let robot = SafeRobot::new(Arc::new(sim.clone()));
    // The nodes: the engine's built-ins and the skills, bound to that robot.
    let mut registry = Registry::default();
    register(&mut registry, SkillContext::new(robot));
    // The tree: loaded and checked (types, ports, subtrees) before anything moves.
    let library = Library::load_files(&[root.join("trees/idioms/parallel_arms.yaml")]);
    let (mut tree, warnings) = reel_engine::build(&library, &registry, &BuildOptions::default())?;
    for w in &warnings {
        eprintln!("warning: {}", w.message);
    }
    tree.add_observer(Box::new(Printer::default()));
    let outcome = tree.run().await?;
    println!("finished: {} after {} ticks; {:.2} s simulated", outcome.status, outcome.ticks, sim.with_world(|w| w.time_s)?);
    assert_eq!(outcome.status, Status::Success);
    Ok(())
}
