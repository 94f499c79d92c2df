//! `if_then_else` (BehaviorTree.CPP v4 `IfThenElse`): 2 or 3 children.
//!
//! The first child is the condition (ticked until it finishes, not re-checked while a branch
//! runs); success runs the second child, failure the third, or fails when there is none.

use crate::status::Status;
use crate::tree_core::{Kind, TickResult, TreeCore};

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    let n = tree.child_count(id);
    let branch = match tree.kind(id) {
        Kind::IfThenElse { branch } => *branch,
        _ => unreachable!(),
    };
    let branch = match branch {
        Some(b) => b,
        None => {
            let c = tree.child(id, 0);
            let b = match tree.tick(c)? {
                Status::Running => return Ok(Status::Running),
                Status::Success => 1,
                _ if n == 3 => 2,
                _ => {
                    tree.halt_children(id, 0);
                    return Ok(Status::Failure);
                }
            };
            if let Kind::IfThenElse { branch } = tree.kind(id) {
                *branch = Some(b);
            }
            b
        }
    };
    let c = tree.child(id, branch);
    let st = tree.tick(c)?;
    if st != Status::Running {
        tree.halt_children(id, 0);
        tree.reset_kind(id);
    }
    Ok(st)
}
