//! `reactive_fallback`: re-ticks its children from the first on every tick, so a
//! higher-priority child that starts succeeding preempts a running lower one.
//!
//! The children are ticked in order while they fail; a success succeeds the node (halting all
//! children) and failure of the last child fails it. When a child is running, every other child
//! is halted. It is `reactive_sequence`'s loop with success and failure swapped. Same as
//! BehaviorTree.CPP v4 `ReactiveFallback`, except that an action about to start while a sibling
//! it preempts still holds one of its resources waits for that sibling's halt to finish, so
//! the new branch's command never starts before the old one has stopped (the failure of
//! BehaviorTree.CPP issue #1031), see [`crate::resources`].

use crate::controls::reactive_sequence;
use crate::graph;
use crate::kind::Kind;
use crate::registry::{Category, NodeSpec};
use crate::status::Status;
use crate::tree_core::{TickResult, TreeCore};

pub(crate) fn spec() -> NodeSpec {
    NodeSpec::builtin(
        "reactive_fallback",
        Category::Control { min: 1, max: None },
        "Re-tick children from the first on every tick; a higher-priority success preempts a running child.",
        |_| Kind::ReactiveFallback,
    )
    .graph(graph::FALLBACK)
}

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    reactive_sequence::run(tree, id, Status::Failure)
}
