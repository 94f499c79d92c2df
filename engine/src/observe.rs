//! Observability: status transitions, blackboard writes, backend events and the end of a
//! run to observers; a JSON-lines trace writer; per-node statistics.

use std::time::Duration;

use crate::status::Status;
use crate::tree_core::NodeInfo;
use crate::value::Value;

/// One status change (or, when `from == to`, a note about a node such as a resource wait).
pub struct Transition<'a> {
    /// Seconds on the tree's clock since the tree was built (the backend's time: simulated
    /// on the simulator; tokio's clock, paused in tests, with no robot).
    pub time_s: f64,
    /// Seconds of wall time since the tree was built, when the tree's clock is not the wall.
    pub wall_s: Option<f64>,
    pub node: &'a NodeInfo,
    pub from: Status,
    pub to: Status,
    /// Execution number of the node (1 = first start).
    pub attempt: u32,
    /// Failure reason, halt cause (`running → idle`) or note.
    pub note: Option<&'a str>,
    /// The failure's stable reason code, if it has one (see [`crate::reason`]).
    pub code: Option<&'a str>,
}

/// A blackboard write.
pub struct Write<'a> {
    pub time_s: f64,
    pub wall_s: Option<f64>,
    /// The node that wrote it; `None` for initial values (`blackboard:`, `--set`, test inputs).
    pub node: Option<&'a str>,
    /// The key, qualified by its subtree call for private keys (`root/subtree:key`).
    pub key: &'a str,
    pub value: &'a Value,
}

/// Something that happened in the backend (a simulator event, a command the mock received).
#[derive(Clone, Debug)]
pub struct BackendEvent {
    /// The backend time it happened at (the tree's clock, from its epoch): set by the source.
    pub at: Duration,
    /// Seconds since the tree was built (filled in by the engine).
    pub time_s: f64,
    /// Wall seconds since the tree was built, when the clock is not the wall (engine).
    pub wall_s: Option<f64>,
    /// Who reports it: `sim`, `mock`.
    pub source: String,
    /// The event's kind (`pinch`, `capture`, `move_cp`).
    pub kind: String,
    /// The rest of the event (its arm and fields).
    pub data: serde_json::Value,
}

/// A backend's event log, polled by the engine once per cycle while observers listen.
pub trait EventSource: Send {
    /// The events since the last poll.
    fn poll(&mut self) -> Vec<BackendEvent>;
}

/// How a run ended, for [`Observer::on_finish`].
pub struct RunEnd<'a> {
    pub time_s: f64,
    pub wall_s: Option<f64>,
    /// The root's final status; `None` when the run stopped with an error.
    pub status: Option<Status>,
    pub interrupted: bool,
    pub ticks: u64,
    /// The error that stopped the run (a fatal node error, a halt overrun, a budget).
    pub error: Option<&'a crate::error::EngineError>,
}

/// Receives every transition as it happens. Keep it fast: it runs inside the tick.
pub trait Observer: Send {
    fn on_transition(&mut self, t: &Transition<'_>);
    /// A blackboard write (reported just before the status change of the node that made it).
    fn on_write(&mut self, _w: &Write<'_>) {}
    /// An event of the backend.
    fn on_event(&mut self, _e: &BackendEvent) {}
    /// Called once per engine cycle, after the tick (flush buffers, redraw views).
    fn on_cycle(&mut self) {}
    /// Called once when a run ends (finished, interrupted or failed): final redraws, flushes.
    fn on_finish(&mut self, _end: &RunEnd<'_>) {}
}

fn round6(x: f64) -> f64 {
    (x * 1e6).round() / 1e6
}

/// Writes one JSON line per transition, blackboard write, backend event and the end of the
/// run, after an optional header line; flushed every engine cycle so a crash or Ctrl-C leaves
/// everything so far on disk. The format is in docs/tree-format.md ("Observing a run").
pub struct TraceWriter<W: std::io::Write + Send> {
    out: W,
    health: TraceHealth,
}

/// Whether a [`TraceWriter`] (or another writer of a run's records) wrote everything, readable
/// after the writer went to the tree: a record that could not be written (a full disk) is an
/// error of the run, not a silent loss.
#[derive(Clone, Debug, Default)]
pub struct TraceHealth(std::sync::Arc<std::sync::Mutex<TraceState>>);

#[derive(Debug, Default)]
struct TraceState {
    /// Lines written (and, at the last flush, on disk) before the first error.
    lines: u64,
    error: Option<std::io::Error>,
}

/// A trace that lost lines: how many were written before the first error, and the error.
#[derive(Debug, thiserror::Error)]
#[error("writing failed after {lines} line(s): {error}; everything after is lost")]
pub struct TraceLost {
    pub lines: u64,
    pub error: std::io::Error,
}

impl TraceHealth {
    /// The first write error and how far the trace got, if it failed.
    pub fn lost(&self) -> Option<TraceLost> {
        let mut st = self.0.lock().ok()?;
        let error = st.error.take()?;
        Some(TraceLost { lines: st.lines, error })
    }
    /// True once a write failed (later lines are not attempted).
    pub fn failed(&self) -> bool {
        self.0.lock().map(|s| s.error.is_some()).unwrap_or(true)
    }
    /// Records the result of writing a line (`line`) or of a flush.
    pub fn record(&self, result: std::io::Result<()>, line: bool) {
        if let Ok(mut st) = self.0.lock() {
            match result {
                Ok(()) if line => st.lines += 1,
                Ok(()) => {}
                Err(e) => {
                    st.error.get_or_insert(e);
                }
            }
        }
    }
}

impl<W: std::io::Write + Send> TraceWriter<W> {
    pub fn new(out: W) -> Self {
        TraceWriter { out, health: TraceHealth::default() }
    }
    /// A handle on whether the writing succeeded (see [`TraceHealth::lost`]).
    pub fn health(&self) -> TraceHealth {
        self.health.clone()
    }
    /// Writes the header line: `{"event": "header", "format": 2, "engine": VERSION, ...fields}`.
    pub fn header(&mut self, fields: serde_json::Map<String, serde_json::Value>) {
        let mut line = serde_json::Map::new();
        line.insert("event".into(), "header".into());
        line.insert("format".into(), 2.into());
        line.insert("engine".into(), env!("CARGO_PKG_VERSION").into());
        line.extend(fields);
        self.line(&serde_json::Value::Object(line));
        self.on_cycle();
    }
    /// The first write error, if any.
    pub fn take_error(&mut self) -> Option<std::io::Error> {
        self.health.lost().map(|l| l.error)
    }
    fn line(&mut self, v: &serde_json::Value) {
        if self.health.failed() {
            return;
        }
        let r = writeln!(self.out, "{v}");
        self.health.record(r, true);
    }
}

fn stamp(line: &mut serde_json::Value, time_s: f64, wall_s: Option<f64>) {
    line["t"] = round6(time_s).into();
    if let Some(w) = wall_s {
        line["wall"] = round6(w).into();
    }
}

impl<W: std::io::Write + Send> Observer for TraceWriter<W> {
    fn on_transition(&mut self, t: &Transition<'_>) {
        let mut line = serde_json::json!({});
        stamp(&mut line, t.time_s, t.wall_s);
        line["node"] = (&*t.node.path).into();
        line["type"] = (&*t.node.type_name).into();
        line["from"] = t.from.as_str().into();
        line["status"] = t.to.as_str().into();
        line["attempt"] = t.attempt.into();
        if let Some(n) = t.note {
            line["note"] = n.into();
        }
        if let Some(c) = t.code {
            line["code"] = c.into();
        }
        self.line(&line);
    }
    fn on_write(&mut self, w: &Write<'_>) {
        let mut line = serde_json::json!({"event": "write"});
        stamp(&mut line, w.time_s, w.wall_s);
        line["key"] = w.key.into();
        line["node"] = w.node.map(Into::into).unwrap_or(serde_json::Value::Null);
        line["value"] = w.value.to_json_summary();
        self.line(&line);
    }
    fn on_event(&mut self, e: &BackendEvent) {
        let mut line = serde_json::json!({"event": "backend"});
        stamp(&mut line, e.time_s, e.wall_s);
        line["source"] = e.source.as_str().into();
        line["kind"] = e.kind.as_str().into();
        line["data"] = e.data.clone();
        self.line(&line);
    }
    fn on_cycle(&mut self) {
        if self.health.failed() {
            return;
        }
        let r = self.out.flush();
        self.health.record(r, false);
    }
    fn on_finish(&mut self, end: &RunEnd<'_>) {
        let mut line = serde_json::json!({"event": "end"});
        stamp(&mut line, end.time_s, end.wall_s);
        line["status"] = end.status.map(|s| s.as_str().into()).unwrap_or(serde_json::Value::Null);
        line["interrupted"] = end.interrupted.into();
        line["ticks"] = end.ticks.into();
        if let Some(e) = end.error {
            line["error"] = e.to_string().into();
        }
        self.line(&line);
        self.on_cycle();
    }
}

/// Counters of one node.
#[derive(Clone, Debug, Default)]
pub struct NodeStats {
    pub ticks: u64,
    pub successes: u64,
    pub failures: u64,
    pub running_time: Duration,
    pub(crate) running_since: Option<Duration>,
}

/// A row of the statistics table printed after a run.
#[derive(Clone, Debug, serde::Serialize)]
pub struct StatsRow {
    pub path: String,
    pub depth: usize,
    pub ticks: u64,
    pub successes: u64,
    pub failures: u64,
    pub running_s: f64,
}

/// Formats statistics as an aligned table; a path longer than
/// [`STATS_PATH_CHARS`](crate::limits::STATS_PATH_CHARS) is cut in the middle (`…`), so the
/// table stays readable and the column width within what the formatter allows.
pub fn format_stats(rows: &[StatsRow]) -> String {
    let paths: Vec<String> = rows.iter().map(|r| cut_middle(&r.path, crate::limits::STATS_PATH_CHARS)).collect();
    let w = paths.iter().map(|p| p.chars().count()).max().unwrap_or(4).max(4);
    let mut s = format!("{:<w$}  {:>8}  {:>8}  {:>8}  {:>10}\n", "node", "ticks", "success", "failure", "running s");
    for (r, path) in rows.iter().zip(&paths) {
        s.push_str(&format!(
            "{:<w$}  {:>8}  {:>8}  {:>8}  {:>10.3}\n",
            path, r.ticks, r.successes, r.failures, r.running_s
        ));
    }
    s
}

/// `text` if at most `max` characters, else its start and end around `…`.
fn cut_middle(text: &str, max: usize) -> String {
    let n = text.chars().count();
    if n <= max {
        return text.to_string();
    }
    let head = (max - 1) / 2;
    let tail = max - 1 - head;
    let mut out: String = text.chars().take(head).collect();
    out.push('…');
    out.extend(text.chars().skip(n - tail));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_paths_are_cut_in_the_middle_of_the_statistics_table() {
        let row = |path: String| StatsRow { path, depth: 0, ticks: 1, successes: 1, failures: 0, running_s: 0.0 };
        let max = crate::limits::STATS_PATH_CHARS;
        for len in [1, max, max + 1, 64 * 1024, 1 << 20] {
            let path = format!("a{}z", "é".repeat(len.saturating_sub(2)));
            let table = format_stats(&[row(path.clone()), row("main".into())]);
            let first = table.lines().nth(1).unwrap();
            let shown: String = first.chars().take_while(|c| *c != ' ').collect();
            assert!(shown.chars().count() <= max, "{len}: {} characters", shown.chars().count());
            assert!(shown.starts_with('a') && shown.ends_with('z'), "{len}: {shown}");
            assert_eq!(shown == path, path.chars().count() <= max, "{len}");
        }
    }
}
