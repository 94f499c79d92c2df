//! The ROS side of the served robot: for each arm the topics a dVRK publishes (latched
//! operating_state, error, warning, status, goal_reached; measured_cp, setpoint_cp,
//! jaw/measured_js) and the command topics it subscribes (state_command, move_cp, servo_cp,
//! jaw/move_jp, hold, set_tool_type); for the camera, `left|right/image_rect_color` and
//! `left|right/camera_info`.

use roslibrust::RosMessageType;
use roslibrust::ros1::{NodeHandle, Publisher, Subscriber};
use tokio::sync::mpsc;
use tokio::task::JoinHandle;

use crate::error::DvrkError;
use crate::msgs::{crtk_msgs, geometry_msgs, sensor_msgs, std_msgs};
use crate::transport::ArmCommand;
use crate::transport::ros1_convert::{first_position, header, pose_of};
use reel_robot::{Image, OperatingState, StereoCalibration};

/// A command received for arm `arm` (0 or 1).
#[derive(Debug, Clone)]
pub struct Received {
    pub arm: usize,
    pub command: ArmCommand,
}

/// One arm's 100 Hz sample publishers (moved to their own task).
pub struct SamplePubs {
    pub name: String,
    pub measured_cp: Publisher<geometry_msgs::PoseStamped>,
    pub setpoint_cp: Publisher<geometry_msgs::PoseStamped>,
    pub jaw: Publisher<sensor_msgs::JointState>,
}

/// One arm's event publishers.
pub struct ArmTopics {
    pub name: String,
    pub operating_state: Publisher<crtk_msgs::OperatingState>,
    pub error: Publisher<std_msgs::String>,
    pub warning: Publisher<std_msgs::String>,
    pub status: Publisher<std_msgs::String>,
    pub goal_reached: Publisher<std_msgs::Bool>,
}

fn terr(topic: &str, e: impl std::fmt::Display) -> DvrkError {
    DvrkError::Transport { topic: topic.into(), reason: e.to_string() }
}

async fn adv<T: RosMessageType>(nh: &NodeHandle, topic: &str, latched: bool) -> Result<Publisher<T>, DvrkError> {
    nh.advertise::<T>(topic, 10, latched).await.map_err(|e| terr(topic, e))
}

async fn sub<T: RosMessageType>(nh: &NodeHandle, topic: &str) -> Result<Subscriber<T>, DvrkError> {
    nh.subscribe::<T>(topic, 10).await.map_err(|e| terr(topic, e))
}

fn forward<T: RosMessageType>(mut s: Subscriber<T>, arm: usize, tx: mpsc::UnboundedSender<Received>, f: fn(T) -> Option<ArmCommand>) -> JoinHandle<()> {
    tokio::spawn(async move {
        while let Some(r) = s.next().await {
            // Malformed or skipped messages are dropped: the robot gets only valid commands.
            if let Ok(m) = r
                && let Some(command) = f(m)
                && tx.send(Received { arm, command }).is_err()
            {
                break;
            }
        }
    })
}

impl ArmTopics {
    /// Advertises one arm's topics and forwards its commands to `tx`.
    pub async fn new(nh: &NodeHandle, ns: &str, arm: usize, tx: &mpsc::UnboundedSender<Received>) -> Result<(ArmTopics, SamplePubs, Vec<JoinHandle<()>>), DvrkError> {
        let ns = ns.trim_end_matches('/');
        let t = |s: &str| format!("{ns}/{s}");
        let name = ns.rsplit('/').next().unwrap_or("PSM").to_string();
        let samples = SamplePubs {
            name: name.clone(),
            measured_cp: adv(nh, &t("measured_cp"), false).await?,
            setpoint_cp: adv(nh, &t("setpoint_cp"), false).await?,
            jaw: adv(nh, &t("jaw/measured_js"), false).await?,
        };
        let topics = ArmTopics {
            name,
            operating_state: adv(nh, &t("operating_state"), true).await?,
            error: adv(nh, &t("error"), true).await?,
            warning: adv(nh, &t("warning"), true).await?,
            status: adv(nh, &t("status"), true).await?,
            goal_reached: adv(nh, &t("goal_reached"), true).await?,
        };
        let tasks = vec![
            forward(sub::<crtk_msgs::StringStamped>(nh, &t("state_command")).await?, arm, tx.clone(), |m| Some(ArmCommand::State(m.string))),
            forward(sub::<geometry_msgs::PoseStamped>(nh, &t("move_cp")).await?, arm, tx.clone(), |m| pose_of(&m.pose).map(ArmCommand::MoveCp)),
            forward(sub::<geometry_msgs::PoseStamped>(nh, &t("servo_cp")).await?, arm, tx.clone(), |m| pose_of(&m.pose).map(ArmCommand::ServoCp)),
            forward(sub::<sensor_msgs::JointState>(nh, &t("jaw/move_jp")).await?, arm, tx.clone(), |m| first_position(&m).map(ArmCommand::JawMoveJp)),
            forward(sub::<std_msgs::Empty>(nh, &t("hold")).await?, arm, tx.clone(), |_| Some(ArmCommand::Hold)),
            forward(sub::<std_msgs::String>(nh, &t("set_tool_type")).await?, arm, tx.clone(), |m| Some(ArmCommand::SetToolType(m.data))),
        ];
        Ok((topics, samples, tasks))
    }

    /// Publishes an operating state (latched).
    pub async fn state(&self, s: &OperatingState) {
        let m = crtk_msgs::OperatingState { header: header(""), state: s.state.to_string(), is_homed: s.is_homed, is_busy: s.is_busy };
        let _ = self.operating_state.publish(&m).await;
    }

    /// Publishes a text on error, warning or status.
    pub async fn text(&self, which: &Publisher<std_msgs::String>, text: String) {
        let _ = which.publish(&std_msgs::String { data: text }).await;
    }
}

/// The camera's publishers.
pub struct CameraTopics {
    pub left: Publisher<sensor_msgs::Image>,
    pub right: Publisher<sensor_msgs::Image>,
    pub left_info: Publisher<sensor_msgs::CameraInfo>,
    pub right_info: Publisher<sensor_msgs::CameraInfo>,
}

impl CameraTopics {
    pub async fn new(nh: &NodeHandle, ns: &str) -> Result<CameraTopics, DvrkError> {
        let ns = ns.trim_end_matches('/');
        Ok(CameraTopics {
            left: adv(nh, &format!("{ns}/left/image_rect_color"), false).await?,
            right: adv(nh, &format!("{ns}/right/image_rect_color"), false).await?,
            left_info: adv(nh, &format!("{ns}/left/camera_info"), true).await?,
            right_info: adv(nh, &format!("{ns}/right/camera_info"), true).await?,
        })
    }

    /// Publishes a rectified pair and its camera_info with one stamp.
    pub async fn publish(&self, left: &Image, right: &Image, c: &StereoCalibration) {
        let h = header("sim_camera_left");
        let img = |im: &Image| sensor_msgs::Image {
            header: h.clone(),
            height: im.height,
            width: im.width,
            encoding: "rgb8".into(),
            is_bigendian: 0,
            step: im.width * 3,
            data: im.rgb.clone(),
        };
        let info = |tx: f64| sensor_msgs::CameraInfo {
            header: h.clone(),
            height: c.height_px,
            width: c.width_px,
            distortion_model: "plumb_bob".into(),
            D: vec![0.0; 5],
            K: [c.fx_px, 0.0, c.cx_px, 0.0, c.fy_px, c.cy_px, 0.0, 0.0, 1.0],
            R: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            P: [c.fx_px, 0.0, c.cx_px, tx, 0.0, c.fy_px, c.cy_px, 0.0, 0.0, 0.0, 1.0, 0.0],
            ..Default::default()
        };
        let _ = self.left_info.publish(&info(0.0)).await;
        let _ = self.right_info.publish(&info(-c.fx_px * c.baseline_m)).await;
        let _ = self.left.publish(&img(left)).await;
        let _ = self.right.publish(&img(right)).await;
    }
}
