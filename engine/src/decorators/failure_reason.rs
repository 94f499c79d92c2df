//! `failure_reason`: runs its child and, when the child fails, writes why: the stable reason
//! code (`code`) and the message (`message`) of the failure that started the child's chain of
//! failures (the latest failure with a reason inside it), then fails too.
//!
//! So a tree can branch on why a skill failed: a `fallback` whose first child is
//! `failure_reason` around the task and whose next children test `{code}` with `reason_is`
//! (or `check`). A failure without a reason (a condition that returned false) writes the
//! code `""` and the message `""`. Success passes through and writes nothing.
//! BehaviorTree.CPP v4 has no such node.

use crate::graph;
use crate::kind::Kind;
use crate::ports::{Direction, PortSpec};
use crate::registry::{Category, NodeSpec};
use crate::status::Status;
use crate::tree_core::{TickResult, TreeCore};
use crate::value::{PortType, Value};

pub(crate) fn spec() -> NodeSpec {
    NodeSpec::builtin(
        "failure_reason",
        Category::Decorator,
        "Run the child; when it fails, write the reason code and message of its failure to `code` and `message`, then fail.",
        |_| Kind::FailureReason(State::default()),
    )
    .port(PortSpec::typed("code", Direction::Out, PortType::String).doc("the failure's reason code (\"\" when it has none)"))
    .port(PortSpec::typed("message", Direction::Out, PortType::String).doc("the failure's message"))
    .graph(graph::DECORATOR)
}

/// The failure count when this execution started (reasons recorded after it belong to it).
#[derive(Default)]
pub(crate) struct State {
    since: Option<u64>,
}

impl State {
    pub(crate) fn reset(&mut self) {
        self.since = None;
    }
}

fn state(tree: &mut TreeCore, id: usize) -> &mut State {
    match tree.kind(id) {
        Kind::FailureReason(s) => s,
        _ => unreachable!(),
    }
}

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    let failures = tree.failures;
    let since = *state(tree, id).since.get_or_insert(failures);
    let c = tree.child(id, 0);
    let st = tree.tick(c)?;
    if st == Status::Running {
        return Ok(st);
    }
    tree.halt(c);
    state(tree, id).reset();
    if st == Status::Failure {
        let (code, message) = match &tree.last_failure {
            Some(r) if tree.failures > since => (r.code.as_deref().unwrap_or("").to_string(), r.message.clone()),
            _ => (String::new(), String::new()),
        };
        let ports = tree.nodes[id].ports.clone();
        for (port, v) in [("code", code), ("message", message)] {
            if let Err(e) = ports.set_value(port, Value::Str(v.into())) {
                return tree.input_error(id, e);
            }
        }
    }
    Ok(st)
}
