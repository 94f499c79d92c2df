//! Built-in leaves: one file per node. `always_success` and `always_failure` are constants of
//! the engine; `wait`, `set`, `check`, `reason_is` and `log` are an action and conditions written like any
//! registered skill (a spec with ports and a factory).

pub(crate) mod always_failure;
pub(crate) mod always_success;
pub(crate) mod check;
pub(crate) mod log;
pub(crate) mod reason_is;
pub(crate) mod set;
pub(crate) mod wait;
