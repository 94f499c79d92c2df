//! The thread's implicit solve converges in a few Gauss–Newton iterations on the states a
//! pickup spends its time in: a thread resting on the tissue and a thread dragged over it
//! (docs/simulator.md, Performance). A regression here is a slower simulator and a
//! less converged one, not a failing pickup, so it is checked on its own.

use reel_sim::reference_scenarios::{Drag, hard_world};
use reel_sim::world::World;

/// Gauss–Newton iterations per integrated step over `seconds` of simulated time.
fn iterations_per_step(w: &mut World, seconds: f64, mut between: impl FnMut(&mut World)) -> f64 {
    let before = w.thread.rod.iterations_total;
    let steps = (seconds / w.scene.sim.dt_s).round() as usize;
    for _ in 0..steps {
        between(w);
        w.step();
    }
    (w.thread.rod.iterations_total - before) as f64 / steps as f64
}

/// The reference Hard scene, every particle integrated (sleeping off). (A dragged thread with
/// sleeping off still takes about 5 iterations per step: the rest of the 45 cm thread slides
/// on the tissue with it.)
fn awake_world() -> World {
    let mut w = hard_world();
    w.scene.sim.sleep = false;
    w.wake();
    w
}

#[test]
fn a_resting_thread_converges_in_few_iterations() {
    let mut w = awake_world();
    let per_step = iterations_per_step(&mut w, 0.5, |_| {});
    println!("resting: {per_step:.2} iterations per step");
    assert!(per_step <= 3.0, "a thread at rest on the tissue took {per_step:.2} Gauss–Newton iterations per step (5.85 before pressing contacts kept their stiffness in the model and the step stopped at 1 µm)");
}

#[test]
fn a_dragged_thread_converges_in_few_iterations() {
    let mut w = hard_world();
    let mut drag = Drag::grasp(&mut w);
    let per_step = iterations_per_step(&mut w, 1.0, |w| drag.drive(w));
    println!("dragged: {per_step:.2} iterations per step");
    assert!(per_step <= 5.0, "a thread dragged over the tissue took {per_step:.2} Gauss–Newton iterations per step (7.6 of at most 8 before pressing contacts kept their stiffness in the model and the step stopped at 1 µm)");
}
