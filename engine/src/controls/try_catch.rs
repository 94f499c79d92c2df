//! `try_catch`: children run as a sequence (the try block); the last child is the catch.
//!
//! If a try child fails, the catch child runs to completion and the node fails. If the node
//! is halted while the try block runs (and `catch_on_halt`, the default, is true), the try
//! block is halted and the catch child still runs — detached from the parent, ticked by the
//! engine until done, bounded by `halt_timeout` — for cleanup such as "open the jaw, retract".
//! A tick that arrives while that cleanup is still running waits for it (reports `Running`)
//! before starting the try block again. Like BehaviorTree.CPP 4's `TryCatch`, the catch
//! child's own status is not the node's: the node fails after catching.

use std::time::Duration;

use crate::error::EngineError;
use crate::status::Status;
use crate::tree_core::{Kind, TickResult, Timer, TreeCore};

#[derive(Default)]
pub(crate) struct TryCatchState {
    current: usize,
    catching: bool,
    /// Catch running after a halt.
    cleanup: bool,
    deadline: Timer,
    epoch: u64,
}

impl TryCatchState {
    pub(crate) fn reset(&mut self) {
        self.current = 0;
        self.catching = false;
    }
}

fn st(tree: &mut TreeCore, id: usize) -> &mut TryCatchState {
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
        let s = st(tree, id);
        s.cleanup = true;
        s.deadline = Some(Box::pin(tokio::time::sleep(timeout)));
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
