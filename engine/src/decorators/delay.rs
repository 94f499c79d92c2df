//! `delay`: waits `duration`, then runs its child and reports its status.
//!
//! The node reports `Running` while it waits. Same as BehaviorTree.CPP v4 `Delay`, whose
//! `delay_msec` is `duration` here (any duration literal: `500ms`, `2s`).

use std::time::Duration;

use crate::graph;
use crate::kind::Kind;
use crate::ports::{Direction, PortSpec};
use crate::registry::{Category, NodeSpec};
use crate::status::Status;
use crate::tree_core::{TickResult, Timer, TreeCore};
use crate::value::PortType;

pub(crate) fn spec() -> NodeSpec {
    NodeSpec::builtin("delay", Category::Decorator, "Wait duration, then run the child.", |_| Kind::Delay(State::default()))
        .port(PortSpec::typed("duration", Direction::In, PortType::Duration).doc("time to wait"))
        .graph(graph::DECORATOR)
}

/// The wait of this execution, and whether it is over.
#[derive(Default)]
pub(crate) struct State {
    timer: Timer,
    elapsed: bool,
}

impl State {
    pub(crate) fn reset(&mut self) {
        self.timer = None;
        self.elapsed = false;
    }
}

fn state(tree: &mut TreeCore, id: usize) -> &mut State {
    match tree.kind(id) {
        Kind::Delay(s) => s,
        _ => unreachable!(),
    }
}

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    if !state(tree, id).elapsed {
        let mut timer = state(tree, id).timer.take();
        if timer.is_none() {
            let d: Duration = match tree.nodes[id].ports.get("duration") {
                Ok(d) => d,
                Err(e) => return tree.input_error(id, e),
            };
            timer = Some(tree.timer(d));
        }
        let mut t = timer.unwrap();
        if !tree.poll_timer(&mut t) {
            state(tree, id).timer = Some(t);
            return Ok(Status::Running);
        }
        state(tree, id).elapsed = true;
    }
    let c = tree.child(id, 0);
    let st = tree.tick(c)?;
    if st != Status::Running {
        tree.halt(c);
        state(tree, id).reset();
    }
    Ok(st)
}
