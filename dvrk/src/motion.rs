//! The move/wait protocol of the crtk_python_client, as a judgement of what an arm said
//! since a command started:
//!
//! 1. the command is published at `start` (local time);
//! 2. it is done when an `is_busy = true` arrived after `start` and the latest state is not
//!    busy (so the busy/idle pair belongs to this command, not an earlier one);
//! 3. it fails fast instead of timing out on: FAULT or DISABLED (reported after `start`), an
//!    `error` after `start` (inverse kinematics or limits: unreachable; otherwise a fault),
//!    `goal_reached = false` after `start` (the IK failure of the dVRK: it never goes busy),
//!    a `warning` "… not ready" after `start`, and a lost link (no measured data for the
//!    liveness timeout);
//! 4. past its deadline (from distance and speed: an unreachable goal stays busy forever on
//!    the real software) it is a timeout.
//!
//! After it is done, only samples received after the end and stamped later than the sample
//! current at the end count (the first queued sample after a move can be stale).

use std::time::{Duration, Instant};

use reel_robot::RobotError;

use crate::feed::FeedState;

/// What the arm said about a running command.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// Still running.
    Running,
    /// Busy then idle after the command.
    Done,
    /// Failed.
    Failed(RobotError),
}

/// The fixed facts of one wait.
#[derive(Debug, Clone, Copy)]
pub struct Wait<'a> {
    pub arm: &'a str,
    pub command: &'a str,
    pub start: Instant,
    pub deadline: Instant,
    pub liveness: Duration,
}

impl Wait<'_> {
    fn fault(&self, reason: impl Into<String>) -> Verdict {
        Verdict::Failed(RobotError::Fault { arm: self.arm.into(), command: self.command.into(), reason: reason.into() })
    }
}

/// How long a FAULT or DISABLED state waits for the error text that says why.
pub const REASON_GRACE: Duration = Duration::from_millis(150);

/// A lost link as a robot error (nothing is sent to the arm until it is seen again).
pub fn link_lost(arm: &str, command: &str, silent: Option<Duration>) -> RobotError {
    let how = match silent {
        Some(d) => format!("no measured_cp or jaw/measured_js for {:.2} s", d.as_secs_f64()),
        None => "never received measured_cp or jaw/measured_js".to_string(),
    };
    RobotError::Backend { backend: "dvrk".into(), message: format!("{arm}: {command}: link lost ({how}); nothing is sent until the arm is seen again") }
}

/// True when an error text is about a goal the arm cannot reach.
pub fn is_unreachable_text(text: &str) -> bool {
    let t = text.to_ascii_lowercase();
    ["inverse kinematic", "unreachable", "joint limit", "out of range", "no solution", "ik failed", "ik error"].iter().any(|k| t.contains(k))
}

/// Judges a running command from the arm's feed at `now`.
pub fn judge(w: &Wait<'_>, f: &FeedState, now: Instant) -> Verdict {
    if !f.alive(now, w.liveness) {
        return Verdict::Failed(link_lost(w.arm, w.command, f.silent_for(now)));
    }
    let after = |t: Instant| t > w.start;
    if let Some(op) = &f.operating
        && after(op.received)
    {
        let (state, generic) = match op.value.state.as_str() {
            "FAULT" => (true, "the arm went to FAULT"),
            "DISABLED" => (true, "the arm went DISABLED"),
            _ => (false, ""),
        };
        if state {
            // The arm publishes why on its error topic, a connection of its own that can
            // arrive a little after the state: wait for it that long before saying nothing.
            return match last_text(f, w.start) {
                Some(text) => w.fault(text),
                None if now < op.received + REASON_GRACE => Verdict::Running,
                None => w.fault(generic),
            };
        }
    }
    if let Some(e) = &f.error
        && after(e.received)
    {
        return if is_unreachable_text(&e.value) {
            Verdict::Failed(RobotError::Unreachable { arm: w.arm.into(), command: w.command.into(), reason: e.value.clone() })
        } else {
            w.fault(e.value.clone())
        };
    }
    if let Some(g) = &f.goal_reached
        && after(g.received)
        && !g.value
    {
        let reason = last_text(f, w.start).unwrap_or_else(|| "goal_reached false (inverse kinematics failed)".into());
        return Verdict::Failed(RobotError::Unreachable { arm: w.arm.into(), command: w.command.into(), reason });
    }
    if let Some(m) = &f.warning
        && after(m.received)
        && m.value.to_ascii_lowercase().contains("not ready")
    {
        let state = f.operating.as_ref().map(|o| format!("{}{}, says: {}", o.value.state, if o.value.is_homed { "" } else { ", not homed" }, m.value)).unwrap_or_else(|| m.value.clone());
        return Verdict::Failed(RobotError::NotReady { arm: w.arm.into(), command: w.command.into(), state });
    }
    let was_busy = f.last_busy.is_some_and(after);
    let idle = f.operating.as_ref().is_some_and(|o| !o.value.is_busy);
    if was_busy && idle {
        return Verdict::Done;
    }
    if now > w.deadline {
        return Verdict::Failed(RobotError::Timeout {
            arm: w.arm.into(),
            command: w.command.into(),
            timeout_s: w.deadline.saturating_duration_since(w.start).as_secs_f64(),
        });
    }
    Verdict::Running
}

/// The latest error (or warning) text received after `start`.
fn last_text(f: &FeedState, start: Instant) -> Option<String> {
    [&f.error, &f.warning].into_iter().flatten().filter(|t| t.received > start).max_by_key(|t| t.received).map(|t| t.value.clone())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::feed::{RawOperatingState, Stamped};

    fn op(state: &str, busy: bool, at: Instant) -> Option<Stamped<RawOperatingState>> {
        Some(Stamped { value: RawOperatingState { state: state.into(), is_homed: true, is_busy: busy }, stamp_s: 1.0, received: at })
    }

    fn setup() -> (Instant, FeedState) {
        let t0 = Instant::now();
        let f = FeedState { operating: op("ENABLED", false, t0), last_data: Some(t0 + Duration::from_millis(5)), ..Default::default() };
        (t0, f)
    }

    fn wait(start: Instant) -> Wait<'static> {
        Wait { arm: "PSM1", command: "move_cp", start, deadline: start + Duration::from_secs(2), liveness: Duration::from_millis(300) }
    }

    #[test]
    fn done_needs_busy_after_the_start_then_idle() {
        let (t0, mut f) = setup();
        let start = t0 + Duration::from_millis(1);
        let w = wait(start);
        let now = t0 + Duration::from_millis(6);
        assert_eq!(judge(&w, &f, now), Verdict::Running, "idle from before the command is not done");
        f.last_busy = Some(t0); // a busy from before the command
        assert_eq!(judge(&w, &f, now), Verdict::Running);
        f.last_busy = Some(t0 + Duration::from_millis(3));
        f.operating = op("ENABLED", true, t0 + Duration::from_millis(3));
        assert_eq!(judge(&w, &f, now), Verdict::Running);
        f.operating = op("ENABLED", false, t0 + Duration::from_millis(4));
        assert_eq!(judge(&w, &f, now), Verdict::Done);
    }

    #[test]
    fn fails_fast_with_the_right_error() {
        let (t0, f0) = setup();
        let start = t0 + Duration::from_millis(1);
        let w = wait(start);
        let now = t0 + Duration::from_millis(6);
        let later = t0 + Duration::from_millis(2);
        let mut f = f0.clone();
        f.goal_reached = Some(Stamped { value: false, stamp_s: 0.0, received: later });
        assert!(matches!(judge(&w, &f, now), Verdict::Failed(RobotError::Unreachable { .. })));
        let mut f = f0.clone();
        f.error = Some(Stamped { value: "PSM1: inverse kinematics failed".into(), stamp_s: 0.0, received: later });
        assert!(matches!(judge(&w, &f, now), Verdict::Failed(RobotError::Unreachable { .. })));
        let mut f = f0.clone();
        f.operating = op("FAULT", false, later);
        assert_eq!(judge(&w, &f, now), Verdict::Running, "a FAULT waits a moment for the error text that says why");
        let after_grace = later + REASON_GRACE + Duration::from_millis(1);
        f.last_data = Some(after_grace);
        assert!(matches!(judge(&w, &f, after_grace), Verdict::Failed(RobotError::Fault { ref reason, .. }) if reason == "the arm went to FAULT"));
        f.error = Some(Stamped { value: "PSM1: encoder/potentiometer consistency check failed".into(), stamp_s: 0.0, received: later + Duration::from_millis(3) });
        assert!(matches!(judge(&w, &f, now), Verdict::Failed(RobotError::Fault { ref reason, .. }) if reason.contains("consistency")));
        let mut f = f0.clone();
        f.warning = Some(Stamped { value: "PSM1: move_cp, arm not ready".into(), stamp_s: 0.0, received: later });
        assert!(matches!(judge(&w, &f, now), Verdict::Failed(RobotError::NotReady { .. })));
        let mut f = f0.clone();
        f.error = Some(Stamped { value: "old error".into(), stamp_s: 0.0, received: t0 });
        assert_eq!(judge(&w, &f, now), Verdict::Running, "an error from before the command is ignored");
        assert!(matches!(judge(&w, &f0, start + Duration::from_millis(400)), Verdict::Failed(RobotError::Backend { .. })), "silent arm: link lost");
        let mut f = f0.clone();
        f.last_data = Some(start + Duration::from_secs(3));
        assert!(matches!(judge(&w, &f, start + Duration::from_secs(3)), Verdict::Failed(RobotError::Timeout { .. })));
    }
}
