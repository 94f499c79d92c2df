//! `repeat` (BehaviorTree.CPP v4 `Repeat`): run the child `num_cycles` times (-1 = forever)
//! while it succeeds; a failure fails the node.
//!
//! Difference: after each finished cycle the node yields (reports `Running` and asks for an
//! immediate re-tick) instead of looping within one tick, so a repeat of instant children can
//! always be halted and traced cycle by cycle.

use crate::status::Status;
use crate::tree_core::{Kind, TickResult, TreeCore};

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    let max: i64 = tree.nodes[id].ports.get("num_cycles").map_err(|e| Box::new(e.into()))?;
    if max == 0 {
        return Ok(Status::Success);
    }
    let c = tree.child(id, 0);
    match tree.tick(c)? {
        Status::Running => Ok(Status::Running),
        Status::Success => {
            tree.halt(c);
            let Kind::Repeat { cycles } = tree.kind(id) else { unreachable!() };
            *cycles += 1;
            if max >= 0 && *cycles as i64 >= max {
                *cycles = 0;
                return Ok(Status::Success);
            }
            tree.retick = true;
            Ok(Status::Running)
        }
        _ => {
            tree.halt(c);
            tree.reset_kind(id);
            Ok(Status::Failure)
        }
    }
}
