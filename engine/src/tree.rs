//! The public [`Tree`]: a built tree and how to run it (event-driven ticking until the root
//! finishes, Ctrl-C or any shutdown future halting it cleanly, waiting for every cleanup
//! before returning), with its statistics, live view and structure.
//!
//! The loop ticks, then sleeps until a running action's future, a timer, a finished cleanup
//! or a released resource wakes it: no busy loop. `max_rate_hz` bounds how often it ticks.

use std::future::Future;
use std::pin::pin;
use std::time::Duration;

use crate::blackboard::Blackboard;
use crate::error::EngineError;
use crate::observe::{Observer, StatsRow};
use crate::status::Status;
use crate::tree_core::{NodeInfo, TreeCore};

/// How to run.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// At most this many ticks per second (None: tick whenever something progressed).
    pub max_rate_hz: Option<f64>,
    /// Stop with [`EngineError::TickBudget`] after this many ticks (a guard for trials).
    pub max_ticks: Option<u64>,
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
        Tree { core, root, name, ticks: 0 }
    }

    /// The name of the tree that was instantiated.
    pub fn name(&self) -> &str {
        &self.name
    }

    pub fn blackboard(&self) -> &Blackboard {
        &self.core.bb
    }

    pub fn add_observer(&mut self, o: Box<dyn Observer>) {
        self.core.observers.push(o);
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
        self.core.epoch += 1;
        self.core.retick = false;
        self.ticks += 1;
        let st = self.core.tick(self.root).map_err(|e| *e)?;
        self.core.tick_detached().map_err(|e| *e)?;
        self.core.poll_halting().map_err(|e| *e)?;
        for o in &mut self.core.observers {
            o.on_cycle();
        }
        Ok(st)
    }

    /// Halts whatever runs (cleanups continue in the background of later cycles) and resets the
    /// tree to idle, so the next tick starts it afresh.
    pub fn reset(&mut self) {
        self.core.halt(self.root);
    }

    /// Ticks until the root finishes, then waits for cleanups.
    pub async fn run(&mut self) -> Result<RunOutcome, EngineError> {
        self.run_with(RunOptions::default(), std::future::pending()).await
    }

    /// Like [`Tree::run`], halting the tree when `shutdown` completes (e.g. Ctrl-C).
    pub async fn run_with<F: Future<Output = ()>>(&mut self, opts: RunOptions, shutdown: F) -> Result<RunOutcome, EngineError> {
        let out = self.run_inner(opts, shutdown).await;
        for o in &mut self.core.observers {
            o.on_finish();
        }
        out
    }

    async fn run_inner<F: Future<Output = ()>>(&mut self, opts: RunOptions, shutdown: F) -> Result<RunOutcome, EngineError> {
        let mut shutdown = pin!(shutdown);
        let period = opts.max_rate_hz.filter(|r| *r > 0.0).map(|r| Duration::from_secs_f64(1.0 / r));
        let start_ticks = self.ticks;
        loop {
            let before = tokio::time::Instant::now();
            let st = self.tick_once()?;
            if let Some(max) = opts.max_ticks {
                if self.ticks - start_ticks >= max && !st.is_done() {
                    self.halt_and_drain().await?;
                    return Err(EngineError::TickBudget { ticks: max });
                }
            }
            if st.is_done() {
                self.core.halt(self.root);
                self.drain().await?;
                return Ok(RunOutcome { status: st, interrupted: false, ticks: self.ticks - start_ticks });
            }
            if !self.core.retick {
                tokio::select! {
                    _ = self.core.engine_wake.notify.notified() => {}
                    _ = &mut shutdown => {
                        self.halt_and_drain().await?;
                        return Ok(RunOutcome { status: Status::Failure, interrupted: true, ticks: self.ticks - start_ticks });
                    }
                }
            }
            if let Some(p) = period {
                tokio::time::sleep_until(before + p).await;
            }
        }
    }

    /// Halts everything that runs and waits for every cleanup (bounded by halt deadlines).
    pub async fn halt_and_drain(&mut self) -> Result<(), EngineError> {
        self.core.halt(self.root);
        self.drain().await
    }

    /// Polls halting actions and detached cleanups until none is left (each is bounded by
    /// its halt deadline, so this ends).
    async fn drain(&mut self) -> Result<(), EngineError> {
        loop {
            self.core.epoch += 1;
            self.core.tick_detached().map_err(|e| *e)?;
            self.core.poll_halting().map_err(|e| *e)?;
            for o in &mut self.core.observers {
                o.on_cycle();
            }
            if self.core.halting.is_empty() && self.core.detached.is_empty() {
                return Ok(());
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
