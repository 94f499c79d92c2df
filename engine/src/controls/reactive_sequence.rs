//! `reactive_sequence`: re-ticks its children from the first on every tick, so the conditions
//! before a running action are checked again each tick.
//!
//! The children are ticked in order while they succeed; a failure fails the node (halting all
//! children) and success of the last child succeeds it. When a child is running, every other
//! child is halted, so a condition that starts failing stops the action after it. Same as
//! BehaviorTree.CPP v4 `ReactiveSequence`, except that an action about to start while a sibling
//! it replaces still holds one of its resources waits for that sibling's halt to finish, so
//! the new branch's command never starts before the old one has stopped (the failure of
//! BehaviorTree.CPP issue #1031), see [`crate::resources`].

use crate::graph;
use crate::kind::Kind;
use crate::registry::{Category, NodeSpec};
use crate::status::Status;
use crate::tree_core::{TickResult, TreeCore};

pub(crate) fn spec() -> NodeSpec {
    NodeSpec::builtin(
        "reactive_sequence",
        Category::Control { min: 1, max: None },
        "Re-tick all children from the first on every tick; a running child halts the others.",
        |_| Kind::ReactiveSequence,
    )
    .graph(graph::SEQUENCE)
}

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    run(tree, id, Status::Success)
}

/// The loop of `reactive_sequence` and, mirrored, of `reactive_fallback`. `go_on`: the child
/// status that moves to the next child (success for a sequence, failure for a fallback); the
/// other finished status ends the node with it.
pub(crate) fn run(tree: &mut TreeCore, id: usize, go_on: Status) -> TickResult {
    let n = tree.child_count(id);
    for i in 0..n {
        let c = tree.child(id, i);
        match tree.tick(c)? {
            Status::Running => {
                tree.halt_parent = id;
                for j in 0..n {
                    if j == i {
                        continue;
                    }
                    let other = tree.child(id, j);
                    match tree.nodes[other].status {
                        Status::Idle => {}
                        Status::Running => {
                            let (me, by) = (tree.nodes[id].info.path.clone(), tree.nodes[c].info.path.clone());
                            let cause = if j > i {
                                format!("`{me}` re-ticked its children: `{by}`, before this one, is running")
                            } else {
                                format!("`{me}` moved on to `{by}`")
                            };
                            tree.halt_because(other, || cause);
                        }
                        _ => tree.halt(other),
                    }
                }
                return Ok(Status::Running);
            }
            s if s == go_on => {}
            s => {
                let (me, by) = (tree.nodes[id].info.path.clone(), tree.nodes[c].info.path.clone());
                tree.halt_children_because(id, 0, || format!("`{me}` re-checked its children: `{by}` returned {s}"));
                return Ok(s);
            }
        }
    }
    tree.halt_children(id, 0);
    Ok(go_on)
}
