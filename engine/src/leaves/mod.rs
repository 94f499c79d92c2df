//! Built-in leaves: always_success, always_failure, wait, set, check, log.

mod check;
mod log;
mod set;
mod wait;

use crate::registry::{NodeSpec, Registry};

pub(crate) fn register(r: &mut Registry) {
    r.add_condition(NodeSpec::condition("always_success", "Succeed at once."), |_| Ok(Box::new(|_: &crate::Ports| Ok(true))));
    r.add_condition(NodeSpec::condition("always_failure", "Fail at once."), |_| Ok(Box::new(|_: &crate::Ports| Ok(false))));
    wait::register(r);
    set::register(r);
    check::register(r);
    log::register(r);
}
