//! `reel trace summary FILE`: what happened in a run, from its trace alone (docs/tree-format.md,
//! "Observing a run"): the header (tree, file, backend, scene, seed, versions, clock), the
//! result, the phases (the root's children) with their times and attempts, every failure with
//! its reason, halts with their causes, backend events, the last value of each key, and a fatal
//! error if the run stopped on one.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;

use serde_json::Value as J;

use super::{CliError, CmdResult};

#[derive(Debug, clap::Subcommand)]
pub enum TraceCommand {
    /// Print what happened in a run: phases, failures and their reasons, halts, events.
    Summary {
        /// A trace written by `reel run --trace` (JSON lines).
        file: PathBuf,
        /// List every failure and halt, not only the first ones.
        #[arg(long)]
        all: bool,
    },
}

/// Failures, halts and events listed before "… and N more".
const SHOWN: usize = 12;

/// Bytes of a trace read (traces of long runs are larger than the tree files of
/// docs/limits.md; this is its limit for traces).
const TRACE_BYTES: u64 = 1 << 30;

pub fn run(cmd: TraceCommand) -> CmdResult {
    let TraceCommand::Summary { file, all } = cmd;
    let text = reel_engine::read::read_text_limited(&file, TRACE_BYTES).map_err(reel_engine::read::ReadError::into_io).map_err(|source| CliError::Read { path: file.display().to_string(), source })?;
    let mut lines = Vec::new();
    for (i, l) in text.lines().enumerate() {
        if l.trim().is_empty() {
            continue;
        }
        match serde_json::from_str::<J>(l) {
            Ok(v) if v.is_object() => lines.push(v),
            // A run killed while writing leaves a cut last line: say so, use the rest.
            Err(_) if i + 1 == text.lines().count() => eprintln!("warning: {}:{}: the last line is cut short (the run was killed?); it is left out", file.display(), i + 1),
            _ => return Err(CliError::msg(format!("{}:{}: not a trace line (a JSON object per line): `{}`", file.display(), i + 1, cut(l, 80)))),
        }
    }
    out!("{}", summarize(&lines, all));
    Ok(ExitCode::SUCCESS)
}

fn cut(s: &str, n: usize) -> String {
    match s.char_indices().nth(n) {
        Some((i, _)) => format!("{}…", &s[..i]),
        None => s.to_string(),
    }
}

fn f(v: &J, k: &str) -> f64 {
    v.get(k).and_then(J::as_f64).unwrap_or(0.0)
}

fn s<'a>(v: &'a J, k: &str) -> &'a str {
    v.get(k).and_then(J::as_str).unwrap_or("")
}

/// A phase: a child of the root, from its first start to its last end.
#[derive(Default)]
struct Phase {
    ty: String,
    /// Executions of its child (the attempts of a `retry`).
    child_runs: u64,
    start: Option<f64>,
    end: Option<f64>,
    status: String,
    executions: u64,
    failures: usize,
}

/// The summary text of a trace's lines.
pub fn summarize(lines: &[J], all: bool) -> String {
    let mut out = String::new();
    let header = lines.iter().find(|l| s(l, "event") == "header");
    let clock = header.and_then(|h| h.pointer("/clock/name")).and_then(J::as_str).unwrap_or("tree");
    match header {
        Some(h) => {
            out.push_str(&format!("tree `{}` from {} ({} nodes)\n", s(h, "tree"), s(h, "file"), h.get("nodes").and_then(J::as_u64).unwrap_or(0)));
            let mut backend = format!("backend: {}", s(h, "backend"));
            if h.get("scene").is_some() {
                backend.push_str(&format!(", scene {} seed {}", s(h, "scene"), h.get("seed").and_then(J::as_u64).unwrap_or(0)));
            }
            if h.get("mock").is_some() {
                backend.push_str(&format!(", mock script {}", s(h, "mock")));
            }
            let kind = h.pointer("/clock/kind").and_then(J::as_str).unwrap_or("?");
            backend.push_str(&format!("; clock {clock} ({kind})"));
            if let Some(ts) = h.get("time_scale").and_then(J::as_f64) {
                backend.push_str(&format!(", paced at {ts}× real time"));
            }
            out.push_str(&backend);
            out.push('\n');
            let inputs: Vec<&str> = h.get("inputs").and_then(J::as_array).map(|a| a.iter().filter_map(J::as_str).collect()).unwrap_or_default();
            if !inputs.is_empty() {
                out.push_str(&format!("inputs: {}\n", inputs.join(", ")));
            }
            if let Some(sub) = h.get("substitute").and_then(J::as_str) {
                out.push_str(&format!("substitution rules: {sub}\n"));
            }
            out.push_str(&format!("versions: reel {}, engine {}\n", h.pointer("/versions/reel").and_then(J::as_str).unwrap_or("?"), s(h, "engine")));
        }
        None => out.push_str("(no header line: a trace from before headers were written)\n"),
    }
    let transitions: Vec<&J> = lines.iter().filter(|l| l.get("event").is_none() && l.get("node").is_some()).collect();
    let root = header.map(|h| s(h, "tree").to_string()).filter(|r| !r.is_empty()).or_else(|| transitions.iter().map(|t| s(t, "node")).min_by_key(|p| p.matches('/').count()).map(str::to_string)).unwrap_or_default();
    // The result.
    match lines.iter().rev().find(|l| s(l, "event") == "end") {
        Some(e) => {
            let wall = e.get("wall").and_then(J::as_f64).map(|w| format!(" (wall {w:.3} s)")).unwrap_or_default();
            let status = match (e.get("status").and_then(J::as_str), e.get("interrupted").and_then(J::as_bool)) {
                (_, Some(true)) => "interrupted".to_string(),
                (Some(st), _) => st.to_string(),
                (None, _) => "stopped with an error".to_string(),
            };
            out.push_str(&format!("result: {status} at {:.3} s{wall}, {} ticks\n", f(e, "t"), e.get("ticks").and_then(J::as_u64).unwrap_or(0)));
            if let Some(err) = e.get("error").and_then(J::as_str) {
                out.push_str(&format!("fatal error: {err}\n"));
            }
        }
        None => out.push_str("result: none recorded (the run was killed, or is still running)\n"),
    }
    // Phases: the root's children.
    let depth = root.matches('/').count() + 1;
    let mut phases: BTreeMap<String, Phase> = BTreeMap::new();
    let mut order: Vec<String> = Vec::new();
    for t in &transitions {
        let node = s(t, "node");
        if let Some((parent, _)) = node.rsplit_once('/')
            && let Some(p) = phases.get_mut(parent)
        {
            p.child_runs = p.child_runs.max(t.get("attempt").and_then(J::as_u64).unwrap_or(1));
        }
        if node.matches('/').count() != depth || !node.starts_with(&root) {
            continue;
        }
        if !phases.contains_key(node) {
            order.push(node.to_string());
        }
        let p = phases.entry(node.to_string()).or_default();
        p.ty = s(t, "type").to_string();
        let (from, to, time) = (s(t, "from"), s(t, "status"), f(t, "t"));
        if from == to {
            continue;
        }
        p.start.get_or_insert(time);
        p.executions = p.executions.max(t.get("attempt").and_then(J::as_u64).unwrap_or(1));
        if to == "success" || to == "failure" {
            p.end = Some(time);
            p.status = to.to_string();
            if to == "failure" {
                p.failures += 1;
            }
        } else if to == "idle" {
            p.end = Some(time);
            p.status = "halted".into();
        } else {
            p.status = to.to_string();
        }
    }
    if !order.is_empty() {
        out.push_str(&format!("\nphases ({clock} time, s):\n"));
        for name in &order {
            let p = &phases[name];
            let runs = if p.ty == "retry" && p.child_runs > 0 {
                format!("  ({} attempt{})", p.child_runs, if p.child_runs == 1 { "" } else { "s" })
            } else if p.executions > 1 {
                format!("  ({} runs, {} failed)", p.executions, p.failures)
            } else {
                String::new()
            };
            let end = p.end.map(|e| format!("{e:8.3}")).unwrap_or_else(|| "       …".into());
            out.push_str(&format!("  {:8.3} – {end}  {:<8} {name}{runs}\n", p.start.unwrap_or(0.0), p.status));
        }
    }
    // Steps: each execution of a leaf (a node no other node is under), in order.
    let parents: std::collections::HashSet<&str> = transitions.iter().filter_map(|t| s(t, "node").rsplit_once('/').map(|(p, _)| p)).collect();
    let mut steps: Vec<(f64, f64, String, String, u64)> = Vec::new();
    let mut open: BTreeMap<(String, u64), f64> = BTreeMap::new();
    for t in &transitions {
        let node = s(t, "node");
        if parents.contains(node) || s(t, "from") == s(t, "status") {
            continue;
        }
        let (to, time, attempt) = (s(t, "status"), f(t, "t"), t.get("attempt").and_then(J::as_u64).unwrap_or(1));
        match to {
            "running" => {
                open.insert((node.to_string(), attempt), time);
            }
            "success" | "failure" | "idle" => {
                let start = open.remove(&(node.to_string(), attempt)).unwrap_or(time);
                let status = if to == "idle" { "halted" } else { to };
                steps.push((start, time, status.to_string(), node.to_string(), attempt));
            }
            _ => {}
        }
    }
    if !steps.is_empty() {
        out.push_str(&format!("\nsteps ({}):\n", steps.len()));
        let prefix = format!("{root}/");
        for (i, (a, b, st, node, attempt)) in steps.iter().enumerate() {
            if !all && i == 3 * SHOWN {
                out.push_str(&format!("  … and {} more (--all)\n", steps.len() - 3 * SHOWN));
                break;
            }
            let again = if *attempt > 1 { format!(" (attempt {attempt})") } else { String::new() };
            out.push_str(&format!("  {a:8.3} – {b:8.3}  {st:<8} {}{again}\n", node.strip_prefix(&prefix).unwrap_or(node)));
        }
    }
    // Failures with reasons (those with a reason: where it failed, not every parent).
    let failures: Vec<&&J> = transitions.iter().filter(|t| s(t, "status") == "failure" && t.get("note").is_some()).collect();
    list(&mut out, &format!("failures with a reason ({})", failures.len()), &failures, all, |t| {
        let code = t.get("code").and_then(J::as_str).map(|c| format!(" [{c}]")).unwrap_or_default();
        let attempt = t.get("attempt").and_then(J::as_u64).filter(|a| *a > 1).map(|a| format!(" (attempt {a})")).unwrap_or_default();
        format!("{:8.3}  {}{attempt}: {}{code}", f(t, "t"), s(t, "node"), s(t, "note"))
    });
    let halts: Vec<&&J> = transitions.iter().filter(|t| s(t, "from") == "running" && s(t, "status") == "idle").collect();
    list(&mut out, &format!("halts ({})", halts.len()), &halts, all, |t| format!("{:8.3}  {}: {}", f(t, "t"), s(t, "node"), s(t, "note")));
    let notes: Vec<&&J> = transitions.iter().filter(|t| s(t, "from") == s(t, "status") && t.get("note").is_some()).collect();
    list(&mut out, &format!("notes ({})", notes.len()), &notes, all, |t| format!("{:8.3}  {}: {}", f(t, "t"), s(t, "node"), s(t, "note")));
    // Backend events: the world (simulator) in full, the mock's commands counted.
    let mut events: Vec<&J> = lines.iter().filter(|l| s(l, "event") == "backend").collect();
    events.sort_by(|a, b| f(a, "t").total_cmp(&f(b, "t")));
    let mut counts: BTreeMap<(String, String), usize> = BTreeMap::new();
    for e in &events {
        *counts.entry((s(e, "source").to_string(), s(e, "kind").to_string())).or_default() += 1;
    }
    if !events.is_empty() {
        let c: Vec<String> = counts.iter().map(|((src, k), n)| format!("{src} {k} ×{n}")).collect();
        out.push_str(&format!("\nbackend events: {}\n", c.join(", ")));
        let world: Vec<&&J> = events.iter().filter(|e| s(e, "source") == "sim").collect();
        let shown: Vec<&&J> = if world.is_empty() { events.iter().collect() } else { world };
        for (i, e) in shown.iter().enumerate() {
            if !all && i == SHOWN {
                out.push_str(&format!("  … and {} more (--all)\n", shown.len() - SHOWN));
                break;
            }
            let data = e.get("data").and_then(J::as_object).map(|m| m.iter().map(|(k, v)| format!("{k} {}", plain(v))).collect::<Vec<_>>().join(", ")).unwrap_or_default();
            out.push_str(&format!("  {:8.3}  {} {}: {data}\n", f(e, "t"), s(e, "source"), s(e, "kind")));
        }
    }
    // The blackboard as last written.
    let mut last: BTreeMap<&str, (&J, f64)> = BTreeMap::new();
    for w in lines.iter().filter(|l| s(l, "event") == "write") {
        last.insert(s(w, "key"), (w.get("value").unwrap_or(&J::Null), f(w, "t")));
    }
    if !last.is_empty() {
        out.push_str("\nlast value of each key:\n");
        let width = last.keys().map(|k| k.len()).max().unwrap_or(0);
        for (k, (v, t)) in &last {
            out.push_str(&format!("  {k:<width$}  {}  (at {t:.3} s)\n", cut(&plain(v), 90)));
        }
    }
    out
}

fn plain(v: &J) -> String {
    match v {
        J::String(s) => s.clone(),
        J::Object(m) if m.contains_key("xyz_m") => {
            let mm: Vec<String> = m["xyz_m"].as_array().map(|a| a.iter().map(|x| format!("{:.1}", x.as_f64().unwrap_or(0.0) * 1e3)).collect()).unwrap_or_default();
            let q: Vec<String> = m.get("quat_xyzw").and_then(J::as_array).map(|a| a.iter().map(|x| format!("{:.3}", x.as_f64().unwrap_or(0.0))).collect()).unwrap_or_default();
            format!("pose [{}] mm, quat [{}]", mm.join(", "), q.join(", "))
        }
        J::Object(m) if m.contains_key("type") => match m.get("summary").and_then(J::as_str) {
            Some(s) => format!("<{}: {s}>", m["type"].as_str().unwrap_or("")),
            None => format!("<{}>", m["type"].as_str().unwrap_or("")),
        },
        v => v.to_string(),
    }
}

fn list(out: &mut String, title: &str, items: &[&&J], all: bool, line: impl Fn(&J) -> String) {
    if items.is_empty() {
        return;
    }
    out.push_str(&format!("\n{title}:\n"));
    for (i, t) in items.iter().enumerate() {
        if !all && i == SHOWN {
            out.push_str(&format!("  … and {} more (--all)\n", items.len() - SHOWN));
            break;
        }
        out.push_str(&format!("  {}\n", line(t)));
    }
}
