//! The reference scenarios the simulator is measured on (docs/simulator.md, Performance): a
//! 45 cm thread on the Hard scene of seed 7 (a loop, tissue and self contacts), resting, and
//! grasped at its 60th particle and dragged back and forth over the tissue. The benchmarks
//! (`sim/benches/sim.rs`) time them; the solver's convergence tests count their iterations.

use nalgebra::Vector3;

use crate::arm::downward_gripper;
use crate::generate::{Setup, generate};
use crate::world::World;

/// The Hard scene of seed 7, settled for 1 s.
pub fn hard_world() -> World {
    let scene = generate(Setup::Hard, 7).expect("the generator builds the Hard scene of seed 7");
    let mut w = World::new(scene, 7);
    w.run_for(1.0);
    w
}

/// [`hard_world`] with PSM1's jaw closed on the thread at particle 60 and settled 1 s more;
/// [`Drag::drive`] then moves it back and forth.
pub struct Drag {
    moves: usize,
}

impl Drag {
    pub fn grasp(w: &mut World) -> Drag {
        let p = w.thread.centerline()[60];
        w.arms[0].config.reach_m = 10.0;
        w.arms[0].setpoint = downward_gripper(p);
        w.arms[0].tip = w.arms[0].setpoint;
        w.arms[0].jaw_rad = 0.8;
        w.arms[0].start_jaw(-0.3);
        w.run_for(1.0);
        Drag { moves: 0 }
    }

    /// Starts the next 1 cm move (alternating along world x, with 5 mm along y) once the arm
    /// is at its goal: the arm's speed limit keeps the whole thread moving.
    pub fn drive(&mut self, w: &mut World) {
        if !w.arms[0].state.is_busy {
            self.moves += 1;
            let dx: f64 = if self.moves.is_multiple_of(2) { 0.01 } else { -0.01 };
            let goal = w.arms[0].tip.translation.vector + Vector3::new(dx, 0.005 * dx.signum(), 0.0);
            w.arms[0].start_move(downward_gripper(goal));
        }
    }
}
