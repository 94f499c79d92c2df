//! The liveness and fault watchdog of a connected robot: it reports when an arm's measured
//! data stops (a lost link: the arm's commands fail and nothing is sent to it until it is
//! seen again) or comes back, and when an arm goes to FAULT it makes every arm hold.

use std::sync::Arc;
use std::time::Duration;

use reel_robot::{Arm, ArmState};

use crate::arm::DvrkArm;

/// How often the watchdog looks.
const PERIOD: Duration = Duration::from_millis(20);

/// Runs until the task is aborted.
pub async fn run(arms: [Arc<DvrkArm>; 2]) {
    let mut alive = [false; 2];
    let mut fault = [false; 2];
    let mut seen = [false; 2];
    loop {
        for (i, arm) in arms.iter().enumerate() {
            let now_alive = arm.is_alive();
            if now_alive != alive[i] {
                if now_alive {
                    if seen[i] {
                        tracing::warn!("{}: seen again (measured data flows)", arm.name());
                    }
                    seen[i] = true;
                } else if seen[i] {
                    tracing::warn!("{}: link lost: no measured data; nothing is sent to it until it is seen again", arm.name());
                }
                alive[i] = now_alive;
            }
            let now_fault = arm.operating_state().state == ArmState::Fault;
            if now_fault && !fault[i] {
                tracing::warn!("{}: FAULT: every arm holds", arm.name());
                for a in &arms {
                    let _ = a.hold();
                }
            }
            fault[i] = now_fault;
        }
        tokio::time::sleep(PERIOD).await;
    }
}
