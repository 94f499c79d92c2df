//! `check`: succeeds when a blackboard key compares to a value by `op` (`==`, `!=`, `<`, `<=`,
//! `>`, `>=`).
//!
//! Numbers compare numerically; a key that is not set fails the check; an unknown `op` is a
//! fatal error. BehaviorTree.CPP v4 has no such node (a `ScriptCondition` does it there).

use crate::error::ActionError;
use crate::ports::{Direction, PortSpec, Ports};
use crate::registry::NodeSpec;
use crate::value::PortType;

/// The comparisons `check` knows.
const OPS: &[&str] = &["==", "!=", "<", "<=", ">", ">="];

pub(crate) fn spec() -> NodeSpec {
    NodeSpec::condition("check", "Succeed when `key` compares to `value` by `op` (default ==).")
        .port(PortSpec::typed("key", Direction::In, PortType::Any).unset_ok().doc("the key to read, e.g. `{attempt}`; unset fails the check"))
        .port(PortSpec::typed("value", Direction::In, PortType::Any).doc("the value to compare with"))
        .port(PortSpec::typed("op", Direction::In, PortType::String).default("==").one_of(OPS).doc("==, !=, <, <=, >, >="))
        .with_condition(|_| {
            Ok(Box::new(|p: &Ports| -> Result<bool, ActionError> {
                let op: String = p.get("op")?;
                let Some(a) = p.get_value("key")? else { return Ok(false) };
                let b = p.get_value("value")?.ok_or_else(|| ActionError::fatal(format!("{}: `value` is not set", p.node_path())))?;
                let ord = match (a.as_f64(), b.as_f64()) {
                    (Some(x), Some(y)) => x.partial_cmp(&y),
                    _ => None,
                };
                use std::cmp::Ordering::*;
                Ok(match op.as_str() {
                    "==" => a.loosely_equals(&b),
                    "!=" => !a.loosely_equals(&b),
                    "<" => ord == Some(Less),
                    "<=" => matches!(ord, Some(Less | Equal)),
                    ">" => ord == Some(Greater),
                    ">=" => matches!(ord, Some(Greater | Equal)),
                    other => return Err(ActionError::fatal(format!("{}: unknown op `{other}` (use ==, !=, <, <=, >, >=)", p.node_path()))),
                })
            }))
        })
}
