//! `run_once` (BehaviorTree.CPP v4 `RunOnce` with `then_skip: false`): run the child to
//! completion once; every later tick returns that first result without ticking the child.
//! Difference: reel has no SKIPPED status, so `then_skip: true` is not offered.

use crate::status::Status;
use crate::tree_core::{Kind, TickResult, TreeCore};

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    if let Kind::RunOnce { result: Some(r) } = tree.kind(id) {
        return Ok(*r);
    }
    let c = tree.child(id, 0);
    let st = tree.tick(c)?;
    if st != Status::Running {
        tree.halt(c);
        if let Kind::RunOnce { result } = tree.kind(id) {
            *result = Some(st);
        }
    }
    Ok(st)
}
