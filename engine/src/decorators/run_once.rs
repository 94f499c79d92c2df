//! `run_once`: runs its child to completion once; every later tick returns that first result
//! without ticking the child.
//!
//! The result is kept for the node's lifetime: halts and resets do not clear it.
//!
//! This is BehaviorTree.CPP v4 `RunOnce` with `then_skip: false`. Difference: reel has no
//! SKIPPED status, so `then_skip: true` is not offered.

use crate::graph;
use crate::kind::Kind;
use crate::registry::{Category, NodeSpec};
use crate::status::Status;
use crate::tree_core::{TickResult, TreeCore};

pub(crate) fn spec() -> NodeSpec {
    NodeSpec::builtin("run_once", Category::Decorator, "Run the child once; later ticks return its first result.", |_| {
        Kind::RunOnce(State::default())
    })
    .graph(graph::DECORATOR)
}

/// The child's first result, once it has finished.
#[derive(Default)]
pub(crate) struct State {
    result: Option<Status>,
}

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    if let Kind::RunOnce(State { result: Some(r) }) = tree.kind(id) {
        return Ok(*r);
    }
    let c = tree.child(id, 0);
    let st = tree.tick(c)?;
    if st != Status::Running {
        tree.halt(c);
        if let Kind::RunOnce(s) = tree.kind(id) {
            s.result = Some(st);
        }
    }
    Ok(st)
}
