//! The task that owns the served robot's time: it applies the commands received, advances
//! the robot one 10 ms chunk per tick at real time (× time scale) and publishes what
//! changed, as a dVRK would: busy while a motion runs, idle with goal_reached at its end,
//! an IK failure as `error` + goal_reached false (never busy), a command to an arm that is
//! not ready as the warning "… not ready", FAULT as the state with an `error`.

use std::future::Future;
use std::pin::Pin;
use std::sync::Arc;
use std::task::{Context, Poll, Waker};
use std::time::{Duration, Instant};

use reel_robot::{ArmId, OperatingState, Robot, RobotError, RobotResult};
use tokio::sync::mpsc;

use super::ServeOptions;
use super::topics::{ArmTopics, CameraTopics, Received, SamplePubs};
use crate::error::DvrkError;
use crate::transport::ArmCommand;

/// Simulated time per tick (s): the simulator's chunk.
const TICK_S: f64 = 0.01;

type Motion = Pin<Box<dyn Future<Output = RobotResult<()>> + Send>>;

/// A running motion of one arm.
struct Running {
    motion: Motion,
    command: &'static str,
}

/// Polls a future once (it advances the simulation one chunk and yields).
fn poll_once<T>(f: &mut Pin<Box<dyn Future<Output = T> + Send>>) -> Poll<T> {
    f.as_mut().poll(&mut Context::from_waker(Waker::noop()))
}

struct ArmSlot {
    id: ArmId,
    topics: ArmTopics,
    running: Option<Running>,
    published: Option<OperatingState>,
}

/// Serves `robot` until `stop` completes.
pub async fn serve(robot: Arc<dyn Robot>, opts: ServeOptions, stop: impl Future<Output = ()>) -> Result<(), DvrkError> {
    let nh = match tokio::time::timeout(opts.connect_timeout, roslibrust::ros1::NodeHandle::new(&opts.master_uri, &opts.node_name)).await {
        Ok(Ok(nh)) => nh,
        Ok(Err(e)) => return Err(DvrkError::Master { uri: opts.master_uri.clone(), origin: " given with --master".into(), reason: e.to_string() }),
        Err(_) => return Err(DvrkError::Master { uri: opts.master_uri.clone(), origin: " given with --master".into(), reason: "no answer".into() }),
    };
    let (tx, mut rx) = mpsc::unbounded_channel::<Received>();
    let mut tasks = Vec::new();
    let mut slots = Vec::new();
    let mut pubs = Vec::new();
    for (i, id) in ArmId::ALL.into_iter().enumerate() {
        let (topics, sample_pubs, mut t) = ArmTopics::new(&nh, &opts.namespaces[i], i, &tx).await?;
        tasks.append(&mut t);
        pubs.push(sample_pubs);
        slots.push(ArmSlot { id, topics, running: None, published: None });
    }
    let camera = CameraTopics::new(&nh, &opts.camera_ns).await?;
    let samples = tokio::spawn(publish_samples(robot.clone(), pubs, opts.state_rate_hz));
    let images = tokio::spawn(publish_images(robot.clone(), camera, opts.image_rate_hz));
    tracing::info!("serving {} on {} as {} and {}", robot.backend(), opts.master_uri, opts.namespaces[0], opts.namespaces[1]);

    let scale = if opts.time_scale.is_finite() && opts.time_scale > 0.0 { opts.time_scale } else { 1.0 };
    let mut stop = std::pin::pin!(stop);
    let mut wall0 = Instant::now();
    let mut sim0 = robot.now_s();
    let mut turn = 0usize;
    loop {
        while let Ok(r) = rx.try_recv() {
            apply(&robot, &mut slots[r.arm], r.command).await;
        }
        // One chunk: one running motion (round robin) or an idle sleep.
        let n = slots.len();
        let pick = (0..n).map(|k| (turn + k) % n).find(|&i| slots[i].running.is_some());
        match pick {
            Some(i) => {
                turn = i + 1;
                advance(&mut slots[i]).await;
            }
            None => robot.sleep(TICK_S).await,
        }
        for s in &mut slots {
            publish_state(&robot, s).await;
        }
        // Real-time pacing: sleep until the wall clock catches up with simulated time.
        let target = wall0 + Duration::from_secs_f64(((robot.now_s() - sim0) / scale).max(0.0));
        let now = Instant::now();
        if now > target + Duration::from_millis(200) {
            // Behind (a slow machine): run on from here rather than rush.
            wall0 = now;
            sim0 = robot.now_s();
        }
        tokio::select! {
            _ = tokio::time::sleep_until(target.max(now).into()) => {}
            _ = &mut stop => break,
        }
    }
    samples.abort();
    images.abort();
    for t in tasks {
        t.abort();
    }
    for s in &mut slots {
        // A stopped server leaves the arms where they are.
        s.running = None;
        let _ = robot.arm(s.id).hold();
    }
    drop(nh);
    Ok(())
}

/// Publishes the outcome of a motion that ended.
async fn finish(slot: &mut ArmSlot, command: &str, r: RobotResult<()>) {
    let t = &slot.topics;
    match r {
        Ok(()) => {
            let _ = t.goal_reached.publish(&crate::msgs::std_msgs::Bool { data: true }).await;
        }
        Err(RobotError::Unreachable { reason, .. }) => {
            t.text(&t.error, format!("{}: {command}, inverse kinematics failed: {reason}", t.name)).await;
            let _ = t.goal_reached.publish(&crate::msgs::std_msgs::Bool { data: false }).await;
        }
        Err(RobotError::NotReady { .. }) => t.text(&t.warning, format!("{}: {command}, arm not ready", t.name)).await,
        // The deadline of the simulator's own wait: the arm stays where it is (busy ends).
        Err(RobotError::Timeout { .. }) => {}
        Err(e) => t.text(&t.error, format!("{}: {command}: {e}", t.name)).await,
    }
}

async fn advance(slot: &mut ArmSlot) {
    let Some(run) = slot.running.as_mut() else { return };
    if let Poll::Ready(r) = poll_once(&mut run.motion) {
        let command = run.command;
        slot.running = None;
        finish(slot, command, r).await;
    }
}

async fn apply(robot: &Arc<dyn Robot>, slot: &mut ArmSlot, cmd: ArmCommand) {
    let arm = robot.arm(slot.id);
    let (motion, command): (Motion, &'static str) = match cmd {
        ArmCommand::MoveCp(goal) => {
            let a = arm.clone();
            (Box::pin(async move { a.move_cp(goal).await }), "move_cp")
        }
        ArmCommand::JawMoveJp(angle) => {
            let a = arm.clone();
            (Box::pin(async move { a.jaw_move(angle).await }), "jaw/move_jp")
        }
        ArmCommand::ServoCp(p) => {
            if let Err(e) = arm.servo_cp(p) {
                let t = &slot.topics;
                let text = match e {
                    RobotError::NotReady { .. } => format!("{}: servo_cp, arm not ready", t.name),
                    e => format!("{}: servo_cp: {e}", t.name),
                };
                t.text(&t.warning, text).await;
            }
            return;
        }
        ArmCommand::Hold => {
            slot.running = None; // dropping a motion stops the arm at its setpoint
            let _ = arm.hold();
            return;
        }
        ArmCommand::State(s) => {
            let r = match s.as_str() {
                "enable" => arm.enable().await,
                "home" => arm.home().await,
                other => {
                    slot.topics.text(&slot.topics.warning, format!("{}: state_command {other} is not simulated", slot.topics.name)).await;
                    Ok(())
                }
            };
            if let Err(e) = r {
                slot.topics.text(&slot.topics.error, format!("{}: {s}: {e}", slot.topics.name)).await;
            }
            slot.topics.text(&slot.topics.status, format!("{}: {s} done", slot.topics.name)).await;
            return;
        }
        ArmCommand::SetToolType(t) => {
            slot.topics.text(&slot.topics.status, format!("{}: tool type {t}", slot.topics.name)).await;
            return;
        }
    };
    // A new motion replaces the running one (which stops where it is).
    slot.running = None;
    let mut run = Running { motion, command };
    match poll_once(&mut run.motion) {
        Poll::Ready(r) => {
            let busy_then_idle = r.is_ok();
            if busy_then_idle {
                // It ended within one chunk: still report a busy phase, as the dVRK does.
                let mut st = arm.operating_state();
                st.is_busy = true;
                slot.topics.state(&st).await;
                slot.published = Some(st);
            }
            finish(slot, command, r).await;
        }
        Poll::Pending => slot.running = Some(run),
    }
}

async fn publish_state(robot: &Arc<dyn Robot>, slot: &mut ArmSlot) {
    let mut st = robot.arm(slot.id).operating_state();
    st.is_busy = slot.running.is_some();
    if slot.published != Some(st) {
        slot.topics.state(&st).await;
        slot.published = Some(st);
    }
}

async fn publish_samples(robot: Arc<dyn Robot>, pubs: Vec<SamplePubs>, rate_hz: f64) {
    use crate::transport::ros1_convert::{joint_state, pose_stamped};
    let mut tick = tokio::time::interval(Duration::from_secs_f64(1.0 / rate_hz.clamp(1.0, 1000.0)));
    loop {
        tick.tick().await;
        for (id, p) in ArmId::ALL.into_iter().zip(&pubs) {
            let arm = robot.arm(id);
            // Like the dVRK: no measured data while the arm is not enabled and homed.
            if !arm.operating_state().is_ready() {
                continue;
            }
            let (Ok(m), Ok(s), Ok(j)) = (arm.measured_cp(), arm.setpoint_cp(), arm.jaw_measured()) else { continue };
            let frame = format!("{}_base", p.name);
            let _ = p.measured_cp.publish(&pose_stamped(&m, &frame)).await;
            let _ = p.setpoint_cp.publish(&pose_stamped(&s, &frame)).await;
            let _ = p.jaw.publish(&joint_state(j, "jaw")).await;
        }
    }
}

async fn publish_images(robot: Arc<dyn Robot>, camera: CameraTopics, rate_hz: f64) {
    let mut tick = tokio::time::interval(Duration::from_secs_f64(1.0 / rate_hz.clamp(0.1, 60.0)));
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let cam = robot.camera();
    let calibration = cam.calibration();
    loop {
        tick.tick().await;
        if !(camera.left.has_connected_clients() || camera.right.has_connected_clients()) {
            continue;
        }
        match cam.latest().await {
            Ok(f) => camera.publish(&f.left, &f.right, &calibration).await,
            Err(e) => tracing::warn!("camera: {e}"),
        }
    }
}
