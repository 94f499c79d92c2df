//! `fallback`: tries its children in order until one succeeds.
//!
//! A running child is resumed on the next tick without re-ticking the ones before it; the node
//! succeeds with the first child that succeeds and fails when every child failed. It is
//! `sequence`'s loop and state with success and failure swapped. Same as BehaviorTree.CPP v4
//! `Fallback`.

use crate::controls::sequence::{self, State};
use crate::graph;
use crate::kind::Kind;
use crate::registry::{Category, NodeSpec};
use crate::status::Status;
use crate::tree_core::{TickResult, TreeCore};

pub(crate) fn spec() -> NodeSpec {
    NodeSpec::builtin("fallback", Category::Control { min: 1, max: None }, "Tick children in order until one succeeds.", |_| {
        Kind::Fallback(State::default())
    })
    .graph(graph::FALLBACK)
}

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    sequence::run(tree, id, Status::Failure, false)
}
