//! `while_do_else` (BehaviorTree.CPP v4 `WhileDoElse`): 2 or 3 children, reactive.
//!
//! The condition is ticked every tick. While it succeeds the second child runs; when it
//! fails the third child runs (or the node fails). A change of the condition halts the branch
//! that was running.

use crate::status::Status;
use crate::tree_core::{TickResult, TreeCore};

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    let n = tree.child_count(id);
    let cond = tree.child(id, 0);
    let branch = match tree.tick(cond)? {
        Status::Running => return Ok(Status::Running),
        Status::Success => {
            if n == 3 {
                tree.halt_child(id, 2);
            }
            1
        }
        _ => {
            tree.halt_child(id, 1);
            if n == 3 {
                2
            } else {
                tree.halt_children(id, 0);
                return Ok(Status::Failure);
            }
        }
    };
    let c = tree.child(id, branch);
    let st = tree.tick(c)?;
    if st != Status::Running {
        tree.halt_children(id, 0);
    }
    Ok(st)
}
