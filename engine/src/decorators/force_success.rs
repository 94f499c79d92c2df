//! `force_success`: succeeds when its child finishes, whatever the child returned.
//!
//! `Running` passes through. Same as BehaviorTree.CPP v4 `ForceSuccess`.

use crate::decorators::map_child;
use crate::graph;
use crate::kind::Kind;
use crate::registry::{Category, NodeSpec};
use crate::status::Status;
use crate::tree_core::{TickResult, TreeCore};

pub(crate) fn spec() -> NodeSpec {
    NodeSpec::builtin("force_success", Category::Decorator, "Finish with success whatever the child returned.", |_| Kind::ForceSuccess).graph(graph::DECORATOR)
}

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    map_child(tree, id, |_| Status::Success)
}
