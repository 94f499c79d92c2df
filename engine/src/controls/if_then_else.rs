//! `if_then_else`: runs its second child if the first (the condition) succeeds, else its third.
//!
//! 2 or 3 children. The condition is ticked until it finishes and is not checked again while
//! the chosen branch runs; with no third child a failed condition fails the node. The node
//! reports the branch's status. Same as BehaviorTree.CPP v4 `IfThenElse`.

use crate::graph;
use crate::kind::Kind;
use crate::registry::{Category, NodeSpec};
use crate::status::Status;
use crate::tree_core::{TickResult, TreeCore};

pub(crate) fn spec() -> NodeSpec {
    NodeSpec::builtin(
        "if_then_else",
        Category::Control { min: 2, max: Some(3) },
        "Condition, then-branch, optional else-branch; the condition is not re-checked while a branch runs.",
        |_| Kind::IfThenElse(State::default()),
    )
    .graph(graph::CONTROL)
}

/// The branch chosen by the condition in this execution (child 1 or 2).
#[derive(Default)]
pub(crate) struct State {
    branch: Option<usize>,
}

impl State {
    pub(crate) fn reset(&mut self) {
        self.branch = None;
    }
}

fn state(tree: &mut TreeCore, id: usize) -> &mut State {
    match tree.kind(id) {
        Kind::IfThenElse(s) => s,
        _ => unreachable!(),
    }
}

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    let n = tree.child_count(id);
    let branch = match state(tree, id).branch {
        Some(b) => b,
        None => {
            let c = tree.child(id, 0);
            let b = match tree.tick(c)? {
                Status::Running => return Ok(Status::Running),
                Status::Success => 1,
                _ if n == 3 => 2,
                _ => {
                    tree.halt_children(id, 0);
                    return Ok(Status::Failure);
                }
            };
            state(tree, id).branch = Some(b);
            b
        }
    };
    let c = tree.child(id, branch);
    let st = tree.tick(c)?;
    if st != Status::Running {
        tree.halt_children(id, 0);
        state(tree, id).reset();
    }
    Ok(st)
}
