//! Control nodes: several children, one policy each (one file per node, after
//! BehaviorTree.CPP's `src/controls/`).

pub(crate) mod fallback;
pub(crate) mod if_then_else;
pub(crate) mod parallel;
pub(crate) mod reactive;
pub(crate) mod recovery;
pub(crate) mod sequence;
pub(crate) mod try_catch;
pub(crate) mod while_do_else;
