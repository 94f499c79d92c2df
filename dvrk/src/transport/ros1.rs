//! The ROS 1 transport (roslibrust, native TCPROS on tokio, no ROS install): checks the
//! topics against the master first (publishers, subscribers, type names, MD5 sums: see
//! [`super::ros1_checks`]), then subscribes to each arm's CRTK topics and the camera's, and
//! advertises the command topics, waiting for the dVRK to connect to them (they are not
//! latched: a command sent before would be lost).

use std::sync::Arc;
use std::time::Duration;

use roslibrust::RosMessageType;
use roslibrust::ros1::{NodeHandle, Publisher, Subscriber};
use tokio::sync::mpsc;
use tokio::task::JoinHandle;

use super::ros1_checks::{Check, TopicRole, check_topics, wait_for_subscriber};
use super::ros1_convert::{first_position, header, joint_state, pose_of, pose_stamped, time_s};
use super::{ArmCommand, ArmLink, CommandSink, Connection};
use crate::camera_feed::{CameraFeed, CameraInfo, RawImage, Side};
use crate::config::DvrkConfig;
use crate::error::DvrkError;
use crate::feed::{ArmFeed, RawOperatingState, TextKind};
use crate::msgs::{crtk_msgs, geometry_msgs, sensor_msgs, std_msgs};
use reel_robot::ArmId;

/// Aborts the tasks when dropped.
struct Tasks(Vec<JoinHandle<()>>);

impl Drop for Tasks {
    fn drop(&mut self) {
        for t in &self.0 {
            t.abort();
        }
    }
}

/// What keeps the connection up.
struct Keep {
    _node: NodeHandle,
    _tasks: Tasks,
}

/// Commands go through a channel to one task per arm, so they are sent in order and
/// `servo_cp` needs no await.
struct ChannelSink(mpsc::UnboundedSender<ArmCommand>);

impl CommandSink for ChannelSink {
    fn send(&self, cmd: ArmCommand) -> Result<(), String> {
        self.0.send(cmd).map_err(|_| "the ROS connection is closed".to_string())
    }
}

/// Connects the node to the master, within the configured timeout.
pub async fn node(cfg: &DvrkConfig, name: &str) -> Result<NodeHandle, DvrkError> {
    let (uri, origin) = cfg.master();
    let timeout = Duration::from_secs_f64(cfg.connect_timeout_s);
    match tokio::time::timeout(timeout, NodeHandle::new(&uri, name)).await {
        Ok(Ok(nh)) => Ok(nh),
        Ok(Err(e)) => Err(DvrkError::Master { uri, origin, reason: e.to_string() }),
        Err(_) => Err(DvrkError::Master { uri, origin, reason: format!("no answer within {:.1} s", cfg.connect_timeout_s) }),
    }
}

/// The topics of one arm with what the checks need to know.
fn arm_checks(cfg: &DvrkConfig, id: ArmId) -> Vec<Check> {
    let ns = cfg.arms.get(id).namespace.trim_end_matches('/').to_string();
    let field = format!("arms.{}.namespace", id.name().to_lowercase());
    let t = |name: &str| format!("{ns}/{name}");
    let sub = |name: &str, ty: (&'static str, &'static str)| Check { topic: t(name), field: field.clone(), role: TopicRole::Subscribe, type_name: ty.0, md5: ty.1, required: true };
    let opt = |name: &str, ty: (&'static str, &'static str)| Check { required: false, ..sub(name, ty) };
    let cmd = |name: &str, ty: (&'static str, &'static str)| Check { topic: t(name), field: field.clone(), role: TopicRole::Publish, type_name: ty.0, md5: ty.1, required: true };
    vec![
        sub("operating_state", ty::<crtk_msgs::OperatingState>()),
        sub("measured_cp", ty::<geometry_msgs::PoseStamped>()),
        sub("setpoint_cp", ty::<geometry_msgs::PoseStamped>()),
        sub("jaw/measured_js", ty::<sensor_msgs::JointState>()),
        sub("error", ty::<std_msgs::String>()),
        sub("warning", ty::<std_msgs::String>()),
        opt("status", ty::<std_msgs::String>()),
        opt("goal_reached", ty::<std_msgs::Bool>()),
        cmd("state_command", ty::<crtk_msgs::StringStamped>()),
        cmd("move_cp", ty::<geometry_msgs::PoseStamped>()),
        cmd("servo_cp", ty::<geometry_msgs::PoseStamped>()),
        cmd("jaw/move_jp", ty::<sensor_msgs::JointState>()),
        cmd("hold", ty::<std_msgs::Empty>()),
    ]
}

fn ty<T: RosMessageType>() -> (&'static str, &'static str) {
    (T::DESCRIPTION.ros_type_name, T::DESCRIPTION.md5sum)
}

/// Checks every topic, subscribes and advertises; returns the connection.
pub async fn connect(cfg: &DvrkConfig) -> Result<Connection, DvrkError> {
    let nh = node(cfg, &cfg.node_name).await?;
    tracing::debug!("connected to the master");
    let mut checks: Vec<Check> = ArmId::ALL.iter().flat_map(|id| arm_checks(cfg, *id)).collect();
    if let Some(c) = &cfg.camera {
        let img = ty::<sensor_msgs::Image>();
        let info = ty::<sensor_msgs::CameraInfo>();
        for (topic, field, t) in [
            (Some(&c.left), "camera.left", img),
            (Some(&c.right), "camera.right", img),
            (c.left_info.as_ref(), "camera.left_info", info),
            (c.right_info.as_ref(), "camera.right_info", info),
        ] {
            if let Some(topic) = topic {
                checks.push(Check { topic: topic.clone(), field: field.into(), role: TopicRole::Subscribe, type_name: t.0, md5: t.1, required: true });
            }
        }
    }
    check_topics(cfg, &checks).await?;
    tracing::debug!("topics checked");

    let mut tasks = Vec::new();
    let mut links = Vec::new();
    for id in ArmId::ALL {
        let (link, mut t) = arm(cfg, &nh, id).await?;
        tasks.append(&mut t);
        links.push(link);
    }
    let camera = match &cfg.camera {
        Some(c) => {
            let feed = Arc::new(CameraFeed::default());
            tasks.push(image_task(subscribe::<sensor_msgs::Image>(&nh, &c.left, 2).await?, feed.clone(), Side::Left));
            tasks.push(image_task(subscribe::<sensor_msgs::Image>(&nh, &c.right, 2).await?, feed.clone(), Side::Right));
            for (topic, side) in [(&c.left_info, Side::Left), (&c.right_info, Side::Right)] {
                if let Some(topic) = topic {
                    tasks.push(info_task(subscribe::<sensor_msgs::CameraInfo>(&nh, topic, 2).await?, feed.clone(), side));
                }
            }
            Some(feed)
        }
        None => None,
    };
    let mut it = links.into_iter();
    let (Some(a), Some(b)) = (it.next(), it.next()) else {
        return Err(DvrkError::Transport { topic: String::new(), reason: "two arms expected".into() });
    };
    Ok(Connection { arms: [a, b], camera, keepalive: Box::new(Keep { _node: nh, _tasks: Tasks(tasks) }) })
}

async fn subscribe<T: RosMessageType>(nh: &NodeHandle, topic: &str, queue: usize) -> Result<Subscriber<T>, DvrkError> {
    nh.subscribe::<T>(topic, queue).await.map_err(|e| DvrkError::Transport { topic: topic.into(), reason: format!("cannot subscribe: {e}") })
}

async fn advertise<T: RosMessageType>(nh: &NodeHandle, topic: &str, latched: bool) -> Result<Publisher<T>, DvrkError> {
    nh.advertise::<T>(topic, 10, latched).await.map_err(|e| DvrkError::Transport { topic: topic.into(), reason: format!("cannot advertise: {e}") })
}

/// Reads a subscriber until it closes, handing each message to `f`; lagging (a slow reader
/// missed messages) is not an error, a message that does not deserialize is counted.
fn reader<T: RosMessageType>(mut sub: Subscriber<T>, topic: String, mut f: impl FnMut(Option<T>) + Send + 'static) -> JoinHandle<()> {
    tokio::spawn(async move {
        while let Some(r) = sub.next().await {
            match r {
                Ok(m) => f(Some(m)),
                // A slow reader skipped messages: not an error (the latest one counts).
                Err(e) if e.to_string().contains("skipped") => {}
                Err(e) => {
                    tracing::debug!("{topic}: unusable message: {e}");
                    f(None)
                }
            }
        }
    })
}

async fn arm(cfg: &DvrkConfig, nh: &NodeHandle, id: ArmId) -> Result<(ArmLink, Vec<JoinHandle<()>>), DvrkError> {
    let acfg = cfg.arms.get(id);
    let ns = acfg.namespace.trim_end_matches('/').to_string();
    let name = ns.rsplit('/').next().unwrap_or(id.name()).to_string();
    let t = |s: &str| format!("{ns}/{s}");
    let feed = Arc::new(ArmFeed::new(name.clone()));
    let mut tasks = Vec::new();

    let f = feed.clone();
    tasks.push(reader(subscribe::<crtk_msgs::OperatingState>(nh, &t("operating_state"), 10).await?, t("operating_state"), move |m| {
        if let Some(m) = m {
            f.on_operating_state(RawOperatingState { state: m.state, is_homed: m.is_homed, is_busy: m.is_busy }, time_s(&m.header.stamp));
        }
    }));
    let f = feed.clone();
    tasks.push(reader(subscribe::<geometry_msgs::PoseStamped>(nh, &t("measured_cp"), 1).await?, t("measured_cp"), move |m| match m {
        Some(m) => f.on_measured_cp(pose_of(&m.pose), time_s(&m.header.stamp)),
        None => f.on_measured_cp(None, 1.0),
    }));
    let f = feed.clone();
    tasks.push(reader(subscribe::<geometry_msgs::PoseStamped>(nh, &t("setpoint_cp"), 1).await?, t("setpoint_cp"), move |m| {
        if let Some(m) = m {
            f.on_setpoint_cp(pose_of(&m.pose), time_s(&m.header.stamp))
        }
    }));
    let f = feed.clone();
    tasks.push(reader(subscribe::<sensor_msgs::JointState>(nh, &t("jaw/measured_js"), 1).await?, t("jaw/measured_js"), move |m| match m {
        Some(m) => f.on_jaw(first_position(&m), time_s(&m.header.stamp)),
        None => f.on_jaw(None, 1.0),
    }));
    for (topic, kind) in [("error", TextKind::Error), ("warning", TextKind::Warning), ("status", TextKind::Status)] {
        let f = feed.clone();
        tasks.push(reader(subscribe::<std_msgs::String>(nh, &t(topic), 10).await?, t(topic), move |m| {
            if let Some(m) = m {
                f.on_text(kind, m.data)
            }
        }));
    }
    let f = feed.clone();
    tasks.push(reader(subscribe::<std_msgs::Bool>(nh, &t("goal_reached"), 10).await?, t("goal_reached"), move |m| {
        if let Some(m) = m {
            f.on_goal_reached(m.data)
        }
    }));

    let field = format!("arms.{}.namespace", id.name().to_lowercase());
    let timeout = Duration::from_secs_f64(cfg.timing.subscriber_timeout_s);
    let state = advertise::<crtk_msgs::StringStamped>(nh, &t("state_command"), false).await?;
    let move_cp = advertise::<geometry_msgs::PoseStamped>(nh, &t("move_cp"), false).await?;
    let servo_cp = advertise::<geometry_msgs::PoseStamped>(nh, &t("servo_cp"), false).await?;
    let jaw = advertise::<sensor_msgs::JointState>(nh, &t("jaw/move_jp"), false).await?;
    let hold = advertise::<std_msgs::Empty>(nh, &t("hold"), false).await?;
    let tool = advertise::<std_msgs::String>(nh, &t("set_tool_type"), false).await?;
    wait_for_subscriber(&t("state_command"), &field, || state.has_connected_clients(), timeout, cfg).await?;
    wait_for_subscriber(&t("move_cp"), &field, || move_cp.has_connected_clients(), timeout, cfg).await?;
    wait_for_subscriber(&t("servo_cp"), &field, || servo_cp.has_connected_clients(), timeout, cfg).await?;
    wait_for_subscriber(&t("jaw/move_jp"), &field, || jaw.has_connected_clients(), timeout, cfg).await?;
    wait_for_subscriber(&t("hold"), &field, || hold.has_connected_clients(), timeout, cfg).await?;

    let (tx, mut rx) = mpsc::unbounded_channel::<ArmCommand>();
    let frame = format!("{name}_base");
    tasks.push(tokio::spawn(async move {
        while let Some(cmd) = rx.recv().await {
            let topic = cmd.topic();
            let r = match cmd {
                ArmCommand::State(s) => state.publish(&crtk_msgs::StringStamped { header: header(""), string: s }).await,
                ArmCommand::MoveCp(p) => move_cp.publish(&pose_stamped(&p, &frame)).await,
                ArmCommand::ServoCp(p) => servo_cp.publish(&pose_stamped(&p, &frame)).await,
                ArmCommand::JawMoveJp(a) => jaw.publish(&joint_state(a, "jaw")).await,
                ArmCommand::Hold => hold.publish(&std_msgs::Empty {}).await,
                ArmCommand::SetToolType(s) => tool.publish(&std_msgs::String { data: s }).await,
            };
            if let Err(e) = r {
                tracing::warn!("{frame}: cannot publish {topic}: {e}");
            }
        }
    }));
    Ok((ArmLink { feed, commands: Arc::new(ChannelSink(tx)) }, tasks))
}

fn image_task(sub: Subscriber<sensor_msgs::Image>, feed: Arc<CameraFeed>, side: Side) -> JoinHandle<()> {
    reader(sub, format!("{side:?} image"), move |m| {
        if let Some(m) = m {
            let stamp = time_s(&m.header.stamp);
            feed.on_image(side, RawImage { width: m.width, height: m.height, encoding: m.encoding, step: m.step, data: m.data }, stamp);
        }
    })
}

fn info_task(sub: Subscriber<sensor_msgs::CameraInfo>, feed: Arc<CameraFeed>, side: Side) -> JoinHandle<()> {
    reader(sub, format!("{side:?} camera_info"), move |m| {
        if let Some(m) = m
            && m.P.iter().all(|x| x.is_finite())
        {
            feed.on_info(side, CameraInfo { width: m.width, height: m.height, p: m.P });
        }
    })
}
