//! The clock the engine runs on: every timer of the engine (`wait`, `delay`, `timeout`, the
//! back-off of `retry`, a substitution's `after:`, halt deadlines) and every trace timestamp
//! reads it.
//!
//! The backend provides it (docs/tree-format.md, "Time"): simulated time on the simulator, the
//! robot's time on a robot, wall time with no robot. The engine knows no robot, so a backend
//! adapts its own time to [`Clock`] (the skills crate does it for every robot backend) and hands
//! it to the [`Registry`](crate::Registry) it registers its nodes in. Without one the engine
//! runs on [`WallClock`], tokio's clock — so `tokio::time::pause` still drives engine tests.
//!
//! A simulated clock's time advances only while something awaits it: its sleep steps the
//! simulation. So the engine never reads wall time for anything a tree can see.

use std::future::Future;
use std::pin::Pin;
use std::sync::Arc;
use std::time::Duration;

/// A sleep on a [`Clock`]: completes once the clock has reached the deadline it was made for.
pub type ClockSleep = Pin<Box<dyn Future<Output = ()> + Send>>;

/// Where a clock's time comes from (written in trace headers).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ClockKind {
    /// Wall time (tokio's clock): no robot, or a mock on tokio time.
    Wall,
    /// A simulation's time: advances only while awaited, independent of the machine's load.
    Simulated,
    /// A robot's own time (the real dVRK's).
    Robot,
}

impl ClockKind {
    pub fn as_str(self) -> &'static str {
        match self {
            ClockKind::Wall => "wall",
            ClockKind::Simulated => "simulated",
            ClockKind::Robot => "robot",
        }
    }
}

/// The time source of a tree.
pub trait Clock: Send + Sync {
    /// The time since the clock's own epoch (monotonic).
    fn now(&self) -> Duration;
    /// A future completing when [`Clock::now`] reaches `deadline`.
    fn sleep_until(&self, deadline: Duration) -> ClockSleep;
    /// Where the time comes from.
    fn kind(&self) -> ClockKind;
    /// A short name for headers and views (`wall`, `sim`, `dvrk`).
    fn name(&self) -> &str {
        self.kind().as_str()
    }
    /// A future completing `d` from now (measured from this call, not from the first poll).
    fn sleep(&self, d: Duration) -> ClockSleep {
        self.sleep_until(self.now().saturating_add(d))
    }
}

/// Wall time on tokio's clock (paused and advanced by `tokio::time` in tests).
#[derive(Debug, Clone, Copy)]
pub struct WallClock {
    epoch: tokio::time::Instant,
}

impl WallClock {
    pub fn new() -> Self {
        WallClock { epoch: tokio::time::Instant::now() }
    }
    /// The default clock of a registry, shared.
    pub fn shared() -> Arc<dyn Clock> {
        Arc::new(WallClock::new())
    }
}

impl Default for WallClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for WallClock {
    fn now(&self) -> Duration {
        tokio::time::Instant::now().saturating_duration_since(self.epoch)
    }
    fn sleep_until(&self, deadline: Duration) -> ClockSleep {
        // A deadline past what the platform's instant can hold is as good as never.
        match self.epoch.checked_add(deadline) {
            Some(at) => Box::pin(tokio::time::sleep_until(at)),
            None => Box::pin(std::future::pending()),
        }
    }
    fn kind(&self) -> ClockKind {
        ClockKind::Wall
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test(start_paused = true)]
    async fn wall_clock_sleeps_are_measured_from_the_call() {
        let c = WallClock::new();
        let s = c.sleep(Duration::from_millis(300));
        tokio::time::sleep(Duration::from_millis(200)).await;
        let t0 = c.now();
        s.await;
        assert_eq!(c.now() - t0, Duration::from_millis(100));
        assert_eq!(c.now(), Duration::from_millis(300));
    }
}
