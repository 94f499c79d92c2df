//! The dVRK backend against a real ROS master and the rospy fake PSM (fake_psm.py), one
//! protocol edge case at a time: each case ends the command with the right `RobotError`
//! and leaves the arm safe (held, or nothing sent on a lost link). Commands go through
//! `SafeRobot`, as skills send them.

mod support;

use std::sync::Arc;
use std::time::{Duration, Instant};

use nalgebra::Isometry3;
use reel_dvrk::{DvrkConfig, DvrkRobot};
use reel_robot::{ArmId, RobotError, SafeRobot};
use support::{FakePsm, Master, set_env, write_config};

fn rt() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().unwrap()
}

async fn connect(master: &Master, ns1: &str, ns2: &str, extra: &str) -> (Arc<DvrkRobot>, SafeRobot) {
    let _ = tracing_subscriber::fmt().with_env_filter(tracing_subscriber::EnvFilter::from_default_env()).with_test_writer().try_init();
    set_env(master);
    let cfg = DvrkConfig::from_file(write_config(master, ns1, ns2, extra)).unwrap();
    let robot = Arc::new(DvrkRobot::connect(&cfg).await.unwrap_or_else(|e| panic!("connect: {e}")));
    let safe = SafeRobot::new(robot.clone());
    (robot, safe)
}

async fn ready(safe: &SafeRobot, id: ArmId) {
    let arm = safe.arm(id);
    arm.enable().await.unwrap_or_else(|e| panic!("enable: {e}"));
    arm.home().await.unwrap_or_else(|e| panic!("home: {e}"));
}

/// A camera-frame goal `dx` metres beside the arm's current pose.
fn beside(safe: &SafeRobot, id: ArmId, dx: f64) -> Isometry3<f64> {
    let mut g = safe.arm(id).measured_cp().unwrap();
    g.translation.vector.x += dx;
    g
}

fn held_after(fake: &FakePsm, command: &str) -> bool {
    let c = fake.commands();
    c.iter().position(|x| x == command).is_some_and(|i| c[i + 1..].iter().any(|x| x == "hold"))
}

fn wait_hold(fake: &FakePsm, command: &str) {
    let end = Instant::now() + Duration::from_secs(3);
    while !held_after(fake, command) {
        assert!(Instant::now() < end, "{}: no hold after {command}: {:?}", fake.name, fake.commands());
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn enable_home_with_tool_type_move_jaw_servo_and_no_stale_sample() {
    let master = Master::start();
    let psm1 = FakePsm::start(&master, "P1", "normal", &["--tool-type-request"]);
    let psm2 = FakePsm::start(&master, "P2", "stale", &[]);
    rt().block_on(async {
        let (robot, safe) = connect(&master, "/P1", "/P2", "").await;
        ready(&safe, ArmId::Psm1).await;
        ready(&safe, ArmId::Psm2).await;
        assert!(psm1.commands().contains(&"set_tool_type".to_string()), "the arm asked for its tool type: {:?}", psm1.commands());
        // move_cp: busy then idle, the measured pose is the goal.
        let goal = beside(&safe, ArmId::Psm1, 0.01);
        safe.arm(ArmId::Psm1).move_cp(goal).await.unwrap();
        let reached = safe.arm(ArmId::Psm1).measured_cp().unwrap();
        assert!((reached.translation.vector - goal.translation.vector).norm() < 1e-6);
        // The stale sample the fake sends right after the move is not the one seen.
        for dx in [0.01, -0.01, 0.01] {
            let goal = beside(&safe, ArmId::Psm2, dx);
            safe.arm(ArmId::Psm2).move_cp(goal).await.unwrap();
            let m = safe.arm(ArmId::Psm2).measured_cp().unwrap();
            assert!((m.translation.vector - goal.translation.vector).norm() < 1e-6, "stale measured_cp after the move: {m:?} vs {goal:?}");
        }
        safe.arm(ArmId::Psm1).jaw_move(0.5).await.unwrap();
        assert!((safe.arm(ArmId::Psm1).jaw_measured().unwrap() - 0.5).abs() < 1e-9);
        // servo_cp streams without waiting.
        let mut p = safe.arm(ArmId::Psm1).measured_cp().unwrap();
        for _ in 0..5 {
            p.translation.vector.x += 0.0005;
            safe.arm(ArmId::Psm1).servo_cp(p).unwrap();
            safe.sleep(0.02).await;
        }
        psm1.wait_line("servo_cp", Duration::from_secs(2));
        drop(robot);
    });
    let _ = psm2;
}

#[test]
fn ik_error_is_unreachable_and_not_ready_is_refused() {
    let master = Master::start();
    let psm1 = FakePsm::start(&master, "Q1", "ik_error", &[]);
    let psm2 = FakePsm::start(&master, "Q2", "not_ready", &[]);
    rt().block_on(async {
        let (_robot, safe) = connect(&master, "/Q1", "/Q2", "").await;
        ready(&safe, ArmId::Psm1).await;
        ready(&safe, ArmId::Psm2).await;
        let t = Instant::now();
        let e = safe.arm(ArmId::Psm1).move_cp(beside(&safe, ArmId::Psm1, 0.01)).await.unwrap_err();
        assert!(matches!(e, RobotError::Unreachable { .. }), "{e}");
        assert!(t.elapsed() < Duration::from_secs(1), "IK errors fail fast, not at the deadline");
        wait_hold(&psm1, "move_cp");
        let e = safe.arm(ArmId::Psm2).move_cp(beside(&safe, ArmId::Psm2, 0.01)).await.unwrap_err();
        assert!(matches!(e, RobotError::NotReady { .. }), "{e}");
        wait_hold(&psm2, "move_cp");
    });
}

#[test]
fn fault_mid_move_holds_every_arm_and_unreachable_goal_times_out() {
    let master = Master::start();
    let psm1 = FakePsm::start(&master, "R1", "fault", &[]);
    let psm2 = FakePsm::start(&master, "R2", "unreachable", &[]);
    rt().block_on(async {
        let (_robot, safe) = connect(&master, "/R1", "/R2", "timing: {deadline_factor: 1.5, deadline_margin_s: 0.3}\n").await;
        ready(&safe, ArmId::Psm1).await;
        ready(&safe, ArmId::Psm2).await;
        let e = safe.arm(ArmId::Psm1).move_cp(beside(&safe, ArmId::Psm1, 0.02)).await.unwrap_err();
        assert!(matches!(e, RobotError::Fault { .. }), "{e}");
        assert!(e.to_string().contains("consistency"), "the reason comes from the arm's error: {e}");
        // The watchdog makes every arm hold on a FAULT.
        let end = Instant::now() + Duration::from_secs(3);
        while !psm2.commands().contains(&"hold".to_string()) {
            assert!(Instant::now() < end, "PSM2 did not hold after PSM1's FAULT: {:?}", psm2.commands());
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        // A goal the arm never reaches stays busy forever: the deadline ends it.
        let t = Instant::now();
        let e = safe.arm(ArmId::Psm2).move_cp(beside(&safe, ArmId::Psm2, 0.02)).await.unwrap_err();
        assert!(matches!(e, RobotError::Timeout { .. }), "{e}");
        let took = t.elapsed().as_secs_f64();
        assert!(took < 5.0, "deadline from distance and speed (0.02 m / 0.05 m/s · 1.5 + 0.3 s), took {took:.2} s");
        wait_hold(&psm2, "move_cp");
        // A FAULTed arm is refused before anything is sent.
        let e = safe.arm(ArmId::Psm1).move_cp(beside(&safe, ArmId::Psm1, 0.01)).await.unwrap_err();
        assert!(matches!(e, RobotError::Fault { .. }), "{e}");
    });
    let _ = psm1;
}

#[test]
fn zero_stamps_are_no_data_and_a_dropped_link_stops_all_commands_until_seen_again() {
    let master = Master::start();
    let psm1 = FakePsm::start(&master, "S1", "zero_stamps", &[]);
    let mut psm2 = FakePsm::start(&master, "S2", "drop_link", &[]);
    rt().block_on(async {
        let (_robot, safe) = connect(&master, "/S1", "/S2", "").await;
        ready(&safe, ArmId::Psm1).await;
        ready(&safe, ArmId::Psm2).await;
        let e = safe.arm(ArmId::Psm1).move_cp(beside(&safe, ArmId::Psm1, 0.01)).await.unwrap_err();
        assert!(matches!(&e, RobotError::Backend { message, .. } if message.contains("zero stamps")), "{e}");
        assert!(safe.arm(ArmId::Psm1).measured_cp().is_err(), "a zero-stamped measured_cp is no data");
        let e = safe.arm(ArmId::Psm2).move_cp(beside(&safe, ArmId::Psm2, 0.02)).await.unwrap_err();
        assert!(matches!(&e, RobotError::Backend { message, .. } if message.contains("link lost")), "{e}");
        assert!(psm2.exited());
        // Nothing is commanded while the link is lost: refused at once.
        let e = safe.arm(ArmId::Psm2).hold().unwrap_err();
        assert!(e.to_string().contains("link lost"), "{e}");
        assert!(safe.arm(ArmId::Psm2).servo_cp(Isometry3::translation(0.0, 0.0, 0.2)).is_err());
        // The arm comes back: seen alive again, commands work.
        let back = FakePsm::start(&master, "S2", "normal", &[]);
        let end = Instant::now() + Duration::from_secs(10);
        loop {
            let st = safe.arm(ArmId::Psm2).operating_state();
            if !st.is_ready() {
                let _ = safe.arm(ArmId::Psm2).enable().await;
                let _ = safe.arm(ArmId::Psm2).home().await;
            }
            if safe.arm(ArmId::Psm2).measured_cp().is_ok() {
                break;
            }
            assert!(Instant::now() < end, "PSM2 not seen again");
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        safe.arm(ArmId::Psm2).move_cp(beside(&safe, ArmId::Psm2, 0.005)).await.unwrap();
        assert!(!back.commands().is_empty());
    });
    let _ = psm1;
}
