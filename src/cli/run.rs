//! `reel run FILE`: run a tree, printing what happens (or a live view with `--watch`),
//! with an optional JSON-lines trace, substitution rules, a picture of every reconstruction
//! attempt (`--record DIR`), and per-node statistics at the end.
//! Ctrl-C halts the tree cleanly (running actions halted, cleanups run) before exiting.

use std::fs::File;
use std::io::LineWriter;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;

use reel_engine::diagnostic::render_all;
use reel_engine::observe::format_stats;
use reel_engine::{BuildOptions, Library, RunOptions, Status, Substitution, TraceWriter};

use super::watch::{EventLines, LiveTree};
use super::{CliError, CmdResult};

#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Tree file.
    pub file: PathBuf,
    /// Tree to run (default: the file's `main:`).
    #[arg(long)]
    pub tree: Option<String>,
    /// Write every status transition as JSON lines to this file.
    #[arg(long)]
    pub trace: Option<PathBuf>,
    /// Show the tree live in the terminal.
    #[arg(long)]
    pub watch: bool,
    /// Tick at most this often (Hz); default: whenever something progressed.
    #[arg(long, value_name = "HZ")]
    pub max_rate: Option<f64>,
    /// Replace nodes by scripted ones (rules file, see docs/tree-format.md).
    #[arg(long, value_name = "RULES")]
    pub substitute: Option<PathBuf>,
    /// Don't print events or statistics.
    #[arg(long, short)]
    pub quiet: bool,
    /// Robot backend: the simulated dVRK, a dVRK over ROS 1 (with --robot), or none (trees without robot skills).
    #[arg(long, value_enum, default_value_t = Backend::Sim)]
    pub backend: Backend,
    /// dVRK configuration (YAML, see examples/dvrk.yaml) for --backend dvrk.
    #[arg(long, value_name = "FILE")]
    pub robot: Option<PathBuf>,
    /// Simulated scene (YAML); default: scenes/default.yaml.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Seed of the simulation (same seed, same trial).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Run the simulation at this multiple of real time (e.g. 1 to watch it); default: as fast as possible.
    #[arg(long)]
    pub time_scale: Option<f64>,
    /// Perception settings (YAML, see docs/perception.md); default for the simulator:
    /// config/reconstruct-sim.yaml (its blue thread on pink tissue).
    #[arg(long, value_name = "FILE")]
    pub perception: Option<PathBuf>,
    /// Write a picture of every reconstruction attempt (reconstruct_001.png, …) to this directory.
    #[arg(long, value_name = "DIR")]
    pub record: Option<PathBuf>,
}

/// The perception settings shipped for the simulator's renders.
pub(super) const SIM_PERCEPTION: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/config/reconstruct-sim.yaml");

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Backend {
    /// The built-in simulated dVRK.
    Sim,
    /// A dVRK (or `reel sim serve-ros`) over its CRTK ROS 1 topics, configured by --robot.
    Dvrk,
    /// No robot: robot skills fail if run.
    None,
}

/// Starts the chosen backend and returns the skill context for it.
fn backend(args: &RunArgs, rt: &tokio::runtime::Runtime) -> Result<(reel_skills::nodes::SkillContext, String, Option<reel_sim::SimRobot>, Option<Arc<reel_dvrk::DvrkRobot>>), CliError> {
    use reel_robot::SafeRobot;
    use reel_sim::{SimRobot, default_scene_path};
    match args.backend {
        Backend::None => {
            let mut ctx = reel_skills::nodes::SkillContext::default();
            if let Some(p) = &args.perception {
                ctx = ctx.with_perception(reel_perception::ReconstructConfig::from_file(p).map_err(|e| CliError::msg(e.to_string()))?);
            }
            Ok((ctx, "no robot".into(), None, None))
        }
        Backend::Sim => {
            if let Some(t) = args.time_scale {
                if !(t.is_finite() && t > 0.0) {
                    return Err(CliError::msg(format!("--time-scale must be a positive number, got {t}")));
                }
            }
            let scene = args.scene.clone().unwrap_or_else(default_scene_path);
            let sim = SimRobot::from_scene_file(&scene, args.seed).map_err(|e| CliError::Rendered(format!("error: {e}")))?;
            sim.set_time_scale(args.time_scale);
            let robot = SafeRobot::new(Arc::new(sim.clone()));
            let perception_file = args.perception.clone().unwrap_or_else(|| PathBuf::from(SIM_PERCEPTION));
            let perception = reel_perception::ReconstructConfig::from_file(&perception_file).map_err(|e| CliError::msg(e.to_string()))?;
            let ctx = reel_skills::nodes::SkillContext::new(robot).with_perception(perception);
            Ok((ctx, format!("simulated dVRK, scene {} seed {}", scene.display(), args.seed), Some(sim), None))
        }
        Backend::Dvrk => {
            let (robot, name) = rt.block_on(super::dvrk::connect(&args.robot))?;
            let perception_file = args.perception.clone().unwrap_or_else(|| PathBuf::from(SIM_PERCEPTION));
            let perception = reel_perception::ReconstructConfig::from_file(&perception_file).map_err(|e| CliError::msg(e.to_string()))?;
            let ctx = reel_skills::nodes::SkillContext::new(SafeRobot::new(robot.clone())).with_perception(perception);
            Ok((ctx, name, None, Some(robot)))
        }
    }
}

pub fn run(args: RunArgs) -> CmdResult {
    if let Some(r) = args.max_rate {
        if !(r.is_finite() && r > 0.0) {
            return Err(CliError::msg(format!("--max-rate must be a positive number of ticks per second, got {r}")));
        }
    }
    let lib = Library::load_files(&[&args.file]);
    let mut opts = BuildOptions { tree: args.tree.clone(), ..Default::default() };
    if let Some(rules) = &args.substitute {
        opts.substitutions = Substitution::load_file(rules).map_err(|e| CliError::Rendered(e.to_string()))?;
    }
    // Check the tree before starting a backend, so a typo costs nothing.
    if lib.has_errors() {
        let diags = reel_engine::check(&lib, &super::registry(), &opts);
        return Err(CliError::Rendered(render_all(&diags, &lib.sources).trim_end().to_string()));
    }
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().map_err(|e| CliError::msg(format!("cannot start the async runtime: {e}")))?;
    let (mut ctx, backend_name, sim, dvrk) = backend(&args, &rt)?;
    if let Some(dir) = &args.record {
        std::fs::create_dir_all(dir).map_err(|source| CliError::Write { path: dir.display().to_string(), source })?;
        ctx = ctx.with_recording(dir);
    }
    let recording = ctx.recording.clone();
    let (mut tree, warnings) = reel_engine::build(&lib, &super::registry_with(ctx), &opts).map_err(|e| CliError::Rendered(e.to_string()))?;
    if !warnings.is_empty() && !args.quiet {
        eprint!("{}", render_all(&warnings, &lib.sources));
    }
    if let Some(p) = &args.trace {
        let f = File::create(p).map_err(|source| CliError::Write { path: p.display().to_string(), source })?;
        tree.add_observer(Box::new(TraceWriter::new(LineWriter::new(f))));
    }
    if args.watch {
        let paths = tree.structure().into_iter().map(|(i, _)| i.path.to_string()).collect();
        let mut live = LiveTree::new(&tree.view(), paths);
        live.draw();
        tree.add_observer(Box::new(live));
    } else if !args.quiet {
        println!("running tree `{}` ({} nodes) from {} on the {backend_name}", tree.name(), tree.node_count(), args.file.display());
        tree.add_observer(Box::new(EventLines));
    }
    let result = rt.block_on(async {
        let ctrl_c = async {
            if tokio::signal::ctrl_c().await.is_err() {
                std::future::pending::<()>().await
            }
            eprintln!("\ninterrupted: halting the tree (cleanup runs; Ctrl-C again to abort)");
            tokio::spawn(async {
                if tokio::signal::ctrl_c().await.is_ok() {
                    eprintln!("aborted during cleanup");
                    std::process::exit(130);
                }
            });
        };
        tree.run_with(RunOptions { max_rate_hz: args.max_rate, ..Default::default() }, ctrl_c).await
    });
    if let Some(d) = &dvrk {
        // However the run ended (success, failure, Ctrl-C): every reachable arm holds.
        d.hold_all();
    }
    if !args.quiet {
        println!("\n{}", format_stats(&tree.stats()));
    }
    if let (Some(sim), false) = (&sim, args.quiet) {
        println!("{}", sim_report(sim));
    }
    if let (Some(r), false) = (&recording, args.quiet) {
        println!("perception: {} picture(s) of reconstruction attempts in {}", r.count(), r.dir.display());
    }
    let outcome = result.map_err(|e| CliError::msg(format!("tree `{}` stopped: {e}", tree.name())))?;
    if outcome.interrupted {
        println!("interrupted after {} ticks", outcome.ticks);
        return Ok(ExitCode::from(130));
    }
    println!("tree `{}` finished: {} ({} ticks)", tree.name(), outcome.status, outcome.ticks);
    Ok(if outcome.status == Status::Success { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

/// What happened in the simulated world: grasps, pinches, needle dragging.
pub(super) fn sim_report(sim: &reel_sim::SimRobot) -> String {
    use reel_sim::EventKind;
    let events = sim.events();
    let count = |f: fn(&EventKind) -> bool| events.iter().filter(|e| f(&e.kind)).count();
    let captures = count(|k| matches!(k, EventKind::Capture { .. }));
    let double = count(|k| matches!(k, EventKind::Capture { strands, .. } if *strands > 1));
    let empty = count(|k| matches!(k, EventKind::EmptyClose));
    let pinches = count(|k| matches!(k, EventKind::Pinch { .. }));
    let (t, drag) = sim.with_world(|w| (w.time_s, w.needle_drag_m)).unwrap_or((0.0, 0.0));
    format!(
        "simulation: {t:.2} s simulated; jaw closes on thread {captures} ({double} on two strands), on nothing {empty}; tissue pinched {pinches} times; needle dragged {:.1} mm",
        drag * 1e3
    )
}
