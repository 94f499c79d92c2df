//! `while_do_else`: checks its first child (the condition) on every tick and runs the second
//! while it holds, the third while it does not.
//!
//! 2 or 3 children. A change of the condition halts the branch that was running; with no
//! third child a failed condition fails the node. The node reports the branch's status. Same
//! as BehaviorTree.CPP v4 `WhileDoElse`.

use crate::graph;
use crate::kind::Kind;
use crate::registry::{Category, NodeSpec};
use crate::status::Status;
use crate::tree_core::{TickResult, TreeCore};

pub(crate) fn spec() -> NodeSpec {
    NodeSpec::builtin(
        "while_do_else",
        Category::Control { min: 2, max: Some(3) },
        "Reactive: re-check the condition every tick; run the do-branch while it holds, else the else-branch.",
        |_| Kind::WhileDoElse,
    )
    .graph(graph::CONTROL)
}

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    let n = tree.child_count(id);
    let cond = tree.child(id, 0);
    let branch = match tree.tick(cond)? {
        Status::Running => return Ok(Status::Running),
        Status::Success => {
            if n == 3 {
                let me = tree.nodes[id].info.path.clone();
                tree.halt_parent = id;
                tree.halt_because(tree.child(id, 2), || format!("the condition of `{me}` holds again"));
            }
            1
        }
        _ => {
            let me = tree.nodes[id].info.path.clone();
            tree.halt_parent = id;
            tree.halt_because(tree.child(id, 1), || format!("the condition of `{me}` no longer holds"));
            if n == 3 {
                2
            } else {
                tree.halt_children(id, 0);
                return Ok(Status::Failure);
            }
        }
    };
    let c = tree.child(id, branch);
    let st = tree.tick(c)?;
    if st != Status::Running {
        tree.halt_children(id, 0);
    }
    Ok(st)
}
