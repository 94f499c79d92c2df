//! The dVRK on the command line: `reel run … --backend dvrk --robot dvrk.yaml` (connect,
//! check, and hold every arm when the run ends, however it ends) and
//! `reel sim serve-ros SCENE` (the simulated dVRK published as CRTK topics over ROS 1). See
//! docs/dvrk.md.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;

use reel_dvrk::config::RegistrationFrame;
use reel_dvrk::serve::ServeOptions;
use reel_dvrk::{DvrkConfig, DvrkRobot};
use reel_robot::{ArmId, Robot};

use super::{CliError, CmdResult};

/// Connects to the dVRK described by `--robot FILE` (on the current runtime).
pub async fn connect(robot_file: &Option<PathBuf>) -> Result<(Arc<DvrkRobot>, String), CliError> {
    let path = robot_file.as_ref().ok_or_else(|| CliError::msg("--backend dvrk needs --robot FILE (a dVRK configuration, see examples/dvrk.yaml)"))?;
    let cfg = DvrkConfig::from_file(path).map_err(|e| CliError::msg(e.to_string()))?;
    let robot = DvrkRobot::connect(&cfg).await.map_err(|e| CliError::msg(format!("{}: {e}", path.display())))?;
    Ok((Arc::new(robot), format!("dVRK ({}, master {})", path.display(), cfg.master().0)))
}

/// `reel sim serve-ros` arguments.
#[derive(Debug, clap::Args)]
pub struct ServeRosArgs {
    /// Scene file (YAML).
    pub scene: PathBuf,
    /// Simulation seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// ROS master URI (default: ROS_MASTER_URI, else http://localhost:11311).
    #[arg(long)]
    pub master: Option<String>,
    /// Simulated seconds per wall second (1 = real time).
    #[arg(long, default_value_t = 1.0)]
    pub time_scale: f64,
    /// Stereo pairs published per second.
    #[arg(long, default_value_t = 5.0)]
    pub image_rate: f64,
    /// Write each arm's registration (PSM1-registration-dVRK.json, …) and the scene's safety
    /// limits (safety.json) into this directory.
    #[arg(long, value_name = "DIR")]
    pub registration_out: Option<PathBuf>,
}

/// Serves a scene until Ctrl-C (or SIGTERM), then prints what happened in the world.
pub fn serve_ros(a: ServeRosArgs) -> CmdResult {
    reel_engine::limits::check_range("--time-scale", a.time_scale, &reel_engine::limits::TIME_SCALE, " times real time (see docs/limits.md)").map_err(CliError::msg)?;
    if !(a.image_rate.is_finite() && a.image_rate > 0.0) {
        return Err(CliError::msg(format!("--image-rate must be a positive number, got {}", a.image_rate)));
    }
    let sim = reel_sim::SimRobot::from_scene_file(&a.scene, a.seed).map_err(|e| CliError::Rendered(format!("error: {e}")))?;
    if let Some(dir) = &a.registration_out {
        std::fs::create_dir_all(dir).map_err(|source| CliError::Write { path: dir.display().to_string(), source })?;
        for id in ArmId::ALL {
            let p = dir.join(format!("{}-registration-dVRK.json", id.name()));
            reel_dvrk::registration::write(&p, &sim.registration(id), RegistrationFrame::Dvrk).map_err(|source| CliError::Write { path: p.display().to_string(), source })?;
        }
        // The scene's safety limits, for the `safety:` section of the backend configuration.
        let p = dir.join("safety.json");
        let json = serde_json::to_string(&sim.safety_config()).map_err(|e| CliError::Other(Box::new(e)))?;
        std::fs::write(&p, json + "\n").map_err(|source| CliError::Write { path: p.display().to_string(), source })?;
    }
    let mut opts = ServeOptions { time_scale: a.time_scale, image_rate_hz: a.image_rate, ..Default::default() };
    if let Some(m) = a.master {
        opts.master_uri = m;
    }
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().map_err(|e| CliError::msg(format!("cannot start the async runtime: {e}")))?;
    let robot: Arc<dyn Robot> = Arc::new(sim.clone());
    println!("serving {} (seed {}) on {} as /PSM1, /PSM2 and {}/{{left,right}}/image_rect_color; Ctrl-C stops", a.scene.display(), a.seed, opts.master_uri, opts.camera_ns);
    let stop = async {
        let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()).ok();
        tokio::select! {
            _ = tokio::signal::ctrl_c() => {}
            _ = async { match term.as_mut() { Some(t) => { t.recv().await; } None => std::future::pending::<()>().await } } => {}
        }
    };
    rt.block_on(reel_dvrk::serve::serve(robot, opts, stop)).map_err(|e| CliError::msg(e.to_string()))?;
    println!("{}", super::run::sim_report(&sim));
    Ok(ExitCode::SUCCESS)
}
