//! The CRTK-shaped robot interface, the safety filter under it, and the backends.
//!
//! - [`interface`]: the async traits every backend implements ([`Arm`], [`StereoCamera`],
//!   [`Robot`]) in the arm's base frame, CRTK style.
//! - [`error`]: typed errors (FAULT, IK/unreachable, timeout, refused by safety, …).
//! - [`safety`]: the safety filter rules and their YAML configuration.
//! - [`safe`]: [`SafeRobot`], what skills use: camera-frame commands, converted to each arm's
//!   base frame through its registration, every command checked by the safety filter first.
//! - [`mock`]: a scriptable mock robot for unit tests of skills.
//! - [`sim`]: the simulated dVRK (thread physics, needle, tissue, jaws, stereo renderer).

pub mod error;
pub mod interface;
pub mod mock;
pub mod safe;
pub mod safety;
pub mod sim;

pub use error::{RobotError, RobotResult};
pub use interface::{
    Arm, ArmId, ArmState, BoxFut, Image, OperatingState, Robot, StereoCalibration, StereoCamera, StereoFrame,
};
pub use safe::{SafeArm, SafeRobot};
pub use safety::{SafetyConfig, SafetyFilter, SafetyRule, SafetyViolation, TissueEstimate};
