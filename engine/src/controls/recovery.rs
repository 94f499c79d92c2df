//! `recovery` (Nav2's RecoveryNode): a task and a recovery, with `retries`.
//!
//! The task runs; if it fails and fewer than `retries` recoveries have run, the recovery
//! runs, and when the recovery succeeds the task is tried again. The node succeeds when the
//! task succeeds and fails when the recovery fails or the retries are used up.

use crate::status::Status;
use crate::tree_core::{Kind, TickResult, TreeCore};

fn state(tree: &mut TreeCore, id: usize) -> (&mut u32, &mut bool) {
    match tree.kind(id) {
        Kind::Recovery { retries, recovering } => (retries, recovering),
        _ => unreachable!(),
    }
}

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    let max: u32 = tree.nodes[id].ports.get("retries").map_err(|e| Box::new(e.into()))?;
    loop {
        let (retries, recovering) = state(tree, id);
        let (r, rec) = (*retries, *recovering);
        if !rec {
            let task = tree.child(id, 0);
            match tree.tick(task)? {
                Status::Running => return Ok(Status::Running),
                Status::Success => {
                    tree.halt_children(id, 0);
                    tree.reset_kind(id);
                    return Ok(Status::Success);
                }
                _ => {
                    tree.halt_child(id, 0);
                    if r >= max {
                        tree.halt_children(id, 0);
                        tree.reset_kind(id);
                        return Ok(Status::Failure);
                    }
                    *state(tree, id).1 = true;
                }
            }
        } else {
            let recovery = tree.child(id, 1);
            match tree.tick(recovery)? {
                Status::Running => return Ok(Status::Running),
                Status::Success => {
                    tree.halt_child(id, 1);
                    let (retries, recovering) = state(tree, id);
                    *retries += 1;
                    *recovering = false;
                }
                _ => {
                    tree.halt_children(id, 0);
                    tree.reset_kind(id);
                    return Ok(Status::Failure);
                }
            }
        }
    }
}
