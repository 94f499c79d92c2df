//! `repeat`: runs its child `num_cycles` times (-1 = forever) while it succeeds.
//!
//! The node succeeds after the last cycle and fails when a cycle fails; `num_cycles: 0`
//! succeeds at once.
//!
//! Difference from BehaviorTree.CPP v4 `Repeat`: after each finished cycle the node yields
//! (reports `Running` and asks for an immediate re-tick) instead of looping within one tick,
//! so a repeat of instant children can always be halted and traced cycle by cycle.

use crate::graph;
use crate::kind::Kind;
use crate::registry::{Category, NodeSpec};
use crate::ports::{Direction, PortSpec};
use crate::status::Status;
use crate::tree_core::{TickResult, TreeCore};
use crate::value::PortType;

pub(crate) fn spec() -> NodeSpec {
    NodeSpec::builtin("repeat", Category::Decorator, "Run the child num_cycles times while it succeeds (-1 = forever).", |_| {
        Kind::Repeat(State::default())
    })
    .port(PortSpec::typed("num_cycles", Direction::In, PortType::Int).range(-1.0, f64::INFINITY).doc("cycles (-1 = forever)"))
    .graph(graph::DECORATOR)
}

/// Cycles finished in this execution.
#[derive(Default)]
pub(crate) struct State {
    cycles: u32,
}

impl State {
    pub(crate) fn reset(&mut self) {
        self.cycles = 0;
    }
}

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    let max: i64 = match tree.nodes[id].ports.get("num_cycles") {
        Ok(m) => m,
        Err(e) => return tree.input_error(id, e),
    };
    if max == 0 {
        return Ok(Status::Success);
    }
    let c = tree.child(id, 0);
    match tree.tick(c)? {
        Status::Running => Ok(Status::Running),
        Status::Success => {
            tree.halt(c);
            let Kind::Repeat(s) = tree.kind(id) else { unreachable!() };
            s.cycles += 1;
            if max >= 0 && s.cycles as i64 >= max {
                s.reset();
                return Ok(Status::Success);
            }
            tree.retick = true;
            Ok(Status::Running)
        }
        _ => {
            tree.halt(c);
            let Kind::Repeat(s) = tree.kind(id) else { unreachable!() };
            s.reset();
            Ok(Status::Failure)
        }
    }
}
