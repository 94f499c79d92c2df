//! `subtree`: runs another tree of the library in its own blackboard scope.
//!
//! Written `subtree: NAME` or `subtree: {tree: NAME, ports: {...}, autoremap: false}`; the
//! builder (`build/subtree.rs`) expands the called tree under this node and gives it its own
//! scope, `ports:` mapping its keys to the caller's keys or to literals (docs/tree-format.md,
//! "Subtrees and scopes"). At run time the node is its one child: it ticks it and reports its
//! status. Like BehaviorTree.CPP v4 `SubTree` (whose `_autoremap` is `autoremap` here).

use crate::graph;
use crate::kind::Kind;
use crate::registry::{Category, NodeSpec};
use crate::tree_core::{TickResult, TreeCore};

pub(crate) fn spec() -> NodeSpec {
    NodeSpec::builtin(
        "subtree",
        Category::Subtree,
        "Run another tree of the library in its own blackboard scope; `ports` maps its keys to this tree's keys or literals.",
        |_| Kind::Subtree,
    )
    .graph(graph::SUBTREE)
}

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    let c = tree.child(id, 0);
    tree.tick(c)
}
