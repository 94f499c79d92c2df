//! `log`: write a message (and optionally a key's value) to the log; succeeds.

use crate::error::ActionError;
use crate::ports::{Direction, PortSpec, Ports};
use crate::registry::{NodeSpec, Registry};
use crate::value::PortType;

pub(crate) fn register(r: &mut Registry) {
    let spec = NodeSpec::condition("log", "Log `message` (and `value` when given); succeeds.")
        .port(PortSpec::typed("message", Direction::In, PortType::String).doc("text to log"))
        .port(PortSpec::typed("value", Direction::In, PortType::Any).optional().doc("a value to show, e.g. `{attempt}`"))
        .port(PortSpec::typed("level", Direction::In, PortType::String).default("info").doc("info, warn or error"));
    r.add_condition(spec, |_| {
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
    });
}
