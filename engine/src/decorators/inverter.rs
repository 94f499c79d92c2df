//! `inverter`: turns its child's success into failure and failure into success.
//!
//! `Running` passes through. Same as BehaviorTree.CPP v4 `Inverter`.

use crate::decorators::map_child;
use crate::graph;
use crate::kind::Kind;
use crate::registry::{Category, NodeSpec};
use crate::status::Status;
use crate::tree_core::{TickResult, TreeCore};

pub(crate) fn spec() -> NodeSpec {
    NodeSpec::builtin("inverter", Category::Decorator, "Success becomes failure and failure success.", |_| Kind::Inverter).graph(graph::DECORATOR)
}

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    map_child(tree, id, |st| if st == Status::Success { Status::Failure } else { Status::Success })
}
