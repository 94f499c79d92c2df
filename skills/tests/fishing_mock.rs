//! `fishing` (docs/method.md §7, Algorithm 2) on the mock robot: the goals are p_hold − i·s·n,
//! the free gripper meets each one step below the holder in R_bi-grasp and closes before the
//! holder opens, the holder retracts, the new holder lifts back to the old holder's height, the
//! roles swap, and it stops within reach of the needle; a missed handoff leaves the holder
//! holding; a halt holds both arms.
//!
//! Scene: camera along +z, tissue plane at depth 200 mm (n = −z); PSM1 holds the thread at
//! [−10 mm, 0, 100 mm], PSM2 is free at [10 mm, 0, 100 mm] (identity registrations).

use std::sync::Arc;

use nalgebra::Vector3;
use reel_engine::value::Shared;
use reel_engine::{PortValue, Registry, Status, Tree, Value, tree_from_str};
use reel_geometry::TissueSurface;
use reel_geometry::frames::Pose;
use reel_perception::TissueEstimate;
use reel_robot::mock::{Command, MockRobot, Outcome};
use reel_robot::{ArmId, SafeRobot};
use reel_skills::nodes::{SkillContext, register};

const HOLD: [f64; 3] = [-0.01, 0.0, 0.1];
const N: [f64; 3] = [0.0, 0.0, -1.0];

fn setup() -> (Arc<MockRobot>, Registry) {
    let mock = Arc::new(MockRobot::new());
    let mut reg = Registry::default();
    register(&mut reg, SkillContext::new(SafeRobot::new(mock.clone())));
    (mock, reg)
}

fn tree(node: &str, reg: &Registry) -> Tree {
    let t = tree_from_str(&format!("trees:\n  t:\n    {node}\n"), reg).unwrap();
    let pts: Vec<Vector3<f64>> = (-50..=50).flat_map(|i| (-50..=50).map(move |j| Vector3::new(i as f64 * 1e-3, j as f64 * 1e-3, 0.2))).collect();
    let est = TissueEstimate { surface: Arc::new(TissueSurface::new(pts, vec![], Vector3::from(N)).unwrap()), times: Default::default() };
    let bb = t.blackboard();
    bb.set(bb.find("tissue").unwrap(), Shared::new(est).into_value());
    t
}

/// What each arm did, in order: servo setpoints and jaw moves (angle).
#[derive(Debug, Clone)]
enum Step {
    Servo(ArmId, Pose),
    Jaw(ArmId, f64),
    Hold(ArmId),
}

fn steps(mock: &MockRobot) -> Vec<Step> {
    mock.log()
        .into_iter()
        .filter_map(|r| match r.command {
            Command::ServoCp { setpoint } => Some(Step::Servo(r.arm, setpoint)),
            Command::JawMove { angle_rad } => Some(Step::Jaw(r.arm, angle_rad)),
            Command::Hold => Some(Step::Hold(r.arm)),
            _ => None,
        })
        .collect()
}

/// The last setpoint each arm was sent before each of its closing jaw moves.
fn grasps(steps: &[Step]) -> Vec<(ArmId, Pose)> {
    let mut last: [Option<Pose>; 2] = [None, None];
    let mut out = Vec::new();
    for s in steps {
        match s {
            Step::Servo(a, p) => last[*a as usize] = Some(*p),
            Step::Jaw(a, angle) if *angle < 0.0 => out.push((*a, last[*a as usize].expect("a setpoint before the close"))),
            _ => {}
        }
    }
    out
}

fn get(t: &Tree, key: &str) -> Value {
    let bb = t.blackboard();
    bb.get(bb.find(key).unwrap()).unwrap_or_else(|| panic!("{key} unset"))
}

#[tokio::test(start_paused = true)]
async fn fishing_steps_down_the_thread_handing_it_over_until_the_needle_is_within_reach() {
    // l_thread 50 mm > h_workspace 40 mm: goals 15, 30, 45, 50 mm down; after three handoffs
    // 5 mm are left, within the 10 mm reach.
    let (mock, reg) = setup();
    let mut t = tree(
        "fishing: {arm: psm1, tissue: \"{tissue}\", thread_length: 50mm, h_workspace: 40mm, goals: \"{goals}\", steps: \"{steps}\", holder: \"{holder}\", needle_distance: \"{d}\"}",
        &reg,
    );
    assert_eq!(t.run().await.unwrap().status, Status::Success);
    let (hold, n) = (Vector3::from(HOLD), Vector3::from(N));
    // the goals p_hold − i·s·n
    let Value::List(goals) = get(&t, "goals") else { panic!("goals") };
    let want = [0.015, 0.03, 0.045, 0.05];
    assert_eq!(goals.len(), want.len());
    for (g, d) in goals.iter().zip(want) {
        let Value::Pose(g) = g else { panic!("{g:?}") };
        assert!((Vector3::from(g.xyz_m) - (hold - d * n)).norm() < 1e-12, "goal {d}");
    }
    assert_eq!(get(&t, "steps").as_f64(), Some(3.0));
    assert_eq!(get(&t, "holder").display(), "psm2", "three swaps: psm1 → psm2 → psm1 → psm2");
    assert!((get(&t, "d").as_f64().unwrap() - 0.005).abs() < 1e-9);
    let s = steps(&mock);
    let g = grasps(&s);
    // The roles alternate, and each grasp is one step (15 mm) below the holder, which the
    // previous lift brought back to p_hold's height: the thread point i·s down from the first
    // hold, reeled in by (i − 1)·s.
    assert_eq!(g.iter().map(|(a, _)| *a).collect::<Vec<_>>(), [ArmId::Psm2, ArmId::Psm1, ArmId::Psm2]);
    for (k, (arm, p)) in g.iter().enumerate() {
        assert!((p.translation.vector - (hold - 0.015 * n)).norm() < 1e-9, "grasp {k} by {arm} at {:?}", p.translation.vector);
        // R_bi-grasp: the thread (along n) runs along the gripper's z; the approach y is horizontal
        assert!((p.rotation * Vector3::z() - n).norm() < 1e-9, "grasp {k}: z is n");
        assert!((p.rotation * Vector3::y()).dot(&n).abs() < 1e-9, "grasp {k}: y is perpendicular to n");
    }
    // Each handoff: the new holder closes, then the old one opens; the new holder then lifts
    // back to p_hold's height along n.
    let jaws: Vec<(ArmId, bool)> = s.iter().filter_map(|x| if let Step::Jaw(a, ang) = x { Some((*a, *ang > 0.0)) } else { None }).collect();
    let expected = [
        (ArmId::Psm2, true), (ArmId::Psm2, false), (ArmId::Psm1, true),
        (ArmId::Psm1, true), (ArmId::Psm1, false), (ArmId::Psm2, true),
        (ArmId::Psm2, true), (ArmId::Psm2, false), (ArmId::Psm1, true),
    ];
    assert_eq!(jaws, expected, "open/close order (true = open)");
    let end = |arm: ArmId| s.iter().rev().find_map(|x| if let Step::Servo(a, p) = x { (*a == arm).then_some(p.translation.vector) } else { None }).unwrap();
    assert!((end(ArmId::Psm2) - hold).norm() < 1e-9, "the last holder is back at p_hold: {:?}", end(ArmId::Psm2));
    // the old holder backed off along its approach axis, away from the thread
    assert!((end(ArmId::Psm1) - hold).norm() > 0.019);
}

#[tokio::test(start_paused = true)]
async fn a_short_thread_is_taken_in_one_step_and_the_step_follows_from_w_and_theta() {
    // l_thread 30 mm ≤ h_workspace 60 mm: one goal, 30 mm below the holder.
    let (mock, reg) = setup();
    let mut t = tree("fishing: {arm: psm1, tissue: \"{tissue}\", thread_length: 30mm, steps: \"{steps}\"}", &reg);
    assert_eq!(t.run().await.unwrap().status, Status::Success);
    let g = grasps(&steps(&mock));
    assert_eq!(g.len(), 1);
    assert!((g[0].1.translation.vector - (Vector3::from(HOLD) - 0.03 * Vector3::from(N))).norm() < 1e-9);
    // w = 2 mm, θ = 10°: s = 11.3 mm, so 50 mm take ⌈50 / 11.34⌉ = 5 goals
    let (_, reg) = setup();
    let mut t = tree("fishing: {arm: psm1, tissue: \"{tissue}\", thread_length: 50mm, h_workspace: 40mm, jaw_half_opening: 2mm, cone_half_angle: 10deg, goals: \"{goals}\"}", &reg);
    assert_eq!(t.run().await.unwrap().status, Status::Success);
    let Value::List(goals) = get(&t, "goals") else { panic!() };
    assert_eq!(goals.len(), 5);
    let Value::Pose(g1) = &goals[0] else { panic!() };
    assert!(((Vector3::from(g1.xyz_m) - Vector3::from(HOLD)).norm() - 0.002 / 10f64.to_radians().tan()).abs() < 1e-12);
}

#[tokio::test(start_paused = true)]
async fn no_handoff_is_tried_for_less_thread_than_two_jaws_need() {
    // 4 mm of thread below the holder, the needle to be reached within 1 mm: a handoff there
    // would close the free jaw on the holder's; none is tried, and the thread left decides.
    let (mock, reg) = setup();
    let mut t = tree("failure_reason: {code: \"{why}\", child: {fishing: {arm: psm1, tissue: \"{tissue}\", thread_length: 4mm, reach: 1mm, needle_distance: \"{d}\"}}}", &reg);
    assert_eq!(t.run().await.unwrap().status, Status::Failure);
    assert_eq!(get(&t, "why").display(), "needle_not_reached");
    assert!(grasps(&steps(&mock)).is_empty(), "no jaw closed: {:?}", steps(&mock));
    let Value::Float(d) = get(&t, "d") else { panic!() };
    assert!((d - 0.004).abs() < 1e-9, "{d}");
}

#[tokio::test(start_paused = true)]
async fn a_missed_handoff_reopens_backs_off_and_leaves_the_holder_holding() {
    let (mock, reg) = setup();
    mock.mock_arm(ArmId::Psm2).script_jaw([Outcome::Succeed { after_ms: 10 }, Outcome::Empty { after_ms: 10 }]);
    let mut t = tree("failure_reason: {code: \"{why}\", child: {fishing: {arm: psm1, tissue: \"{tissue}\", thread_length: 50mm, h_workspace: 40mm}}}", &reg);
    assert_eq!(t.run().await.unwrap().status, Status::Failure);
    assert_eq!(get(&t, "why").display(), "handoff_missed");
    let s = steps(&mock);
    assert!(!s.iter().any(|x| matches!(x, Step::Jaw(ArmId::Psm1, _))), "the holder never opened: {s:?}");
    assert!(matches!(s.iter().rev().find(|x| matches!(x, Step::Jaw(ArmId::Psm2, _))), Some(Step::Jaw(_, a)) if *a > 0.0), "the free jaw reopened");
}

#[tokio::test(start_paused = true)]
async fn a_halt_mid_fishing_holds_both_arms() {
    let (mock, reg) = setup();
    let mut t = tree("timeout: {duration: 1s, child: {fishing: {arm: psm1, tissue: \"{tissue}\", thread_length: 50mm, h_workspace: 40mm}}}", &reg);
    assert_eq!(t.run().await.unwrap().status, Status::Failure);
    let s = steps(&mock);
    let tail: Vec<_> = s.iter().rev().take(2).collect();
    assert!(tail.iter().any(|x| matches!(x, Step::Hold(ArmId::Psm2))), "{tail:?}");
    assert!(t.held_resources().is_empty());
}

#[tokio::test(start_paused = true)]
async fn a_re_approach_lower_on_the_thread_goes_lower_by_that_much_and_a_missed_handoff_reports_what_is_left() {
    // After a miss, the holder (PSM1) still holds 50 mm of thread above the needle.
    let (mock, reg) = setup();
    mock.mock_arm(ArmId::Psm2).script_jaw([Outcome::Succeed { after_ms: 10 }, Outcome::Empty { after_ms: 10 }]);
    let mut t = tree("fishing: {arm: psm1, tissue: \"{tissue}\", thread_length: 50mm, h_workspace: 40mm, holder: \"{holder}\", needle_distance: \"{d}\"}", &reg);
    assert_eq!(t.run().await.unwrap().status, Status::Failure);
    assert_eq!(get(&t, "holder").display(), "psm1");
    assert!((get(&t, "d").as_f64().unwrap() - 0.05).abs() < 1e-12);
    // Fishing again, 5 mm lower: the first grasp 20 mm below the holder, goals 20, 35, 50 mm.
    let (mock, reg) = setup();
    let mut t = tree("fishing: {arm: psm1, tissue: \"{tissue}\", thread_length: 50mm, h_workspace: 40mm, lower: 5mm, goals: \"{goals}\"}", &reg);
    assert_eq!(t.run().await.unwrap().status, Status::Success);
    let g = grasps(&steps(&mock));
    assert!((g[0].1.translation.vector - (Vector3::from(HOLD) - 0.02 * Vector3::from(N))).norm() < 1e-9, "{:?}", g[0].1.translation.vector);
    let Value::List(goals) = get(&t, "goals") else { panic!() };
    assert_eq!(goals.len(), 3);
}
