//! `keep_running_until_failure`: runs its child again each time it succeeds, and fails when
//! it fails.
//!
//! After each success the node reports `Running` and asks for another tick at once, so the
//! child starts afresh on the next tick. Same as BehaviorTree.CPP v4 `KeepRunningUntilFailure`.

use crate::graph;
use crate::kind::Kind;
use crate::registry::{Category, NodeSpec};
use crate::status::Status;
use crate::tree_core::{TickResult, TreeCore};

pub(crate) fn spec() -> NodeSpec {
    NodeSpec::builtin("keep_running_until_failure", Category::Decorator, "Re-run the child while it succeeds; fail when it fails.", |_| {
        Kind::KeepRunningUntilFailure
    })
    .graph(graph::DECORATOR)
}

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    let c = tree.child(id, 0);
    match tree.tick(c)? {
        Status::Running => Ok(Status::Running),
        Status::Success => {
            tree.halt(c);
            tree.retick = true;
            Ok(Status::Running)
        }
        _ => {
            tree.halt(c);
            Ok(Status::Failure)
        }
    }
}
