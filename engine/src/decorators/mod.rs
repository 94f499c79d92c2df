//! Decorators: one child, one rule each; one file per node, after BehaviorTree.CPP's
//! `src/decorators/` (which also holds its `SubTree`). Each file holds the node's spec
//! (`spec`), its state (`State`, if it has one) and its `tick`.

use crate::status::Status;
use crate::tree_core::{TickResult, TreeCore};

pub(crate) mod delay;
pub(crate) mod failure_reason;
pub(crate) mod force_failure;
pub(crate) mod force_success;
pub(crate) mod inverter;
pub(crate) mod keep_running_until_failure;
pub(crate) mod repeat;
pub(crate) mod retry;
pub(crate) mod run_once;
pub(crate) mod subtree;
pub(crate) mod timeout;

/// Ticks the child; `Running` passes through, a finished status is mapped by `map` (the rule
/// of `inverter`, `force_success` and `force_failure`).
#[inline]
pub(crate) fn map_child(tree: &mut TreeCore, id: usize, map: fn(Status) -> Status) -> TickResult {
    let c = tree.child(id, 0);
    let st = tree.tick(c)?;
    if st == Status::Running {
        return Ok(st);
    }
    tree.halt(c);
    Ok(map(st))
}
