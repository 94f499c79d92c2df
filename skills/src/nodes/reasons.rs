//! The stable reason codes skill nodes give beside their failure messages
//! (`ActionError::with_code`), so a tree can branch on why a skill failed (`failure_reason`,
//! `reason_is`; docs/tree-format.md, "Reason codes"). [`CODES`] is what [`super::register`]
//! registers, so `reel check` knows them; docs/skills.md lists which node gives which.

use reel_robot::RobotError;

pub const NO_CANDIDATE: &str = "no_candidate";
pub const INVALID_PARAMETER: &str = "invalid_parameter";
pub const EMPTY_GRASP: &str = "empty_grasp";
pub const TWO_STRANDS: &str = "two_strands";
pub const SLIPPED: &str = "slipped";
pub const TISSUE_PINCH: &str = "tissue_pinch";
pub const UNREACHABLE: &str = "unreachable";
pub const SAFETY_REFUSED: &str = "safety_refused";
pub const TIMEOUT: &str = "timeout";
pub const ARM_FAULT: &str = "arm_fault";
pub const ARM_NOT_READY: &str = "arm_not_ready";
pub const CAMERA: &str = "camera";
pub const BACKEND: &str = "backend";
pub const PERCEPTION: &str = "perception";
pub const DEGENERATE_GEOMETRY: &str = "degenerate_geometry";
pub const HANDOFF_MISSED: &str = "handoff_missed";
pub const NEEDLE_NOT_REACHED: &str = "needle_not_reached";
pub const NEEDLE_NOT_FOUND: &str = "needle_not_found";
pub const NEEDLE_ON_TISSUE: &str = "needle_on_tissue";
pub const CONE_ESCAPE: &str = "cone_escape";

/// Every code with what it means.
pub const CODES: &[(&str, &str)] = &[
    (NO_CANDIDATE, "no thread sample met every grasp constraint (or all candidates are excluded)"),
    (INVALID_PARAMETER, "a skill's parameter is out of range"),
    (EMPTY_GRASP, "the jaw closed on nothing"),
    (TWO_STRANDS, "the jaw caught two overlapping strands"),
    (SLIPPED, "a held thread slipped out of the jaw"),
    (TISSUE_PINCH, "the jaw closed on tissue"),
    (UNREACHABLE, "the goal is out of the arm's reach (IK failure, joint limits)"),
    (SAFETY_REFUSED, "the safety filter refused a command; the arm did not move"),
    (TIMEOUT, "a command or a node did not finish in time"),
    (ARM_FAULT, "the arm is in FAULT"),
    (ARM_NOT_READY, "the arm is not enabled and homed"),
    (CAMERA, "the camera gave no image"),
    (BACKEND, "the robot backend failed (transport, simulator)"),
    (PERCEPTION, "reconstruction failed"),
    (DEGENERATE_GEOMETRY, "the motion's geometry is degenerate (e.g. the grasp point at the needle end)"),
    (HANDOFF_MISSED, "the gripper taking the thread over closed on nothing"),
    (NEEDLE_NOT_REACHED, "fishing ran out of steps before the holder came within reach of the needle"),
    (NEEDLE_NOT_FOUND, "no needle-shaped component near the thread's needle end in both views, or its points fit no circle"),
    (NEEDLE_ON_TISSUE, "the needle lies too near the tissue for a jaw to take it without pinching"),
    (CONE_ESCAPE, "the hanging thread lies outside the uncertainty cone under the holder"),
];

/// What a skill's error says about why it failed, as a code.
pub trait ReasonCode {
    fn reason_code(&self) -> &'static str;
}

impl ReasonCode for RobotError {
    fn reason_code(&self) -> &'static str {
        match self {
            RobotError::Fault { .. } => ARM_FAULT,
            RobotError::Unreachable { .. } => UNREACHABLE,
            RobotError::Timeout { .. } => TIMEOUT,
            RobotError::NotReady { .. } => ARM_NOT_READY,
            RobotError::Safety(_) => SAFETY_REFUSED,
            RobotError::NonFinite { .. } => INVALID_PARAMETER,
            RobotError::Camera(_) => CAMERA,
            RobotError::Backend { .. } => BACKEND,
        }
    }
}

impl ReasonCode for Box<reel_robot::SafetyViolation> {
    fn reason_code(&self) -> &'static str {
        SAFETY_REFUSED
    }
}

/// A perception failure, as its message.
impl ReasonCode for String {
    fn reason_code(&self) -> &'static str {
        PERCEPTION
    }
}

impl ReasonCode for crate::manipulation::lift::LiftError {
    fn reason_code(&self) -> &'static str {
        match self {
            crate::manipulation::lift::LiftError::InvalidParameter { .. } => INVALID_PARAMETER,
            _ => DEGENERATE_GEOMETRY,
        }
    }
}
