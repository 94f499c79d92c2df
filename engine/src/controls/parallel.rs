//! `parallel`: ticks all its children together and succeeds when enough of them succeeded.
//!
//! Each tick, every child that has not finished yet is ticked. The node succeeds when
//! `success_count` children succeeded and fails when `failure_count` failed, or when success
//! has become impossible. Negative counts are relative to the number of children: -1 = all.
//! Finished children are not ticked again; when the node finishes, the children still running
//! are halted. Same as BehaviorTree.CPP v4 `Parallel` (same ports and defaults).

use crate::graph;
use crate::kind::Kind;
use crate::ports::{Binding, BoundPort, Direction, PortSpec};
use crate::registry::{Category, NodeSpec};
use crate::status::Status;
use crate::tree_core::{TickResult, TreeCore};
use crate::value::{PortType, Value};

pub(crate) fn spec() -> NodeSpec {
    NodeSpec::builtin(
        "parallel",
        Category::Control { min: 1, max: None },
        "Tick all children; succeed when success_count succeeded, fail when failure_count failed (negative: relative to the number of children, -1 = all).",
        |children| Kind::Parallel(State::new(children)),
    )
    .port(PortSpec::typed("success_count", Direction::In, PortType::Int).default("-1").doc("successes needed (-1 = all children)"))
    .port(PortSpec::typed("failure_count", Direction::In, PortType::Int).default("1").doc("failures that fail the node"))
    .check_children(counts_fit)
    .graph(graph::CONTROL)
}

/// A literal count must be reachable with this many children: `success_count: 3` with two
/// children could never succeed.
fn counts_fit(ports: &[BoundPort], n: usize) -> Result<(), (&'static str, String)> {
    for name in ["success_count", "failure_count"] {
        let Some(Binding::Literal(Value::Int(t))) = ports.iter().find(|p| p.name == name).map(|p| &p.binding) else { continue };
        let reach = n as i64;
        if *t > reach || *t < -(reach + 1) {
            return Err((name, format!("`{name}: {t}` cannot be reached with {n} children (at most {n}, or -1 to -{} counting from all)", n + 1)));
        }
    }
    Ok(())
}

/// How each child finished in this execution, and the counts.
pub(crate) struct State {
    done: Vec<Status>,
    successes: usize,
    failures: usize,
}

impl State {
    fn new(children: usize) -> Self {
        State { done: vec![Status::Idle; children], successes: 0, failures: 0 }
    }

    pub(crate) fn reset(&mut self) {
        self.done.iter_mut().for_each(|d| *d = Status::Idle);
        self.successes = 0;
        self.failures = 0;
    }
}

fn state(tree: &mut TreeCore, id: usize) -> &mut State {
    match tree.kind(id) {
        Kind::Parallel(s) => s,
        _ => unreachable!(),
    }
}

fn threshold(t: i64, n: usize) -> usize {
    if t < 0 { (n as i64 + t + 1).max(0) as usize } else { t as usize }
}

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    let n = tree.child_count(id);
    let ports = tree.nodes[id].ports.clone();
    let (need_s, need_f) = match (ports.get::<i64>("success_count"), ports.get::<i64>("failure_count")) {
        (Ok(s), Ok(f)) => (threshold(s, n), threshold(f, n)),
        (Err(e), _) | (_, Err(e)) => return tree.input_error(id, e),
    };
    for i in 0..n {
        if state(tree, id).done[i].is_done() {
            continue;
        }
        let c = tree.child(id, i);
        let st = tree.tick(c)?;
        let s = state(tree, id);
        match st {
            Status::Success => s.successes += 1,
            Status::Failure => s.failures += 1,
            _ => {}
        }
        s.done[i] = st;
    }
    let s = state(tree, id);
    let (successes, failures) = (s.successes, s.failures);
    let result = if successes >= need_s {
        Status::Success
    } else if failures >= need_f.max(1) || n - failures < need_s {
        Status::Failure
    } else {
        return Ok(Status::Running);
    };
    let path = tree.nodes[id].info.path.clone();
    tree.halt_children_because(id, 0, || format!("`{path}` finished ({result}: {successes} succeeded, {failures} failed)"));
    state(tree, id).reset();
    Ok(result)
}
