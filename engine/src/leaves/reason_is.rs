//! `reason_is`: succeeds when a reason code (written by `failure_reason`) is one of `codes`.
//!
//! The codes are checked when the tree is loaded: a code no node registered is an error with
//! the nearest known one ("did you mean"), so a typo cannot silently turn a recovery branch
//! off. An unset `code` fails the condition. BehaviorTree.CPP v4 has no such node.

use crate::error::ActionError;
use crate::ports::{Direction, PortSpec, Ports};
use crate::registry::NodeSpec;
use crate::value::PortType;

pub(crate) fn spec() -> NodeSpec {
    NodeSpec::condition("reason_is", "Succeed when `code` (from failure_reason) is one of `codes`.")
        .port(PortSpec::typed("code", Direction::In, PortType::String).unset_ok().doc("the reason code, e.g. `{why}`; unset fails"))
        .port(PortSpec::typed("codes", Direction::In, PortType::List(Box::new(PortType::String))).reason_codes().doc("the codes to match (registered reason codes)"))
        .with_condition(|_| {
            Ok(Box::new(|p: &Ports| -> Result<bool, ActionError> {
                let Some(code) = p.get_opt::<String>("code")? else { return Ok(false) };
                let codes: Vec<String> = p.get("codes")?;
                Ok(codes.contains(&code))
            }))
        })
}
