//! reel-dvrk: the da Vinci Research Kit behind the robot interface, over its CRTK topics and
//! ROS 1, and the simulated dVRK served as the same topics. See docs/dvrk.md.
//!
//! | module | what |
//! |---|---|
//! | [`config`] | the configuration file (`--robot dvrk.yaml`), checked with file and field names |
//! | [`registration`] | each arm's `camera_T_base` from a dVRK camera-registration JSON |
//! | [`transport`] | the seam to the middleware: feeds in, commands out; [`transport::ros1`] (roslibrust) and its master checks |
//! | [`feed`] | what an arm last said (states, busy times, samples with stamps, texts) |
//! | [`motion`] | the move/wait protocol: busy after the command then idle, fail fast, deadlines |
//! | [`arm`] | one PSM: enable, home, move_cp, servo_cp, jaw, hold |
//! | [`watchdog`] | lost links and FAULTs (every arm holds) |
//! | [`camera_feed`], [`image_convert`], [`camera`] | stereo images and their calibration |
//! | [`robot`] | [`DvrkRobot`]: connect, the [`reel_robot::Robot`] implementation, stop |
//! | [`serve`] | `reel sim serve-ros`: any robot (the simulator) published as dVRK CRTK topics |
//! | [`msgs`] | the ROS message types generated from the vendored `.msg` files |
//!
//! Skills never use this crate directly: they command a `reel_robot::SafeRobot` built on
//! [`DvrkRobot`], so the safety filter checks every command as on the simulator.

pub mod arm;
pub mod camera;
pub mod camera_feed;
pub mod config;
pub mod error;
pub mod feed;
pub mod image_convert;
pub mod motion;
pub mod msgs;
pub mod registration;
pub mod robot;
pub mod serve;
pub mod transport;
pub mod watchdog;

pub use config::DvrkConfig;
pub use error::DvrkError;
pub use robot::DvrkRobot;
