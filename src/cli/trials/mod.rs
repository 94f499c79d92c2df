//! `reel trials`: Monte-Carlo trials of trees on generated scenes of the paper's setups, scored
//! from the simulator's ground truth (see [`trial`]), with the summary tables (`summary.txt`,
//! `summary.json`), every trial as a JSON line (`trials.jsonl`, written as the trials finish,
//! in seed order, so an interrupted run keeps every finished trial and `--resume` continues
//! it), CSV and plots, sharding over batch systems (`--shard i/n`, `reel trials merge`).
//! docs/trials.md is the user guide.
//!
//! Determinism: a trial depends only on its tree, setup and seed (the simulator runs on its
//! own clock), so the same seeds give the same table whatever `--jobs`.

mod plot;
mod summary;
mod trial;
mod wilson;

use std::io::{BufRead, Write as _};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::{Arc, Mutex};
use std::sync::atomic::{AtomicUsize, Ordering};

use reel_sim::generate::Setup;

use super::{CliError, CmdResult};
use trial::{TrialRecord, TrialSpec, run_trial, tree_name};

/// Which setups.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SetupChoice {
    Easy,
    Medium,
    Hard,
    Occlusion,
    All,
}

impl SetupChoice {
    fn setups(self) -> Vec<Setup> {
        match self {
            SetupChoice::Easy => vec![Setup::Easy],
            SetupChoice::Medium => vec![Setup::Medium],
            SetupChoice::Hard => vec![Setup::Hard],
            SetupChoice::Occlusion => vec![Setup::Occlusion],
            SetupChoice::All => Setup::ALL.to_vec(),
        }
    }
}

/// The paper's ablations (Table II), as the tree inputs the pickup trees take.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Ablation {
    /// Selection without reliability: δr = 0 and eq. 10 with the depth estimate, not its bound.
    Reliability,
    /// Selection without pinch avoidance: δs = 0.
    Pinch,
    /// The direct lift instead of the circular one.
    CircularLift,
}

impl Ablation {
    /// The `--set` inputs that make it.
    pub fn inputs(self) -> &'static [&'static str] {
        match self {
            Ablation::Reliability => &["min_reliability=0", "use_depth_bound=false"],
            Ablation::Pinch => &["safety_margin=0mm"],
            Ablation::CircularLift => &["lift=direct"],
        }
    }

    fn name(self) -> &'static str {
        match self {
            Ablation::Reliability => "reliability",
            Ablation::Pinch => "pinch",
            Ablation::CircularLift => "circular-lift",
        }
    }
}

/// `reel trials` and `reel trials merge`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct TrialsArgs {
    #[command(subcommand)]
    pub merge: Option<TrialsCommand>,
    #[command(flatten)]
    pub run: RunTrials,
}

#[derive(Debug, clap::Subcommand)]
pub enum TrialsCommand {
    /// Join the outputs of several shards (or runs) into one table in --out.
    Merge {
        /// Output directories of `reel trials` (each with its trials.jsonl).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Where the merged tables go.
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Debug, clap::Args)]
pub struct RunTrials {
    /// Tree file to run (repeat for a paired comparison on the same seeds).
    #[arg(long = "tree", value_name = "FILE")]
    pub trees: Vec<PathBuf>,
    /// Which setup (scenes generated as by `reel scene generate`).
    #[arg(long, value_enum, default_value_t = SetupChoice::All)]
    pub setup: SetupChoice,
    /// Trials per tree and setup.
    #[arg(long, default_value_t = 10)]
    pub n: u64,
    /// First seed; trial k of a setup uses seed + k.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Trials run at once (each on one thread).
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    /// Run only the i-th of n disjoint slices of the seeds (1-based, e.g. `--shard 2/8`).
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Output directory.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Continue the run in --out (the same trees, setups and seeds) after its last finished trial.
    #[arg(long)]
    pub resume: bool,
    /// Also run each tree without one of the paper's ideas, on the same seeds (repeat for
    /// several): the summary pairs each with its tree. The trees take these as inputs
    /// (docs/trials.md, "Ablations").
    #[arg(long, value_enum)]
    pub ablate: Vec<Ablation>,
    /// Give every trial's tree a key's value: `--set min_reliability=0` (typed by the ports
    /// that use it) — how an ablation reaches a tree that takes the setting as an input.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Perception settings (YAML); default: config/reconstruct-sim.yaml.
    #[arg(long, value_name = "FILE")]
    pub perception: Option<PathBuf>,
    /// No progress bar or lines.
    #[arg(long)]
    pub quiet: bool,
}

/// Parses `i/n` (1 ≤ i ≤ n).
fn parse_shard(s: &str) -> Result<(u64, u64), CliError> {
    let bad = || CliError::msg(format!("--shard {s}: expected I/N with 1 ≤ I ≤ N (e.g. 2/8)"));
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (u64, u64) = (i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
    if n == 0 || i == 0 || i > n {
        return Err(bad());
    }
    Ok((i, n))
}

/// A tree as the trials run it: loaded once with its inputs (`--set`, an ablation's), checked,
/// and shared by every trial.
struct Variant {
    tree: PathBuf,
    label: String,
    library: Arc<reel_engine::Library>,
}

/// Loads and checks every tree and its ablations before the first trial, so a typo costs
/// nothing; an ablation whose keys a tree never reads would run unchanged and is refused.
fn variants(a: &RunTrials) -> Result<Vec<Variant>, CliError> {
    let mut out = Vec::new();
    for tree in &a.trees {
        let base = {
            let mut lib = reel_engine::Library::load_files(&[tree.as_path()]);
            for s in &a.set {
                lib.add_input("--set", s);
            }
            lib
        };
        let read_anywhere = |key: &str| {
            let needle = format!("{{{key}}}");
            base.sources.paths().enumerate().any(|(i, _)| base.sources.text(reel_engine::diagnostic::FileId(i)).contains(&needle))
        };
        for ab in &a.ablate {
            for input in ab.inputs() {
                let key = input.split_once('=').map(|(k, _)| k).unwrap_or(input);
                if !read_anywhere(key) {
                    return Err(CliError::msg(format!("--ablate {}: {} does not read `{key}`, so the ablation would change nothing (docs/trials.md, Ablations)", ab.name(), tree.display())));
                }
            }
        }
        let mut made = vec![(tree_name(tree), base.clone())];
        for ab in &a.ablate {
            let mut lib = base.clone();
            for input in ab.inputs() {
                lib.add_input("--set", input);
            }
            made.push((format!("{} -{}", tree_name(tree), ab.name()), lib));
        }
        for (label, lib) in made {
            let diags = reel_engine::check(&lib, &super::registry(), &reel_engine::BuildOptions::default());
            if diags.iter().any(|d| d.severity == reel_engine::Severity::Error) {
                return Err(CliError::Rendered(reel_engine::diagnostic::render_all(&diags, &lib.sources).trim_end().to_string()));
            }
            out.push(Variant { tree: tree.clone(), label, library: Arc::new(lib) });
        }
    }
    Ok(out)
}

/// The trials of a run, in their order in trials.jsonl.
fn plan(a: &RunTrials, variants: &[Variant]) -> Result<Vec<TrialSpec>, CliError> {
    let shard = a.shard.as_deref().map(parse_shard).transpose()?;
    let mut specs = Vec::new();
    for v in variants {
        for setup in a.setup.setups() {
            for k in 0..a.n {
                if let Some((i, n)) = shard
                    && k % n != i - 1
                {
                    continue;
                }
                let seed = a.seed.checked_add(k).ok_or_else(|| CliError::msg(format!("--seed {} + --n {}: the seeds overflow", a.seed, a.n)))?;
                specs.push(TrialSpec { tree: v.tree.clone(), library: v.library.clone(), setup, seed, label: v.label.clone() });
            }
        }
    }
    Ok(specs)
}

/// The header line of trials.jsonl: what the run is, so `--resume` and `merge` can check it.
fn header(a: &RunTrials) -> serde_json::Value {
    serde_json::json!({
        "reel_trials": 1,
        "trees": a.trees.iter().map(|t| t.display().to_string()).collect::<Vec<_>>(),
        "setup": format!("{:?}", a.setup).to_lowercase(),
        "n": a.n,
        "seed": a.seed,
        "shard": a.shard,
        "set": a.set,
        "ablate": a.ablate.iter().map(|x| x.name()).collect::<Vec<_>>(),
    })
}

/// Reads trials.jsonl: its header and records.
fn read_jsonl(path: &Path) -> Result<(serde_json::Value, Vec<TrialRecord>), CliError> {
    let f = std::fs::File::open(path).map_err(|e| CliError::msg(format!("{}: {e}", path.display())))?;
    let mut lines = std::io::BufReader::new(f).lines();
    let head = match lines.next() {
        Some(Ok(l)) => serde_json::from_str::<serde_json::Value>(&l).map_err(|e| CliError::msg(format!("{}:1: not a trials header: {e}", path.display())))?,
        _ => return Err(CliError::msg(format!("{}: empty (no header line)", path.display()))),
    };
    if head.get("reel_trials").is_none() {
        return Err(CliError::msg(format!("{}:1: not a trials header (no `reel_trials`)", path.display())));
    }
    let mut records = Vec::new();
    for (i, l) in lines.enumerate() {
        let l = l.map_err(|e| CliError::msg(format!("{}: {e}", path.display())))?;
        if l.trim().is_empty() {
            continue;
        }
        match serde_json::from_str::<TrialRecord>(&l) {
            Ok(r) => records.push(r),
            // A line cut short by an interrupted write is dropped (it is the one trial run again).
            Err(e) if e.is_eof() => break,
            Err(e) => return Err(CliError::msg(format!("{}:{}: not a trial record: {e}", path.display(), i + 2))),
        }
    }
    Ok((head, records))
}

/// Writes the tables and plots of `records` into `dir`; returns the summary text.
fn write_tables(dir: &Path, records: &[TrialRecord]) -> Result<String, CliError> {
    let w = |name: &str, text: &str| std::fs::write(dir.join(name), text).map_err(|source| CliError::Write { path: dir.join(name).display().to_string(), source });
    let text = summary::render(records);
    w("summary.txt", &text)?;
    let json = serde_json::json!({"rows": summary::rows(records), "paired": summary::paired(records)});
    w("summary.json", &serde_json::to_string_pretty(&json).unwrap_or_default())?;
    w("trials.csv", &summary::csv(records))?;
    let rows = summary::rows(records);
    let codes = plot::failure_counts(&rows);
    let failures_height = 120 + 28 * codes.len().max(1) as u32;
    for (stem, size, p) in [("success", (900, 480), plot::Plot::Success(&rows)), ("drag", (900, 420), plot::Plot::Drag(records)), ("failures", (900, failures_height), plot::Plot::Failures(&codes))] {
        plot::both(dir, stem, size, &p).map_err(|e| CliError::msg(format!("{stem} plot in {}: {e}", dir.display())))?;
    }
    Ok(text)
}

pub fn run(a: TrialsArgs) -> CmdResult {
    match a.merge {
        Some(TrialsCommand::Merge { dirs, out }) => merge(&dirs, &out),
        None => run_trials(a.run),
    }
}

fn merge(dirs: &[PathBuf], out: &Path) -> CmdResult {
    let mut all: Vec<TrialRecord> = Vec::new();
    for d in dirs {
        let (_, records) = read_jsonl(&d.join("trials.jsonl"))?;
        for r in records {
            if all.iter().any(|x| x.tree == r.tree && x.setup == r.setup && x.seed == r.seed) {
                return Err(CliError::msg(format!("{}: trial {} {} seed {} is also in another directory (overlapping shards?)", d.display(), r.tree, r.setup, r.seed)));
            }
            all.push(r);
        }
    }
    all.sort_by(|a, b| (a.tree.as_str(), a.setup.as_str(), a.seed).cmp(&(b.tree.as_str(), b.setup.as_str(), b.seed)));
    std::fs::create_dir_all(out).map_err(|source| CliError::Write { path: out.display().to_string(), source })?;
    let text = write_tables(out, &all)?;
    println!("{text}merged {} trials from {} directories into {}", all.len(), dirs.len(), out.display());
    Ok(ExitCode::SUCCESS)
}

fn run_trials(a: RunTrials) -> CmdResult {
    if a.trees.is_empty() {
        return Err(CliError::msg("reel trials needs at least one --tree FILE"));
    }
    for t in &a.trees {
        if !t.is_file() {
            return Err(CliError::msg(format!("--tree {}: no such file", t.display())));
        }
    }
    if a.jobs == 0 || a.jobs > 256 {
        return Err(CliError::msg(format!("--jobs must be between 1 and 256, got {}", a.jobs)));
    }
    if a.n == 0 {
        return Err(CliError::msg("--n must be at least 1"));
    }
    let names: Vec<String> = a.trees.iter().map(|t| tree_name(t)).collect();
    if let Some(dup) = names.iter().enumerate().find(|(i, n)| names[..*i].contains(n)).map(|(_, n)| n) {
        return Err(CliError::msg(format!("two --tree files are both named `{dup}` in the tables; rename one")));
    }
    let variants = variants(&a)?;
    let specs = plan(&a, &variants)?;
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from("trials-out"));
    let jsonl = out.join("trials.jsonl");
    let head = header(&a);
    let mut done: Vec<TrialRecord> = Vec::new();
    if jsonl.exists() {
        let (old_head, records) = read_jsonl(&jsonl)?;
        if !a.resume {
            return Err(CliError::msg(format!("{} already holds a run's results ({} trials); choose another --out, or --resume to continue it", out.display(), records.len())));
        }
        if old_head != head {
            return Err(CliError::msg(format!("--resume: {} holds a different run ({old_head}); this one is {head}", jsonl.display())));
        }
        done = records;
    } else if a.resume {
        return Err(CliError::msg(format!("--resume: {} has no trials.jsonl to continue", out.display())));
    }
    for (k, r) in done.iter().enumerate() {
        let s = specs.get(k).ok_or_else(|| CliError::msg(format!("--resume: {} holds more trials than this run has", jsonl.display())))?;
        if r.tree != s.label || r.setup != s.setup.to_string() || r.seed != s.seed {
            return Err(CliError::msg(format!("--resume: trial {} in {} is {} {} seed {}, expected {} {} seed {}", k + 1, jsonl.display(), r.tree, r.setup, r.seed, s.label, s.setup, s.seed)));
        }
    }
    std::fs::create_dir_all(&out).map_err(|source| CliError::Write { path: out.display().to_string(), source })?;
    // Rewrite the file with exactly the finished records (drops a line cut short).
    {
        let mut f = std::fs::File::create(&jsonl).map_err(|source| CliError::Write { path: jsonl.display().to_string(), source })?;
        let mut text = format!("{head}\n");
        for r in &done {
            text.push_str(&serde_json::to_string(r).unwrap_or_default());
            text.push('\n');
        }
        f.write_all(text.as_bytes()).map_err(|source| CliError::Write { path: jsonl.display().to_string(), source })?;
    }
    let perception_file = a.perception.clone().unwrap_or_else(|| PathBuf::from(super::backends::SIM_PERCEPTION));
    let perception = reel_perception::ReconstructConfig::from_file(&perception_file).map_err(|e| CliError::msg(e.to_string()))?;

    let todo: Vec<(usize, TrialSpec)> = specs.iter().cloned().enumerate().skip(done.len()).collect();
    let total = specs.len();
    let started = std::time::Instant::now();
    let bar = progress(total as u64, done.len() as u64, a.quiet);
    let next = AtomicUsize::new(0);
    // Finished trials wait here until every earlier one has been written, so the file is in
    // seed order whatever --jobs.
    struct Sink {
        file: std::fs::File,
        pending: std::collections::BTreeMap<usize, TrialRecord>,
        next_index: usize,
        records: Vec<TrialRecord>,
        error: Option<CliError>,
    }
    let file = std::fs::OpenOptions::new().append(true).open(&jsonl).map_err(|source| CliError::Write { path: jsonl.display().to_string(), source })?;
    let sink = Mutex::new(Sink { file, pending: Default::default(), next_index: done.len(), records: done, error: None });
    let interrupted = std::sync::atomic::AtomicBool::new(false);
    std::thread::scope(|scope| {
        for _ in 0..a.jobs.min(todo.len().max(1)) {
            scope.spawn(|| {
                loop {
                    if interrupted.load(Ordering::Relaxed) {
                        return;
                    }
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    let Some((index, spec)) = todo.get(k) else { return };
                    let result = run_trial(spec, &perception);
                    let mut s = sink.lock().unwrap_or_else(|e| e.into_inner());
                    match result {
                        Ok(r) => {
                            s.pending.insert(*index, r);
                        }
                        Err(e) => {
                            if s.error.is_none() {
                                s.error = Some(CliError::msg(format!("trial {} {} seed {}: {e}", spec.label, spec.setup, spec.seed)));
                            }
                            interrupted.store(true, Ordering::Relaxed);
                            return;
                        }
                    }
                    while let Some(r) = {
                        let i = s.next_index;
                        s.pending.remove(&i)
                    } {
                        let line = format!("{}\n", serde_json::to_string(&r).unwrap_or_default());
                        if let Err(source) = s.file.write_all(line.as_bytes()).and_then(|_| s.file.flush()) {
                            s.error.get_or_insert(CliError::Write { path: jsonl.display().to_string(), source });
                            interrupted.store(true, Ordering::Relaxed);
                        }
                        s.next_index += 1;
                        s.records.push(r);
                        bar.tick(s.records.len() as u64, &s.records[s.records.len() - 1]);
                    }
                }
            });
        }
    });
    bar.finish();
    let s = sink.into_inner().unwrap_or_else(|e| e.into_inner());
    let text = write_tables(&out, &s.records)?;
    if let Some(e) = s.error {
        eprintln!("{} of {total} trials finished and kept in {}", s.records.len(), jsonl.display());
        return Err(e);
    }
    let wall = started.elapsed().as_secs_f64();
    let ran = s.records.len();
    println!("{text}");
    println!("{ran} trials ({} this run) in {wall:.1} s wall, {} job(s); results in {}", todo.len(), a.jobs, out.display());
    Ok(ExitCode::SUCCESS)
}

/// Progress: a bar with ETA on a terminal, a plain line every tenth of the run otherwise.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    total: u64,
    quiet: bool,
}

fn progress(total: u64, done: u64, quiet: bool) -> Progress {
    let bar = super::progress::terminal_bar(total, "trials", quiet);
    if let Some(b) = &bar {
        b.set_position(done);
    }
    Progress { bar, total, quiet }
}

impl Progress {
    /// `d` trials of the run are finished, `r` the last.
    fn tick(&self, d: u64, r: &TrialRecord) {
        match &self.bar {
            Some(b) => {
                b.set_position(d);
                b.set_message(format!("last: {} {} seed {} {}", r.tree, r.setup, r.seed, r.status));
            }
            None if !self.quiet => {
                let step = (self.total / 10).max(1);
                if d % step == 0 || d == self.total {
                    eprintln!("trials: {d}/{} (last: {} {} seed {}: {})", self.total, r.tree, r.setup, r.seed, r.status);
                }
            }
            None => {}
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
