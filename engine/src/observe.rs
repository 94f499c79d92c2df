//! Observability: status transitions to observers, a JSON-lines trace writer, and per-node
//! statistics.

use std::io::Write;
use std::time::Duration;

use crate::status::Status;
use crate::tree_core::NodeInfo;

/// One status change (or, when `from == to`, a note about a node such as a resource wait).
pub struct Transition<'a> {
    /// Seconds since the tree was created (tokio's monotonic clock; paused in tests).
    pub time_s: f64,
    pub node: &'a NodeInfo,
    pub from: Status,
    pub to: Status,
    /// Execution number of the node (1 = first start).
    pub attempt: u32,
    /// Failure reason or note.
    pub note: Option<&'a str>,
}

/// Receives every transition as it happens. Keep it fast: it runs inside the tick.
pub trait Observer: Send {
    fn on_transition(&mut self, t: &Transition<'_>);
    /// Called once per engine cycle, after the tick (flush buffers, redraw views).
    fn on_cycle(&mut self) {}
    /// Called once when a run ends (finished, interrupted or failed): final redraws, flushes.
    fn on_finish(&mut self) {}
}

/// Writes `{"t":…,"node":…,"from":…,"status":…,"attempt":…}` lines, flushed every engine cycle
/// so a crash or Ctrl-C leaves everything so far on disk.
pub struct TraceWriter<W: Write + Send> {
    out: W,
    error: Option<std::io::Error>,
}

impl<W: Write + Send> TraceWriter<W> {
    pub fn new(out: W) -> Self {
        TraceWriter { out, error: None }
    }
    /// The first write error, if any.
    pub fn take_error(&mut self) -> Option<std::io::Error> {
        self.error.take()
    }
}

impl<W: Write + Send> Observer for TraceWriter<W> {
    fn on_transition(&mut self, t: &Transition<'_>) {
        if self.error.is_some() {
            return;
        }
        let mut line = serde_json::json!({
            "t": (t.time_s * 1e6).round() / 1e6,
            "node": &*t.node.path,
            "type": &*t.node.type_name,
            "from": t.from,
            "status": t.to,
            "attempt": t.attempt,
        });
        if let Some(n) = t.note {
            line["note"] = serde_json::Value::String(n.to_string());
        }
        if let Err(e) = writeln!(self.out, "{line}") {
            self.error = Some(e);
        }
    }
    fn on_cycle(&mut self) {
        if let Err(e) = self.out.flush() {
            self.error.get_or_insert(e);
        }
    }
    fn on_finish(&mut self) {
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
    pub(crate) running_since: Option<tokio::time::Instant>,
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

/// Formats statistics as an aligned table.
pub fn format_stats(rows: &[StatsRow]) -> String {
    let w = rows.iter().map(|r| r.path.len()).max().unwrap_or(4).max(4);
    let mut s = format!("{:<w$}  {:>8}  {:>8}  {:>8}  {:>10}\n", "node", "ticks", "success", "failure", "running s");
    for r in rows {
        s.push_str(&format!(
            "{:<w$}  {:>8}  {:>8}  {:>8}  {:>10.3}\n",
            r.path, r.ticks, r.successes, r.failures, r.running_s
        ));
    }
    s
}
