//! Command-line front end: argument parsing, dispatch and error rendering.

/// Prints a line to stdout, ignoring a closed pipe (`reel … | head`).
macro_rules! outln {
    () => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout());
    }};
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

/// Prints to stdout without a newline, ignoring a closed pipe.
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($t)*);
    }};
}

pub mod backends;
pub mod check;
pub mod dvrk;
pub mod eval;
pub mod events;
pub mod graph;
pub mod progress;
pub mod run;
pub mod scene;
pub mod schema;
pub mod signals;
pub mod sim;
pub mod test;
pub mod trace;
pub mod trials;
pub mod watch;

use std::error::Error as StdError;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// reel: behaviour trees for autonomous suture-needle pickup on the dVRK.
#[derive(Debug, Parser)]
#[command(name = "reel", version, about, long_about = None)]
pub struct Cli {
    /// More log output (-v info, -vv debug, -vvv trace). RUST_LOG overrides.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    pub verbose: u8,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Check tree files: node types, ports, types, subtrees, includes.
    Check(check::CheckArgs),
    /// Print a JSON Schema of the tree format built from the node registry.
    Schema(schema::SchemaArgs),
    /// Run a tree (on the simulated dVRK by default).
    Run(run::RunArgs),
    /// Write a tree as Graphviz dot (and SVG where `dot` exists).
    Graph(graph::GraphArgs),
    /// Simulated scenes: generate the paper's setups.
    #[command(subcommand)]
    Scene(scene::SceneCommand),
    /// The simulated dVRK: render scenes, step scripted moves.
    #[command(subcommand)]
    Sim(sim::SimCommand),
    /// Evaluations against datasets.
    #[command(subcommand)]
    Eval(eval::EvalCommand),
    /// Run test files: trees and skills on the mock or the simulator, checked against
    /// expectations (docs/testing.md).
    Test(test::TestArgs),
    /// Read a trace written by `reel run --trace`.
    #[command(subcommand)]
    Trace(trace::TraceCommand),
    /// Monte-Carlo trials of trees on generated scenes of the paper's setups, scored from the
    /// simulator's ground truth, with tables, CSV and plots (docs/trials.md).
    Trials(trials::TrialsArgs),
}

/// What a subcommand returns.
pub type CmdResult = Result<ExitCode, CliError>;

/// Errors of the command line; each names what it was working on.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error("{0}")]
    Message(String),
    #[error("cannot read `{path}`")]
    Read { path: String, #[source] source: std::io::Error },
    #[error("cannot write `{path}`")]
    Write { path: String, #[source] source: std::io::Error },
    /// Already-rendered diagnostics (printed as they are).
    #[error("{0}")]
    Rendered(String),
    #[error(transparent)]
    Other(#[from] Box<dyn StdError + Send + Sync>),
}

impl CliError {
    pub fn msg(s: impl Into<String>) -> Self {
        CliError::Message(s.into())
    }
}

/// `error: …` with the chain of causes, one per line.
pub fn render_error(err: &CliError) -> String {
    if let CliError::Rendered(s) = err {
        return s.clone();
    }
    let mut out = format!("error: {err}");
    let mut src = err.source();
    while let Some(s) = src {
        out.push_str(&format!("\n  caused by: {s}"));
        src = s.source();
    }
    out
}

pub fn init_logging(verbose: u8, quiet_tree_logs: bool) {
    let level = match verbose {
        0 if quiet_tree_logs => "warn",
        0 => "warn,reel::log=info",
        1 => "info",
        2 => "debug",
        _ => "trace",
    };
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(level));
    let _ = tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::stderr).with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr())).without_time().with_target(false).try_init();
}

pub fn dispatch(cmd: Command) -> CmdResult {
    match cmd {
        Command::Check(a) => check::run(a),
        Command::Schema(a) => schema::run(a),
        Command::Run(a) => run::run(a),
        Command::Graph(a) => graph::run(a),
        Command::Scene(c) => scene::run(c),
        Command::Sim(c) => sim::run(c),
        Command::Eval(c) => eval::run(c),
        Command::Test(a) => test::run(a),
        Command::Trace(c) => trace::run(c),
        Command::Trials(a) => trials::run(a),
    }
}

/// Every node type the command line knows: the engine's built-ins and the suturing skills
/// (without a robot: for checking, schemas and graphs).
pub fn registry() -> reel_engine::Registry {
    registry_with(reel_skills::nodes::SkillContext::default())
}

/// The registry with skills bound to a backend.
pub fn registry_with(ctx: reel_skills::nodes::SkillContext) -> reel_engine::Registry {
    let mut r = reel_engine::Registry::default();
    reel_skills::nodes::register(&mut r, ctx);
    r
}
