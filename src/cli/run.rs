//! `reel run FILE`: run a tree, printing what happens (or a live view with `--watch`),
//! with an optional JSON-lines trace, substitution rules, and per-node statistics at the end.
//! Ctrl-C halts the tree cleanly (running actions halted, cleanups run) before exiting.

use std::fs::File;
use std::io::LineWriter;
use std::path::PathBuf;
use std::process::ExitCode;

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
    let (mut tree, warnings) = reel_engine::build(&lib, &super::registry(), &opts).map_err(|e| CliError::Rendered(e.to_string()))?;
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
        println!("running tree `{}` ({} nodes) from {}", tree.name(), tree.node_count(), args.file.display());
        tree.add_observer(Box::new(EventLines));
    }
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().map_err(|e| CliError::msg(format!("cannot start the async runtime: {e}")))?;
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
    if !args.quiet {
        println!("\n{}", format_stats(&tree.stats()));
    }
    let outcome = result.map_err(|e| CliError::msg(format!("tree `{}` stopped: {e}", tree.name())))?;
    if outcome.interrupted {
        println!("interrupted after {} ticks", outcome.ticks);
        return Ok(ExitCode::from(130));
    }
    println!("tree `{}` finished: {} ({} ticks)", tree.name(), outcome.status, outcome.ticks);
    Ok(if outcome.status == Status::Success { ExitCode::SUCCESS } else { ExitCode::from(1) })
}
