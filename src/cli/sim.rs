//! `reel sim …`: the simulated dVRK from the command line: render a scene's stereo pair with
//! its ground truth, or step scripted arm moves and print what happened.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use reel_sim::render::encode_png;
use reel_sim::script::{self, Script};
use reel_sim::{GroundTruth, SimRobot};
use reel_robot::{RobotError, StereoFrame};

use super::{CliError, CmdResult};

/// Prints to stdout, ignoring a closed pipe (`reel … | head`).
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}


#[derive(Debug, clap::Subcommand)]
pub enum SimCommand {
    /// Render a scene's stereo pair: left.png, right.png and truth.json in DIR.
    Render {
        /// Scene file (YAML).
        scene: PathBuf,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// Simulation seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
    },
    /// Run scripted arm moves on a scene and print what happened.
    Step {
        /// Scene file (YAML).
        scene: PathBuf,
        /// Moves script (YAML), see docs/simulator.md.
        #[arg(long)]
        script: PathBuf,
        /// Simulation seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Also render the final state into this directory.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Real-time factor (1 = watch at real time); default as fast as possible.
        #[arg(long)]
        time_scale: Option<f64>,
    },
    /// Publish the simulated dVRK as the dVRK's CRTK topics and stereo images over ROS 1
    /// (docs/dvrk.md), until Ctrl-C.
    ServeRos(super::dvrk::ServeRosArgs),
}

fn write_frame(dir: &Path, frame: &StereoFrame, truth: &GroundTruth) -> Result<(), CliError> {
    std::fs::create_dir_all(dir).map_err(|source| CliError::Write { path: dir.display().to_string(), source })?;
    for (name, img) in [("left.png", &frame.left), ("right.png", &frame.right)] {
        let bytes = encode_png(img).map_err(|e| CliError::Other(Box::new(e)))?;
        let p = dir.join(name);
        std::fs::write(&p, bytes).map_err(|source| CliError::Write { path: p.display().to_string(), source })?;
    }
    let json = serde_json::to_string_pretty(truth).map_err(|e| CliError::Other(Box::new(e)))?;
    let p = dir.join("truth.json");
    std::fs::write(&p, json).map_err(|source| CliError::Write { path: p.display().to_string(), source })?;
    Ok(())
}

fn load(scene: &Path, seed: u64) -> Result<SimRobot, CliError> {
    SimRobot::from_scene_file(scene, seed).map_err(|e| CliError::Rendered(format!("error: {e}")))
}

fn sim_err(e: RobotError) -> CliError {
    CliError::Other(Box::new(e))
}

pub fn run(cmd: SimCommand) -> CmdResult {
    match cmd {
        SimCommand::ServeRos(a) => super::dvrk::serve_ros(a),
        SimCommand::Render { scene, out, seed } => {
            let robot = load(&scene, seed)?;
            let (frame, truth) = robot.render().map_err(sim_err)?;
            write_frame(&out, &frame, &truth)?;
            let vis = truth.visible_left.iter().filter(|v| **v).count();
            out!(
                "rendered {} at t = {:.3} s: {}x{} stereo pair, thread {:.4} m (rest {:.4} m), {:.4} m visible in the left image ({vis} of {} segments), needle drag {:.5} m, highest point {:.4} m above the tissue",
                scene.display(),
                truth.time_s,
                frame.left.width,
                frame.left.height,
                truth.thread_length_m,
                truth.thread_rest_length_m,
                truth.visible_length_left_m,
                truth.visible_left.len(),
                truth.needle.drag_m,
                truth.max_elevation_m
            );
            out!("wrote {0}/left.png {0}/right.png {0}/truth.json", out.display());
            Ok(ExitCode::SUCCESS)
        }
        SimCommand::Step { scene, script, seed, out, time_scale } => {
            if let Some(t) = time_scale {
                reel_engine::limits::check_range("--time-scale", t, &reel_engine::limits::TIME_SCALE, " times real time (see docs/limits.md)").map_err(CliError::msg)?;
            }
            let src = reel_engine::read::read_text_io(&script).map_err(|source| CliError::Read { path: script.display().to_string(), source })?;
            let script_v = Script::from_yaml(&src, &script.display().to_string()).map_err(|e| CliError::Rendered(format!("error: {e}")))?;
            let robot = load(&scene, seed)?;
            robot.set_time_scale(time_scale);
            let rt = tokio::runtime::Builder::new_current_thread().enable_time().build().map_err(|e| CliError::Other(Box::new(e)))?;
            let reports = rt.block_on(script::run(&robot, &script_v, |r| out!("{r}")));
            let failures = reports.iter().filter(|r| r.result.is_err()).count();
            let (drag, len, rest) = robot.with_world(|w| (w.needle_drag_m, w.thread.length(), w.thread.rest_length())).map_err(sim_err)?;
            out!("needle drag {drag:.5} m; thread length {len:.4} m (rest {rest:.4} m); {failures} failed step(s)");
            if let Some(dir) = out {
                let (frame, truth) = robot.render().map_err(sim_err)?;
                write_frame(&dir, &frame, &truth)?;
                out!("wrote {0}/left.png {0}/right.png {0}/truth.json", dir.display());
            }
            Ok(if failures == 0 { ExitCode::SUCCESS } else { ExitCode::from(1) })
        }
    }
}

