//! Terminal views of a running tree: a live tree with statuses (`--watch`) and a line per
//! event (the default).

use std::collections::HashMap;
use std::io::Write;
use std::time::{Duration, Instant};

use reel_engine::runner::NodeView;
use reel_engine::{Observer, Status, Transition};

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

/// Redraws the whole tree, at most 10 times a second.
pub struct LiveTree {
    rows: Vec<(usize, String, String)>,
    status: HashMap<String, Status>,
    notes: HashMap<String, String>,
    last_draw: Option<Instant>,
    dirty: bool,
}

impl LiveTree {
    pub fn new(view: &[NodeView], paths: Vec<String>) -> Self {
        let rows = view.iter().zip(paths).map(|(v, p)| (v.depth, v.label.clone(), p)).collect();
        LiveTree { rows, status: HashMap::new(), notes: HashMap::new(), last_draw: None, dirty: true }
    }

    pub fn draw(&mut self) {
        let mut out = String::from("\x1b[H\x1b[2J");
        for (depth, label, path) in &self.rows {
            let st = self.status.get(path).copied().unwrap_or(Status::Idle);
            let note = self.notes.get(path).map(|n| format!("  \x1b[2m{n}\x1b[0m")).unwrap_or_default();
            out.push_str(&format!("{}{}{:<8}\x1b[0m {}{}\n", "  ".repeat(*depth), colour(st), st.as_str(), label, note));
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
        self.status.insert(t.node.path.to_string(), t.to);
        if let Some(n) = t.note {
            self.notes.insert(t.node.path.to_string(), n.to_string());
        }
        self.dirty = true;
    }
    fn on_cycle(&mut self) {
        if self.dirty && self.last_draw.is_none_or(|d| d.elapsed() >= Duration::from_millis(100)) {
            self.draw();
        }
    }
    fn on_finish(&mut self) {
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
        println!("{:>9.3}s  {:<8} {}{attempt}{note}", t.time_s, what, t.node.path);
    }
}
