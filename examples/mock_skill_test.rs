//! How to unit-test a skill on the mock robot: script what each arm command does (succeed,
//! fault, IK error, never finish, slip), run a small tree, and check the commands the skill
//! sent. Run the tests with `cargo test --example mock_skill_test`; `cargo run --example
//! mock_skill_test` runs one scenario and prints the command log.
//!
//! The mock runs on tokio's clock, so under `#[tokio::test(start_paused = true)]` a test with
//! seconds of scripted motion finishes at once and always the same way.

use std::sync::Arc;

use reel_engine::{Registry, tree_from_str};
use reel_robot::mock::{MockRobot, Outcome};
use reel_robot::{ArmId, SafeRobot};
use reel_skills::nodes::{SkillContext, register};

/// The mock and a registry whose skills command it (through the safety filter).
fn setup() -> (Arc<MockRobot>, Registry) {
    let mock = Arc::new(MockRobot::new());
    let mut registry = Registry::default();
    register(&mut registry, SkillContext::new(SafeRobot::new(mock.clone())));
    (mock, registry)
}

/// A move that faults once, retried: the tree recovers and the arm got two move commands.
const RETRIED_MOVE: &str = r#"
trees:
  t:
    retry:
      max_attempts: 2
      child:
        move_arm_by: {arm: psm1, offset: [0, 0, 5mm]}
"#;

#[tokio::main(flavor = "current_thread", start_paused = true)]
async fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (mock, registry) = setup();
    mock.mock_arm(ArmId::Psm1).script([Outcome::Fault { after_ms: 50 }]);
    let mut tree = tree_from_str(RETRIED_MOVE, &registry)?;
    let outcome = tree.run().await?;
    println!("finished: {}", outcome.status);
    for r in mock.log() {
        println!("{:6.3} s  {}  {:?}", r.t_s, r.arm, r.command);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use reel_engine::Status;
    use reel_robot::mock::Command;

    /// The commands one arm received, in order.
    fn commands(mock: &MockRobot, arm: ArmId) -> Vec<Command> {
        mock.log().into_iter().filter(|r| r.arm == arm).map(|r| r.command).collect()
    }

    #[tokio::test(start_paused = true)]
    async fn a_faulted_arm_fails_the_move_and_the_retry_does_not_hide_it() {
        let (mock, registry) = setup();
        // A FAULT stays until the arm is re-enabled: the second attempt fails too.
        mock.mock_arm(ArmId::Psm1).script([Outcome::Fault { after_ms: 50 }]);
        let mut tree = tree_from_str(RETRIED_MOVE, &registry).unwrap();
        assert_eq!(tree.run().await.unwrap().status, Status::Failure);
        let moves = commands(&mock, ArmId::Psm1).into_iter().filter(|c| matches!(c, Command::MoveCp { .. })).count();
        assert_eq!(moves, 1, "the faulted arm is not commanded again: {:?}", mock.log());
    }

    #[tokio::test(start_paused = true)]
    async fn an_ik_error_is_retried_with_a_second_command() {
        let (mock, registry) = setup();
        mock.mock_arm(ArmId::Psm1).script([Outcome::IkError { after_ms: 5 }, Outcome::Succeed { after_ms: 20 }]);
        let mut tree = tree_from_str(RETRIED_MOVE, &registry).unwrap();
        assert_eq!(tree.run().await.unwrap().status, Status::Success);
        let moves: Vec<Command> = commands(&mock, ArmId::Psm1).into_iter().filter(|c| matches!(c, Command::MoveCp { .. })).collect();
        assert_eq!(moves.len(), 2);
        // The goal of both commands is the same point 5 mm deeper (camera z) than the start.
        if let [Command::MoveCp { goal: a }, Command::MoveCp { goal: b }] = moves.as_slice() {
            assert!((a.translation.vector - b.translation.vector).norm() < 1e-12);
        }
    }

    #[tokio::test(start_paused = true)]
    async fn a_halted_move_leaves_the_arm_holding() {
        let (mock, registry) = setup();
        mock.mock_arm(ArmId::Psm1).script([Outcome::NeverFinish]);
        let src = "trees:\n  t:\n    timeout:\n      duration: 200ms\n      child:\n        move_arm_by: {arm: psm1, offset: [0, 0, 5mm]}\n";
        let mut tree = tree_from_str(src, &registry).unwrap();
        assert_eq!(tree.run().await.unwrap().status, Status::Failure);
        assert!(matches!(commands(&mock, ArmId::Psm1).last(), Some(Command::Hold)), "{:?}", mock.log());
    }
}
