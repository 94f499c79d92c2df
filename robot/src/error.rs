//! Typed errors of the robot interface: what a skill (or a recovery branch) can tell apart.

use crate::safety_filter::SafetyViolation;

/// Result of a robot command.
pub type RobotResult<T> = Result<T, RobotError>;

/// Why a robot command failed. Every variant names the arm (or the camera) involved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RobotError {
    /// The arm reported FAULT (or went DISABLED) while or before executing the command.
    #[error("{arm}: arm in FAULT during {command}: {reason}")]
    Fault { arm: String, command: String, reason: String },
    /// The goal cannot be reached (IK failure, joint limits); the arm did not move towards it.
    #[error("{arm}: {command} goal unreachable: {reason}")]
    Unreachable { arm: String, command: String, reason: String },
    /// The command did not finish within its deadline (busy for too long without progress).
    #[error("{arm}: {command} did not finish within {timeout_s:.3} s")]
    Timeout { arm: String, command: String, timeout_s: f64 },
    /// The arm is not enabled/homed.
    #[error("{arm}: {command} refused, arm not ready (state {state})")]
    NotReady { arm: String, command: String, state: String },
    /// The safety filter refused the command; the arm did not move.
    #[error(transparent)]
    Safety(#[from] Box<SafetyViolation>),
    /// A goal or setpoint with NaN or infinite values.
    #[error("{arm}: {command} with a non-finite value")]
    NonFinite { arm: String, command: String },
    /// The camera has no image or failed.
    #[error("camera: {0}")]
    Camera(String),
    /// Any other backend failure (transport, simulator).
    #[error("{backend}: {message}")]
    Backend { backend: String, message: String },
}
