//! `reel test FILE…`: run the cases of test files (docs/testing.md) — a tree, one of its trees
//! with inputs, or a single skill, on the mock robot, the simulator or no robot, with
//! substitution rules — and check what each run did against its expectations. Output in the
//! style of `cargo test`; `--junit FILE` writes JUnit XML for lab CI.
//!
//! | file | what |
//! |---|---|
//! | `file.rs` | the test file format, read with positions |
//! | `expect.rs` | the expectations and how a run is checked against them |
//! | `junit.rs` | the JUnit XML report |

mod expect;
mod file;
mod junit;

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use reel_engine::diagnostic::{Diagnostic, render_all};
use reel_engine::loader::TreeDef;
use reel_engine::{BuildOptions, Library, RunOptions};

use super::{CliError, CmdResult, backends};
use expect::{Ended, Recorder, Run};
use file::{BackendSpec, Case, TestFile, TreeSource};

#[derive(Debug, clap::Args)]
pub struct TestArgs {
    /// Test files (YAML with a top-level `cases:` list).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Run only the cases whose `file::name` contains this text.
    #[arg(long)]
    pub filter: Option<String>,
    /// Also write the results as JUnit XML to this file.
    #[arg(long, value_name = "FILE")]
    pub junit: Option<PathBuf>,
}

/// The result of one case.
pub struct CaseResult {
    pub file: String,
    pub name: String,
    pub time: Duration,
    /// Empty when the case passed.
    pub failures: Vec<String>,
}

pub fn run(args: TestArgs) -> CmdResult {
    let t0 = Instant::now();
    let mut results: Vec<CaseResult> = Vec::new();
    let mut bad_files = 0;
    let mut filtered = 0;
    for path in &args.files {
        let (tf, problems) = match TestFile::load(path) {
            Ok(x) => x,
            Err(problems) => {
                eprint!("{}", render_all(&problems.diagnostics, &problems.sources));
                bad_files += 1;
                continue;
            }
        };
        if !problems.diagnostics.is_empty() {
            eprint!("{}", render_all(&problems.diagnostics, &problems.sources));
        }
        let cases: Vec<&Case> = tf
            .cases
            .iter()
            .filter(|c| {
                let keep = args.filter.as_ref().is_none_or(|f| format!("{}::{}", tf.path.display(), c.name).contains(f.as_str()));
                if !keep {
                    filtered += 1;
                }
                keep
            })
            .collect();
        outln!("\nrunning {} test{} from {}", cases.len(), if cases.len() == 1 { "" } else { "s" }, tf.path.display());
        for case in cases {
            let start = Instant::now();
            let failures = run_case(&tf, case);
            let r = CaseResult { file: tf.path.display().to_string(), name: case.name.clone(), time: start.elapsed(), failures };
            outln!("test {}::{} ... {} ({:.2} s)", r.file, r.name, if r.failures.is_empty() { "ok" } else { "FAILED" }, r.time.as_secs_f64());
            results.push(r);
        }
    }
    let failed: Vec<&CaseResult> = results.iter().filter(|r| !r.failures.is_empty()).collect();
    if !failed.is_empty() {
        outln!("\nfailures:\n");
        for r in &failed {
            outln!("---- {}::{} ----", r.file, r.name);
            for f in &r.failures {
                outln!("  {f}");
            }
            outln!();
        }
        outln!("failures:");
        for r in &failed {
            outln!("    {}::{}", r.file, r.name);
        }
    }
    let passed = results.len() - failed.len();
    let verdict = if failed.is_empty() && bad_files == 0 { "ok" } else { "FAILED" };
    let bad = if bad_files > 0 { format!("; {bad_files} test file(s) with errors") } else { String::new() };
    outln!("\ntest result: {verdict}. {passed} passed; {} failed; {filtered} filtered out{bad}; finished in {:.2}s", failed.len(), t0.elapsed().as_secs_f64());
    if let Some(p) = &args.junit {
        std::fs::write(p, junit::report(&results, t0.elapsed())).map_err(|source| CliError::Write { path: p.display().to_string(), source })?;
    }
    Ok(if bad_files > 0 {
        ExitCode::from(2)
    } else if failed.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// The library a case runs: its tree file, or its one node as a tree named `case`, with the
/// test file among the sources (inputs and rules point into it).
fn library(tf: &TestFile, case: &Case) -> (Library, reel_engine::diagnostic::FileId) {
    match &case.tree {
        TreeSource::File(p) => {
            let mut lib = Library::load_files(&[p]);
            let id = lib.sources.add(tf.path.clone(), tf.text.clone());
            (lib, id)
        }
        TreeSource::Node(n) => {
            let mut lib = Library::default();
            let id = lib.sources.add(tf.path.clone(), tf.text.clone());
            lib.roots.push(id);
            lib.trees.insert("case".into(), TreeDef { name: "case".into(), file: id, name_span: case.span, root: n.clone() });
            (lib, id)
        }
    }
}

/// Runs a case; its failed expectations (or why it could not run).
fn run_case(tf: &TestFile, case: &Case) -> Vec<String> {
    let (mut lib, id) = library(tf, case);
    for (k, v) in &case.inputs {
        lib.inputs.push((k.clone(), id, v.clone()));
    }
    let mut diags: Vec<Diagnostic> = Vec::new();
    let substitutions = case.substitute.as_ref().map(|n| reel_engine::substitute::parse_rules(id, n, &mut diags)).unwrap_or_default();
    if !diags.is_empty() || lib.has_errors() {
        diags.extend(lib.diagnostics.iter().cloned());
        return vec![render_all(&diags, &lib.sources).trim_end().replace('\n', "\n  ")];
    }
    // The mock and no robot run on virtual time (a paused tokio clock), the simulator on its own.
    let paused = !matches!(case.backend, BackendSpec::Scene(..));
    let rt = match tokio::runtime::Builder::new_current_thread().enable_all().start_paused(paused).build() {
        Ok(rt) => rt,
        Err(e) => return vec![format!("cannot start the async runtime: {e}")],
    };
    let _in_runtime = rt.enter();
    let started = match &case.backend {
        BackendSpec::None => backends::none(None),
        BackendSpec::Mock(p) => backends::mock(p, None),
        BackendSpec::Scene(p, seed) => backends::sim(p, *seed, None),
    };
    let started = match started {
        Ok(s) => s,
        Err(e) => return vec![format!("the backend did not start: {}", super::render_error(&e))],
    };
    let opts = BuildOptions { tree: case.run.clone(), substitutions, ..Default::default() };
    let (mut tree, _warnings) = match reel_engine::build(&lib, &super::registry_with(started.ctx.clone()), &opts) {
        Ok(t) => t,
        Err(e) => return vec![format!("the tree did not build:\n  {}", e.to_string().replace('\n', "\n  "))],
    };
    let recorder = Recorder::default();
    tree.add_observer(Box::new(recorder.clone()));
    let limit = case.max_time;
    let ended = rt.block_on(async {
        let run = tokio::time::timeout(limit, tree.run_with(RunOptions { max_time: Some(limit), ..Default::default() }, std::future::pending())).await;
        match run {
            Ok(Ok(o)) => Ended::Status(o.status),
            Ok(Err(e)) => Ended::Error(e.to_string()),
            Err(_) => {
                let _ = tree.halt_and_drain().await;
                Ended::Error(format!("did not finish within max_time {limit:?}"))
            }
        }
    });
    let commands = started.mock.as_ref().map(|m| m.log());
    let events: Option<Vec<(String, String)>> = started.sim.as_ref().map(|s| {
        s.events()
            .iter()
            .map(|e| {
                let be = super::events::sim_event(e);
                (be.kind, e.arm.name().to_string())
            })
            .collect()
    });
    let record = recorder.0.lock().map(|mut r| std::mem::take(&mut *r)).unwrap_or_default();
    let run = Run { ended: &ended, record: &record, blackboard: tree.blackboard(), commands: commands.as_deref(), events: events.as_deref(), elapsed_s: tree.elapsed_s() };
    expect::check(&case.expect, &run)
}

