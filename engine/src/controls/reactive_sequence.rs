//! `reactive_sequence` (BehaviorTree.CPP v4 `ReactiveSequence`).
//!
//! Every tick starts again from the first child, so conditions before a running action are
//! re-checked each tick. When a child is running, every other child is halted; when a child
//! fails, all are halted. Difference from BehaviorTree.CPP: an action that would start while a
//! previously running sibling holds one of its resources waits for that sibling's halt to
//! finish (issue #1031 cannot happen), see [`crate::resources`].

use crate::status::Status;
use crate::tree::{TickResult, TreeCore};

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    let n = tree.child_count(id);
    for i in 0..n {
        let c = tree.child(id, i);
        match tree.tick(c)? {
            Status::Success => {}
            Status::Running => {
                for j in 0..n {
                    if j != i {
                        tree.halt_child(id, j);
                    }
                }
                return Ok(Status::Running);
            }
            _ => {
                tree.halt_children(id, 0);
                return Ok(Status::Failure);
            }
        }
    }
    tree.halt_children(id, 0);
    Ok(Status::Success)
}
