//! A simulated PSM tool tip with its jaw: speed-limited Cartesian motion with the dVRK's
//! busy → idle behaviour (no joint model), reach limits like the real arm (an unreachable
//! goal leaves the arm busy at its limit), and the jaw's angle, which stops where it clamps
//! something. The tool's shape at its pose is [`crate::tool::ToolShape`].

use nalgebra::{Rotation3, Vector3};

use reel_geometry::frames::{Pose, interpolate, pose_from, rotation_distance, translation_distance};
use reel_robot::interface::{ArmId, ArmState, OperatingState};
use crate::scene::{ArmConfig, JawConfig};
use crate::tool::{InstrumentShape, ToolShape};

/// A jaw commanded to this angle or less is closing to grasp (the dVRK closes to about −20°).
pub const CLOSE_RAD: f64 = 0.0;

/// A straight-line move in progress (translation lerp, rotation slerp).
#[derive(Debug, Clone)]
pub struct Motion {
    pub start: Pose,
    pub goal: Pose,
    pub duration_s: f64,
    pub elapsed_s: f64,
}

/// One simulated arm.
#[derive(Debug, Clone)]
pub struct SimArm {
    pub id: ArmId,
    pub config: ArmConfig,
    pub jaw_config: JawConfig,
    pub world_t_base: Pose,
    /// `registration_error` of the scene: the reported `camera_T_base` is the true one times it.
    pub registration_error: Pose,
    /// `kinematic_error` of the scene: the true tip is the reported pose times it.
    pub kinematic_error: Pose,
    /// Measured tool-tip pose (world).
    pub tip: Pose,
    /// Current setpoint (world).
    pub setpoint: Pose,
    pub motion: Option<Motion>,
    /// Target of `servo_cp` streaming (world).
    pub servo_target: Option<Pose>,
    pub state: OperatingState,
    pub jaw_rad: f64,
    pub jaw_target_rad: f64,
    /// A close is in progress (commanded below the current angle to [`CLOSE_RAD`] or less, not
    /// finished yet): narrowing an open jaw (60° to 40° before a grasp) is no close, and
    /// stopping there is no close on nothing.
    pub closing: bool,
    /// Tissue was found between the blades during the current close (reported once).
    pub pinched: bool,
    /// Angle the jaw stops at while it clamps thread or the needle.
    pub stop_rad: Option<f64>,
    pub instrument: InstrumentShape,
    /// Simulated time of a pending slip.
    pub slip_at_s: Option<f64>,
    /// Incremented on every motion command (lets a waiting future see it was superseded).
    pub command_seq: u64,
    /// True while the tip is blocked at its reach limit.
    pub at_limit: bool,
}

/// The gripper pointing down (approach +y along world −z), thread axis z along world x.
pub fn downward_gripper(p: Vector3<f64>) -> Pose {
    let y = -Vector3::z();
    let z = Vector3::x();
    let x = y.cross(&z);
    pose_from(Rotation3::from_basis_unchecked(&[x, y, z]), p)
}

impl SimArm {
    /// The pose the arm reports for a true tip pose (world), in its base frame: what its
    /// encoders and kinematic model say, off by the kinematic error.
    pub fn reported(&self, world_tip: &Pose) -> Pose {
        self.world_t_base.inverse() * world_tip * self.kinematic_error.inverse()
    }

    /// Where the tip truly goes (world) for a commanded pose in the base frame.
    pub fn actual(&self, base_goal: &Pose) -> Pose {
        self.world_t_base * base_goal * self.kinematic_error
    }

    pub fn new(id: ArmId, config: ArmConfig, jaw_config: JawConfig) -> Self {
        let world_t_base = pose_from(Rotation3::from_axis_angle(&Vector3::z_axis(), config.base_yaw_rad), Vector3::from(config.base_m));
        let tip = downward_gripper(Vector3::from(config.tip_m));
        let jaw = jaw_config.initial_rad;
        SimArm {
            id,
            registration_error: config.registration_error.pose(),
            kinematic_error: config.kinematic_error.pose(),
            config,
            jaw_config,
            world_t_base,
            tip,
            setpoint: tip,
            motion: None,
            servo_target: None,
            state: OperatingState { state: ArmState::Enabled, is_homed: true, is_busy: false },
            jaw_rad: jaw,
            jaw_target_rad: jaw,
            closing: false,
            pinched: false,
            stop_rad: None,
            instrument: InstrumentShape::default(),
            slip_at_s: None,
            command_seq: 0,
            at_limit: false,
        }
    }

    fn reachable(&self, p: &Vector3<f64>) -> bool {
        (p - self.world_t_base.translation.vector).norm() <= self.config.reach_m
    }

    /// Starts a move to `goal` (world).
    pub fn start_move(&mut self, goal: Pose) {
        let dist = translation_distance(&self.setpoint, &goal);
        let ang = rotation_distance(&self.setpoint, &goal);
        let duration_s = (dist / self.config.max_speed_m_s).max(ang / self.config.max_angular_speed_rad_s).max(0.005);
        self.motion = Some(Motion { start: self.setpoint, goal, duration_s, elapsed_s: 0.0 });
        self.servo_target = None;
        self.command_seq += 1;
        self.state.is_busy = true;
    }

    /// Streams a setpoint (world).
    pub fn servo(&mut self, target: Pose) {
        self.motion = None;
        self.servo_target = Some(target);
    }

    /// Stops at the current setpoint.
    pub fn hold(&mut self) {
        self.motion = None;
        self.servo_target = None;
        self.command_seq += 1;
        self.update_busy();
    }

    /// Starts a jaw motion.
    pub fn start_jaw(&mut self, angle_rad: f64) {
        let narrowing = angle_rad < self.jaw_rad;
        self.closing = narrowing && angle_rad <= CLOSE_RAD;
        // any narrowing can pinch tissue between the blades: reported once per jaw motion
        if narrowing {
            self.pinched = false;
        }
        self.jaw_target_rad = angle_rad;
        self.command_seq += 1;
        self.update_busy();
    }

    fn jaw_goal(&self) -> f64 {
        match self.stop_rad {
            Some(s) if self.jaw_target_rad < s => s,
            _ => self.jaw_target_rad,
        }
    }

    /// Whether the jaw is still moving.
    pub fn jaw_moving(&self) -> bool {
        (self.jaw_rad - self.jaw_goal()).abs() > 1e-9
    }

    fn update_busy(&mut self) {
        self.state.is_busy = self.motion.is_some() || self.jaw_moving();
    }

    /// Advances the tip and the jaw by `dt`. Returns true when the jaw crossed the contact
    /// angle while closing (the world then decides what it caught).
    pub fn advance(&mut self, dt: f64) {
        if self.state.state != ArmState::Enabled {
            self.motion = None;
            self.servo_target = None;
        }
        if let Some(mut m) = self.motion.take() {
            let t_next = (m.elapsed_s + dt).min(m.duration_s);
            let cand = interpolate(&m.start, &m.goal, t_next / m.duration_s);
            if self.reachable(&cand.translation.vector) {
                m.elapsed_s = t_next;
                self.setpoint = cand;
                self.at_limit = false;
                if m.elapsed_s < m.duration_s {
                    self.motion = Some(m);
                }
            } else {
                // Like the dVRK: stays busy at the limit, no error.
                self.at_limit = true;
                self.motion = Some(m);
            }
        } else if let Some(target) = self.servo_target {
            let d = translation_distance(&self.setpoint, &target);
            let a = rotation_distance(&self.setpoint, &target);
            let max_frac = ((self.config.max_speed_m_s * dt) / d.max(1e-15)).min((self.config.max_angular_speed_rad_s * dt) / a.max(1e-15)).min(1.0);
            let cand = interpolate(&self.setpoint, &target, max_frac);
            if self.reachable(&cand.translation.vector) {
                self.setpoint = cand;
            }
            if max_frac >= 1.0 {
                self.servo_target = None;
            }
        }
        self.tip = self.setpoint;
        let goal = self.jaw_goal();
        let step = self.jaw_config.speed_rad_s * dt;
        self.jaw_rad = if (goal - self.jaw_rad).abs() <= step { goal } else { self.jaw_rad + step * (goal - self.jaw_rad).signum() };
        self.update_busy();
    }

    /// The tool's shape at its current pose and jaw angle.
    pub fn shape(&self) -> ToolShape {
        ToolShape::new(self.tip, self.jaw_rad, &self.jaw_config, &self.instrument)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::ArmsConfig;

    fn arm() -> SimArm {
        SimArm::new(ArmId::Psm1, ArmsConfig::default().psm1, JawConfig::default())
    }

    #[test]
    fn move_is_speed_limited_and_goes_idle() {
        let mut a = arm();
        let goal = downward_gripper(a.tip.translation.vector + Vector3::new(0.02, 0.0, 0.0));
        a.start_move(goal);
        assert!(a.state.is_busy);
        let mut t = 0.0;
        while a.state.is_busy && t < 5.0 {
            a.advance(0.001);
            t += 0.001;
        }
        assert!((t - 0.02 / a.config.max_speed_m_s).abs() < 0.003, "took {t}");
        assert!(translation_distance(&a.tip, &goal) < 1e-9);
    }

    #[test]
    fn unreachable_goal_stays_busy_at_the_limit() {
        let mut a = arm();
        let goal = downward_gripper(Vector3::new(0.5, 0.5, 0.0));
        a.start_move(goal);
        for _ in 0..20000 {
            a.advance(0.001);
        }
        assert!(a.state.is_busy && a.at_limit);
        assert!((a.tip.translation.vector - a.world_t_base.translation.vector).norm() <= a.config.reach_m + 1e-9);
    }
}
