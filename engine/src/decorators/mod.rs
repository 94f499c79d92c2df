//! Decorators: one child, one rule each.

pub(crate) mod delay;
pub(crate) mod invert_force;
pub(crate) mod keep_running;
pub(crate) mod repeat;
pub(crate) mod retry;
pub(crate) mod run_once;
pub(crate) mod timeout;
