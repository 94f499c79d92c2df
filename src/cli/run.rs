//! `reel run FILE`: run a tree, printing what happens (or a live view with `--watch`),
//! with an optional JSON-lines trace, substitution rules, a picture of every reconstruction
//! attempt (`--record DIR`), and per-node statistics and the blackboard at the end.
//! SIGINT (Ctrl-C), SIGTERM and SIGHUP halt the tree cleanly (running actions halted, cleanups
//! run, the trace and statistics written) before exiting with 130, 143 or 129 (see
//! `signals.rs`).
//!
//! The tree runs on the backend's clock: simulated time on the simulator (`--time-scale` only
//! paces the run against wall time), virtual time on the mock, wall time with no robot.

use std::fs::File;
use std::io::LineWriter;
use std::path::PathBuf;
use std::process::ExitCode;

use reel_engine::diagnostic::render_all;
use reel_engine::limits::{MAX_RATE_HZ, TIME_SCALE, check_range};
use reel_engine::observe::format_stats;
use reel_engine::{BuildOptions, Library, RunOptions, Status, Substitution, TraceWriter};

use super::backends::{self, Started};
use super::events::{MockCommands, MockLog, SimEvents};
use super::watch::{EventLines, LiveTree};
use super::{CliError, CmdResult};

#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Tree file.
    pub file: PathBuf,
    /// Tree to run (default: the file's `main:`): any tree of the file or its includes, given
    /// its inputs with `--set`.
    #[arg(long)]
    pub tree: Option<String>,
    /// Give a key a value before the run: `--set arm=psm2 --set offset=[5mm,0,0]` (YAML,
    /// typed by the ports that use the key; overrides the file's `blackboard:`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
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
    /// Robot backend: the simulated dVRK, the scriptable mock (`--mock FILE`), a dVRK over ROS 1
    /// (`--robot FILE`), or none (trees without robot skills).
    #[arg(long, value_enum, default_value_t = Backend::Sim)]
    pub backend: Backend,
    /// The mock robot's script (YAML, see docs/testing.md); implies `--backend mock`.
    #[arg(long, value_name = "FILE")]
    pub mock: Option<PathBuf>,
    /// Write every command the mock received as JSON lines to this file.
    #[arg(long, value_name = "FILE")]
    pub mock_log: Option<PathBuf>,
    /// dVRK configuration (YAML, see examples/dvrk.yaml) for --backend dvrk.
    #[arg(long, value_name = "FILE")]
    pub robot: Option<PathBuf>,
    /// Simulated scene (YAML); default: scenes/default.yaml.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Seed of the simulation (same seed, same trial).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Pace the simulation at this multiple of real time (e.g. 1 to watch it); default: as
    /// fast as possible. Only the pace changes: the simulated run is the same.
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

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Backend {
    /// The built-in simulated dVRK.
    Sim,
    /// The scriptable mock robot (`--mock FILE`), on virtual time.
    Mock,
    /// A dVRK (or `reel sim serve-ros`) over its CRTK ROS 1 topics, configured by --robot.
    Dvrk,
    /// No robot: robot skills fail if run.
    None,
}

/// Starts the chosen backend.
fn backend(args: &RunArgs, rt: &tokio::runtime::Runtime) -> Result<Started, CliError> {
    let perception = args.perception.as_deref();
    match args.backend {
        Backend::None => backends::none(perception),
        Backend::Mock => match &args.mock {
            Some(script) => backends::mock(script, perception),
            None => Err(CliError::msg("--backend mock needs its script: --mock FILE (see docs/testing.md)")),
        },
        Backend::Dvrk => backends::dvrk(&args.robot, rt, perception),
        Backend::Sim => {
            let scene = args.scene.clone().unwrap_or_else(reel_sim::default_scene_path);
            backends::sim(&scene, args.seed, perception)
        }
    }
}

pub fn run(mut args: RunArgs) -> CmdResult {
    if let Some(r) = args.max_rate {
        check_range("--max-rate", r, &MAX_RATE_HZ, " ticks per second (see docs/limits.md)").map_err(CliError::msg)?;
    }
    if let Some(t) = args.time_scale {
        check_range("--time-scale", t, &TIME_SCALE, " times real time (see docs/limits.md)").map_err(CliError::msg)?;
    }
    if args.mock.is_some() {
        args.backend = Backend::Mock;
    }
    if args.backend == Backend::Mock && args.time_scale.is_some() {
        return Err(CliError::msg("--time-scale paces the simulator; the mock robot runs on virtual time (a scripted 2 s move takes no wall time)"));
    }
    if args.scene.is_some() && args.backend != Backend::Sim {
        return Err(CliError::msg("--scene is for the simulator (a mock script renders a scene with `camera: {scene: FILE}`)"));
    }
    if args.robot.is_some() && args.backend != Backend::Dvrk {
        return Err(CliError::msg("--robot FILE configures a dVRK: use it with --backend dvrk"));
    }
    if args.backend == Backend::Dvrk && args.time_scale.is_some() {
        return Err(CliError::msg("--time-scale paces the simulator; a dVRK runs in real time"));
    }
    if args.mock_log.is_some() && args.backend != Backend::Mock {
        return Err(CliError::msg("--mock-log writes the mock robot's commands: use it with --mock FILE"));
    }
    let mut lib = Library::load_files(&[&args.file]);
    for s in &args.set {
        lib.add_input("--set", s);
    }
    let mut opts = BuildOptions { tree: args.tree.clone(), ..Default::default() };
    if let Some(rules) = &args.substitute {
        opts.substitutions = Substitution::load_into(&mut lib.sources, rules).map_err(|d| CliError::Rendered(render_all(&d, &lib.sources).trim_end().to_string()))?;
    }
    // Check the tree before starting a backend, so a typo costs nothing.
    if lib.has_errors() {
        let diags = reel_engine::check(&lib, &super::registry(), &opts);
        return Err(CliError::Rendered(render_all(&diags, &lib.sources).trim_end().to_string()));
    }
    // The mock runs on tokio's clock, paused: virtual time, advanced whenever all waits.
    // Everything (the robot included) is made inside the runtime, so it starts on that clock.
    let rt = if args.backend == Backend::Mock {
        tokio::runtime::Builder::new_current_thread().enable_all().start_paused(true).build()
    } else {
        tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build()
    }
    .map_err(|e| CliError::msg(format!("cannot start the async runtime: {e}")))?;
    let _in_runtime = rt.enter();
    // Before the backend starts, so that a signal while the scene settles is not lost.
    let signals = super::signals::Signals::install().map_err(|e| CliError::msg(format!("cannot install the signal handlers: {e}")))?;
    let stopped_by = signals.got.clone();
    let started = backend(&args, &rt)?;
    let mut ctx = started.ctx.clone();
    if let Some(dir) = &args.record {
        std::fs::create_dir_all(dir).map_err(|source| CliError::Write { path: dir.display().to_string(), source })?;
        ctx = ctx.with_recording(dir);
    }
    let recording = ctx.recording.clone();
    let (mut tree, warnings) = reel_engine::build(&lib, &super::registry_with(ctx), &opts).map_err(|e| CliError::Rendered(e.to_string()))?;
    if !warnings.is_empty() && !args.quiet {
        eprint!("{}", render_all(&warnings, &lib.sources));
    }
    let time_scale = args.time_scale.or(started.scene_time_scale);
    // Every file this run reads: an output must not be written over one of them.
    let inputs: Vec<PathBuf> = lib
        .sources
        .paths()
        .map(PathBuf::from)
        .chain([&args.substitute, &args.mock, &args.scene, &args.perception, &args.robot].into_iter().flatten().cloned())
        .collect();
    for (flag, out) in [("--trace", &args.trace), ("--mock-log", &args.mock_log)] {
        if let Some(out) = out
            && let Some(input) = same_file_as(out, &inputs)
        {
            return Err(CliError::msg(format!("{flag} `{}` is `{}`, an input of this run: writing it would destroy it", out.display(), input.display())));
        }
    }
    // The files that record the run, each with whether everything reached it.
    let mut records = Vec::new();
    if let Some(p) = &args.trace {
        let f = File::create(p).map_err(|source| CliError::Write { path: p.display().to_string(), source })?;
        let mut w = TraceWriter::new(LineWriter::new(f));
        records.push(("--trace", p.clone(), w.health()));
        let mut extra = serde_json::Map::new();
        extra.insert("time_scale".into(), time_scale.map(Into::into).unwrap_or(serde_json::Value::Null));
        extra.insert("inputs".into(), args.set.clone().into());
        if let Some(r) = &args.substitute {
            extra.insert("substitute".into(), r.display().to_string().into());
        }
        w.header(backends::header(&tree, &args.file, &started, extra));
        tree.add_observer(Box::new(w));
    }
    if let Some(p) = &args.mock_log {
        let f = File::create(p).map_err(|source| CliError::Write { path: p.display().to_string(), source })?;
        let log = MockLog::new(LineWriter::new(f));
        records.push(("--mock-log", p.clone(), log.health()));
        tree.add_observer(Box::new(log));
    }
    if args.watch {
        let paths = tree.structure().into_iter().map(|(i, _)| i.path.to_string()).collect();
        let mut live = LiveTree::new(&tree.view(), paths, tree.clock().name());
        live.draw();
        tree.add_observer(Box::new(live));
    } else if !args.quiet {
        outln!("running tree `{}` ({} nodes) from {} on the {}, {} clock", tree.name(), tree.node_count(), args.file.display(), started.description, tree.clock().name());
        tree.add_observer(Box::new(EventLines));
    }
    if let Some(sim) = &started.sim {
        tree.add_event_source(Box::new(SimEvents::new(sim.clone())));
    }
    if let Some(mock) = &started.mock {
        tree.add_event_source(Box::new(MockCommands::new(mock.clone())));
    }
    let result = rt.block_on(tree.run_with(RunOptions { max_rate_hz: args.max_rate, time_scale, ..Default::default() }, signals.first()));
    if let Some(d) = &started.dvrk {
        // However the run ended (success, failure, Ctrl-C): every reachable arm holds.
        d.hold_all();
    }
    if !args.quiet {
        outln!("\n{}", format_stats(&tree.stats()));
        outln!("{}", blackboard_report(&tree));
    }
    if let (Some(sim), false) = (&started.sim, args.quiet) {
        outln!("{}", sim_report(sim));
    }
    if let (Some(mock), false) = (&started.mock, args.quiet) {
        let written = args.mock_log.as_ref().map(|p| format!(", written to {}", p.display())).unwrap_or_default();
        outln!("mock robot: {} command(s) received{written}", mock.log().len());
    }
    if let (Some(r), false) = (&recording, args.quiet) {
        outln!("perception: {} picture(s) of reconstruction attempts in {}", r.count(), r.dir.display());
        if r.grasp_count() > 0 {
            outln!("grasp selection: {} picture(s) of ranked candidates in {}", r.grasp_count(), r.dir.display());
        }
        if r.named_count("fishing") > 0 {
            outln!("fishing: {} picture(s) of the cone under the holder in {}", r.named_count("fishing"), r.dir.display());
        }
    }
    // A record that lost lines fails the run, whatever the tree did: the record is part of it.
    let lost: Vec<String> = records.iter().filter_map(|(flag, p, h)| h.lost().map(|l| format!("{flag} `{}`: {l}", p.display()))).collect();
    if !lost.is_empty() {
        let status = match &result {
            Ok(o) if o.interrupted => "was interrupted".to_string(),
            Ok(o) => format!("finished: {}", o.status),
            Err(e) => format!("stopped: {e}"),
        };
        return Err(CliError::msg(format!("{} (the tree {status})", lost.join("\n"))));
    }
    let outcome = result.map_err(|e| CliError::msg(format!("tree `{}` stopped: {e}", tree.name())))?;
    if outcome.interrupted {
        let stop = stopped_by.get().copied().unwrap_or(super::signals::Stop::Interrupt);
        outln!("interrupted by {} after {} ticks", stop.name(), outcome.ticks);
        return Ok(ExitCode::from(stop.exit_code()));
    }
    outln!("tree `{}` finished: {} ({} ticks, {:.3} s on the {} clock)", tree.name(), outcome.status, outcome.ticks, tree.elapsed_s(), tree.clock().name());
    Ok(if outcome.status == Status::Success { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

/// The input that `out` is (the same file, by another name too), if it is one.
fn same_file_as<'a>(out: &std::path::Path, inputs: &'a [PathBuf]) -> Option<&'a PathBuf> {
    let out = out.canonicalize().ok()?; // an output that does not exist yet is no input
    inputs.iter().find(|i| i.canonicalize().is_ok_and(|i| i == out))
}

/// The blackboard at the end: every key with a value, private keys of subtree calls included.
fn blackboard_report(tree: &reel_engine::Tree) -> String {
    let snap = tree.blackboard().snapshot();
    if snap.is_empty() {
        return "blackboard: empty".into();
    }
    let w = snap.iter().map(|(k, _)| k.len()).max().unwrap_or(0);
    let mut out = String::from("blackboard at the end:\n");
    for (k, v) in snap {
        let text = v.display();
        let text = match text.char_indices().nth(100) {
            Some((i, _)) => format!("{}…", &text[..i]),
            None => text,
        };
        out.push_str(&format!("  {k:<w$}  {text}\n"));
    }
    out.trim_end().to_string()
}

/// What happened in the simulated world: grasps, pinches, needle dragging.
pub(super) fn sim_report(sim: &reel_sim::SimRobot) -> String {
    use reel_sim::EventKind;
    let events = sim.events();
    let count = |f: fn(&EventKind) -> bool| events.iter().filter(|e| f(&e.kind)).count();
    let captures = count(|k| matches!(k, EventKind::Capture { .. }));
    let double = count(|k| matches!(k, EventKind::Capture { strands, .. } if *strands > 1));
    let empty = count(|k| matches!(k, EventKind::EmptyClose { .. }));
    let pinches = count(|k| matches!(k, EventKind::Pinch { .. }));
    let (t, drag) = sim.with_world(|w| (w.time_s, w.needle_drag_m)).unwrap_or((0.0, 0.0));
    // The jaw nearest the needle's swage, from ground truth (docs/method.md §8: a pickup
    // succeeds when a gripper holding the thread, or the needle it hangs from, is within 10 mm
    // of the needle).
    let truth = sim.ground_truth().ok();
    let nearest = truth.as_ref().and_then(|truth| {
        let swage = truth.needle.swage_camera_m;
        let dist = |p: [f64; 3]| p.iter().zip(&swage).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
        truth
            .arms
            .iter()
            .map(|a| {
                let holds = if truth.needle.held_by.as_deref() == Some(a.name.as_str()) {
                    "holding the needle"
                } else if !a.held_particles.is_empty() {
                    "holding the thread"
                } else {
                    "holding nothing"
                };
                (dist(a.tip_camera.translation_m), a.name.clone(), holds)
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
    });
    let mut nearest = match nearest {
        Some((d, arm, holds)) => format!("; nearest jaw to the needle's swage: {arm}, {:.1} mm ({holds})", d * 1e3),
        None => String::new(),
    };
    // where the jaw holding the needle took it (its last grasp of it), along the arc
    if let Some(truth) = &truth
        && let Some(arm) = truth.needle.held_by.as_deref()
        && let Some(arc) = events.iter().rev().find_map(|e| match e.kind {
            EventKind::NeedleGrasp { arc_from_swage_m } if e.arm.name() == arm => Some(arc_from_swage_m),
            _ => None,
        })
    {
        let length = std::f64::consts::PI * truth.needle.radius_m;
        nearest.push_str(&format!("; the needle in {arm}'s jaw {:.1} mm along its arc from the swage ({:.0} %)", arc * 1e3, 100.0 * arc / length));
    }
    format!(
        "simulation: {t:.2} s simulated; jaw closes on thread {captures} ({double} on two strands), on nothing {empty}; tissue pinched {pinches} times; needle dragged {:.1} mm{nearest}",
        drag * 1e3
    )
}
