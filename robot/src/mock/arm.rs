//! A mock arm: every command recorded, each motion's outcome taken from a script.
//!
//! `move_cp` takes the next outcome from the arm's move queue, `jaw_move` from its jaw queue;
//! either falls back to the shared queue ([`MockArm::script`]) and then to the arm's default
//! (`then`, succeed after 10 ms unless set). Time is tokio time.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use tokio::time::Instant;

use reel_geometry::frames::Pose;
use super::{Command, Shared};
use crate::error::{RobotError, RobotResult};
use crate::interface::{Arm, ArmId, ArmState, BoxFut, OperatingState};

/// The jaw angle a mock jaw stops at when it closes on something (rad).
pub const HOLDING_JAW_RAD: f64 = 0.1;
/// Where a jaw closed on a bite of tissue stops (rad): wider than on a thread.
pub const PINCHED_JAW_RAD: f64 = 0.2;

/// What the next motion command of an arm does.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Busy for `after_ms`, then reaches the goal. A jaw closing to [`HOLDING_JAW_RAD`] or
    /// below holds something.
    Succeed { after_ms: u64 },
    /// Busy for `after_ms`, then the arm goes FAULT (stays where it was).
    Fault { after_ms: u64 },
    /// Fails with an IK error after `after_ms` without moving.
    IkError { after_ms: u64 },
    /// Fails after `after_ms` without moving, with `reason`: an IK error when `unreachable`,
    /// any other backend error otherwise.
    Fail { after_ms: u64, unreachable: bool, reason: String },
    /// Busy forever; only cancelling (dropping the future) ends it.
    NeverFinish,
    /// Jaw close succeeds after `after_ms`, then the grasp slips `slip_after_ms` later.
    Slip { after_ms: u64, slip_after_ms: u64 },
    /// Jaw: closes on something after `after_ms` (stops at [`HOLDING_JAW_RAD`]), whatever the angle.
    Hold { after_ms: u64 },
    /// Jaw: closes on nothing after `after_ms` (reaches the commanded angle).
    Empty { after_ms: u64 },
    /// Jaw: closes on tissue after `after_ms` (stops at [`PINCHED_JAW_RAD`]).
    Pinch { after_ms: u64 },
}

/// The default outcome when an arm's script is empty.
pub const DEFAULT_OUTCOME: Outcome = Outcome::Succeed { after_ms: 10 };

/// Which queue a command takes its outcome from.
#[derive(Clone, Copy)]
enum Motion {
    Move,
    Jaw,
}

#[derive(Debug)]
pub(super) struct ArmInner {
    state: OperatingState,
    measured: Pose,
    setpoint: Pose,
    jaw_rad: f64,
    holding: bool,
    /// Commanded jaw angle (reached once nothing is held).
    jaw_commanded_rad: f64,
    slip_at: Option<Instant>,
    script: VecDeque<Outcome>,
    moves: VecDeque<Outcome>,
    jaw: VecDeque<Outcome>,
    then_move: Outcome,
    then_jaw: Outcome,
}

/// One mock arm.
#[derive(Debug)]
pub struct MockArm {
    id: ArmId,
    shared: Arc<Shared>,
    inner: Mutex<ArmInner>,
}

/// Marks a motion as cancelled if dropped before completion.
struct CancelGuard<'a> {
    arm: &'a MockArm,
    command: &'static str,
    done: bool,
}

impl Drop for CancelGuard<'_> {
    fn drop(&mut self) {
        if !self.done {
            if let Ok(mut a) = self.arm.inner.lock() {
                a.state.is_busy = false;
                a.setpoint = a.measured;
            }
            self.arm.shared.record(self.arm.id, Command::Cancelled { command: self.command });
        }
    }
}

impl MockArm {
    pub(super) fn new(id: ArmId, shared: Arc<Shared>, start: Pose) -> Self {
        MockArm {
            id,
            shared,
            inner: Mutex::new(ArmInner {
                state: OperatingState { state: ArmState::Enabled, is_homed: true, is_busy: false },
                measured: start,
                setpoint: start,
                jaw_rad: 0.5,
                holding: false,
                jaw_commanded_rad: 0.5,
                slip_at: None,
                script: VecDeque::new(),
                moves: VecDeque::new(),
                jaw: VecDeque::new(),
                then_move: DEFAULT_OUTCOME,
                then_jaw: DEFAULT_OUTCOME,
            }),
        }
    }

    fn lock(&self) -> RobotResult<std::sync::MutexGuard<'_, ArmInner>> {
        self.inner.lock().map_err(|_| RobotError::Backend { backend: "mock".into(), message: "arm state poisoned".into() })
    }

    fn with(&self, f: impl FnOnce(&mut ArmInner)) {
        if let Ok(mut a) = self.inner.lock() {
            f(&mut a);
        }
    }

    /// Appends outcomes for the next motion commands of either kind.
    pub fn script(&self, outcomes: impl IntoIterator<Item = Outcome>) {
        self.with(|a| a.script.extend(outcomes));
    }

    /// Appends outcomes for the next `move_cp` commands.
    pub fn script_moves(&self, outcomes: impl IntoIterator<Item = Outcome>) {
        self.with(|a| a.moves.extend(outcomes));
    }

    /// Appends outcomes for the next `jaw_move` commands.
    pub fn script_jaw(&self, outcomes: impl IntoIterator<Item = Outcome>) {
        self.with(|a| a.jaw.extend(outcomes));
    }

    /// What `move_cp` and `jaw_move` do once their scripts are used up.
    pub fn set_defaults(&self, moves: Outcome, jaw: Outcome) {
        self.with(|a| {
            a.then_move = moves;
            a.then_jaw = jaw;
        });
    }

    /// Forces an operating state (e.g. DISABLED to test "arm not ready").
    pub fn set_state(&self, state: OperatingState) {
        self.with(|a| a.state = state);
    }

    /// Puts the tool tip at `pose` (base frame), measured and setpoint.
    pub fn set_pose(&self, pose: Pose) {
        self.with(|a| {
            a.measured = pose;
            a.setpoint = pose;
        });
    }

    /// Whether the jaw currently holds something (ground truth of the mock).
    pub fn holding(&self) -> bool {
        self.update_slip();
        self.inner.lock().map(|a| a.holding).unwrap_or(false)
    }

    /// Applies a due scripted slip.
    fn update_slip(&self) {
        let slipped = match self.inner.lock() {
            Ok(mut a) => match a.slip_at {
                Some(t) if Instant::now() >= t => {
                    a.slip_at = None;
                    a.holding = false;
                    a.jaw_rad = a.jaw_commanded_rad;
                    true
                }
                _ => false,
            },
            Err(_) => false,
        };
        if slipped {
            self.shared.record(self.id, Command::Slipped);
        }
    }

    fn check_ready(&self, command: &str) -> RobotResult<()> {
        let a = self.lock()?;
        if a.state.state == ArmState::Fault {
            return Err(RobotError::Fault { arm: self.id.name().into(), command: command.into(), reason: "arm is in FAULT".into() });
        }
        if !a.state.is_ready() {
            return Err(RobotError::NotReady { arm: self.id.name().into(), command: command.into(), state: a.state.state.to_string() });
        }
        Ok(())
    }

    fn next_outcome(&self, motion: Motion) -> Outcome {
        self.inner
            .lock()
            .ok()
            .and_then(|mut a| {
                let own = match motion {
                    Motion::Move => a.moves.pop_front(),
                    Motion::Jaw => a.jaw.pop_front(),
                };
                own.or_else(|| a.script.pop_front()).or_else(|| {
                    Some(match motion {
                        Motion::Move => a.then_move.clone(),
                        Motion::Jaw => a.then_jaw.clone(),
                    })
                })
            })
            .unwrap_or(DEFAULT_OUTCOME)
    }

    async fn run_motion(&self, command: &'static str, motion: Motion, apply: impl FnOnce(&mut ArmInner, &Outcome)) -> RobotResult<()> {
        self.check_ready(command)?;
        let outcome = self.next_outcome(motion);
        let name = self.id.name().to_string();
        let mut guard = CancelGuard { arm: self, command, done: false };
        self.lock()?.state.is_busy = !matches!(outcome, Outcome::IkError { .. } | Outcome::Fail { .. });
        let sleep = |ms: u64| tokio::time::sleep(Duration::from_millis(ms));
        let result = match &outcome {
            Outcome::Succeed { after_ms } | Outcome::Hold { after_ms } | Outcome::Empty { after_ms } | Outcome::Pinch { after_ms } => {
                sleep(*after_ms).await;
                apply(&mut *self.lock()?, &outcome);
                Ok(())
            }
            Outcome::Slip { after_ms, slip_after_ms } => {
                sleep(*after_ms).await;
                let mut a = self.lock()?;
                apply(&mut a, &outcome);
                if a.holding {
                    a.slip_at = Some(Instant::now() + Duration::from_millis(*slip_after_ms));
                }
                Ok(())
            }
            Outcome::Fault { after_ms } => {
                sleep(*after_ms).await;
                let mut a = self.lock()?;
                a.state.state = ArmState::Fault;
                a.state.is_busy = false;
                Err(RobotError::Fault { arm: name, command: command.into(), reason: "scripted FAULT".into() })
            }
            Outcome::IkError { after_ms } => {
                sleep(*after_ms).await;
                Err(RobotError::Unreachable { arm: name, command: command.into(), reason: "scripted IK error".into() })
            }
            Outcome::Fail { after_ms, unreachable, reason } => {
                sleep(*after_ms).await;
                if *unreachable {
                    Err(RobotError::Unreachable { arm: name, command: command.into(), reason: reason.clone() })
                } else {
                    Err(RobotError::Backend { backend: "mock".into(), message: format!("{name}: {command}: {reason}") })
                }
            }
            Outcome::NeverFinish => {
                std::future::pending::<()>().await;
                Ok(())
            }
        };
        if let Ok(mut a) = self.lock() {
            a.state.is_busy = false;
        }
        guard.done = true;
        result
    }
}

impl Arm for MockArm {
    fn name(&self) -> &str {
        self.id.name()
    }

    fn operating_state(&self) -> OperatingState {
        self.inner.lock().map(|a| a.state).unwrap_or(OperatingState { state: ArmState::Fault, is_homed: false, is_busy: false })
    }

    fn enable(&self) -> BoxFut<'_, RobotResult<()>> {
        Box::pin(async move {
            self.shared.record(self.id, Command::Enable);
            let mut a = self.lock()?;
            a.state.state = ArmState::Enabled;
            Ok(())
        })
    }

    fn home(&self) -> BoxFut<'_, RobotResult<()>> {
        Box::pin(async move {
            self.shared.record(self.id, Command::Home);
            let mut a = self.lock()?;
            if a.state.state != ArmState::Enabled {
                return Err(RobotError::NotReady { arm: self.id.name().into(), command: "home".into(), state: a.state.state.to_string() });
            }
            a.state.is_homed = true;
            Ok(())
        })
    }

    fn measured_cp(&self) -> RobotResult<Pose> {
        Ok(self.lock()?.measured)
    }

    fn setpoint_cp(&self) -> RobotResult<Pose> {
        Ok(self.lock()?.setpoint)
    }

    fn move_cp(&self, goal: Pose) -> BoxFut<'_, RobotResult<()>> {
        Box::pin(async move {
            self.shared.record(self.id, Command::MoveCp { goal });
            self.lock()?.setpoint = goal;
            self.run_motion("move_cp", Motion::Move, move |a, _| {
                a.measured = goal;
                a.setpoint = goal;
            })
            .await
            .inspect_err(|_| {
                if let Ok(mut a) = self.inner.lock() {
                    a.setpoint = a.measured;
                }
            })
        })
    }

    fn servo_cp(&self, setpoint: Pose) -> RobotResult<()> {
        self.shared.record(self.id, Command::ServoCp { setpoint });
        self.check_ready("servo_cp")?;
        let mut a = self.lock()?;
        a.setpoint = setpoint;
        a.measured = setpoint;
        Ok(())
    }

    fn hold(&self) -> RobotResult<()> {
        self.shared.record(self.id, Command::Hold);
        let mut a = self.lock()?;
        a.setpoint = a.measured;
        Ok(())
    }

    fn jaw_move(&self, angle_rad: f64) -> BoxFut<'_, RobotResult<()>> {
        Box::pin(async move {
            self.shared.record(self.id, Command::JawMove { angle_rad });
            self.run_motion("jaw_move", Motion::Jaw, move |a, outcome| {
                a.jaw_commanded_rad = angle_rad;
                a.slip_at = None;
                let holds = match outcome {
                    Outcome::Hold { .. } => true,
                    Outcome::Empty { .. } | Outcome::Pinch { .. } => false,
                    _ => angle_rad <= HOLDING_JAW_RAD,
                };
                a.holding = holds;
                a.jaw_rad = if holds {
                    HOLDING_JAW_RAD.max(angle_rad)
                } else if matches!(outcome, Outcome::Pinch { .. }) {
                    PINCHED_JAW_RAD.max(angle_rad)
                } else {
                    angle_rad
                };
            })
            .await
        })
    }

    fn jaw_measured(&self) -> RobotResult<f64> {
        self.update_slip();
        Ok(self.lock()?.jaw_rad)
    }
}
