//! `fallback` (BehaviorTree.CPP v4 `Fallback`): try children in order until one succeeds.
//!
//! A running child is resumed on the next tick; the node fails when every child failed.

use crate::status::Status;
use crate::tree_core::{Kind, TickResult, TreeCore};

fn current(tree: &mut TreeCore, id: usize) -> &mut usize {
    match tree.kind(id) {
        Kind::Fallback { current } => current,
        _ => unreachable!(),
    }
}

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    let n = tree.child_count(id);
    let mut i = *current(tree, id);
    while i < n {
        let c = tree.child(id, i);
        match tree.tick(c)? {
            Status::Failure => i += 1,
            Status::Running => {
                *current(tree, id) = i;
                return Ok(Status::Running);
            }
            _ => {
                tree.halt_children(id, 0);
                *current(tree, id) = 0;
                return Ok(Status::Success);
            }
        }
    }
    tree.halt_children(id, 0);
    *current(tree, id) = 0;
    Ok(Status::Failure)
}
