//! The public [`Tree`]: a built tree and how to run it (event-driven ticking until the root
//! finishes, Ctrl-C or any shutdown future halting it cleanly, waiting for every cleanup
//! before returning), with its statistics, live view and structure.
//!
//! The loop ticks, then sleeps until a running action's future, a timer, a finished cleanup
//! or a released resource wakes it: no busy loop. `max_rate_hz` bounds how often it ticks;
//! `time_scale` paces it so the tree's clock (a simulation's) runs no faster than that multiple
//! of wall time — a view setting: what the tree sees is the same at any scale.

use crate::limits::{MAX_RATE_HZ, TIME_SCALE};
use std::future::Future;
use std::pin::pin;
use std::time::Duration;

use crate::blackboard::Blackboard;
use crate::clock::Clock;
use crate::error::EngineError;
use crate::observe::{EventSource, Observer, RunEnd, StatsRow, Write};
use crate::status::Status;
use crate::tree_core::{NodeInfo, TreeCore};

/// How to run.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// At most this many ticks per second (None: tick whenever something progressed).
    pub max_rate_hz: Option<f64>,
    /// Stop with [`EngineError::TickBudget`] after this many ticks (a guard for trials).
    pub max_ticks: Option<u64>,
    /// Stop with [`EngineError::TimeBudget`] after this much time on the tree's clock.
    pub max_time: Option<Duration>,
    /// Pace the run so the tree's clock advances at most this many times faster than wall time
    /// (1 = real time; for watching a simulation). Nothing the tree sees changes.
    pub time_scale: Option<f64>,
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RunOutcome {
    /// The root's final status (`Failure` when interrupted).
    pub status: Status,
    /// The shutdown future fired and the tree was halted.
    pub interrupted: bool,
    pub ticks: u64,
}

/// A runnable tree instance.
pub struct Tree {
    pub(crate) core: TreeCore,
    root: usize,
    name: String,
    ticks: u64,
    /// Initial values were reported to the observers.
    announced: bool,
}

/// One line of a live view: indentation depth, label and status.
#[derive(Clone, Debug)]
pub struct NodeView {
    pub depth: usize,
    pub label: String,
    pub type_name: String,
    pub status: Status,
}

impl Tree {
    pub(crate) fn new(core: TreeCore, name: String) -> Self {
        let root = core.nodes.len() - 1;
        Tree { core, root, name, ticks: 0, announced: false }
    }

    /// The name of the tree that was instantiated.
    pub fn name(&self) -> &str {
        &self.name
    }

    pub fn blackboard(&self) -> &Blackboard {
        &self.core.bb
    }

    pub fn add_observer(&mut self, o: Box<dyn Observer>) {
        self.core.bb.log_writes();
        self.core.observers.push(o);
    }

    /// Adds a backend's event log (simulator events, mock commands), polled every cycle and
    /// reported to the observers with the tree's timestamps.
    pub fn add_event_source(&mut self, s: Box<dyn EventSource>) {
        self.core.sources.push(s);
    }

    /// The clock the tree runs on.
    pub fn clock(&self) -> &std::sync::Arc<dyn Clock> {
        &self.core.clock
    }

    /// The clock's time when the tree was built: traces count from here.
    pub fn clock_start(&self) -> Duration {
        self.core.start
    }

    /// Seconds on the tree's clock since it was built.
    pub fn elapsed_s(&self) -> f64 {
        self.core.stamps(None).0
    }

    /// Number of nodes in the instantiated tree (subtrees expanded).
    pub fn node_count(&self) -> usize {
        self.core.nodes.len()
    }

    /// The root's current status.
    pub fn status(&self) -> Status {
        self.core.nodes[self.root].status
    }

    /// One engine cycle: tick the root, detached cleanups, and halting actions.
    pub fn tick_once(&mut self) -> Result<Status, EngineError> {
        if !self.announced {
            self.announce();
        }
        self.core.epoch += 1;
        self.core.retick = false;
        self.ticks += 1;
        let st = self.core.tick(self.root).map_err(|e| *e)?;
        self.core.tick_detached().map_err(|e| *e)?;
        self.core.poll_halting().map_err(|e| *e)?;
        self.end_cycle();
        Ok(st)
    }

    fn end_cycle(&mut self) {
        if self.core.observers.is_empty() {
            return;
        }
        self.core.flush_writes();
        self.core.poll_sources();
        for o in &mut self.core.observers {
            o.on_cycle();
        }
    }

    /// Reports the values the blackboard starts with (`blackboard:`, `--set`, test inputs).
    fn announce(&mut self) {
        self.announced = true;
        if self.core.observers.is_empty() {
            return;
        }
        let (time_s, wall_s) = self.core.stamps(None);
        for (key, value) in self.core.bb.snapshot() {
            let w = Write { time_s, wall_s, node: None, key: &key, value: &value };
            for o in &mut self.core.observers {
                o.on_write(&w);
            }
        }
        self.core.bb.take_writes();
    }

    /// Halts whatever runs (cleanups continue in the background of later cycles) and resets the
    /// tree to idle, so the next tick starts it afresh.
    pub fn reset(&mut self) {
        self.core.halt_parent = self.root;
        self.core.halt(self.root);
    }

    /// Ticks until the root finishes, then waits for cleanups.
    pub async fn run(&mut self) -> Result<RunOutcome, EngineError> {
        self.run_with(RunOptions::default(), std::future::pending()).await
    }

    /// Like [`Tree::run`], halting the tree when `shutdown` completes (e.g. Ctrl-C).
    pub async fn run_with<F: Future<Output = ()>>(&mut self, opts: RunOptions, shutdown: F) -> Result<RunOutcome, EngineError> {
        let start_ticks = self.ticks;
        let out = self.run_inner(opts, shutdown).await;
        if !self.core.observers.is_empty() {
            self.end_cycle();
            let (time_s, wall_s) = self.core.stamps(None);
            let end = RunEnd {
                time_s,
                wall_s,
                status: out.as_ref().ok().map(|o| o.status),
                interrupted: out.as_ref().is_ok_and(|o| o.interrupted),
                ticks: self.ticks - start_ticks,
                error: out.as_ref().err(),
            };
            for o in &mut self.core.observers {
                o.on_finish(&end);
            }
        }
        out
    }

    async fn run_inner<F: Future<Output = ()>>(&mut self, opts: RunOptions, shutdown: F) -> Result<RunOutcome, EngineError> {
        let mut shutdown = pin!(shutdown);
        // Out-of-range rates and scales are refused at the door (`reel run`); here they are
        // bounded so that no period or pace overflows a duration (docs/limits.md).
        let period = opts.max_rate_hz.filter(|r| *r > 0.0).map(|r| Duration::from_secs_f64(1.0 / r.clamp(*MAX_RATE_HZ.start(), *MAX_RATE_HZ.end())));
        let start_ticks = self.ticks;
        let run_start = self.core.clock.now();
        let mut pace = opts.time_scale.filter(|s| s.is_finite() && *s > 0.0).map(|s| Pace::new(s.clamp(*TIME_SCALE.start(), *TIME_SCALE.end()), run_start));
        // On the wall clock a stuck tree must still meet its time budget: a timer for it. (On
        // a simulated clock a timer would advance the simulation itself; the budget is checked
        // after each cycle instead.)
        let mut watchdog = match (opts.max_time, self.core.clock.kind()) {
            (Some(limit), crate::clock::ClockKind::Wall) => Some(self.core.clock.sleep_until(run_start + limit)),
            _ => None,
        };
        let interrupted = |t: &Tree| RunOutcome { status: Status::Failure, interrupted: true, ticks: t.ticks - start_ticks };
        loop {
            let before = tokio::time::Instant::now();
            let st = self.tick_once()?;
            if let Some(max) = opts.max_ticks {
                if self.ticks - start_ticks >= max && !st.is_done() {
                    self.halt_tree(format!("the tick budget of {max} ticks ran out")).await?;
                    return Err(EngineError::TickBudget { ticks: max });
                }
            }
            if st.is_done() {
                self.core.halt_because(self.root, || "the tree finished".into());
                self.drain().await?;
                return Ok(RunOutcome { status: st, interrupted: false, ticks: self.ticks - start_ticks });
            }
            let now = self.core.clock.now();
            if let Some(limit) = opts.max_time {
                if now.saturating_sub(run_start) >= limit {
                    let clock = self.core.clock.name().to_string();
                    self.halt_tree(format!("the time budget of {limit:?} ran out")).await?;
                    return Err(EngineError::TimeBudget { limit, clock });
                }
            }
            if let Some(target) = pace.as_mut().and_then(|p| p.target(now)) {
                tokio::select! {
                    _ = tokio::time::sleep_until(target) => {}
                    _ = &mut shutdown => {
                        self.halt_tree("interrupted".into()).await?;
                        return Ok(interrupted(self));
                    }
                }
            }
            if self.core.retick {
                // A tree that asks for another tick at once (an endless retry of an instant
                // failure) still yields to the runtime, and to a shutdown, every cycle: it
                // cannot starve a signal handler.
                tokio::select! {
                    biased;
                    _ = &mut shutdown => {
                        self.halt_tree("interrupted".into()).await?;
                        return Ok(interrupted(self));
                    }
                    _ = tokio::task::yield_now() => {}
                }
            } else {
                tokio::select! {
                    _ = self.core.engine_wake.notify.notified() => {}
                    _ = async { match watchdog.as_mut() { Some(w) => w.await, None => std::future::pending().await } } => {
                        watchdog = None;
                    }
                    _ = &mut shutdown => {
                        self.halt_tree("interrupted".into()).await?;
                        return Ok(interrupted(self));
                    }
                }
            }
            if let Some(p) = period {
                tokio::select! {
                    _ = tokio::time::sleep_until(before + p) => {}
                    _ = &mut shutdown => {
                        self.halt_tree("interrupted".into()).await?;
                        return Ok(interrupted(self));
                    }
                }
            }
        }
    }

    /// Halts everything that runs and waits for every cleanup (bounded by halt deadlines).
    pub async fn halt_and_drain(&mut self) -> Result<(), EngineError> {
        self.halt_tree("halted from outside the tree".into()).await
    }

    async fn halt_tree(&mut self, cause: String) -> Result<(), EngineError> {
        self.core.halt_parent = self.root;
        self.core.halt_because(self.root, || cause);
        self.drain().await
    }

    /// Polls halting actions and detached cleanups until none is left (each is bounded by
    /// its halt deadline, so this ends). An overrun abandons that cleanup and the others still
    /// finish; the first overrun is the result.
    async fn drain(&mut self) -> Result<(), EngineError> {
        let mut first: Option<EngineError> = None;
        loop {
            self.core.epoch += 1;
            if let Err(e) = self.core.tick_detached() {
                first.get_or_insert(*e);
            }
            if let Err(e) = self.core.poll_halting() {
                first.get_or_insert(*e);
            }
            self.end_cycle();
            if self.core.halting.is_empty() && self.core.detached.is_empty() {
                return first.map_or(Ok(()), Err);
            }
            self.core.engine_wake.notify.notified().await;
        }
    }

    /// True while any action runs, waits for a resource, or cleans up.
    pub fn anything_active(&self) -> bool {
        self.core.anything_active()
    }

    /// Resources currently held, as (resource, node path).
    pub fn held_resources(&self) -> Vec<(String, String)> {
        self.core.resources.held().iter().map(|(r, n)| (r.to_string(), self.core.nodes[*n].info.path.to_string())).collect()
    }

    fn preorder(&self) -> Vec<usize> {
        let mut out = Vec::with_capacity(self.core.nodes.len());
        let mut stack = vec![self.root];
        while let Some(i) = stack.pop() {
            out.push(i);
            for &c in self.core.nodes[i].children.iter().rev() {
                stack.push(c);
            }
        }
        out
    }

    /// Per-node statistics in tree order.
    pub fn stats(&self) -> Vec<StatsRow> {
        self.preorder()
            .into_iter()
            .map(|i| {
                let n = &self.core.nodes[i];
                StatsRow {
                    path: n.info.path.to_string(),
                    depth: n.info.depth,
                    ticks: n.stats.ticks,
                    successes: n.stats.successes,
                    failures: n.stats.failures,
                    running_s: n.stats.running_time.as_secs_f64(),
                }
            })
            .collect()
    }

    /// The tree with current statuses, in tree order (for live views and graphs).
    pub fn view(&self) -> Vec<NodeView> {
        self.preorder()
            .into_iter()
            .map(|i| {
                let n = &self.core.nodes[i];
                let label = match &n.info.name {
                    Some(name) => format!("{} ({})", name, n.info.type_name),
                    None => n.info.type_name.to_string(),
                };
                NodeView { depth: n.info.depth, label, type_name: n.info.type_name.to_string(), status: n.status }
            })
            .collect()
    }

    /// Static facts of every node in tree order, with child indices into the same list.
    pub fn structure(&self) -> Vec<(NodeInfo, Vec<usize>)> {
        let order = self.preorder();
        let pos: std::collections::HashMap<usize, usize> = order.iter().enumerate().map(|(k, &i)| (i, k)).collect();
        order
            .iter()
            .map(|&i| {
                let n = &self.core.nodes[i];
                (n.info.clone(), n.children.iter().map(|c| pos[c]).collect())
            })
            .collect()
    }
}

/// Paces a run against wall time (see [`RunOptions::time_scale`]). A cycle that took longer
/// than its share (a long computation) is not made up for afterwards.
struct Pace {
    scale: f64,
    wall0: tokio::time::Instant,
    clock0: Duration,
}

impl Pace {
    fn new(scale: f64, clock_now: Duration) -> Self {
        Pace { scale, wall0: tokio::time::Instant::now(), clock0: clock_now }
    }

    /// When the wall clock should be at for the tree's clock to be at `now`; `None` if it is
    /// there already.
    fn target(&mut self, now: Duration) -> Option<tokio::time::Instant> {
        let t = self.wall0 + now.saturating_sub(self.clock0).div_f64(self.scale);
        let wall = tokio::time::Instant::now();
        if t > wall {
            return Some(t);
        }
        if wall - t > Duration::from_millis(100) {
            self.wall0 = wall;
            self.clock0 = now;
        }
        None
    }
}
