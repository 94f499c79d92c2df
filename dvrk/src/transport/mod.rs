//! The seam between the backend and the middleware. A transport connects to the robot and
//! returns, per arm, an [`ArmFeed`] it keeps filled from the arm's topics and a
//! [`CommandSink`] that sends [`ArmCommand`]s, plus the camera's [`CameraFeed`]. Everything
//! above it (the move/wait protocol, the watchdog, the camera, registration) is the same for
//! every transport; ROS 1 (roslibrust, native TCPROS) is [`ros1`]. A ROS 2 transport would
//! implement the same connection with its own client library.

pub mod md5_probe;
pub mod ros1_master;
pub mod ros1;
pub mod ros1_checks;
pub mod ros1_convert;

use std::sync::Arc;

use nalgebra::Isometry3;

use crate::camera_feed::CameraFeed;
use crate::feed::ArmFeed;

/// A command to one arm (CRTK).
#[derive(Debug, Clone, PartialEq)]
pub enum ArmCommand {
    /// `state_command`: enable, disable, home, unhome, pause, resume.
    State(String),
    /// `move_cp` (base frame).
    MoveCp(Isometry3<f64>),
    /// `servo_cp` (base frame).
    ServoCp(Isometry3<f64>),
    /// `jaw/move_jp` (rad).
    JawMoveJp(f64),
    /// `hold`.
    Hold,
    /// `set_tool_type`.
    SetToolType(String),
}

impl ArmCommand {
    /// The CRTK topic name (relative to the arm's namespace).
    pub fn topic(&self) -> &'static str {
        match self {
            ArmCommand::State(_) => "state_command",
            ArmCommand::MoveCp(_) => "move_cp",
            ArmCommand::ServoCp(_) => "servo_cp",
            ArmCommand::JawMoveJp(_) => "jaw/move_jp",
            ArmCommand::Hold => "hold",
            ArmCommand::SetToolType(_) => "set_tool_type",
        }
    }
}

/// Sends commands to one arm, in order, without waiting.
pub trait CommandSink: Send + Sync {
    /// Queues a command; an error when the transport is closed.
    fn send(&self, cmd: ArmCommand) -> Result<(), String>;
}

/// One connected arm.
pub struct ArmLink {
    pub feed: Arc<ArmFeed>,
    pub commands: Arc<dyn CommandSink>,
}

/// What a transport's `connect` returns. Dropping it disconnects.
pub struct Connection {
    /// PSM1, PSM2.
    pub arms: [ArmLink; 2],
    /// The stereo images, when a camera is configured.
    pub camera: Option<Arc<CameraFeed>>,
    /// Keeps the transport's tasks and handles alive.
    pub keepalive: Box<dyn std::any::Any + Send + Sync>,
}
