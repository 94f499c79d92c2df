//! The simulated dVRK: thread physics (PBD rope with self-contact), rigid needle, textured
//! tissue, two PSM tool tips with jaws, and a stereo renderer; [`SimRobot`] exposes it through
//! the robot interface. See docs/simulator.md.

pub mod arm;
pub mod rope;
pub mod scene;
pub mod tissue;
pub mod world;
pub mod generate;
pub mod render;
