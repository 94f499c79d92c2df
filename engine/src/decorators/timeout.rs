//! `timeout`: halts its child and fails if the child has not finished within `duration`.
//!
//! The clock starts when the node starts; a child that finishes in time gives the node its
//! status. Same as BehaviorTree.CPP v4 `Timeout`, whose `msec` is `duration` here (any
//! duration literal: `500ms`, `2s`).

use std::time::Duration;

use crate::graph;
use crate::kind::Kind;
use crate::ports::{Direction, PortSpec};
use crate::registry::{Category, NodeSpec};
use crate::status::Status;
use crate::tree_core::{TickResult, Timer, TreeCore};
use crate::value::PortType;

pub(crate) fn spec() -> NodeSpec {
    NodeSpec::builtin("timeout", Category::Decorator, "Halt the child and fail if it has not finished within duration.", |_| {
        Kind::Timeout(State::default())
    })
    .port(PortSpec::typed("duration", Direction::In, PortType::Duration).doc("time allowed"))
    .graph(graph::DECORATOR)
}

/// The deadline of this execution, once started.
#[derive(Default)]
pub(crate) struct State {
    timer: Timer,
    duration: Duration,
}

impl State {
    pub(crate) fn reset(&mut self) {
        self.timer = None;
    }
}

fn state(tree: &mut TreeCore, id: usize) -> &mut State {
    match tree.kind(id) {
        Kind::Timeout(s) => s,
        _ => unreachable!(),
    }
}

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    let mut timer = state(tree, id).timer.take();
    if timer.is_none() {
        let d: Duration = match tree.nodes[id].ports.get("duration") {
            Ok(d) => d,
            Err(e) => return tree.input_error(id, e),
        };
        state(tree, id).duration = d;
        timer = Some(tree.timer(d));
    }
    let mut t = timer.unwrap();
    if tree.poll_timer(&mut t) {
        let d = state(tree, id).duration;
        let c = tree.child(id, 0);
        let path = tree.nodes[id].info.path.clone();
        tree.halt_because(c, || format!("`{path}` timed out after {}", fmt_duration(d)));
        tree.fail_with(id, crate::reason::TIMEOUT, format!("timed out after {}", fmt_duration(d)));
        return Ok(Status::Failure);
    }
    let c = tree.child(id, 0);
    let st = tree.tick(c)?;
    if st == Status::Running {
        state(tree, id).timer = Some(t);
    } else {
        tree.halt(c);
    }
    Ok(st)
}

/// `300ms`, `1.5s`: a duration as a tree file writes it.
pub(crate) fn fmt_duration(d: Duration) -> String {
    if d < Duration::from_secs(1) { format!("{}ms", d.as_millis()) } else { format!("{}s", d.as_secs_f64()) }
}
