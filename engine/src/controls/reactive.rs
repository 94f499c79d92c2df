//! `reactive_sequence` and `reactive_fallback` (BehaviorTree.CPP v4 `ReactiveSequence`,
//! `ReactiveFallback`): one loop, mirrored.
//!
//! Every tick starts again from the first child, so conditions before a running action are
//! re-checked each tick (and, in a fallback, a higher-priority child that starts succeeding
//! preempts a running lower one). When a child is running, every other child is halted; when
//! the node finishes, all are. A sequence goes on past successes and stops at a failure; a
//! fallback goes on past failures and stops at a success.
//!
//! Difference from BehaviorTree.CPP: an action that would start while a previously running
//! sibling holds one of its resources waits for that sibling's halt to finish (issue #1031
//! cannot happen), see [`crate::resources`].

use crate::status::Status;
use crate::tree_core::{TickResult, TreeCore};

/// `go_on`: the child status that moves to the next child (Success for a sequence, Failure
/// for a fallback); the other finished status ends the node with it.
pub(crate) fn tick(tree: &mut TreeCore, id: usize, go_on: Status) -> TickResult {
    let n = tree.child_count(id);
    for i in 0..n {
        let c = tree.child(id, i);
        match tree.tick(c)? {
            Status::Running => {
                for j in 0..n {
                    if j != i {
                        tree.halt_child(id, j);
                    }
                }
                return Ok(Status::Running);
            }
            s if s == go_on => {}
            s => {
                tree.halt_children(id, 0);
                return Ok(s);
            }
        }
    }
    tree.halt_children(id, 0);
    Ok(go_on)
}
