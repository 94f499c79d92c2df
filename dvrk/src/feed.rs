//! What one arm last said, as the transport received it: the latest operating state, the
//! local receive time of every busy report, the latest measured/setpoint poses and jaw angle
//! (with their header stamps and receive times), the error/warning/status strings and
//! goal_reached. The transport writes it; the move/wait protocol and the liveness watchdog
//! read it. Waiters are woken on every change.
//!
//! A header stamp of zero means "no valid data" on the dVRK: such samples count as a sign
//! of life of the link but never replace the latest valid sample.

use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

use nalgebra::Isometry3;
use tokio::sync::watch;

/// A value with its header stamp (s, the sender's clock) and local receive time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stamped<T> {
    pub value: T,
    pub stamp_s: f64,
    pub received: Instant,
}

/// `crtk_msgs/OperatingState` as received (the state string unparsed: UNDEFINED exists too).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawOperatingState {
    pub state: String,
    pub is_homed: bool,
    pub is_busy: bool,
}

/// Everything received from one arm.
#[derive(Debug, Clone, Default)]
pub struct FeedState {
    pub operating: Option<Stamped<RawOperatingState>>,
    /// Receive time of the latest `is_busy = true`.
    pub last_busy: Option<Instant>,
    pub measured_cp: Option<Stamped<Isometry3<f64>>>,
    pub setpoint_cp: Option<Stamped<Isometry3<f64>>>,
    pub jaw: Option<Stamped<f64>>,
    /// Receive time of the latest measured_cp or jaw/measured_js, valid or not (liveness).
    pub last_data: Option<Instant>,
    /// Receive time of the latest sample with a zero stamp.
    pub last_zero_stamp: Option<Instant>,
    pub error: Option<Stamped<String>>,
    pub warning: Option<Stamped<String>>,
    pub status: Option<Stamped<String>>,
    pub goal_reached: Option<Stamped<bool>>,
    /// Receive time of a warning asking for the tool type.
    pub tool_type_requested: Option<Instant>,
    /// Messages that could not be used (bad quaternion, empty joint state), for diagnostics.
    pub malformed: u64,
}

impl FeedState {
    /// True when measured data arrived within `timeout` of `now`.
    pub fn alive(&self, now: Instant, timeout: Duration) -> bool {
        self.last_data.is_some_and(|t| now.saturating_duration_since(t) <= timeout)
    }
    /// How long the arm has been silent (None: never heard).
    pub fn silent_for(&self, now: Instant) -> Option<Duration> {
        self.last_data.map(|t| now.saturating_duration_since(t))
    }
}

/// The shared feed of one arm.
#[derive(Debug)]
pub struct ArmFeed {
    name: String,
    state: Mutex<FeedState>,
    changed: watch::Sender<u64>,
}

impl ArmFeed {
    pub fn new(name: impl Into<String>) -> Self {
        ArmFeed { name: name.into(), state: Mutex::new(FeedState::default()), changed: watch::channel(0).0 }
    }

    /// The arm's name (`PSM1`).
    pub fn name(&self) -> &str {
        &self.name
    }

    fn lock(&self) -> MutexGuard<'_, FeedState> {
        // A panic while holding the lock cannot leave the plain data inconsistent.
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// A copy of everything received so far.
    pub fn snapshot(&self) -> FeedState {
        self.lock().clone()
    }

    /// Reads the state under the lock.
    pub fn read<R>(&self, f: impl FnOnce(&FeedState) -> R) -> R {
        f(&self.lock())
    }

    /// Changes the state and wakes the waiters.
    pub fn update(&self, f: impl FnOnce(&mut FeedState)) {
        f(&mut self.lock());
        self.changed.send_modify(|v| *v = v.wrapping_add(1));
    }

    /// A receiver that sees every change.
    pub fn subscribe(&self) -> watch::Receiver<u64> {
        self.changed.subscribe()
    }

    /// Records an operating state.
    pub fn on_operating_state(&self, s: RawOperatingState, stamp_s: f64) {
        let now = Instant::now();
        self.update(|f| {
            if s.is_busy {
                f.last_busy = Some(now);
            }
            f.operating = Some(Stamped { value: s, stamp_s, received: now });
        });
    }

    /// Records a measured pose (zero stamp: a sign of life only).
    pub fn on_measured_cp(&self, pose: Option<Isometry3<f64>>, stamp_s: f64) {
        self.on_sample(stamp_s, move |f, s| match pose {
            Some(p) => f.measured_cp = Some(Stamped { value: p, stamp_s, received: s }),
            None => f.malformed += 1,
        });
    }

    /// Records a setpoint pose.
    pub fn on_setpoint_cp(&self, pose: Option<Isometry3<f64>>, stamp_s: f64) {
        let now = Instant::now();
        self.update(|f| {
            if stamp_s > 0.0 {
                match pose {
                    Some(p) => f.setpoint_cp = Some(Stamped { value: p, stamp_s, received: now }),
                    None => f.malformed += 1,
                }
            }
        });
    }

    /// Records a jaw angle.
    pub fn on_jaw(&self, angle: Option<f64>, stamp_s: f64) {
        self.on_sample(stamp_s, move |f, s| match angle {
            Some(a) => f.jaw = Some(Stamped { value: a, stamp_s, received: s }),
            None => f.malformed += 1,
        });
    }

    fn on_sample(&self, stamp_s: f64, store: impl FnOnce(&mut FeedState, Instant)) {
        let now = Instant::now();
        self.update(|f| {
            f.last_data = Some(now);
            if stamp_s > 0.0 && stamp_s.is_finite() {
                store(f, now);
            } else {
                f.last_zero_stamp = Some(now);
            }
        });
    }

    /// Records an `error`, `warning` or `status` string.
    pub fn on_text(&self, kind: TextKind, text: String) {
        let now = Instant::now();
        self.update(|f| {
            let s = Some(Stamped { value: text.clone(), stamp_s: 0.0, received: now });
            match kind {
                TextKind::Error => f.error = s,
                TextKind::Warning => {
                    if asks_for_tool_type(&text) {
                        f.tool_type_requested = Some(now);
                    }
                    f.warning = s
                }
                TextKind::Status => {
                    if asks_for_tool_type(&text) {
                        f.tool_type_requested = Some(now);
                    }
                    f.status = s
                }
            }
        });
    }

    /// Records goal_reached.
    pub fn on_goal_reached(&self, reached: bool) {
        let now = Instant::now();
        self.update(|f| f.goal_reached = Some(Stamped { value: reached, stamp_s: 0.0, received: now }));
    }
}

/// Which text topic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TextKind {
    Error,
    Warning,
    Status,
}

/// The dVRK's request for a tool type ("tool type requested from user").
pub fn asks_for_tool_type(text: &str) -> bool {
    let t = text.to_ascii_lowercase();
    t.contains("tool type") && t.contains("request")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_stamps_are_life_but_not_data() {
        let f = ArmFeed::new("PSM1");
        f.on_measured_cp(Some(Isometry3::identity()), 0.0);
        let s = f.snapshot();
        assert!(s.measured_cp.is_none() && s.last_data.is_some() && s.last_zero_stamp.is_some());
        f.on_measured_cp(Some(Isometry3::translation(0.1, 0.0, 0.0)), 12.5);
        assert_eq!(f.snapshot().measured_cp.unwrap().stamp_s, 12.5);
        f.on_measured_cp(None, 13.0);
        assert_eq!(f.snapshot().malformed, 1);
        assert!(asks_for_tool_type("PSM1: tool type requested from user"));
    }
}
