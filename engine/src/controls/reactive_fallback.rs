//! `reactive_fallback` (BehaviorTree.CPP v4 `ReactiveFallback`).
//!
//! Every tick starts from the first child: a higher-priority child that starts succeeding
//! preempts a running lower one (which is halted). When a child is running, all others are
//! halted; a success halts all and succeeds.

use crate::status::Status;
use crate::tree::{TickResult, TreeCore};

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    let n = tree.child_count(id);
    for i in 0..n {
        let c = tree.child(id, i);
        match tree.tick(c)? {
            Status::Failure => {}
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
                return Ok(Status::Success);
            }
        }
    }
    tree.halt_children(id, 0);
    Ok(Status::Failure)
}
