//! `try_catch`: runs its children but the last as a sequence, and when one fails (or the node
//! is halted meanwhile) runs the last child, the catch, to clean up.
//!
//! If a try child fails, the catch child runs to completion and the node fails. If the node
//! is halted while the try block runs (and `catch_on_halt`, the default, is true), the try
//! block is halted and the catch child still runs — detached from the parent, ticked by the
//! engine until done, bounded by `halt_timeout` — for cleanup such as "open the jaw, retract".
//! A tick that arrives while that cleanup is still running waits for it (reports `Running`)
//! before starting the try block again. Like BehaviorTree.CPP 4's `TryCatch`, the catch
//! child's own status is not the node's: the node fails after catching.
//!
//! Difference from BehaviorTree.CPP 4 `TryCatch`: `catch_on_halt` defaults to true here (false
//! there), because a halted task on a robot must still leave it safe (instruments released,
//! arms retracted) unless the tree says otherwise.

use std::time::Duration;

use crate::error::EngineError;
use crate::graph;
use crate::kind::Kind;
use crate::ports::{Direction, PortSpec};
use crate::registry::{Category, NodeSpec};
use crate::status::Status;
use crate::tree_core::{TickResult, Timer, TreeCore};
use crate::value::PortType;

pub(crate) fn spec() -> NodeSpec {
    NodeSpec::builtin(
        "try_catch",
        Category::Control { min: 2, max: None },
        "Run the children but the last as a sequence; if one fails (or the node is halted while running them) run the last child (catch) for cleanup, then fail.",
        |_| Kind::TryCatch(State::default()),
    )
    .port(PortSpec::typed("catch_on_halt", Direction::In, PortType::Bool).default("true").doc("also run the catch child when halted"))
    .port(PortSpec::typed("halt_timeout", Direction::In, PortType::Duration).default("5s").doc("deadline for the catch child after a halt"))
    .graph(graph::CONTROL)
}

/// The try child to tick next, whether the catch runs, and the detached cleanup after a halt.
#[derive(Default)]
pub(crate) struct State {
    current: usize,
    catching: bool,
    /// Catch running after a halt.
    cleanup: bool,
    deadline: Timer,
    epoch: u64,
}

impl State {
    pub(crate) fn reset(&mut self) {
        self.current = 0;
        self.catching = false;
    }
}

fn st(tree: &mut TreeCore, id: usize) -> &mut State {
    match tree.kind(id) {
        Kind::TryCatch(s) => s,
        _ => unreachable!(),
    }
}

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    if st(tree, id).cleanup && !tick_cleanup(tree, id)? {
        return Ok(Status::Running);
    }
    tree.detached.retain(|&d| d != id);
    let n = tree.child_count(id);
    let catch = n - 1;
    if !st(tree, id).catching {
        let mut i = st(tree, id).current;
        while i < catch {
            let c = tree.child(id, i);
            match tree.tick(c)? {
                Status::Success => i += 1,
                Status::Running => {
                    st(tree, id).current = i;
                    return Ok(Status::Running);
                }
                _ => {
                    tree.halt_children(id, 0);
                    let s = st(tree, id);
                    s.current = 0;
                    s.catching = true;
                    break;
                }
            }
        }
        if !st(tree, id).catching {
            tree.halt_children(id, 0);
            st(tree, id).reset();
            return Ok(Status::Success);
        }
    }
    let c = tree.child(id, catch);
    match tree.tick(c)? {
        Status::Running => Ok(Status::Running),
        _ => {
            tree.halt_children(id, 0);
            st(tree, id).reset();
            Ok(Status::Failure)
        }
    }
}

/// Halt: stop the try block; run the catch child detached if configured.
pub(crate) fn halt(tree: &mut TreeCore, id: usize) {
    let catch_on_halt = tree.nodes[id].ports.get::<bool>("catch_on_halt").unwrap_or(true);
    let catching = st(tree, id).catching;
    tree.halt_children(id, 0);
    if catching {
        // The catch child was running already; it was halted with the rest.
        st(tree, id).reset();
        return;
    }
    st(tree, id).reset();
    if catch_on_halt {
        let timeout = tree.nodes[id].ports.get::<Duration>("halt_timeout").unwrap_or(Duration::from_secs(5));
        let deadline = tree.timer(timeout);
        let s = st(tree, id);
        s.cleanup = true;
        s.deadline = Some(deadline);
        if !tree.detached.contains(&id) {
            tree.detached.push(id);
        }
        tree.emit_note(id, "halted: running the catch child for cleanup");
        tree.wake_engine();
    }
}

/// One tick of the detached catch child; true when the cleanup is done.
pub(crate) fn tick_cleanup(tree: &mut TreeCore, id: usize) -> Result<bool, Box<EngineError>> {
    let epoch = tree.epoch;
    if !st(tree, id).cleanup {
        return Ok(true);
    }
    if st(tree, id).epoch == epoch {
        return Ok(false); // already ticked in this cycle
    }
    st(tree, id).epoch = epoch;
    let catch = tree.child_count(id) - 1;
    let c = tree.child(id, catch);
    let status = tree.tick(c)?;
    if status == Status::Running {
        let mut timer = st(tree, id).deadline.take();
        let fired = timer.as_mut().map(|t| tree.poll_timer(t)).unwrap_or(false);
        st(tree, id).deadline = timer;
        if fired {
            // Overran: the catch is halted (its actions stopped), the cleanup ends, and the
            // overrun is reported.
            tree.halt(c);
            let s = st(tree, id);
            s.cleanup = false;
            s.deadline = None;
            tree.detached.retain(|&d| d != id);
            let timeout = tree.nodes[id].ports.get::<Duration>("halt_timeout").unwrap_or(Duration::from_secs(5));
            return Err(Box::new(EngineError::HaltOverrun { node: tree.nodes[id].info.path.to_string(), timeout }));
        }
        return Ok(false);
    }
    tree.halt(c);
    let s = st(tree, id);
    s.cleanup = false;
    s.deadline = None;
    tree.emit_note(id, "cleanup finished");
    Ok(true)
}
