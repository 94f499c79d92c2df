//! `force_failure`: fails when its child finishes, whatever the child returned.
//!
//! `Running` passes through. Same as BehaviorTree.CPP v4 `ForceFailure`.

use crate::decorators::map_child;
use crate::graph;
use crate::kind::Kind;
use crate::registry::{Category, NodeSpec};
use crate::status::Status;
use crate::tree_core::{TickResult, TreeCore};

pub(crate) fn spec() -> NodeSpec {
    NodeSpec::builtin("force_failure", Category::Decorator, "Finish with failure whatever the child returned.", |_| Kind::ForceFailure).graph(graph::DECORATOR)
}

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    map_child(tree, id, |_| Status::Failure)
}
