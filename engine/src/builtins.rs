//! The built-in node catalogue: controls, decorators and basic leaves, with their ports.

use crate::ports::{Direction, PortSpec};
use crate::registry::{Category, Registry};
use crate::value::PortType;

fn int(name: &str, default: Option<&str>, doc: &str) -> PortSpec {
    let p = PortSpec::typed(name, Direction::In, PortType::Int).doc(doc);
    match default {
        Some(d) => p.default(d),
        None => p,
    }
}

pub(crate) fn register(r: &mut Registry) {
    use Category::*;
    let many = Control { min: 1, max: None };
    r.add_builtin("sequence", many, "Tick children in order; fail on the first failure (restarting from the first child next time).", vec![]);
    r.add_builtin("sequence_with_memory", many, "Like sequence, but after a failure resume at the failed child instead of the first.", vec![]);
    r.add_builtin("reactive_sequence", many, "Re-tick all children from the first on every tick; a running child halts the others.", vec![]);
    r.add_builtin("fallback", many, "Tick children in order until one succeeds.", vec![]);
    r.add_builtin("reactive_fallback", many, "Re-tick children from the first on every tick; a higher-priority success preempts a running child.", vec![]);
    r.add_builtin(
        "parallel",
        many,
        "Tick all children; succeed when success_count succeeded, fail when failure_count failed (negative: relative to the number of children, -1 = all).",
        vec![
            int("success_count", Some("-1"), "successes needed (-1 = all children)"),
            int("failure_count", Some("1"), "failures that fail the node"),
        ],
    );
    r.add_builtin("if_then_else", Control { min: 2, max: Some(3) }, "Condition, then-branch, optional else-branch; the condition is not re-checked while a branch runs.", vec![]);
    r.add_builtin("while_do_else", Control { min: 2, max: Some(3) }, "Reactive: re-check the condition every tick; run the do-branch while it holds, else the else-branch.", vec![]);
    r.add_builtin(
        "recovery",
        Control { min: 2, max: Some(2) },
        "Nav2 RecoveryNode: run the task; on failure run the recovery and, if it succeeds, the task again, up to `retries` times.",
        vec![int("retries", Some("1"), "recoveries allowed before failing")],
    );
    r.add_builtin(
        "try_catch",
        Control { min: 2, max: None },
        "Run the children but the last as a sequence; if one fails (or the node is halted while running them) run the last child (catch) for cleanup, then fail.",
        vec![
            PortSpec::typed("catch_on_halt", Direction::In, PortType::Bool).default("true").doc("also run the catch child when halted"),
            PortSpec::typed("halt_timeout", Direction::In, PortType::Duration).default("5s").doc("deadline for the catch child after a halt"),
        ],
    );
    r.add_builtin("inverter", Decorator, "Success becomes failure and failure success.", vec![]);
    r.add_builtin("force_success", Decorator, "Finish with success whatever the child returned.", vec![]);
    r.add_builtin("force_failure", Decorator, "Finish with failure whatever the child returned.", vec![]);
    r.add_builtin(
        "retry",
        Decorator,
        "Run the child until it succeeds, at most max_attempts times, with an optional delay and back-off between attempts.",
        vec![
            int("max_attempts", None, "attempts before failing (-1 = forever)"),
            PortSpec::typed("delay", Direction::In, PortType::Duration).default("0s").doc("wait before the second attempt"),
            PortSpec::typed("backoff", Direction::In, PortType::Float).default("1.0").doc("delay multiplier after each failed attempt"),
            PortSpec::typed("max_delay", Direction::In, PortType::Duration).optional().doc("upper bound of the delay"),
            PortSpec::typed("attempt", Direction::Out, PortType::Int).doc("current attempt number (1-based), written before each attempt"),
        ],
    );
    r.add_builtin("repeat", Decorator, "Run the child num_cycles times while it succeeds (-1 = forever).", vec![int("num_cycles", None, "cycles (-1 = forever)")]);
    r.add_builtin(
        "timeout",
        Decorator,
        "Halt the child and fail if it has not finished within duration.",
        vec![PortSpec::typed("duration", Direction::In, PortType::Duration).doc("time allowed")],
    );
    r.add_builtin(
        "delay",
        Decorator,
        "Wait duration, then run the child.",
        vec![PortSpec::typed("duration", Direction::In, PortType::Duration).doc("time to wait")],
    );
    r.add_builtin("run_once", Decorator, "Run the child once; later ticks return its first result.", vec![]);
    r.add_builtin("keep_running_until_failure", Decorator, "Re-run the child while it succeeds; fail when it fails.", vec![]);
    r.add_builtin(
        "subtree",
        Subtree,
        "Run another tree of the library in its own blackboard scope; `ports` maps its keys to this tree's keys or literals.",
        vec![],
    );
    crate::leaves::register(r);
}
