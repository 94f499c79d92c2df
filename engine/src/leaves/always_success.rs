//! `always_success`: succeeds at once.
//!
//! A condition with no ports, built into the engine as a constant so that ticking it costs no
//! call. Same as BehaviorTree.CPP v4 `AlwaysSuccess`.

use crate::kind::Kind;
use crate::registry::{Category, NodeSpec};
use crate::status::Status;

pub(crate) fn spec() -> NodeSpec {
    NodeSpec::builtin("always_success", Category::Condition, "Succeed at once.", |_| Kind::Constant(Status::Success))
}
