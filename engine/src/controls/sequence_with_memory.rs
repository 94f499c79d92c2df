//! `sequence_with_memory`: a `sequence` that, after a failure, resumes at the failed child.
//!
//! Children are ticked in order and a running child is resumed, as in `sequence`; when a child
//! fails the node fails, and its next execution starts at that child, not re-running the ones
//! that had succeeded. Its state and loop are `sequence`'s.
//!
//! The position survives halts — also the halt a parent gives a finished child before running
//! it again (`retry`, `repeat`, a finishing `sequence`) — and is cleared only when the node
//! succeeds, as in BehaviorTree.CPP v4 `SequenceWithMemory`.

use crate::controls::sequence::{self, State};
use crate::graph;
use crate::kind::Kind;
use crate::registry::{Category, NodeSpec};
use crate::status::Status;
use crate::tree_core::{TickResult, TreeCore};

pub(crate) fn spec() -> NodeSpec {
    NodeSpec::builtin(
        "sequence_with_memory",
        Category::Control { min: 1, max: None },
        "Like sequence, but after a failure resume at the failed child instead of the first.",
        |_| Kind::SequenceWithMemory(State::default()),
    )
    .graph(graph::SEQUENCE)
}

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    sequence::run(tree, id, Status::Success, true)
}
