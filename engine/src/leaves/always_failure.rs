//! `always_failure`: fails at once.
//!
//! A condition with no ports, built into the engine as a constant so that ticking it costs no
//! call. Same as BehaviorTree.CPP v4 `AlwaysFailure`.

use crate::kind::Kind;
use crate::registry::{Category, NodeSpec};
use crate::status::Status;

pub(crate) fn spec() -> NodeSpec {
    NodeSpec::builtin("always_failure", Category::Condition, "Fail at once.", |_| Kind::Constant(Status::Failure))
}
