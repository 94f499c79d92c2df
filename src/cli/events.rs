//! What the backend did, for traces and views: the simulator's events and the mock's command
//! log as engine event sources (polled once per cycle), and the mock's command log written out
//! as JSON lines (`--mock-log FILE`) as it grows.

use std::io::Write;
use std::sync::Arc;
use std::time::Duration;

use reel_engine::observe::TraceHealth;
use reel_engine::{BackendEvent, EventSource, Observer, RunEnd, Transition};
use reel_robot::mock::MockRobot;
use reel_sim::SimRobot;
use serde_json::Value as J;

/// Lists longer than this in event data are cut to their length (a capture's particles).
const MAX_ITEMS: usize = 16;

fn shorten(v: J) -> J {
    match v {
        J::Array(a) if a.len() > MAX_ITEMS => J::String(format!("{} items", a.len())),
        J::Array(a) => J::Array(a.into_iter().map(shorten).collect()),
        J::Object(m) => J::Object(m.into_iter().map(|(k, v)| (k, shorten(v))).collect()),
        v => v,
    }
}

/// The simulator's events (grasps, slips, pinches, …), kind named by their serde `type`.
pub struct SimEvents {
    sim: SimRobot,
    seen: usize,
}

impl SimEvents {
    pub fn new(sim: SimRobot) -> Self {
        SimEvents { sim, seen: 0 }
    }
}

/// A simulator event as a backend event: `kind` is its serde `type` (so kinds added to the
/// simulator later need nothing here), `data` the rest with the arm.
pub fn sim_event(e: &reel_sim::SimEvent) -> BackendEvent {
    let mut data = serde_json::to_value(e).unwrap_or(J::Null);
    let kind = data.pointer("/kind/type").and_then(J::as_str).unwrap_or("event").to_string();
    let mut fields = data.get_mut("kind").map(J::take).unwrap_or(J::Null);
    if let J::Object(m) = &mut fields {
        m.remove("type");
        m.insert("arm".into(), data.get("arm").cloned().unwrap_or(J::Null));
    }
    BackendEvent { at: Duration::from_secs_f64(e.t_s.max(0.0)), time_s: 0.0, wall_s: None, source: "sim".into(), kind, data: shorten(fields) }
}

impl EventSource for SimEvents {
    fn poll(&mut self) -> Vec<BackendEvent> {
        let events = self.sim.events();
        let new: Vec<BackendEvent> = events.iter().skip(self.seen).map(sim_event).collect();
        self.seen = events.len();
        new
    }
}

/// The commands the mock received.
pub struct MockCommands {
    mock: Arc<MockRobot>,
    seen: usize,
}

impl MockCommands {
    pub fn new(mock: Arc<MockRobot>) -> Self {
        MockCommands { mock, seen: 0 }
    }
}

impl EventSource for MockCommands {
    fn poll(&mut self) -> Vec<BackendEvent> {
        let log = self.mock.log();
        let new = log
            .iter()
            .skip(self.seen)
            .map(|r| {
                let mut data = r.to_json();
                if let J::Object(m) = &mut data {
                    m.remove("t");
                    m.remove("command");
                }
                BackendEvent { at: Duration::from_secs_f64(r.t_s.max(0.0)), time_s: 0.0, wall_s: None, source: "mock".into(), kind: r.command.name().into(), data }
            })
            .collect();
        self.seen = log.len();
        new
    }
}

/// Writes each command the mock received as a JSON line (`{"t", "arm", "command", …}`, `t` in
/// the tree's time), flushed every cycle.
pub struct MockLog<W: Write + Send> {
    out: W,
    health: TraceHealth,
}

impl<W: Write + Send> MockLog<W> {
    pub fn new(out: W) -> Self {
        MockLog { out, health: TraceHealth::default() }
    }
    /// Whether every line was written (see [`TraceHealth::lost`]).
    pub fn health(&self) -> TraceHealth {
        self.health.clone()
    }
}

impl<W: Write + Send> Observer for MockLog<W> {
    fn on_transition(&mut self, _t: &Transition<'_>) {}
    fn on_event(&mut self, e: &BackendEvent) {
        if e.source != "mock" || self.health.failed() {
            return;
        }
        let mut line = serde_json::json!({"t": (e.time_s * 1e6).round() / 1e6, "command": e.kind});
        if let (J::Object(l), J::Object(d)) = (&mut line, &e.data) {
            l.extend(d.clone());
        }
        let r = writeln!(self.out, "{line}");
        self.health.record(r, true);
    }
    fn on_cycle(&mut self) {
        if !self.health.failed() {
            let r = self.out.flush();
            self.health.record(r, false);
        }
    }
    fn on_finish(&mut self, _end: &RunEnd<'_>) {
        self.on_cycle();
    }
}
