//! [`TreeCore`], the inside of a built tree: the node arena, ticking, halting, resources,
//! statistics and observers.
//!
//! Nodes live in one `Vec` and refer to their children by index. `tick` dispatches on the
//! node's [`Kind`] to its node file (`controls/`, `decorators/`, `leaves/`; registered
//! conditions and actions are ticked here); `halt` stops a running subtree. Actions and timers are futures polled in place with the engine's
//! waker, so a tick never blocks and the run loop ([`crate::tree`]) sleeps until something
//! progresses.

use std::borrow::Cow;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::task::{Context, Poll, Wake, Waker};
use std::time::Duration;

use tokio::sync::Notify;

use crate::action::{Action, ActionFuture, HaltFuture};
use crate::blackboard::Blackboard;
use crate::clock::{Clock, ClockSleep};
use crate::error::{ActionError, EngineError, NodeError};
use crate::observe::{BackendEvent, EventSource, NodeStats, Observer, Transition, Write};
use crate::ports::Ports;
use crate::resources::ResourceTable;
use crate::status::Status;
use crate::controls::try_catch;
use crate::kind::{self, Kind};

pub(crate) type TickResult = Result<Status, Box<EngineError>>;

/// Wakes the run loop: set by any action future, timer or released resource.
pub(crate) struct EngineWake {
    pub(crate) notify: Notify,
}

impl Wake for EngineWake {
    fn wake(self: Arc<Self>) {
        self.notify.notify_one();
    }
    fn wake_by_ref(self: &Arc<Self>) {
        self.notify.notify_one();
    }
}

/// Per-action waker: marks the action as worth polling, then wakes the loop.
pub(crate) struct ActionWake {
    pub(crate) ready: AtomicBool,
    engine: Arc<EngineWake>,
}

impl Wake for ActionWake {
    fn wake(self: Arc<Self>) {
        self.wake_by_ref();
    }
    fn wake_by_ref(self: &Arc<Self>) {
        self.ready.store(true, Ordering::Release);
        self.engine.notify.notify_one();
    }
}

/// Where a resource name comes from.
#[derive(Clone, Debug)]
pub enum ResourceRef {
    Fixed(Arc<str>),
    /// The string value of an input port (e.g. `arm: psm1`).
    Port(String),
}

pub(crate) enum ActionPhase {
    Idle,
    /// Waiting for a resource held by another node.
    Pending,
    Running(ActionFuture),
}

pub(crate) struct ActionSlot {
    pub(crate) action: Box<dyn Action>,
    pub(crate) resources: Vec<ResourceRef>,
    pub(crate) phase: ActionPhase,
    pub(crate) wake: Arc<ActionWake>,
    pub(crate) waker: Waker,
    pub(crate) halt_timeout: Duration,
}

/// A timer on the tree's clock, polled in place.
pub(crate) type Timer = Option<ClockSleep>;

/// Why a node failed: the human message and, where there is one, a stable code.
#[derive(Clone, Debug)]
pub(crate) struct Reason {
    pub(crate) message: String,
    pub(crate) code: Option<Cow<'static, str>>,
}

/// A message without a leading `path: ` (port errors name their node; the trace line and the
/// run error name it already).
fn unprefixed(path: &str, message: String) -> String {
    match message.strip_prefix(path).and_then(|m| m.strip_prefix(": ")) {
        Some(rest) => rest.to_string(),
        None => message,
    }
}

impl Reason {
    fn of(path: &str, e: ActionError) -> Reason {
        Reason { message: unprefixed(path, e.message), code: e.code }
    }
}

/// Static facts about a node instance.
#[derive(Clone, Debug)]
pub struct NodeInfo {
    /// Unique path, e.g. `pickup/root/retry/grasp`.
    pub path: Arc<str>,
    /// Node type (`sequence`, `grasp_thread`).
    pub type_name: Arc<str>,
    /// The `name` given in the tree file.
    pub name: Option<String>,
    /// `file:line:col` of the node in its tree file.
    pub location: String,
    pub depth: usize,
}

pub(crate) struct Node {
    pub(crate) kind: Kind,
    pub(crate) children: Box<[usize]>,
    pub(crate) status: Status,
    pub(crate) ports: Ports,
    pub(crate) info: NodeInfo,
    pub(crate) stats: NodeStats,
    /// Executions started (1 = first), reported as `attempt` in traces.
    pub(crate) executions: u32,
    /// Why the node is about to fail (or failed): reported with the failure transition.
    pub(crate) reason: Option<Box<Reason>>,
}

/// Everything a tick needs.
pub(crate) struct TreeCore {
    pub(crate) nodes: Vec<Node>,
    pub(crate) bb: Blackboard,
    pub(crate) resources: ResourceTable,
    pub(crate) halting: Vec<Halting>,
    /// try_catch nodes running their catch child after being halted.
    pub(crate) detached: Vec<usize>,
    pub(crate) engine_wake: Arc<EngineWake>,
    pub(crate) waker: Waker,
    pub(crate) observers: Vec<Box<dyn Observer>>,
    /// Backend events (simulator events, mock commands) polled every cycle for observers.
    pub(crate) sources: Vec<Box<dyn EventSource>>,
    /// The tree's clock, and its time when the tree was built (traces count from there).
    pub(crate) clock: Arc<dyn Clock>,
    pub(crate) start: Duration,
    /// Wall time when the tree was built, for the second stamp of traces on a non-wall clock.
    pub(crate) wall_start: std::time::Instant,
    /// Why the nodes being halted now are halted (set by the node that halts them).
    pub(crate) halt_cause: Option<String>,
    /// The node whose children are being halted, for "halted by" when no cause is given.
    pub(crate) halt_parent: usize,
    pub(crate) epoch: u64,
    /// Set by nodes that want another tick right away (repeat, keep_running_until_failure).
    pub(crate) retick: bool,
    /// Actions waiting for a resource or their own cleanup: a release wakes the loop only
    /// when someone waits (otherwise a reactive restart-and-halt would spin).
    pub(crate) pending: usize,
    /// Failures that carried a reason so far, and the latest of them: `failure_reason` reads
    /// why its child failed from here.
    pub(crate) failures: u64,
    pub(crate) last_failure: Option<Reason>,
}

/// An action whose cleanup is being awaited.
pub(crate) struct Halting {
    pub(crate) node: usize,
    pub(crate) fut: HaltFuture,
    pub(crate) deadline: ClockSleep,
    pub(crate) timeout: Duration,
}

impl TreeCore {
    pub(crate) fn new(bb: Blackboard, clock: Arc<dyn Clock>) -> Self {
        let engine_wake = Arc::new(EngineWake { notify: Notify::new() });
        let waker = Waker::from(engine_wake.clone());
        TreeCore {
            nodes: Vec::new(),
            bb,
            resources: ResourceTable::default(),
            halting: Vec::new(),
            detached: Vec::new(),
            engine_wake,
            waker,
            observers: Vec::new(),
            sources: Vec::new(),
            start: clock.now(),
            clock,
            wall_start: std::time::Instant::now(),
            halt_cause: None,
            halt_parent: 0,
            epoch: 0,
            retick: false,
            pending: 0,
            failures: 0,
            last_failure: None,
        }
    }

    pub(crate) fn new_action_slot(&self, action: Box<dyn Action>, resources: Vec<ResourceRef>, halt_timeout: Duration) -> ActionSlot {
        let wake = Arc::new(ActionWake { ready: AtomicBool::new(false), engine: self.engine_wake.clone() });
        ActionSlot {
            action,
            resources,
            phase: ActionPhase::Idle,
            waker: Waker::from(wake.clone()),
            wake,
            halt_timeout,
        }
    }

    /// Ticks a node and records its status transition.
    #[inline]
    pub(crate) fn tick(&mut self, id: usize) -> TickResult {
        let st = kind::tick(self, id)?;
        let quiet = self.observers.is_empty();
        let n = &mut self.nodes[id];
        if st == Status::Failure
            && let Some(r) = &n.reason
        {
            // The latest failure with a reason, for `failure_reason` above it.
            self.failures += 1;
            self.last_failure = Some((**r).clone());
            if quiet {
                // Nobody reports it: the node's copy is done with.
                n.reason = None;
            }
        }
        n.stats.ticks += 1;
        match st {
            Status::Success => n.stats.successes += 1,
            Status::Failure => n.stats.failures += 1,
            _ => {}
        }
        if st != n.status {
            if quiet && st != Status::Running && n.status != Status::Running {
                // Nothing to time or report: the common case of a finishing condition.
                n.status = st;
            } else {
                self.set_status(id, st);
            }
        }
        Ok(st)
    }

    /// Ticks a registered condition.
    pub(crate) fn tick_condition(&mut self, id: usize) -> TickResult {
        let n = &mut self.nodes[id];
        let Kind::Condition(c) = &mut n.kind else { unreachable!() };
        match c.check(&n.ports) {
            Ok(true) => Ok(Status::Success),
            Ok(false) => Ok(Status::Failure),
            Err(e) if e.fatal => Err(Box::new(EngineError::ActionFatal { node: n.info.path.to_string(), message: unprefixed(&n.info.path, e.message) })),
            Err(e) => {
                n.reason = Some(Box::new(Reason::of(&n.info.path, e)));
                Ok(Status::Failure)
            }
        }
    }

    /// A port error of a built-in node: a missing input fails the node with reason code
    /// `missing_input` (as in actions, see [`ActionError`]'s `From<NodeError>`); any other
    /// stops the run.
    pub(crate) fn input_error(&mut self, id: usize, e: NodeError) -> TickResult {
        let e = ActionError::from(e);
        let path = self.nodes[id].info.path.clone();
        if e.fatal {
            return Err(Box::new(EngineError::ActionFatal { node: path.to_string(), message: unprefixed(&path, e.message) }));
        }
        self.nodes[id].reason = Some(Box::new(Reason::of(&path, e)));
        Ok(Status::Failure)
    }

    /// Gives the node a failure reason for its coming failure transition.
    pub(crate) fn fail_with(&mut self, id: usize, code: &'static str, message: String) {
        self.nodes[id].reason = Some(Box::new(Reason { message, code: Some(Cow::Borrowed(code)) }));
    }

    /// Resolves the resource names of an action (port-valued ones are read now).
    fn action_resources(&self, id: usize) -> Result<Vec<Arc<str>>, NodeError> {
        let n = &self.nodes[id];
        let Kind::Action(slot) = &n.kind else { unreachable!() };
        let mut out = Vec::with_capacity(slot.resources.len());
        for r in &slot.resources {
            match r {
                ResourceRef::Fixed(s) => out.push(s.clone()),
                ResourceRef::Port(p) => {
                    let v: String = n.ports.get(p)?;
                    // Resource names are case-insensitive; an empty name means "no resource".
                    if !v.is_empty() {
                        out.push(v.to_ascii_lowercase().into());
                    }
                }
            }
        }
        Ok(out)
    }

    /// Ticks a registered action: start it (once its resources are free), then poll it.
    pub(crate) fn tick_action(&mut self, id: usize) -> TickResult {
        // Start (or retry a start blocked on a resource).
        let starting = {
            let Kind::Action(slot) = &self.nodes[id].kind else { unreachable!() };
            matches!(slot.phase, ActionPhase::Idle | ActionPhase::Pending)
        };
        // An action that finishes on its first poll after its backend's clock moved (a short
        // wait on a simulated clock steps the simulation inside the poll) was running meanwhile:
        // with observers, its start is reported at the time it started.
        let started_at = if starting && !self.observers.is_empty() { Some(self.clock.now()) } else { None };
        if starting {
            if self.halting.iter().any(|h| h.node == id) {
                // Its own cleanup from an earlier halt is still running.
                self.set_pending(id, None);
                return Ok(Status::Running);
            }
            let names = if let Kind::Action(slot) = &self.nodes[id].kind {
                if slot.resources.is_empty() {
                    Vec::new()
                } else {
                    match self.action_resources(id) {
                        Ok(n) => n,
                        Err(e) => {
                            // A resource named by a key nobody wrote: the action fails unstarted.
                            if matches!(&self.nodes[id].kind, Kind::Action(s) if matches!(s.phase, ActionPhase::Pending)) {
                                if let Kind::Action(s) = &mut self.nodes[id].kind {
                                    s.phase = ActionPhase::Idle;
                                }
                                self.pending -= 1;
                            }
                            return self.input_error(id, e);
                        }
                    }
                }
            } else {
                unreachable!()
            };
            if !names.is_empty()
                && let Err((res, holder)) = self.resources.try_acquire(id, &names) {
                    self.set_pending(id, Some((res, holder)));
                    return Ok(Status::Running);
                }
            let n = &mut self.nodes[id];
            let Kind::Action(slot) = &mut n.kind else { unreachable!() };
            if matches!(slot.phase, ActionPhase::Pending) {
                self.pending -= 1;
            }
            let fut = slot.action.start(n.ports.clone());
            slot.phase = ActionPhase::Running(fut);
            slot.wake.ready.store(true, Ordering::Relaxed);
        }
        let n = &mut self.nodes[id];
        let Kind::Action(slot) = &mut n.kind else { unreachable!() };
        // Poll only when woken since the last poll.
        if !slot.wake.ready.load(Ordering::Acquire) {
            return Ok(Status::Running);
        }
        slot.wake.ready.store(false, Ordering::Relaxed);
        let ActionPhase::Running(fut) = &mut slot.phase else { unreachable!() };
        let mut cx = Context::from_waker(&slot.waker);
        let out = match fut.as_mut().poll(&mut cx) {
            Poll::Pending => return Ok(Status::Running),
            Poll::Ready(r) => r,
        };
        slot.phase = ActionPhase::Idle;
        let path = n.info.path.clone();
        self.release(id);
        if let Some(t0) = started_at
            && self.nodes[id].status != Status::Running
            && self.clock.now() > t0
        {
            self.set_status_at(id, Status::Running, Some(t0));
        }
        match out {
            Ok(s @ (Status::Success | Status::Failure)) => Ok(s),
            Ok(status) => Err(Box::new(EngineError::BadActionStatus { node: path.to_string(), status })),
            Err(ActionError { fatal: true, message, .. }) => Err(Box::new(EngineError::ActionFatal { node: path.to_string(), message: unprefixed(&path, message) })),
            Err(e) => {
                self.nodes[id].reason = Some(Box::new(Reason::of(&path, e)));
                Ok(Status::Failure)
            }
        }
    }

    fn set_pending(&mut self, id: usize, conflict: Option<(Arc<str>, usize)>) {
        let first = {
            let Kind::Action(slot) = &mut self.nodes[id].kind else { unreachable!() };
            let first = !matches!(slot.phase, ActionPhase::Pending);
            slot.phase = ActionPhase::Pending;
            first
        };
        if first {
            self.pending += 1;
        }
        if first && !self.observers.is_empty() {
            let msg = match conflict {
                Some((res, holder)) => format!("waiting for `{res}` held by {}", self.nodes[holder].info.path),
                None => "waiting for its own cleanup to finish".to_string(),
            };
            self.emit_note(id, &msg);
        }
    }

    pub(crate) fn wake_engine(&self) {
        self.engine_wake.notify.notify_one();
    }

    /// Releases a node's resources; wakes the loop if an action waits for one.
    fn release(&mut self, id: usize) {
        self.resources.release(id);
        if self.pending > 0 {
            self.wake_engine();
        }
    }

    /// Records a status change: statistics, then observers.
    pub(crate) fn set_status(&mut self, id: usize, to: Status) {
        self.set_status_at(id, to, None);
    }

    /// Records a status change that happened at `at` (now if `None`).
    pub(crate) fn set_status_at(&mut self, id: usize, to: Status, at: Option<Duration>) {
        let now = if self.observers.is_empty() && to != Status::Running && self.nodes[id].status != Status::Running {
            None
        } else {
            Some(at.unwrap_or_else(|| self.clock.now()))
        };
        let n = &mut self.nodes[id];
        let from = n.status;
        n.status = to;
        if to == Status::Running {
            n.stats.running_since = now;
        } else if from == Status::Running
            && let (Some(since), Some(now)) = (n.stats.running_since.take(), now) {
                n.stats.running_time += now.saturating_sub(since);
            }
        // Resets of finished nodes back to idle carry no information; halts (running → idle) do.
        if self.observers.is_empty() || (to == Status::Idle && from != Status::Running) {
            return;
        }
        // Writes made during this tick come first: the value a node wrote, then its status.
        self.flush_writes();
        let n = &mut self.nodes[id];
        let reason = if to == Status::Failure { n.reason.take() } else { None };
        let cause = if to == Status::Idle {
            Some(match &self.halt_cause {
                Some(c) => c.clone(),
                None if self.halt_parent != id && self.halt_parent < self.nodes.len() => format!("halted by `{}`", self.nodes[self.halt_parent].info.path),
                None => "halted".to_string(),
            })
        } else {
            None
        };
        let n = &self.nodes[id];
        let (time_s, wall_s) = self.stamps(now);
        let t = Transition {
            time_s,
            wall_s,
            node: &n.info,
            from,
            to,
            attempt: n.executions,
            note: reason.as_ref().map(|r| r.message.as_str()).or(cause.as_deref()),
            code: reason.as_ref().and_then(|r| r.code.as_deref()),
        };
        for o in &mut self.observers {
            o.on_transition(&t);
        }
    }

    /// Seconds on the tree's clock since the build, and on the wall clock when the tree's
    /// clock is not the wall.
    pub(crate) fn stamps(&self, now: Option<Duration>) -> (f64, Option<f64>) {
        let now = now.unwrap_or_else(|| self.clock.now());
        let wall = (self.clock.kind() != crate::clock::ClockKind::Wall).then(|| self.wall_start.elapsed().as_secs_f64());
        (now.saturating_sub(self.start).as_secs_f64(), wall)
    }

    /// A message about a node without a status change (a wait, a recoverable error).
    pub(crate) fn emit_note(&mut self, id: usize, note: &str) {
        if self.observers.is_empty() {
            return;
        }
        self.flush_writes();
        let (time_s, wall_s) = self.stamps(None);
        let n = &self.nodes[id];
        let t = Transition { time_s, wall_s, node: &n.info, from: n.status, to: n.status, attempt: n.executions, note: Some(note), code: None };
        for o in &mut self.observers {
            o.on_transition(&t);
        }
    }

    /// Reports the blackboard writes since the last call to the observers.
    pub(crate) fn flush_writes(&mut self) {
        let writes = self.bb.take_writes();
        if writes.is_empty() {
            return;
        }
        let (time_s, wall_s) = self.stamps(None);
        for w in &writes {
            let key = self.bb.key_name(w.slot);
            let ev = Write { time_s, wall_s, node: w.node.as_deref(), key: &key, value: &w.value };
            for o in &mut self.observers {
                o.on_write(&ev);
            }
        }
    }

    /// Polls the backend event sources and reports what they had to the observers.
    pub(crate) fn poll_sources(&mut self) {
        if self.sources.is_empty() || self.observers.is_empty() {
            return;
        }
        let mut events: Vec<BackendEvent> = Vec::new();
        for s in &mut self.sources {
            events.extend(s.poll());
        }
        if events.is_empty() {
            return;
        }
        self.flush_writes();
        let (_, wall_s) = self.stamps(None);
        for mut e in events {
            e.time_s = (e.at.saturating_sub(self.start)).as_secs_f64();
            e.wall_s = wall_s;
            for o in &mut self.observers {
                o.on_event(&e);
            }
        }
    }

    /// Halts a node, naming why (the cause is written with every halt it causes, unless an
    /// enclosing halt already gave one).
    pub(crate) fn halt_because(&mut self, id: usize, cause: impl FnOnce() -> String) {
        if self.nodes[id].status != Status::Running {
            self.halt(id);
            return;
        }
        let outer = self.halt_cause.is_some();
        if !outer {
            self.halt_cause = Some(cause());
        }
        self.halt(id);
        if !outer {
            self.halt_cause = None;
        }
    }

    /// Halts the children of `id` from `from` on, naming why.
    pub(crate) fn halt_children_because(&mut self, id: usize, from: usize, cause: impl Fn() -> String) {
        self.halt_parent = id;
        for i in from..self.nodes[id].children.len() {
            let c = self.nodes[id].children[i];
            self.halt_because(c, &cause);
        }
    }

    /// Stops a node and everything running under it; finished nodes are reset to idle.
    #[inline]
    pub(crate) fn halt(&mut self, id: usize) {
        let n = &mut self.nodes[id];
        if n.status == Status::Idle {
            return;
        }
        // Conditions have nothing to stop: back to idle without the bookkeeping of a transition
        // (finished → idle is never reported), so their next tick is a new execution.
        if matches!(n.kind, Kind::Condition(..) | Kind::Constant(_)) {
            n.status = Status::Idle;
            return;
        }
        let was_running = self.nodes[id].status == Status::Running;
        if was_running {
            let parent = self.halt_parent;
            self.halt_parent = id;
            kind::halt(self, id);
            self.halt_parent = parent;
        } else {
            kind::reset(self, id);
        }
        self.set_status(id, Status::Idle);
    }

    /// Halts children from `from` on.
    pub(crate) fn halt_children(&mut self, id: usize, from: usize) {
        self.halt_parent = id;
        for i in from..self.nodes[id].children.len() {
            let c = self.nodes[id].children[i];
            self.halt(c);
        }
    }

    /// Halts one child by index.
    pub(crate) fn halt_child(&mut self, id: usize, index: usize) {
        self.halt_parent = id;
        let c = self.nodes[id].children[index];
        self.halt(c);
    }

    /// Halts a registered action: drops its future and starts its cleanup.
    pub(crate) fn halt_action(&mut self, id: usize) {
        let n = &mut self.nodes[id];
        let Kind::Action(slot) = &mut n.kind else { unreachable!() };
        let phase = std::mem::replace(&mut slot.phase, ActionPhase::Idle);
        match phase {
            ActionPhase::Idle => {}
            ActionPhase::Pending => self.pending -= 1,
            ActionPhase::Running(fut) => {
                drop(fut); // cancels the work
                match slot.action.halt() {
                    Some(cleanup) => {
                        let timeout = slot.halt_timeout;
                        let mut h = Halting { node: id, fut: cleanup, deadline: self.clock.sleep(timeout), timeout };
                        // Poll once now: a cleanup that is already done frees the resources at once.
                        let mut cx = Context::from_waker(&self.waker);
                        if h.fut.as_mut().poll(&mut cx).is_ready() {
                            self.release(id);
                        } else {
                            self.halting.push(h);
                        }
                    }
                    None => self.release(id),
                }
            }
        }
    }

    /// Polls cleanups of halted actions; an overrun is an error naming the node.
    pub(crate) fn poll_halting(&mut self) -> Result<(), Box<EngineError>> {
        if self.halting.is_empty() {
            return Ok(());
        }
        let mut cx = Context::from_waker(&self.waker);
        let mut i = 0;
        while i < self.halting.len() {
            let h = &mut self.halting[i];
            if h.fut.as_mut().poll(&mut cx).is_ready() {
                let node = h.node;
                self.halting.swap_remove(i);
                self.resources.release(node);
                // Its own restart or another action may wait for this cleanup.
                if self.pending > 0 {
                    self.wake_engine();
                }
                continue;
            }
            if h.deadline.as_mut().poll(&mut cx).is_ready() {
                // Overran: the cleanup is abandoned (its future dropped, its resources freed)
                // and the overrun reported.
                let (node, timeout) = (h.node, h.timeout);
                self.halting.swap_remove(i);
                self.resources.release(node);
                return Err(Box::new(EngineError::HaltOverrun { node: self.nodes[node].info.path.to_string(), timeout }));
            }
            i += 1;
        }
        Ok(())
    }

    /// Ticks try_catch nodes cleaning up after a halt.
    pub(crate) fn tick_detached(&mut self) -> Result<(), Box<EngineError>> {
        let mut i = 0;
        while i < self.detached.len() {
            let id = self.detached[i];
            if try_catch::tick_cleanup(self, id)? {
                self.detached.retain(|&d| d != id);
            } else {
                i += 1;
            }
        }
        Ok(())
    }

    /// A timer on the tree's clock firing `d` from now.
    pub(crate) fn timer(&self, d: Duration) -> ClockSleep {
        self.clock.sleep(d)
    }

    /// Polls a timer with the engine waker; true when it fired.
    pub(crate) fn poll_timer(&self, timer: &mut ClockSleep) -> bool {
        let mut cx = Context::from_waker(&self.waker);
        timer.as_mut().poll(&mut cx).is_ready()
    }

    /// Mutable access to a node's kind for control implementations.
    #[inline]
    pub(crate) fn kind(&mut self, id: usize) -> &mut Kind {
        &mut self.nodes[id].kind
    }

    #[inline]
    pub(crate) fn child(&self, id: usize, index: usize) -> usize {
        self.nodes[id].children[index]
    }

    #[inline]
    pub(crate) fn child_count(&self, id: usize) -> usize {
        self.nodes[id].children.len()
    }

    /// Any action running, pending, halting, or cleanup detached?
    pub(crate) fn anything_active(&self) -> bool {
        !self.halting.is_empty()
            || !self.detached.is_empty()
            || self.nodes.iter().any(|n| matches!(&n.kind, Kind::Action(s) if !matches!(s.phase, ActionPhase::Idle)))
    }
}
