//! Control nodes: several children, one policy each; one file per node, after
//! BehaviorTree.CPP's `src/controls/`. Each file holds the node's spec (`spec`), its state
//! (`State`, if it has one) and its `tick`.

pub(crate) mod fallback;
pub(crate) mod if_then_else;
pub(crate) mod parallel;
pub(crate) mod reactive_fallback;
pub(crate) mod reactive_sequence;
pub(crate) mod recovery;
pub(crate) mod sequence;
pub(crate) mod sequence_with_memory;
pub(crate) mod try_catch;
pub(crate) mod while_do_else;
