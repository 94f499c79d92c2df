//! The built-in nodes: one plain list of their node files' `spec` functions, in the order of
//! the node catalogue of docs/tree-format.md (a test keeps the two in agreement).
//!
//! Each spec says everything the registry, the builder and `reel graph` need: name, category,
//! documentation, ports with defaults, how to make the state of an instance, and the graph
//! style. To add a node: write its file (in `controls/`, `decorators/` or `leaves/`), add its
//! `spec` here and its variant to [`crate::kind::Kind`].

use crate::registry::NodeSpec;
use crate::{controls, decorators, leaves};

const BUILTINS: &[fn() -> NodeSpec] = &[
    controls::sequence::spec,
    controls::sequence_with_memory::spec,
    controls::reactive_sequence::spec,
    controls::fallback::spec,
    controls::reactive_fallback::spec,
    controls::parallel::spec,
    controls::if_then_else::spec,
    controls::while_do_else::spec,
    controls::recovery::spec,
    controls::try_catch::spec,
    decorators::inverter::spec,
    decorators::force_success::spec,
    decorators::force_failure::spec,
    decorators::retry::spec,
    decorators::repeat::spec,
    decorators::timeout::spec,
    decorators::failure_reason::spec,
    decorators::delay::spec,
    decorators::run_once::spec,
    decorators::keep_running_until_failure::spec,
    decorators::subtree::spec,
    leaves::always_success::spec,
    leaves::always_failure::spec,
    leaves::wait::spec,
    leaves::set::spec,
    leaves::check::spec,
    leaves::reason_is::spec,
    leaves::log::spec,
];

/// The spec of every built-in node, in catalogue order.
pub(crate) fn specs() -> impl Iterator<Item = NodeSpec> {
    BUILTINS.iter().map(|spec| spec())
}
