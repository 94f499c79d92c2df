//! `set`: write a literal (or another key's value) to a blackboard key.

use crate::error::ActionError;
use crate::ports::{Direction, PortSpec, Ports};
use crate::registry::{NodeSpec, Registry};
use crate::value::PortType;

pub(crate) fn register(r: &mut Registry) {
    let spec = NodeSpec::condition("set", "Write `value` to the key bound to `key`; succeeds.")
        .port(PortSpec::typed("key", Direction::Out, PortType::Any).doc("the key to write, e.g. `{count}`"))
        .port(PortSpec::typed("value", Direction::In, PortType::Any).doc("the value (a literal or `{other_key}`)"));
    r.add_condition(spec, |_| {
        Ok(Box::new(|p: &Ports| -> Result<bool, ActionError> {
            let v = p.get_value("value")?.ok_or_else(|| ActionError::fatal(format!("{}: `value` is not set", p.node_path())))?;
            p.set_value("key", v)?;
            Ok(true)
        }))
    });
}
