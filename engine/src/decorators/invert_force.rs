//! `inverter`, `force_success`, `force_failure` (BehaviorTree.CPP v4 semantics): map the
//! child's finished status; `Running` passes through.

use crate::status::Status;
use crate::tree_core::{Kind, TickResult, TreeCore};

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    let c = tree.child(id, 0);
    let st = tree.tick(c)?;
    if st == Status::Running {
        return Ok(st);
    }
    tree.halt(c);
    Ok(match tree.kind(id) {
        Kind::Inverter => {
            if st == Status::Success { Status::Failure } else { Status::Success }
        }
        Kind::ForceSuccess => Status::Success,
        Kind::ForceFailure => Status::Failure,
        _ => unreachable!(),
    })
}
