//! `set`: writes a value (a literal or another key's value) to a blackboard key, and succeeds.
//!
//! A condition with an output port `key` and an input `value`; a `value` bound to a key that is
//! not set is a fatal error naming the node. BehaviorTree.CPP v4 calls it `SetBlackboard`
//! (ports `value`, `output_key`).

use crate::error::ActionError;
use crate::ports::{Direction, PortSpec, Ports};
use crate::registry::NodeSpec;
use crate::value::PortType;

pub(crate) fn spec() -> NodeSpec {
    NodeSpec::condition("set", "Write `value` to the key bound to `key`; succeeds.")
        .port(PortSpec::typed("key", Direction::Out, PortType::Any).doc("the key to write, e.g. `{count}`"))
        .port(PortSpec::typed("value", Direction::In, PortType::Any).doc("the value (a literal or `{other_key}`)"))
        .with_condition(|_| {
            Ok(Box::new(|p: &Ports| -> Result<bool, ActionError> {
                let v = p.get_value("value")?.ok_or_else(|| ActionError::fatal(format!("{}: `value` is not set", p.node_path())))?;
                p.set_value("key", v)?;
                Ok(true)
            }))
        })
}
