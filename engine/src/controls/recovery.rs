//! `recovery`: runs a task, and when it fails runs a recovery and then the task again, up to
//! `retries` times.
//!
//! Two children, the task and the recovery. The node succeeds when the task succeeds and
//! fails when the recovery fails or the task fails with the retries used up. This is Nav2's
//! `RecoveryNode` (BehaviorTree.CPP itself has no such node), with its `number_of_retries`
//! port called `retries`.

use crate::graph;
use crate::kind::Kind;
use crate::ports::{Direction, PortSpec};
use crate::registry::{Category, NodeSpec};
use crate::status::Status;
use crate::tree_core::{TickResult, TreeCore};
use crate::value::PortType;

pub(crate) fn spec() -> NodeSpec {
    NodeSpec::builtin(
        "recovery",
        Category::Control { min: 2, max: Some(2) },
        "Nav2 RecoveryNode: run the task; on failure run the recovery and, if it succeeds, the task again, up to `retries` times.",
        |_| Kind::Recovery(State::default()),
    )
    .port(PortSpec::typed("retries", Direction::In, PortType::Int).default("1").doc("recoveries allowed before failing"))
    .graph(graph::CONTROL)
}

/// Recoveries run so far, and whether the recovery (not the task) is the running child.
#[derive(Clone, Copy, Default)]
pub(crate) struct State {
    retries: u32,
    recovering: bool,
}

impl State {
    pub(crate) fn reset(&mut self) {
        *self = State::default();
    }
}

fn state(tree: &mut TreeCore, id: usize) -> &mut State {
    match tree.kind(id) {
        Kind::Recovery(s) => s,
        _ => unreachable!(),
    }
}

/// Halts both children and ends the execution with `status`.
fn finish(tree: &mut TreeCore, id: usize, status: Status) -> TickResult {
    tree.halt_children(id, 0);
    state(tree, id).reset();
    Ok(status)
}

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    let max: u32 = match tree.nodes[id].ports.get("retries") {
        Ok(m) => m,
        Err(e) => return tree.input_error(id, e),
    };
    loop {
        let State { retries, recovering } = *state(tree, id);
        if !recovering {
            let task = tree.child(id, 0);
            match tree.tick(task)? {
                Status::Running => return Ok(Status::Running),
                Status::Success => return finish(tree, id, Status::Success),
                _ => {
                    tree.halt_child(id, 0);
                    if retries >= max {
                        return finish(tree, id, Status::Failure);
                    }
                    state(tree, id).recovering = true;
                }
            }
        } else {
            let recovery = tree.child(id, 1);
            match tree.tick(recovery)? {
                Status::Running => return Ok(Status::Running),
                Status::Success => {
                    tree.halt_child(id, 1);
                    let s = state(tree, id);
                    s.retries += 1;
                    s.recovering = false;
                }
                _ => return finish(tree, id, Status::Failure),
            }
        }
    }
}
