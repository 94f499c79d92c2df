//! reel-skills: the suturing skills.
//!
//! - [`manipulation`]: from the scene estimate to arm goals, as plain functions: grasp selection
//!   (docs/method.md §3) and the gripper pose at the grasp (§4).
//! - [`nodes`]: the skills as behaviour-tree nodes (ports, resources, registration), and the
//!   adapters from robot types to perception's.
//! - [`eval`]: evaluation harnesses: the published dataset and simulator renders against ground
//!   truth, with one curve-error implementation.
//!
//! The rooms below: `reel-geometry` (frames, splines), `reel-perception` (reconstruction),
//! `reel-robot` (the interface, the safety filter, the mock), `reel-sim` (the simulated dVRK).

pub mod eval;
pub mod manipulation;
pub mod nodes;
