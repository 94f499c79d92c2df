//! Skill nodes in trees against the scriptable mock robot: recovery from scripted faults,
//! halts that stop the arm, and the safety filter refusing commands before they reach an arm.

use std::sync::Arc;

use reel_engine::{Registry, Status, tree_from_str};
use reel_skills::nodes::{SkillContext, register};
use reel_robot::mock::{Command, MockRobot, Outcome};
use reel_robot::{ArmId, SafeRobot};

fn setup() -> (Arc<MockRobot>, Registry) {
    let mock = Arc::new(MockRobot::new());
    let mut reg = Registry::default();
    register(&mut reg, SkillContext::new(SafeRobot::new(mock.clone())));
    (mock, reg)
}

fn commands(mock: &MockRobot, arm: ArmId) -> Vec<Command> {
    mock.log().into_iter().filter(|r| r.arm == arm).map(|r| r.command).collect()
}

#[tokio::test(start_paused = true)]
async fn retry_recovers_from_an_ik_error() {
    let (mock, reg) = setup();
    mock.mock_arm(ArmId::Psm1).script([Outcome::IkError { after_ms: 5 }, Outcome::Succeed { after_ms: 20 }]);
    let mut tree = tree_from_str("trees:\n  t:\n    retry:\n      max_attempts: 3\n      child:\n        move_arm_by: {arm: psm1, offset: [0, 0, 5mm]}\n", &reg).unwrap();
    assert_eq!(tree.run().await.unwrap().status, Status::Success);
    let moves = commands(&mock, ArmId::Psm1).into_iter().filter(|c| matches!(c, Command::MoveCp { .. })).count();
    assert_eq!(moves, 2, "{:?}", mock.log());
}

#[tokio::test(start_paused = true)]
async fn timeout_halts_a_stuck_move_and_the_arm_holds() {
    let (mock, reg) = setup();
    mock.mock_arm(ArmId::Psm1).script([Outcome::NeverFinish]);
    let mut tree = tree_from_str("trees:\n  t:\n    timeout:\n      duration: 100ms\n      child:\n        move_arm_by: {arm: psm1, offset: [0, 0, 5mm]}\n", &reg).unwrap();
    assert_eq!(tree.run().await.unwrap().status, Status::Failure);
    let cmds = commands(&mock, ArmId::Psm1);
    assert!(cmds.iter().any(|c| matches!(c, Command::Cancelled { .. })), "{cmds:?}");
    assert!(matches!(cmds.last(), Some(Command::Hold)), "the halt stops the arm last: {cmds:?}");
    assert!(tree.held_resources().is_empty());
}

#[tokio::test(start_paused = true)]
async fn safety_refusal_fails_the_node_and_nothing_reaches_the_arm() {
    let (mock, reg) = setup();
    // 1 m to the side: outside the workspace box.
    let mut tree = tree_from_str("trees:\n  t:\n    move_arm: {arm: psm2, goal: [1m, 0, 100mm]}\n", &reg).unwrap();
    assert_eq!(tree.run().await.unwrap().status, Status::Failure);
    assert!(commands(&mock, ArmId::Psm2).iter().all(|c| !matches!(c, Command::MoveCp { .. })), "{:?}", mock.log());
}

#[tokio::test(start_paused = true)]
async fn jaw_holds_after_closing_on_something() {
    let (mock, reg) = setup();
    let src = "trees:\n  t:\n    sequence:\n      - close_jaw: {arm: psm1, measured: \"{jaw}\"}\n      - jaw_holds: {arm: psm1}\n";
    let mut tree = tree_from_str(src, &reg).unwrap();
    assert_eq!(tree.run().await.unwrap().status, Status::Success);
    // A slip: the jaw closes, then loses the thread; the check fails afterwards.
    mock.mock_arm(ArmId::Psm1).script([Outcome::Slip { after_ms: 10, slip_after_ms: 5 }]);
    let src = "trees:\n  t:\n    sequence:\n      - close_jaw: {arm: psm1}\n      - wait: {duration: 50ms}\n      - jaw_holds: {arm: psm1}\n";
    let mut tree = tree_from_str(src, &reg).unwrap();
    assert_eq!(tree.run().await.unwrap().status, Status::Failure);
}

#[tokio::test(start_paused = true)]
async fn two_moves_of_one_arm_in_a_parallel_are_serialised() {
    let (mock, reg) = setup();
    let src = "trees:\n  t:\n    parallel:\n      - move_arm_by: {arm: psm1, offset: [0, 0, 2mm]}\n      - move_arm_by: {arm: psm1, offset: [0, 0, 2mm]}\n      - move_arm_by: {arm: psm2, offset: [0, 0, 2mm]}\n";
    let mut tree = tree_from_str(src, &reg).unwrap();
    assert_eq!(tree.run().await.unwrap().status, Status::Success);
    let log = mock.log();
    let psm1: Vec<f64> = log.iter().filter(|r| r.arm == ArmId::Psm1 && matches!(r.command, Command::MoveCp { .. })).map(|r| r.t_s).collect();
    assert_eq!(psm1.len(), 2);
    assert!(psm1[1] - psm1[0] >= 0.009, "the second PSM1 move starts after the first ends: {psm1:?}");
}

#[tokio::test(start_paused = true)]
async fn other_arm_names_the_free_gripper() {
    let (_mock, reg) = setup();
    for (arm, other) in [("psm1", "psm2"), ("psm2", "psm1")] {
        let src = format!("trees:\n  t:\n    sequence:\n      - other_arm: {{arm: {arm}, other: \"{{o}}\"}}\n      - check: {{key: \"{{o}}\", value: {other}}}\n");
        let mut tree = tree_from_str(&src, &reg).unwrap();
        assert_eq!(tree.run().await.unwrap().status, Status::Success, "{arm}");
    }
}

#[test]
fn trees_with_skills_check_without_a_robot() {
    let mut reg = Registry::default();
    register(&mut reg, SkillContext::default());
    let lib = reel_engine::Library::load_str("t.yaml", "trees:\n  t:\n    move_arm: {arm: psm3, goal: [0, 0, 100mm]}\n");
    let diags = reel_engine::check(&lib, &reg, &Default::default());
    let text = reel_engine::diagnostic::render_all(&diags, &lib.sources);
    assert!(text.contains("expected one of psm1, psm2, found `psm3`"), "{text}");
}
