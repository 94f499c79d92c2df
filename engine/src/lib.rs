//! reel-engine: the behaviour-tree runtime of reel. Knows nothing about robots.
//!
//! - Trees are written in YAML ([`loader`], [`build`]; format in docs/tree-format.md) and
//!   checked at load time: node types, ports, key types, subtrees, includes ([`check`]).
//! - Controls and decorators follow BehaviorTree.CPP v4 where names match, plus Nav2's
//!   `recovery` and a `try_catch` whose catch also runs on halt.
//! - Leaves are async [`Action`]s (tokio futures polled in place, halted by dropping the
//!   future and awaiting a bounded cleanup) or synchronous [`Condition`]s, registered by name
//!   in a [`Registry`] with typed [`PortSpec`]s.
//! - Actions declare resources; two running actions never hold the same one ([`resources`]).
//! - Observability: [`observe::TraceWriter`] (JSON lines), per-node statistics, live views.
//!
//! ```no_run
//! # async fn demo() -> Result<(), Box<dyn std::error::Error>> {
//! use reel_engine::{BuildOptions, Library, Registry};
//! let lib = Library::load_files(&["trees/demo.yaml"]);
//! let (mut tree, _warnings) = reel_engine::build(&lib, &Registry::default(), &BuildOptions::default())?;
//! let outcome = tree.run().await?;
//! println!("{}", outcome.status);
//! # Ok(()) }
//! ```

pub mod action;
pub mod blackboard;
pub mod build;
mod builtins;
mod controls;
mod decorators;
pub mod diagnostic;
pub mod error;
pub mod graph;
mod kind;
mod leaves;
pub mod loader;
pub mod observe;
pub mod ports;
pub mod registry;
pub mod resources;
pub mod schema;
pub mod status;
pub mod substitute;
pub mod tree;
mod tree_core;
pub mod value;
pub mod yaml;

pub use action::{Action, ActionFuture, Condition, FnAction, HaltFuture};
pub use blackboard::Blackboard;
pub use build::{BuildOptions, build, check};
pub use diagnostic::{Diagnostic, Severity};
pub use error::{ActionError, EngineError, NodeError};
pub use loader::{Library, LoadError};
pub use observe::{Observer, TraceWriter, Transition};
pub use ports::{Direction, PortSpec, Ports};
pub use registry::{Category, NodeConfig, NodeSpec, Registry};
pub use tree::{RunOptions, RunOutcome, Tree};
/// The former name of [`tree`], kept so `reel_engine::runner::NodeView` still resolves.
pub use tree as runner;
pub use status::Status;
pub use substitute::Substitution;
pub use tree_core::{NodeInfo, ResourceRef};
pub use value::{Pose, PortType, PortValue, Value};

/// Loads a tree from YAML text and builds it with `registry` (for tests and embedded trees).
pub fn tree_from_str(text: &str, registry: &Registry) -> Result<Tree, LoadError> {
    let lib = Library::load_str("<string>", text);
    build(&lib, registry, &BuildOptions::default()).map(|(t, _)| t)
}
