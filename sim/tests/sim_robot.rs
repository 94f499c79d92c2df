//! The simulated dVRK through the robot interface (and the safety filter): busy → idle moves,
//! cancellation, timeout at the reach limit, IK errors, FAULT, refused commands, grasping and
//! measurable needle dragging.

use std::sync::Arc;

use nalgebra::{Isometry3, Vector3};
use reel_geometry::frames::Pose;
use reel_sim::arm::downward_gripper;
use reel_sim::scene::SceneConfig;
use reel_sim::{EventKind, SimRobot};
use reel_robot::{ArmId, Robot, RobotError, SafeRobot, SafetyRule};

/// A 10 cm thread across two phantoms 3 cm apart, so that it spans the gap in the air where a
/// jaw can close on it without touching the tissue.
fn small_scene() -> SceneConfig {
    let src = "thread:\n  length_m: 0.1\n  path_m: [[-0.03, 0.0, 0.0004], [-0.005, 0.0, 0.0004], [0.0, 0.0, 0.0064], [0.03, 0.0, 0.0064], [0.035, 0.0, 0.0004], [0.07, 0.0, 0.0004]]\nprops:\n  - {from_m: [0.0, -0.02, 0.003], to_m: [0.0, 0.02, 0.003], radius_m: 0.003}\n  - {from_m: [0.03, -0.02, 0.003], to_m: [0.03, 0.02, 0.003], radius_m: 0.003}\n";
    let mut s = SceneConfig::from_yaml(src, "small.yaml").unwrap();
    s.sim.settle_s = 0.5;
    s.tissue.size_m = [0.3, 0.3];
    s
}

/// The thread particle in the middle of the span between the phantoms.
fn span_middle(sim: &SimRobot) -> usize {
    sim.with_world(|w| {
        let c = w.thread.centerline();
        (0..c.len()).min_by(|&a, &b| (c[a].x - 0.015).abs().total_cmp(&(c[b].x - 0.015).abs())).unwrap()
    })
    .unwrap()
}

fn robot() -> (SimRobot, SafeRobot, Pose) {
    let sim = SimRobot::from_scene(small_scene(), 1);
    let safe = SafeRobot::new(Arc::new(sim.clone()));
    let cam_t_world = sim.with_world(|w| w.world_t_camera.inverse()).unwrap();
    (sim, safe, cam_t_world)
}

#[tokio::test]
async fn move_completes_on_busy_to_idle_at_the_speed_limit() {
    let (sim, safe, c_t_w) = robot();
    let arm = safe.arm(ArmId::Psm1);
    let start = arm.measured_cp().unwrap();
    let goal = Isometry3::from_parts((start.translation.vector + Vector3::new(0.02, 0.0, 0.0)).into(), start.rotation);
    let t0 = safe.now_s();
    arm.move_cp(goal).await.unwrap();
    let took = safe.now_s() - t0;
    let speed = sim.with_world(|w| w.arms[0].config.max_speed_m_s).unwrap();
    assert!((took - 0.02 / speed).abs() < 0.02, "took {took} s");
    assert!(!arm.operating_state().is_busy);
    let m = arm.measured_cp().unwrap();
    assert!((m.translation.vector - goal.translation.vector).norm() < 1e-9);
    // The camera-frame pose is the world tip seen through camera_T_world.
    let tip_w = sim.with_world(|w| w.arms[0].tip).unwrap();
    assert!(((c_t_w * tip_w).translation.vector - m.translation.vector).norm() < 1e-9);
}

#[tokio::test]
async fn dropping_a_move_stops_the_arm_where_it_is() {
    let (_sim, safe, _) = robot();
    let arm = safe.arm(ArmId::Psm2);
    let start = arm.measured_cp().unwrap();
    let goal = Isometry3::from_parts((start.translation.vector + Vector3::new(-0.03, 0.0, 0.0)).into(), start.rotation);
    tokio::select! {
        r = arm.move_cp(goal) => panic!("finished early: {r:?}"),
        _ = safe.sleep(0.2) => {}
    }
    let stopped = arm.setpoint_cp().unwrap();
    let moved = (stopped.translation.vector - start.translation.vector).norm();
    assert!(moved > 0.002 && moved < 0.025, "moved {moved}");
    safe.sleep(0.5).await;
    assert!((arm.measured_cp().unwrap().translation.vector - stopped.translation.vector).norm() < 1e-12);
    assert!(!arm.operating_state().is_busy);
}

#[tokio::test]
async fn reach_limit_times_out_and_far_goals_are_ik_errors() {
    let (sim, _safe, _) = robot();
    let arm = sim.arm(ArmId::Psm1);
    let base = arm.measured_cp().unwrap();
    // Beyond the reach (0.3 m) but not absurd: busy at the limit, then a timeout.
    let dir = base.translation.vector.normalize();
    let out = Isometry3::from_parts((dir * 0.4).into(), base.rotation);
    match arm.move_cp(out).await {
        Err(RobotError::Timeout { arm, command, .. }) => assert_eq!((arm.as_str(), command.as_str()), ("PSM1", "move_cp")),
        r => panic!("expected a timeout, got {r:?}"),
    }
    let at = sim.with_world(|w| w.arms[0].at_limit).unwrap();
    assert!(at);
    let before = arm.measured_cp().unwrap();
    let far = Isometry3::from_parts((dir * 2.0).into(), base.rotation);
    assert!(matches!(arm.move_cp(far).await, Err(RobotError::Unreachable { .. })));
    assert_eq!(arm.measured_cp().unwrap(), before, "an IK failure does not move the arm");
}

#[tokio::test]
async fn fault_during_a_move_is_reported() {
    let (sim, safe, _) = robot();
    let arm = safe.arm(ArmId::Psm1);
    let start = arm.measured_cp().unwrap();
    let goal = Isometry3::from_parts((start.translation.vector + Vector3::new(0.0, 0.03, 0.0)).into(), start.rotation);
    let r = tokio::join!(arm.move_cp(goal), async {
        safe.sleep(0.1).await;
        sim.inject_fault(ArmId::Psm1).unwrap();
    })
    .0;
    assert!(matches!(r, Err(RobotError::Fault { .. })), "{r:?}");
    assert!(matches!(arm.move_cp(start).await, Err(RobotError::Fault { .. })));
}

#[tokio::test]
async fn refused_commands_never_move_the_arm() {
    let (sim, safe, c_t_w) = robot();
    let arm = safe.arm(ArmId::Psm1);
    let before = sim.with_world(|w| (w.arms[0].tip, w.arms[0].jaw_rad, w.arms[0].command_seq)).unwrap();
    // Into the tissue (below the configured plane), and far outside the workspace.
    let into = c_t_w * downward_gripper(Vector3::new(0.0, 0.0, -0.01));
    let e = arm.move_cp(into).await.unwrap_err();
    assert!(matches!(&e, RobotError::Safety(v) if matches!(v.rule, SafetyRule::TissueClearance { .. })), "{e}");
    let e = arm.move_cp(c_t_w * downward_gripper(Vector3::new(0.0, 0.0, 0.5))).await.unwrap_err();
    assert!(matches!(&e, RobotError::Safety(v) if matches!(v.rule, SafetyRule::Workspace { .. })), "{e}");
    let e = arm.jaw_move(1.6).await.unwrap_err();
    assert!(matches!(&e, RobotError::Safety(v) if matches!(v.rule, SafetyRule::JawLimit { .. })), "{e}");
    let after = sim.with_world(|w| (w.arms[0].tip, w.arms[0].jaw_rad, w.arms[0].command_seq)).unwrap();
    assert_eq!(before, after);
}

/// Grasps the thread at particle `index` with PSM1 through the interface, the tips 1.5 mm past it.
async fn grasp(sim: &SimRobot, safe: &SafeRobot, c_t_w: &Pose, index: usize) {
    let arm = safe.arm(ArmId::Psm1);
    let p = sim.with_world(|w| w.thread.centerline()[index]).unwrap();
    arm.jaw_move(0.8).await.unwrap();
    arm.move_cp(c_t_w * downward_gripper(p + Vector3::new(0.0, 0.0, 0.01))).await.unwrap();
    arm.move_cp(c_t_w * downward_gripper(p - Vector3::new(0.0, 0.0, 0.0015))).await.unwrap();
    arm.jaw_move(-0.3).await.unwrap();
}

#[tokio::test]
async fn grasp_through_the_interface_holds_and_dragging_moves_the_needle() {
    let (sim, safe, c_t_w) = robot();
    let i = span_middle(&sim);
    grasp(&sim, &safe, &c_t_w, i).await;
    let arm = safe.arm(ArmId::Psm1);
    let jaw = arm.jaw_measured().unwrap();
    assert!(jaw > 0.0, "a jaw holding thread stops before closing fully ({jaw})");
    assert!(sim.events().iter().any(|e| matches!(e.kind, EventKind::Capture { strands: 1, .. })), "{:?}", sim.events());
    assert!(!sim.events().iter().any(|e| matches!(e.kind, EventKind::Pinch { .. })), "{:?}", sim.events());
    let drag0 = sim.with_world(|w| w.needle_drag_m).unwrap();
    // Pull away from the needle, over the second phantom: the needle is dragged.
    let tip = sim.with_world(|w| w.arms[0].tip.translation.vector).unwrap();
    arm.move_cp(c_t_w * downward_gripper(tip + Vector3::new(0.04, 0.0, 0.01))).await.unwrap();
    safe.sleep(0.3).await;
    let drag = sim.with_world(|w| w.needle_drag_m).unwrap() - drag0;
    assert!(drag > 0.005, "needle drag {drag}");
    // Opening lets go.
    arm.jaw_move(0.8).await.unwrap();
    assert!(sim.with_world(|w| !w.holds(0)).unwrap());
}

#[tokio::test]
async fn slip_probability_one_always_slips() {
    let mut scene = small_scene();
    scene.jaw.slip_probability = 1.0;
    let sim = SimRobot::from_scene(scene, 9);
    let safe = SafeRobot::new(Arc::new(sim.clone()));
    let c_t_w = sim.with_world(|w| w.world_t_camera.inverse()).unwrap();
    let i = span_middle(&sim);
    grasp(&sim, &safe, &c_t_w, i).await;
    safe.sleep(1.2).await;
    let ev = sim.events();
    assert!(ev.iter().any(|e| matches!(e.kind, EventKind::Slip { .. })), "{ev:?}");
    assert!(safe.arm(ArmId::Psm1).jaw_measured().unwrap() < 0.0, "after a slip the jaw closes fully");
}

#[tokio::test]
async fn commands_can_run_on_spawned_tasks() {
    // Tree nodes run actions as spawned tasks: the futures must be Send + 'static.
    let (_sim, safe, _) = robot();
    let arm = safe.arm(ArmId::Psm2);
    let start = arm.measured_cp().unwrap();
    let goal = Isometry3::from_parts((start.translation.vector + Vector3::new(0.0, 0.0, 0.005)).into(), start.rotation);
    let task = tokio::spawn(async move { arm.move_cp(goal).await });
    task.await.unwrap().unwrap();
    assert!((safe.arm(ArmId::Psm2).measured_cp().unwrap().translation.vector - goal.translation.vector).norm() < 1e-9);
}

/// With a registration error, a camera-frame goal lands beside its target by that error, and
/// the arm reports the goal it was sent; with a kinematic error, the true tip is off by the
/// error while `measured_cp` reports the commanded pose.
#[tokio::test]
async fn registration_and_kinematic_errors_move_the_true_tip_off_the_goal() {
    use reel_sim::scene::PoseError;
    for (reg, kin) in [([0.002, -0.001, 0.0], [0.0; 3]), ([0.0; 3], [0.0, 0.0015, 0.001])] {
        let mut scene = small_scene();
        scene.arms.psm1.registration_error = PoseError { offset_m: reg, rotation_rad: [0.0; 3] };
        scene.arms.psm1.kinematic_error = PoseError { offset_m: kin, rotation_rad: [0.0; 3] };
        let sim = SimRobot::from_scene(scene, 1);
        let safe = SafeRobot::new(Arc::new(sim.clone()));
        let c_t_w = sim.with_world(|w| w.world_t_camera.inverse()).unwrap();
        let target_w = Vector3::new(0.01, 0.0, 0.03);
        let goal_c = c_t_w * downward_gripper(target_w);
        safe.arm(ArmId::Psm1).move_cp(goal_c).await.unwrap();
        let reported = safe.arm(ArmId::Psm1).measured_cp().unwrap();
        assert!((reported.translation.vector - goal_c.translation.vector).norm() < 1e-9, "the arm reports the goal it was sent");
        let tip_w = sim.with_world(|w| w.arms[0].tip.translation.vector).unwrap();
        let miss = tip_w - target_w;
        let expected = Vector3::from(reg).norm().max(Vector3::from(kin).norm());
        assert!((miss.norm() - expected).abs() < 1e-6, "missed by {:.3} mm, expected {:.3} mm", miss.norm() * 1e3, expected * 1e3);
    }
}

/// Two robots from the small scene with camera noise σ = 4 and the same seed.
fn noisy_twins(seed: u64) -> (SimRobot, SimRobot) {
    let mut scene = small_scene();
    scene.camera.noise_std = 4.0;
    (SimRobot::from_scene(scene.clone(), seed), SimRobot::from_scene(scene, seed))
}

#[tokio::test]
async fn reading_the_ground_truth_leaves_the_camera_noise_of_the_next_frames_alone() {
    // Two robots from the same scene and seed; one has its ground truth read before every frame
    // (as a test or a trial does): the frames the skills see are the same, pixel for pixel.
    let (a, b) = noisy_twins(3);
    for _ in 0..2 {
        let truth = b.ground_truth().unwrap();
        assert!(!truth.centerline_camera_m.is_empty());
        let (fa, fb) = (a.camera().latest().await.unwrap(), b.camera().latest().await.unwrap());
        assert!(fa.left == fb.left && fa.right == fb.right, "a frame changed by reading the truth");
    }
    // The noise itself differs from instant to instant.
    let f1 = a.camera().latest().await.unwrap();
    a.with_world_mut(|w| w.run_for(0.05)).unwrap();
    let f2 = a.camera().latest().await.unwrap();
    assert!(f1.left != f2.left);
}

#[tokio::test]
async fn an_extra_frame_leaves_the_later_frames_alone() {
    // Two robots from the same scene and seed; one takes an extra frame at each instant (as
    // `reel run --record` does to draw a picture): two frames of one instant are the same
    // frame, and the frames after it are those of the run without the extra ones.
    let (a, b) = noisy_twins(5);
    for _ in 0..3 {
        let extra = b.camera().latest().await.unwrap();
        let (fa, fb) = (a.camera().latest().await.unwrap(), b.camera().latest().await.unwrap());
        assert!(extra.left == fb.left && extra.right == fb.right, "two frames of one instant differ");
        assert!(fa.left == fb.left && fa.right == fb.right, "a frame changed by an extra frame before it");
        for r in [&a, &b] {
            r.with_world_mut(|w| w.run_for(0.05)).unwrap();
        }
    }
}
