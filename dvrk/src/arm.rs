//! One PSM over a transport, behind the robot interface's [`Arm`]: enable and home by the
//! protocol (several busy phases while homing; the tool type sent when the arm asks for it),
//! `move_cp` and `jaw/move_jp` waited for by the crtk_python_client rules ([`crate::motion`])
//! with a deadline from distance and speed, `servo_cp` streaming, `hold`. After a motion
//! only samples stamped after it count. A failed or dropped motion holds the arm (unless the
//! link is lost: then nothing is sent until the arm is seen again).

use std::sync::Arc;
use std::time::{Duration, Instant};

use nalgebra::Isometry3;
use reel_robot::{Arm, ArmState, BoxFut, OperatingState, RobotError, RobotResult};

use crate::config::{ArmConfig, TimingConfig};
use crate::feed::{ArmFeed, FeedState};
use crate::motion::{Verdict, Wait, judge, link_lost};
use crate::transport::{ArmCommand, CommandSink};

/// How often waits re-check time-based conditions (deadlines, liveness) between messages.
const RECHECK: Duration = Duration::from_millis(10);

/// One dVRK arm.
pub struct DvrkArm {
    name: String,
    feed: Arc<ArmFeed>,
    commands: Arc<dyn CommandSink>,
    config: ArmConfig,
    timing: TimingConfig,
}

/// Holds the arm if a motion future is dropped before it finished (a halted tree node).
struct HoldOnDrop<'a> {
    arm: &'a DvrkArm,
    armed: bool,
}

impl Drop for HoldOnDrop<'_> {
    fn drop(&mut self) {
        if self.armed {
            let _ = self.arm.hold();
        }
    }
}

fn parse_state(s: &str) -> ArmState {
    match s {
        "ENABLED" => ArmState::Enabled,
        "PAUSED" => ArmState::Paused,
        "FAULT" => ArmState::Fault,
        _ => ArmState::Disabled,
    }
}

impl DvrkArm {
    pub fn new(name: String, feed: Arc<ArmFeed>, commands: Arc<dyn CommandSink>, config: ArmConfig, timing: TimingConfig) -> Self {
        DvrkArm { name, feed, commands, config, timing }
    }

    /// The feed this arm reads.
    pub fn feed(&self) -> &Arc<ArmFeed> {
        &self.feed
    }

    fn liveness(&self) -> Duration {
        Duration::from_secs_f64(self.timing.liveness_timeout_s)
    }

    /// True when measured data arrived within the liveness timeout.
    pub fn is_alive(&self) -> bool {
        self.feed.read(|f| f.alive(Instant::now(), self.liveness()))
    }

    fn ensure_alive(&self, command: &str) -> RobotResult<()> {
        let now = Instant::now();
        self.feed.read(|f| if f.alive(now, self.liveness()) { Ok(()) } else { Err(link_lost(&self.name, command, f.silent_for(now))) })
    }

    fn send(&self, cmd: ArmCommand) -> RobotResult<()> {
        let topic = cmd.topic();
        self.commands.send(cmd).map_err(|e| RobotError::Backend { backend: "dvrk".into(), message: format!("{}: {topic}: {e}", self.name) })
    }

    fn finite(&self, p: &Isometry3<f64>, command: &str) -> RobotResult<()> {
        if p.translation.vector.iter().chain(p.rotation.coords.iter()).all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(RobotError::NonFinite { arm: self.name.clone(), command: command.into() })
        }
    }

    /// Waits until `f` gives a result, or `deadline` (None).
    async fn wait_for<R>(&self, deadline: Instant, mut f: impl FnMut(&FeedState, Instant) -> Option<R>) -> Option<R> {
        let mut rx = self.feed.subscribe();
        loop {
            let now = Instant::now();
            if let Some(r) = self.feed.read(|s| f(s, now)) {
                return Some(r);
            }
            if now >= deadline {
                return None;
            }
            let tick = (now + RECHECK).min(deadline);
            tokio::select! {
                _ = rx.changed() => {}
                _ = tokio::time::sleep_until(tick.into()) => {}
            }
        }
    }

    /// Runs a motion command by the move/wait protocol, then waits for a fresh sample of
    /// `fresh` (measured_cp or the jaw).
    async fn motion(&self, cmd: ArmCommand, command: &'static str, expected_s: f64, jaw: bool) -> RobotResult<()> {
        self.ensure_alive(command)?;
        let start = Instant::now();
        let deadline = start + Duration::from_secs_f64(self.timing.deadline_factor * expected_s + self.timing.deadline_margin_s);
        let mut guard = HoldOnDrop { arm: self, armed: true };
        self.send(cmd)?;
        let w = Wait { arm: &self.name, command, start, deadline, liveness: self.liveness() };
        let verdict = self
            .wait_for(deadline + RECHECK, |f, now| match judge(&w, f, now) {
                Verdict::Running => None,
                v => Some(v),
            })
            .await
            .unwrap_or_else(|| judge(&w, &self.feed.snapshot(), Instant::now() + RECHECK * 2));
        match verdict {
            Verdict::Done => {
                guard.armed = false;
                self.fresh_sample(command, jaw).await
            }
            Verdict::Failed(e) => {
                guard.armed = false;
                // A safe arm: stop where it is (not possible, and not tried, on a lost link).
                if self.is_alive() {
                    let _ = self.send(ArmCommand::Hold);
                }
                Err(e)
            }
            Verdict::Running => Err(RobotError::Timeout { arm: self.name.clone(), command: command.into(), timeout_s: deadline.duration_since(start).as_secs_f64() }),
        }
    }

    /// After a motion ended: waits for a sample received after now and stamped later than the
    /// one current now (the first one after a move may be stale); zero stamps do not count.
    async fn fresh_sample(&self, command: &str, jaw: bool) -> RobotResult<()> {
        let end = Instant::now();
        let stamp_at_end = self.feed.read(|f| if jaw { f.jaw.map(|s| s.stamp_s) } else { f.measured_cp.map(|s| s.stamp_s) }).unwrap_or(0.0);
        let deadline = end + Duration::from_secs_f64(self.timing.fresh_sample_timeout_s);
        let pose_fresh = |f: &FeedState| {
            let m = if jaw { f.jaw.map(|s| (s.received, s.stamp_s)) } else { f.measured_cp.map(|s| (s.received, s.stamp_s)) };
            m.is_some_and(|(r, s)| r > end && s > stamp_at_end)
        };
        let ok = self.wait_for(deadline, |f, _| pose_fresh(f).then_some(())).await.is_some();
        if ok {
            // The setpoint too, when it is published (the safety filter steps from it).
            let _ = self
                .wait_for(deadline, |f, _| f.setpoint_cp.map(|s| s.received > end).unwrap_or(true).then_some(()))
                .await;
            return Ok(());
        }
        let zero = self.feed.read(|f| f.last_zero_stamp.is_some_and(|t| t > end));
        let topic = if jaw { "jaw/measured_js" } else { "measured_cp" };
        let why = if zero { "only zero stamps (no valid data)" } else { "none arrived" };
        Err(RobotError::Backend {
            backend: "dvrk".into(),
            message: format!("{}: {command}: no valid {topic} stamped after the motion within {:.2} s: {why}", self.name, self.timing.fresh_sample_timeout_s),
        })
    }

    /// Answers the arm's request for its tool type with the configured one.
    fn answer_tool_request(&self, command: &str) -> RobotResult<()> {
        match &self.config.tool_type {
            Some(t) => self.send(ArmCommand::SetToolType(t.clone())),
            None => Err(RobotError::NotReady {
                arm: self.name.clone(),
                command: command.into(),
                state: "the arm asks for its tool type: set `tool_type` for this arm in the configuration".into(),
            }),
        }
    }

    /// Sends a state command and waits until `done` holds for a state received after it.
    async fn state_command(&self, command: &'static str, timeout_s: f64, done: impl Fn(&FeedState) -> bool) -> RobotResult<()> {
        let start = Instant::now();
        let deadline = start + Duration::from_secs_f64(timeout_s);
        self.send(ArmCommand::State(command.into()))?;
        let mut tool_sent = false;
        let name = self.name.clone();
        loop {
            let r = self
                .wait_for(deadline, |f, now| {
                    let op = f.operating.as_ref()?;
                    if op.received > start && op.value.state == "FAULT" {
                        // as in a motion: the error text may come a moment after the state
                        let why = f.error.as_ref().filter(|e| e.received > start).map(|e| e.value.clone());
                        if why.is_none() && now < op.received + crate::motion::REASON_GRACE {
                            return None;
                        }
                        let why = why.unwrap_or_else(|| "the arm went to FAULT".into());
                        return Some(Err(RobotError::Fault { arm: name.clone(), command: command.into(), reason: why }));
                    }
                    if f.tool_type_requested.is_some_and(|t| t > start) && !tool_sent {
                        return Some(Ok(false));
                    }
                    (op.received > start && done(f)).then_some(Ok(true))
                })
                .await;
            match r {
                Some(Ok(true)) => return Ok(()),
                Some(Ok(false)) => {
                    tool_sent = true;
                    self.answer_tool_request(command)?;
                }
                Some(Err(e)) => return Err(e),
                None => return Err(RobotError::Timeout { arm: self.name.clone(), command: command.into(), timeout_s }),
            }
        }
    }
}

impl Arm for DvrkArm {
    fn name(&self) -> &str {
        &self.name
    }

    fn operating_state(&self) -> OperatingState {
        self.feed.read(|f| match &f.operating {
            Some(o) => OperatingState { state: parse_state(&o.value.state), is_homed: o.value.is_homed, is_busy: o.value.is_busy },
            None => OperatingState { state: ArmState::Disabled, is_homed: false, is_busy: false },
        })
    }

    fn enable(&self) -> BoxFut<'_, RobotResult<()>> {
        Box::pin(async move {
            if self.operating_state().state == ArmState::Enabled {
                return Ok(());
            }
            self.state_command("enable", self.timing.enable_timeout_s, |f| f.operating.as_ref().is_some_and(|o| o.value.state == "ENABLED")).await
        })
    }

    fn home(&self) -> BoxFut<'_, RobotResult<()>> {
        Box::pin(async move {
            let st = self.operating_state();
            if st.state != ArmState::Enabled {
                return Err(RobotError::NotReady { arm: self.name.clone(), command: "home".into(), state: st.state.to_string() });
            }
            // A tool-type request counts from the home command on: the arm may ask as soon as it
            // is homed, before this call has seen the homed state.
            let start = Instant::now();
            if !(st.is_homed && !st.is_busy) {
                // Homing has several busy phases (arm, then tool): wait for homed and idle.
                self.state_command("home", self.timing.home_timeout_s, |f| f.operating.as_ref().is_some_and(|o| o.value.is_homed && !o.value.is_busy && o.value.state == "ENABLED"))
                    .await?;
            }
            // A homed arm publishes measured_cp — in simulation only after its tool type, which
            // it asks for once homed (so the request can come after the homed state).
            let deadline = Instant::now() + Duration::from_secs_f64(self.timing.home_timeout_s);
            let live = self.liveness();
            let mut tool_sent = false;
            loop {
                let seen = self
                    .wait_for(deadline, |f, now| {
                        if f.alive(now, live) && f.measured_cp.is_some() {
                            return Some(true);
                        }
                        (!tool_sent && f.tool_type_requested.is_some_and(|t| t > start)).then_some(false)
                    })
                    .await;
                match seen {
                    Some(true) => return Ok(()),
                    Some(false) => {
                        tool_sent = true;
                        self.answer_tool_request("home")?;
                    }
                    None => return Err(RobotError::Timeout { arm: self.name.clone(), command: "home (waiting for measured_cp)".into(), timeout_s: self.timing.home_timeout_s }),
                }
            }
        })
    }

    fn measured_cp(&self) -> RobotResult<Isometry3<f64>> {
        self.ensure_alive("measured_cp")?;
        self.feed.read(|f| match f.measured_cp {
            Some(s) if f.last_zero_stamp.is_none_or(|z| z < s.received) => Ok(s.value),
            Some(_) => Err(RobotError::Backend { backend: "dvrk".into(), message: format!("{}: measured_cp has a zero stamp (no valid data)", self.name) }),
            None => Err(RobotError::Backend { backend: "dvrk".into(), message: format!("{}: no valid measured_cp received yet", self.name) }),
        })
    }

    fn setpoint_cp(&self) -> RobotResult<Isometry3<f64>> {
        self.ensure_alive("setpoint_cp")?;
        self.feed.read(|f| match (f.setpoint_cp, f.measured_cp) {
            (Some(s), _) => Ok(s.value),
            // Some configurations publish no setpoint: the measured pose stands in.
            (None, Some(m)) => Ok(m.value),
            (None, None) => Err(RobotError::Backend { backend: "dvrk".into(), message: format!("{}: no valid setpoint_cp received yet", self.name) }),
        })
    }

    fn move_cp(&self, goal: Isometry3<f64>) -> BoxFut<'_, RobotResult<()>> {
        Box::pin(async move {
            self.finite(&goal, "move_cp")?;
            let from = self.setpoint_cp()?;
            let d = (goal.translation.vector - from.translation.vector).norm();
            let a = from.rotation.angle_to(&goal.rotation);
            let expected = (d / self.config.max_speed_m_s).max(a / self.config.max_angular_speed_rad_s);
            self.motion(ArmCommand::MoveCp(goal), "move_cp", expected, false).await
        })
    }

    fn servo_cp(&self, setpoint: Isometry3<f64>) -> RobotResult<()> {
        self.finite(&setpoint, "servo_cp")?;
        self.ensure_alive("servo_cp")?;
        self.send(ArmCommand::ServoCp(setpoint))
    }

    fn hold(&self) -> RobotResult<()> {
        // Nothing is commanded after a link loss until the arm is seen again.
        self.ensure_alive("hold")?;
        self.send(ArmCommand::Hold)
    }

    fn jaw_move(&self, angle_rad: f64) -> BoxFut<'_, RobotResult<()>> {
        Box::pin(async move {
            if !angle_rad.is_finite() {
                return Err(RobotError::NonFinite { arm: self.name.clone(), command: "jaw_move".into() });
            }
            let current = self.jaw_measured()?;
            let expected = (current - angle_rad).abs() / self.config.jaw_speed_rad_s;
            self.motion(ArmCommand::JawMoveJp(angle_rad), "jaw_move", expected, true).await
        })
    }

    fn jaw_measured(&self) -> RobotResult<f64> {
        self.ensure_alive("jaw_measured")?;
        self.feed.read(|f| match f.jaw {
            Some(s) => Ok(s.value),
            None => Err(RobotError::Backend { backend: "dvrk".into(), message: format!("{}: no valid jaw/measured_js received yet", self.name) }),
        })
    }
}
