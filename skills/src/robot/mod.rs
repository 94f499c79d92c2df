//! The CRTK-shaped robot interface, the safety filter under it, and the backends
//! (owned by the robot/sim work).

pub mod mock;
pub mod sim;
