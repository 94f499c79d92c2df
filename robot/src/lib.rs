//! reel-robot: the robot room. What every backend implements and what stands between the skills
//! and any arm.
//!
//! - [`interface`]: the async traits every backend implements ([`Arm`], [`StereoCamera`],
//!   [`Robot`]) in the arm's base frame, CRTK style.
//! - [`error`]: typed robot errors (FAULT, IK/unreachable, timeout, refused by safety, …).
//! - [`safety_filter`]: the rules every command passes and their YAML configuration.
//! - [`safe_robot`]: [`SafeRobot`], what skills use: camera-frame commands, converted to each
//!   arm's base frame through its registration, every command checked by the safety filter first.
//! - [`mock`]: a scriptable mock robot for unit tests of skills.
//!
//! Backends live beside this room and depend on it: the simulated dVRK is the `reel-sim` crate.

pub mod error;
pub mod interface;
pub mod mock;
pub mod safe_robot;
pub mod safety_filter;

pub use error::{RobotError, RobotResult};
pub use interface::{
    Arm, ArmId, ArmState, BoxFut, Image, OperatingState, Robot, StereoCalibration, StereoCamera, StereoFrame,
};
pub use safe_robot::{SafeArm, SafeRobot};
pub use safety_filter::{SafetyConfig, SafetyFilter, SafetyRule, SafetyViolation};
