//! `sequence` and `sequence_with_memory` (BehaviorTree.CPP v4 `Sequence`, `SequenceWithMemory`).
//!
//! Children are ticked in order; a running child is resumed on the next tick without re-ticking
//! the ones before it. On failure `sequence` restarts from the first child next time, while
//! `sequence_with_memory` resumes at the failed child (children before it are not re-run).

use crate::status::Status;
use crate::tree_core::{Kind, TickResult, TreeCore};

fn current(tree: &mut TreeCore, id: usize) -> &mut usize {
    match tree.kind(id) {
        Kind::Sequence { current, .. } => current,
        _ => unreachable!(),
    }
}

pub(crate) fn tick(tree: &mut TreeCore, id: usize, memory: bool) -> TickResult {
    let n = tree.child_count(id);
    let mut i = *current(tree, id);
    while i < n {
        let c = tree.child(id, i);
        match tree.tick(c)? {
            Status::Success => i += 1,
            Status::Running => {
                *current(tree, id) = i;
                return Ok(Status::Running);
            }
            _ => {
                if memory {
                    // Keep the position: the failed child is the next to run.
                    tree.halt_children(id, i);
                    *current(tree, id) = i;
                } else {
                    tree.halt_children(id, 0);
                    *current(tree, id) = 0;
                }
                return Ok(Status::Failure);
            }
        }
    }
    tree.halt_children(id, 0);
    *current(tree, id) = 0;
    Ok(Status::Success)
}
