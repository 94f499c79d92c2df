//! Terminal views of a running tree: a live tree with statuses, the time on both clocks, the
//! latest blackboard values and the current failure reason (`--watch`), and a line per event
//! (the default).

use std::collections::HashMap;
use std::io::Write;
use std::time::{Duration, Instant};

use reel_engine::runner::NodeView;
use reel_engine::{BackendEvent, Observer, RunEnd, Status, Transition, Write as BbWrite};

fn colour(s: Status) -> &'static str {
    if !tty() {
        return "";
    }
    match s {
        Status::Idle => "\x1b[2m",
        Status::Running => "\x1b[33m",
        Status::Success => "\x1b[32m",
        Status::Failure => "\x1b[31m",
    }
}

fn tty() -> bool {
    use std::io::IsTerminal;
    static TTY: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *TTY.get_or_init(|| std::io::stdout().is_terminal())
}

fn reset() -> &'static str {
    if tty() { "\x1b[0m" } else { "" }
}

/// Values shown under the tree.
const SHOWN_VALUES: usize = 10;
/// Characters of a value shown.
const VALUE_CHARS: usize = 70;

/// Redraws the whole tree, at most 10 times a second, with the time, the latest values and the
/// current failure reason.
pub struct LiveTree {
    rows: Vec<(usize, String, String)>,
    status: HashMap<String, Status>,
    notes: HashMap<String, String>,
    /// The tree's clock (name) and the latest times seen on it and on the wall.
    clock: String,
    time_s: f64,
    wall_s: Option<f64>,
    /// (key, value) by most recent write.
    values: Vec<(String, String)>,
    reason: Option<String>,
    /// The latest simulator events.
    events: Vec<String>,
    last_draw: Option<Instant>,
    dirty: bool,
}

fn cut(s: &str, n: usize) -> String {
    match s.char_indices().nth(n) {
        Some((i, _)) => format!("{}…", &s[..i]),
        None => s.to_string(),
    }
}

impl LiveTree {
    pub fn new(view: &[NodeView], paths: Vec<String>, clock: &str) -> Self {
        let rows = view.iter().zip(paths).map(|(v, p)| (v.depth, v.label.clone(), p)).collect();
        LiveTree { rows, status: HashMap::new(), notes: HashMap::new(), clock: clock.to_string(), time_s: 0.0, wall_s: None, values: Vec::new(), reason: None, events: Vec::new(), last_draw: None, dirty: true }
    }

    fn at(&mut self, time_s: f64, wall_s: Option<f64>) {
        self.time_s = self.time_s.max(time_s);
        if wall_s.is_some() {
            self.wall_s = wall_s;
        }
        self.dirty = true;
    }

    pub fn draw(&mut self) {
        let mut out = String::from("\x1b[H\x1b[2J");
        let wall = self.wall_s.map(|w| format!("   wall {w:.2} s")).unwrap_or_default();
        out.push_str(&format!("t {:.3} s ({}){wall}\n\n", self.time_s, self.clock));
        for (depth, label, path) in &self.rows {
            let st = self.status.get(path).copied().unwrap_or(Status::Idle);
            let note = self.notes.get(path).map(|n| format!("  \x1b[2m{n}\x1b[0m")).unwrap_or_default();
            out.push_str(&format!("{}{}{:<8}\x1b[0m {}{}\n", "  ".repeat(*depth), colour(st), st.as_str(), label, note));
        }
        if !self.values.is_empty() {
            out.push_str("\nvalues:\n");
            for (k, v) in self.values.iter().rev().take(SHOWN_VALUES) {
                out.push_str(&format!("  {k} = {}\n", cut(v, VALUE_CHARS)));
            }
        }
        if !self.events.is_empty() {
            out.push_str(&format!("\nworld: {}\n", self.events.join(";  ")));
        }
        if let Some(r) = &self.reason {
            out.push_str(&format!("\nreason: {}{r}{}\n", colour(Status::Failure), reset()));
        }
        let mut so = std::io::stdout();
        let _ = so.write_all(out.as_bytes());
        let _ = so.flush();
        self.last_draw = Some(Instant::now());
        self.dirty = false;
    }
}

impl Observer for LiveTree {
    fn on_transition(&mut self, t: &Transition<'_>) {
        self.at(t.time_s, t.wall_s);
        self.status.insert(t.node.path.to_string(), t.to);
        if let Some(n) = t.note {
            self.notes.insert(t.node.path.to_string(), n.to_string());
        }
        if t.to == Status::Failure
            && let Some(n) = t.note {
                let code = t.code.map(|c| format!(" [{c}]")).unwrap_or_default();
                self.reason = Some(format!("{}: {n}{code}", t.node.path));
            }
    }
    fn on_write(&mut self, w: &BbWrite<'_>) {
        self.at(w.time_s, w.wall_s);
        self.values.retain(|(k, _)| k != w.key);
        self.values.push((w.key.to_string(), w.value.display()));
    }
    fn on_event(&mut self, e: &BackendEvent) {
        self.at(e.time_s, e.wall_s);
        if e.source == "sim" {
            let arm = e.data.get("arm").and_then(|a| a.as_str()).unwrap_or("");
            self.events.push(format!("{:.3} s {} {arm}", e.time_s, e.kind));
            let n = self.events.len();
            self.events.drain(..n.saturating_sub(3));
        }
    }
    fn on_cycle(&mut self) {
        if self.dirty && self.last_draw.is_none_or(|d| d.elapsed() >= Duration::from_millis(100)) {
            self.draw();
        }
    }
    fn on_finish(&mut self, end: &RunEnd<'_>) {
        self.at(end.time_s, end.wall_s);
        if let Some(e) = end.error {
            self.reason = Some(format!("stopped: {e}"));
        }
        self.draw();
    }
}

/// Prints what happens: every start, end and note of leaves and subtrees, and failures of
/// controls, one line each.
pub struct EventLines;

impl Observer for EventLines {
    fn on_transition(&mut self, t: &Transition<'_>) {
        let leafish = !matches!(
            &*t.node.type_name,
            "sequence" | "sequence_with_memory" | "reactive_sequence" | "fallback" | "reactive_fallback" | "parallel" | "if_then_else" | "while_do_else" | "inverter" | "force_success" | "force_failure" | "repeat" | "timeout" | "delay" | "run_once" | "keep_running_until_failure"
        );
        let interesting = leafish || t.to == Status::Failure || t.note.is_some();
        if !interesting || (t.to == Status::Idle && t.from != Status::Running) {
            return;
        }
        let what = if t.from == t.to {
            String::new()
        } else if t.to == Status::Idle {
            format!("{}halted{}", colour(Status::Idle), reset())
        } else {
            format!("{}{}{}", colour(t.to), t.to, reset())
        };
        let attempt = if t.attempt > 1 { format!(" (attempt {})", t.attempt) } else { String::new() };
        let note = t.note.map(|n| format!(" — {n}")).unwrap_or_default();
        let code = t.code.map(|c| format!(" [{c}]")).unwrap_or_default();
        outln!("{:>9.3}s  {:<8} {}{attempt}{note}{code}", t.time_s, what, t.node.path);
    }
    fn on_event(&mut self, e: &BackendEvent) {
        // The simulator's events say what happened in the world; the mock's are the commands.
        if e.source != "sim" {
            return;
        }
        let arm = e.data.get("arm").and_then(|a| a.as_str()).unwrap_or("");
        outln!("{:>9.3}s  {:<8} {} {arm}{}", e.time_s, e.source, e.kind, event_detail(&e.kind, &e.data));
    }
}

/// What a simulator event adds to its line: where a jaw that closed on nothing left the thread
/// and the needle's wire (gripper frame: x across the gap, y past the tips, z across the
/// blades), how deep a pinch went.
fn event_detail(kind: &str, data: &serde_json::Value) -> String {
    let mm = |key: &str| data.get(key).and_then(|v| v.as_f64()).map(|x| x * 1e3);
    let local_mm = |key: &str| -> Option<Vec<f64>> {
        let l: Vec<f64> = data.get(key)?.as_array()?.iter().filter_map(|v| v.as_f64()).map(|x| x * 1e3).collect();
        (l.len() == 3).then_some(l)
    };
    let at = |what: &str, d: f64, c: &[f64]| format!("the {what} {d:.1} mm from the tips (x {:+.1} across the gap, y {:+.1} past the tips, z {:+.1} across the blades)", c[0], c[1], c[2]);
    match kind {
        "empty_close" => {
            let parts: Vec<String> = [("thread", "thread_distance_m", "thread_jaw_local_m"), ("needle", "needle_distance_m", "needle_jaw_local_m")]
                .iter()
                .filter_map(|(what, d, l)| Some(at(what, mm(d)?, &local_mm(l)?)))
                .collect();
            if parts.is_empty() { String::new() } else { format!(" — {}", parts.join("; ")) }
        }
        "pinch" => mm("depth_m").map(|d| format!(" — {d:.1} mm of tissue between the blades")).unwrap_or_default(),
        _ => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::event_detail;

    #[test]
    fn a_close_on_nothing_says_where_the_thread_was_and_a_pinch_how_deep() {
        let e = serde_json::json!({"arm": "psm2", "thread_distance_m": 0.0077, "thread_jaw_local_m": [-0.0023, 0.0056, 0.0048]});
        assert_eq!(event_detail("empty_close", &e), " — the thread 7.7 mm from the tips (x -2.3 across the gap, y +5.6 past the tips, z +4.8 across the blades)");
        assert_eq!(event_detail("empty_close", &serde_json::json!({"arm": "psm2", "thread_distance_m": null, "thread_jaw_local_m": null})), "");
        // a needle grasp that missed says where the wire was too
        let e = serde_json::json!({"thread_distance_m": 0.0151, "thread_jaw_local_m": [0.0, -0.011, -0.0108], "needle_distance_m": 0.0042, "needle_jaw_local_m": [0.001, 0.004, -0.0009]});
        assert_eq!(
            event_detail("empty_close", &e),
            " — the thread 15.1 mm from the tips (x +0.0 across the gap, y -11.0 past the tips, z -10.8 across the blades); the needle 4.2 mm from the tips (x +1.0 across the gap, y +4.0 past the tips, z -0.9 across the blades)"
        );
        assert_eq!(event_detail("pinch", &serde_json::json!({"depth_m": 0.0012})), " — 1.2 mm of tissue between the blades");
        assert_eq!(event_detail("capture", &serde_json::json!({"strands": 1})), "");
    }
}
