//! The dVRK behind the robot interface's [`Robot`]: connects through a transport (ROS 1
//! today), reads each arm's registration before anything else, waits for each arm's
//! operating state, sets the camera up, and runs the watchdog. Backend time is monotonic
//! time since connecting. [`DvrkRobot::hold_all`] is what a stop (Ctrl-C, the end of a run)
//! calls: every reachable arm holds, jaws are left as they are.

use std::sync::Arc;
use std::time::{Duration, Instant};

use reel_geometry::frames::Registration;
use reel_robot::{Arm, ArmId, BoxFut, Robot, SafetyConfig, StereoCamera};
use tokio::task::JoinHandle;

use crate::arm::DvrkArm;
use crate::camera::{DvrkCamera, NoCamera};
use crate::config::DvrkConfig;
use crate::error::DvrkError;
use crate::transport::{self, Connection};

/// A connected dVRK.
pub struct DvrkRobot {
    arms: [Arc<DvrkArm>; 2],
    camera: Arc<dyn StereoCamera>,
    registrations: [Registration; 2],
    safety: SafetyConfig,
    start: Instant,
    watchdog: JoinHandle<()>,
    _connection: Connection,
}

impl Drop for DvrkRobot {
    fn drop(&mut self) {
        self.watchdog.abort();
    }
}

impl std::fmt::Debug for DvrkRobot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DvrkRobot").field("arms", &[self.arms[0].name(), self.arms[1].name()]).finish()
    }
}

impl DvrkRobot {
    /// Reads the registrations, connects over ROS 1 and checks every topic; fails, naming
    /// the file, field or topic, before any arm is commanded.
    pub async fn connect(cfg: &DvrkConfig) -> Result<DvrkRobot, DvrkError> {
        let registrations = [
            crate::registration::load(&cfg.arms.psm1.registration, "arms.psm1.registration.file")?,
            crate::registration::load(&cfg.arms.psm2.registration, "arms.psm2.registration.file")?,
        ];
        let connection = transport::ros1::connect(cfg).await?;
        Self::from_connection(cfg, connection, registrations).await
    }

    /// Builds the robot on an established transport connection (any transport).
    pub async fn from_connection(cfg: &DvrkConfig, connection: Connection, registrations: [Registration; 2]) -> Result<DvrkRobot, DvrkError> {
        let timeout = Duration::from_secs_f64(cfg.connect_timeout_s);
        let mut arms = Vec::new();
        for (id, link) in ArmId::ALL.iter().zip(connection.arms.iter()) {
            let arm = Arc::new(DvrkArm::new(link.feed.name().to_string(), link.feed.clone(), link.commands.clone(), cfg.arms.get(*id).clone(), cfg.timing.clone()));
            // operating_state is latched: it arrives as soon as the connection is made.
            let end = tokio::time::Instant::now() + timeout;
            let mut rx = link.feed.subscribe();
            while link.feed.read(|f| f.operating.is_none()) {
                if tokio::time::timeout_at(end, rx.changed()).await.is_err() {
                    return Err(DvrkError::NoData { arm: link.feed.name().into(), topic: "operating_state".into(), timeout_s: cfg.connect_timeout_s });
                }
            }
            arms.push(arm);
        }
        let camera: Arc<dyn StereoCamera> = match (&cfg.camera, &connection.camera) {
            (Some(c), Some(feed)) => Arc::new(DvrkCamera::new(c, feed.clone(), timeout).await?),
            _ => Arc::new(NoCamera),
        };
        let arms: [Arc<DvrkArm>; 2] = [arms[0].clone(), arms[1].clone()];
        let watchdog = tokio::spawn(crate::watchdog::run(arms.clone()));
        Ok(DvrkRobot { arms, camera, registrations, safety: cfg.safety.clone(), start: Instant::now(), watchdog, _connection: connection })
    }

    /// One arm with its concrete type.
    pub fn dvrk_arm(&self, id: ArmId) -> &Arc<DvrkArm> {
        &self.arms[id as usize]
    }

    /// Every reachable arm holds (jaws untouched); arms with a lost link get nothing.
    pub fn hold_all(&self) {
        for a in &self.arms {
            let _ = a.hold();
        }
    }
}

impl Robot for DvrkRobot {
    fn backend(&self) -> &str {
        "dvrk"
    }
    fn arm(&self, id: ArmId) -> Arc<dyn Arm> {
        self.arms[id as usize].clone()
    }
    fn camera(&self) -> Arc<dyn StereoCamera> {
        self.camera.clone()
    }
    fn registration(&self, id: ArmId) -> Registration {
        self.registrations[id as usize]
    }
    fn safety_config(&self) -> SafetyConfig {
        self.safety.clone()
    }
    fn now_s(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }
    fn sleep(&self, dt_s: f64) -> BoxFut<'_, ()> {
        Box::pin(async move {
            if dt_s.is_finite() && dt_s > 0.0 {
                tokio::time::sleep(Duration::from_secs_f64(dt_s)).await
            }
        })
    }
}
