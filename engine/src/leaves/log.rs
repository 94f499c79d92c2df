//! `log`: writes a message, and optionally a value, to the log, and succeeds.
//!
//! The message goes to `tracing` (target `reel::log`) at `level` (info, warn or error) with
//! the node path. BehaviorTree.CPP v4 has no such node.

use crate::error::ActionError;
use crate::ports::{Direction, PortSpec, Ports};
use crate::registry::NodeSpec;
use crate::value::PortType;

pub(crate) fn spec() -> NodeSpec {
    NodeSpec::condition("log", "Log `message` (and `value` when given); succeeds.")
        .port(PortSpec::typed("message", Direction::In, PortType::String).doc("text to log"))
        .port(PortSpec::typed("value", Direction::In, PortType::Any).optional().doc("a value to show, e.g. `{attempt}`"))
        .port(PortSpec::typed("level", Direction::In, PortType::String).default("info").doc("info, warn or error"))
        .with_condition(|_| {
            Ok(Box::new(|p: &Ports| -> Result<bool, ActionError> {
                let msg: String = p.get("message")?;
                let level: String = p.get("level")?;
                let text = match p.get_value("value")? {
                    Some(v) => format!("{msg} {}", v.display()),
                    None => msg,
                };
                match level.as_str() {
                    "error" => tracing::error!(target: "reel::log", node = p.node_path(), "{text}"),
                    "warn" => tracing::warn!(target: "reel::log", node = p.node_path(), "{text}"),
                    _ => tracing::info!(target: "reel::log", node = p.node_path(), "{text}"),
                }
                Ok(true)
            }))
        })
}
