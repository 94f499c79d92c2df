//! `reel sim serve-ros`: a robot behind the robot interface (the simulated dVRK) published as
//! the dVRK's CRTK topics over ROS 1, with the stereo images and camera_info, so the dvrk
//! backend (or any CRTK client) drives it through a real ROS master.
//!
//! | module | what |
//! |---|---|
//! | [`topics`] | the per-arm publishers and subscribers, the camera's publishers |
//! | [`driver`] | the one task that advances the robot: commands in, states out, real-time pacing |
//!
//! Stepping (the simulator advances its physics only while a command is awaited): the
//! driver advances it continuously at real time (× `time_scale`), one 10 ms chunk per tick.
//! When motions are running it polls one of them per tick (each poll steps the world one
//! chunk and checks that motion's end), otherwise it awaits a 10 ms `sleep`; so the world
//! runs at the same rate whether zero, one or two arms move, the thread keeps falling and
//! settling between commands as it would on a real robot, and servo_cp streams are tracked.

pub mod driver;
pub mod topics;

use std::time::Duration;

/// How the robot is served.
#[derive(Debug, Clone)]
pub struct ServeOptions {
    /// ROS master URI.
    pub master_uri: String,
    /// Node name.
    pub node_name: String,
    /// The arms' namespaces (`/PSM1`, `/PSM2`).
    pub namespaces: [String; 2],
    /// Camera namespace: `NS/left/image_rect_color`, `NS/left/camera_info`, likewise right.
    pub camera_ns: String,
    /// Stereo pairs rendered and published per second.
    pub image_rate_hz: f64,
    /// measured_cp, setpoint_cp and jaw/measured_js per second.
    pub state_rate_hz: f64,
    /// Simulated seconds per wall second.
    pub time_scale: f64,
    /// How long connecting to the master may take.
    pub connect_timeout: Duration,
}

impl Default for ServeOptions {
    fn default() -> Self {
        ServeOptions {
            master_uri: std::env::var("ROS_MASTER_URI").unwrap_or_else(|_| "http://localhost:11311".into()),
            node_name: "reel_sim".into(),
            namespaces: ["/PSM1".into(), "/PSM2".into()],
            camera_ns: "/sim_camera".into(),
            image_rate_hz: 5.0,
            state_rate_hz: 100.0,
            time_scale: 1.0,
            connect_timeout: Duration::from_secs(5),
        }
    }
}

pub use driver::serve;
