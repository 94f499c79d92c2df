//! `sequence`: ticks its children in order and fails at the first failure.
//!
//! A running child is resumed on the next tick without re-ticking the ones before it; the node
//! succeeds when the last child succeeds. After a failure the next execution starts again from
//! the first child. Same as BehaviorTree.CPP v4 `Sequence`.

use crate::graph;
use crate::kind::Kind;
use crate::registry::{Category, NodeSpec};
use crate::status::Status;
use crate::tree_core::{TickResult, TreeCore};

pub(crate) fn spec() -> NodeSpec {
    NodeSpec::builtin(
        "sequence",
        Category::Control { min: 1, max: None },
        "Tick children in order; fail on the first failure (restarting from the first child next time).",
        |_| Kind::Sequence(State::default()),
    )
    .graph(graph::SEQUENCE)
}

/// The child to tick next (also the state of `sequence_with_memory` and `fallback`).
#[derive(Default)]
pub(crate) struct State {
    current: usize,
}

impl State {
    pub(crate) fn reset(&mut self) {
        self.current = 0;
    }
}

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    run(tree, id, Status::Success, false)
}

fn current(tree: &mut TreeCore, id: usize) -> &mut usize {
    match tree.kind(id) {
        Kind::Sequence(s) | Kind::SequenceWithMemory(s) | Kind::Fallback(s) => &mut s.current,
        _ => unreachable!(),
    }
}

/// The loop of `sequence`, `sequence_with_memory` and, mirrored, `fallback`. `go_on`: the
/// child status that moves to the next child (success for a sequence, failure for a
/// fallback); the other finished status ends the node with it. `memory`: a node ended that way
/// resumes at the child that ended it (otherwise its next execution starts from the first).
pub(crate) fn run(tree: &mut TreeCore, id: usize, go_on: Status, memory: bool) -> TickResult {
    let n = tree.child_count(id);
    let mut i = *current(tree, id);
    while i < n {
        let c = tree.child(id, i);
        match tree.tick(c)? {
            Status::Running => {
                *current(tree, id) = i;
                return Ok(Status::Running);
            }
            s if s == go_on => i += 1,
            s => {
                if memory {
                    // Keep the position: the child that ended the node is the next to run.
                    tree.halt_children(id, i);
                    *current(tree, id) = i;
                } else {
                    tree.halt_children(id, 0);
                    *current(tree, id) = 0;
                }
                return Ok(s);
            }
        }
    }
    tree.halt_children(id, 0);
    *current(tree, id) = 0;
    Ok(go_on)
}
