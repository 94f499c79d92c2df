//! Stable reason codes of failures the engine itself produces. A failure carries a code beside
//! its human message ([`crate::ActionError::code`]); traces write it as `code`, and test
//! expectations (`reason:` in `reel test` files) match a code exactly or a message by a
//! substring. Skills add their own codes the same way and register them
//! ([`crate::Registry::add_reason_codes`]) so trees that name a code are checked at load time.

/// An input port's key had no value when the node read it.
pub const MISSING_INPUT: &str = "missing_input";
/// A `timeout` halted its child.
pub const TIMEOUT: &str = "timeout";
/// A substituted node failed as its rule said.
pub const SUBSTITUTED: &str = "substituted";

/// The engine's codes with what each means.
pub const ENGINE_CODES: &[(&str, &str)] = &[
    (MISSING_INPUT, "an input port's key had no value"),
    (TIMEOUT, "a `timeout` halted its child (or a command did not finish in time)"),
    (SUBSTITUTED, "a substituted node failed as its rule said"),
];
