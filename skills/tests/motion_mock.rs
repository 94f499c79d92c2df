//! The lifting and lengthening skills (docs/method.md §5–6) on the mock robot: the setpoints
//! they stream match the formulas, at ≥ 100 Hz of robot time, through the safety filter; a halt
//! mid-motion holds the arm.
//!
//! Scene: the camera looks along +z at a tissue plane at depth 120 mm, so the tissue normal n
//! is −z; PSM1's tool tip starts at [−10 mm, 0, 100 mm] (identity registration), holding the
//! thread 20.6 mm from the needle end p1 = [−30 mm, 0, 105 mm].

use std::sync::Arc;

use nalgebra::{UnitQuaternion, Vector3};
use reel_engine::value::Shared;
use reel_engine::{PortValue, Registry, Status, Tree, tree_from_str};
use reel_geometry::TissueSurface;
use reel_perception::TissueEstimate;
use reel_robot::mock::{Command, MockRobot};
use reel_robot::{ArmId, SafeRobot, SafetyConfig};
use reel_skills::nodes::{SkillContext, register};

const START: [f64; 3] = [-0.01, 0.0, 0.1];
const P1: [f64; 3] = [-0.03, 0.0, 0.105];
const N: [f64; 3] = [0.0, 0.0, -1.0];

fn setup(safety: Option<SafetyConfig>) -> (Arc<MockRobot>, Registry) {
    let mut mock = MockRobot::new();
    if let Some(s) = safety {
        mock = mock.with_safety(s);
    }
    let mock = Arc::new(mock);
    let mut reg = Registry::default();
    register(&mut reg, SkillContext::new(SafeRobot::new(mock.clone())));
    (mock, reg)
}

fn tissue() -> Shared<TissueEstimate> {
    let pts: Vec<Vector3<f64>> = (-40..=40).flat_map(|i| (-40..=40).map(move |j| Vector3::new(i as f64 * 1e-3, j as f64 * 1e-3, 0.12))).collect();
    let surface = TissueSurface::new(pts, vec![], Vector3::from(N)).unwrap();
    Shared::new(TissueEstimate { surface: Arc::new(surface), times: Default::default() })
}

/// A tree of one node with the tissue estimate put on the blackboard as `{tissue}`.
fn tree(node: &str, reg: &Registry) -> Tree {
    let t = tree_from_str(&format!("trees:\n  t:\n    {node}\n"), reg).unwrap();
    let bb = t.blackboard();
    bb.set(bb.find("tissue").expect("the node reads {tissue}"), tissue().into_value());
    t
}

/// (time, setpoint) of every servo_cp PSM1 got.
fn servos(mock: &MockRobot) -> Vec<(f64, reel_geometry::frames::Pose)> {
    mock.log()
        .into_iter()
        .filter(|r| r.arm == ArmId::Psm1)
        .filter_map(|r| match r.command {
            Command::ServoCp { setpoint } => Some((r.t_s, setpoint)),
            _ => None,
        })
        .collect()
}

fn rate_at_least_100_hz(s: &[(f64, reel_geometry::frames::Pose)]) {
    for w in s.windows(2) {
        assert!(w[1].0 - w[0].0 <= 0.01 + 1e-6, "setpoints {:.4} s apart", w[1].0 - w[0].0);
    }
}

const NEEDLE: &str = "needle_end: [-30mm, 0, 105mm]";

#[tokio::test(start_paused = true)]
async fn circular_lift_streams_the_arc_about_the_needle_end_turning_the_gripper_in_step() {
    let (mock, reg) = setup(None);
    let mut t = tree(&format!("circular_lift: {{arm: psm1, tissue: \"{{tissue}}\", {NEEDLE}, radius: \"{{r}}\", angle: \"{{phi}}\"}}"), &reg);
    assert_eq!(t.run().await.unwrap().status, Status::Success);
    let (p1, n, start) = (Vector3::from(P1), Vector3::from(N), Vector3::from(START));
    let v = start - p1;
    let r = v.norm();
    let phi = (v.normalize().dot(&n)).acos();
    let s = servos(&mock);
    // 10 mm/s at 100 Hz: a setpoint every 0.1 mm of arc
    let want = (r * phi / 1e-4).ceil() as usize;
    assert_eq!(s.len(), want, "setpoints");
    rate_at_least_100_hz(&s);
    for (k, (_, sp)) in s.iter().enumerate() {
        let p = sp.translation.vector;
        assert!(((p - p1).norm() - r).abs() < 1e-9, "setpoint {k} is {:.4} mm off the circle of |v| about p1", ((p - p1).norm() - r) * 1e3);
        // the same fraction of ΔR as of the arc (the mock starts at the identity orientation)
        let turned = (p - p1).angle(&v);
        assert!((sp.rotation.angle() - turned).abs() < 1e-9, "setpoint {k}: gripper turned {} rad, point {} rad", sp.rotation.angle(), turned);
    }
    let (_, end) = s.last().unwrap();
    assert!((end.translation.vector - (p1 + r * n)).norm() < 1e-9, "ends at p1 + |v|·n");
    let delta = UnitQuaternion::rotation_between(&v, &n).unwrap();
    assert!(end.rotation.angle_to(&delta) < 1e-9, "ends at ΔR·R_grasp");
    assert!(mock.log().iter().all(|r| !matches!(r.command, Command::MoveCp { .. })));
    let bb = t.blackboard();
    assert_eq!(bb.get(bb.find("r").unwrap()).and_then(|v| v.as_f64()).map(|x| (x - r).abs() < 1e-12), Some(true));
    assert_eq!(bb.get(bb.find("phi").unwrap()).and_then(|v| v.as_f64()).map(|x| (x - phi).abs() < 1e-12), Some(true));
}

#[tokio::test(start_paused = true)]
async fn direct_lift_rises_straight_along_the_normal_to_the_same_height() {
    let (mock, reg) = setup(None);
    let mut t = tree(&format!("direct_lift: {{arm: psm1, tissue: \"{{tissue}}\", {NEEDLE}}}"), &reg);
    assert_eq!(t.run().await.unwrap().status, Status::Success);
    let (p1, n, start) = (Vector3::from(P1), Vector3::from(N), Vector3::from(START));
    let s = servos(&mock);
    rate_at_least_100_hz(&s);
    for (_, sp) in &s {
        let d = sp.translation.vector - start;
        assert!((d - n * d.dot(&n)).norm() < 1e-12, "off the line along n");
        assert_eq!(sp.rotation, UnitQuaternion::identity());
    }
    let end = s.last().unwrap().1.translation.vector;
    assert!(((end - p1).dot(&n) - (start - p1).norm()).abs() < 1e-9, "ends |v| above p1 along n");
}

#[tokio::test(start_paused = true)]
async fn lengthen_is_clipped_at_h_workspace_measured_along_the_normal() {
    // The tip is 20 mm above the tissue (depth 100 mm over 120 mm): 30 mm asked, 35 mm allowed.
    let (mock, reg) = setup(None);
    let mut t = tree("lengthen: {arm: psm1, tissue: \"{tissue}\", distance: 30mm, h_workspace: 35mm, moved: \"{moved}\", height: \"{h}\"}", &reg);
    assert_eq!(t.run().await.unwrap().status, Status::Success);
    let s = servos(&mock);
    rate_at_least_100_hz(&s);
    let end = s.last().unwrap().1.translation.vector;
    assert!((end - Vector3::new(-0.01, 0.0, 0.085)).norm() < 1e-9, "{end:?}");
    let bb = t.blackboard();
    let get = |k: &str| bb.get(bb.find(k).unwrap()).and_then(|v| v.as_f64()).unwrap();
    assert!((get("moved") - 0.015).abs() < 1e-9 && (get("h") - 0.035).abs() < 1e-9);
    // unclipped: the whole distance
    let (mock, reg) = setup(None);
    let mut t = tree("lengthen: {arm: psm1, tissue: \"{tissue}\", distance: 10mm, h_workspace: 35mm}", &reg);
    assert_eq!(t.run().await.unwrap().status, Status::Success);
    assert!((servos(&mock).last().unwrap().1.translation.vector.z - 0.09).abs() < 1e-9);
    // already at, or above, h_workspace: no motion
    for h in ["20mm", "15mm"] {
        let (mock, reg) = setup(None);
        let mut t = tree(&format!("lengthen: {{arm: psm1, tissue: \"{{tissue}}\", distance: 10mm, h_workspace: {h}}}"), &reg);
        assert_eq!(t.run().await.unwrap().status, Status::Success);
        assert!(servos(&mock).is_empty(), "h_workspace {h}");
    }
}

#[tokio::test(start_paused = true)]
async fn a_halt_mid_lift_holds_the_arm() {
    let (mock, reg) = setup(None);
    let mut t = tree(&format!("timeout: {{duration: 500ms, child: {{circular_lift: {{arm: psm1, tissue: \"{{tissue}}\", {NEEDLE}}}}}}}"), &reg);
    assert_eq!(t.run().await.unwrap().status, Status::Failure);
    let s = servos(&mock);
    assert!((45..=55).contains(&s.len()), "about 0.5 s of 100 Hz setpoints, got {}", s.len());
    let log = mock.log();
    assert!(matches!(log.last().map(|r| &r.command), Some(Command::Hold)), "the halt holds the arm last: {:?}", log.last());
    assert!(t.held_resources().is_empty());
}

#[tokio::test(start_paused = true)]
async fn a_lift_the_safety_filter_refuses_sends_nothing() {
    // The arc ends 20.6 mm above p1 (depth 84 mm); a workspace starting at 90 mm refuses it.
    let safety = SafetyConfig { workspace_min_m: [-0.1, -0.1, 0.09], ..SafetyConfig::default() };
    let (mock, reg) = setup(Some(safety));
    let mut t = tree(&format!("failure_reason: {{code: \"{{why}}\", child: {{circular_lift: {{arm: psm1, tissue: \"{{tissue}}\", {NEEDLE}}}}}}}"), &reg);
    assert_eq!(t.run().await.unwrap().status, Status::Failure);
    assert!(servos(&mock).is_empty(), "{:?}", mock.log());
    let bb = t.blackboard();
    assert_eq!(bb.get(bb.find("why").unwrap()).map(|v| v.display()), Some("safety_refused".into()));
}
