//! The robot's time as the engine's clock (docs/tree-format.md, "Time"): `Robot::now_s` and
//! `Robot::sleep` behind [`reel_engine::Clock`], so a tree's timers and traces run on the
//! backend's time — simulated time on the simulator (a sleep steps its physics), the robot's
//! own time on a robot.

use std::sync::Arc;
use std::time::Duration;

use reel_engine::{Clock, ClockKind, ClockSleep};
use reel_robot::Robot;

/// A robot backend's clock.
#[derive(Clone)]
pub struct RobotClock {
    robot: Arc<dyn Robot>,
    kind: ClockKind,
}

impl RobotClock {
    /// The clock of `robot`: simulated for the simulator and the mock (whose time `reel` runs
    /// virtually), the robot's own otherwise.
    pub fn new(robot: Arc<dyn Robot>) -> Self {
        let kind = match robot.backend() {
            "sim" | "mock" => ClockKind::Simulated,
            _ => ClockKind::Robot,
        };
        RobotClock { robot, kind }
    }
}

impl Clock for RobotClock {
    fn now(&self) -> Duration {
        Duration::from_secs_f64(self.robot.now_s().max(0.0))
    }

    fn sleep_until(&self, deadline: Duration) -> ClockSleep {
        let robot = self.robot.clone();
        Box::pin(async move {
            // The backend may wake a sleep early (a simulator steps in chunks): until there.
            loop {
                let left = deadline.as_secs_f64() - robot.now_s();
                if left <= 1e-9 {
                    return;
                }
                robot.sleep(left).await;
            }
        })
    }

    fn kind(&self) -> ClockKind {
        self.kind
    }

    fn name(&self) -> &str {
        self.robot.backend()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test(start_paused = true)]
    async fn sleeps_end_at_their_deadline_on_the_robot_clock() {
        let mock: Arc<dyn Robot> = Arc::new(reel_robot::mock::MockRobot::new());
        let clock = RobotClock::new(mock.clone());
        let t0 = clock.now();
        clock.sleep(Duration::from_millis(1500)).await;
        assert_eq!((clock.now() - t0).as_millis(), 1500);
        assert_eq!(clock.kind(), ClockKind::Simulated);
        assert_eq!(clock.name(), "mock");
    }
}
