//! reel-engine: the behaviour-tree runtime of reel. Knows nothing about robots.
//!
//! - Trees are written in YAML ([`loader`], [`build`](mod@build); format in docs/tree-format.md) and
//!   checked at load time: node types, ports, key types, subtrees, includes ([`check`]).
//! - Controls and decorators follow BehaviorTree.CPP v4 where names match, plus Nav2's
//!   `recovery` and a `try_catch` whose catch also runs on halt.
//! - Leaves are async [`Action`]s (tokio futures polled in place, halted by dropping the
//!   future and awaiting a bounded cleanup) or synchronous [`Condition`]s, registered by name
//!   in a [`Registry`] with typed [`PortSpec`]s.
//! - Actions declare resources; two running actions never hold the same one ([`resources`]).
//! - Time is the backend's ([`Clock`]): timers and traces mean the same at any simulation speed.
//! - Observability: [`observe::TraceWriter`] (JSON lines: status changes, blackboard writes,
//!   backend events, halt causes, the end of the run), per-node statistics, live views.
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
//!
//! # Where things live
//!
//! A tree goes from text to running through these modules, in this order:
//!
//! | module | what it holds |
//! |---|---|
//! | [`yaml`] | a YAML document tree that keeps the position of every value |
//! | [`loader`] | tree files: the top-level format, `include:`, the [`Library`] of named trees |
//! | [`registry`] | every node type a tree may use ([`NodeSpec`]: ports, docs, factory) and the clock trees built with it run on |
//! | [`clock`] | the [`Clock`] every timer and trace stamp reads: the backend's time, [`WallClock`] by default |
//! | `builtins.rs` | the one list of built-in nodes, in catalogue order |
//! | [`build`](mod@build) | the builder: library → node arena (node syntax, port binding and scopes, subtrees, substitutions, initial values, type check, data flow) |
//! | `kind.rs` | `Kind`, each node's per-execution state, and the tick/halt/reset dispatch to node files |
//! | `tree_core.rs` | `TreeCore`: the arena, ticking and halting, registered actions and their cleanups |
//! | [`tree`] | the public [`Tree`]: the run loop, statistics, live view, structure |
//! | [`ports`], [`value`], [`blackboard`] | declared and bound ports, typed values and literals, the blackboard |
//! | [`action`], [`resources`] | the leaf traits, and resources held by running actions |
//! | [`observe`], [`graph`], [`schema`] | traces and statistics, Graphviz output, the JSON Schema for editors |
//! | [`diagnostic`], [`error`], [`reason`], [`status`], [`substitute`] | load-time diagnostics, run-time errors, reason codes, tick results, substitution rules |
//! | [`fields`] | reading the fields of other YAML formats (mock scripts, test files) with positions |
//! | [`read`] | reading an input file within the limits: regular files only, a byte cap, UTF-8, no byte order mark |
//! | [`limits`] | the limits on what is read (file bytes, YAML aliases and values, nesting, subtree depth, tree size, numeric flags) |
//!
//! Each built-in node is one file, named for it, holding its spec (name, category, doc, ports
//! with defaults, graph style), its state, its tick and any special halt; its module doc
//! teaches it in one sentence and says how it differs from BehaviorTree.CPP v4.
//!
//! | node file | the node |
//! |---|---|
//! | `controls/sequence.rs` | ticks its children in order and fails at the first failure |
//! | `controls/sequence_with_memory.rs` | a sequence that, after a failure, resumes at the failed child |
//! | `controls/reactive_sequence.rs` | re-ticks its children from the first on every tick |
//! | `controls/fallback.rs` | tries its children in order until one succeeds |
//! | `controls/reactive_fallback.rs` | re-ticks from the first child each tick; a higher-priority success preempts |
//! | `controls/parallel.rs` | ticks all children together; succeeds when enough of them succeeded |
//! | `controls/if_then_else.rs` | runs the second child if the first succeeds, else the third |
//! | `controls/while_do_else.rs` | re-checks the first child every tick; runs the second while it holds, else the third |
//! | `controls/recovery.rs` | runs a task, and on failure a recovery and the task again, `retries` times |
//! | `controls/try_catch.rs` | runs the children but the last as a sequence; on failure or halt runs the last to clean up |
//! | `decorators/inverter.rs` | turns success into failure and failure into success |
//! | `decorators/force_success.rs` | succeeds when the child finishes, whatever it returned |
//! | `decorators/force_failure.rs` | fails when the child finishes, whatever it returned |
//! | `decorators/retry.rs` | runs the child again after each failure, with optional delay and back-off |
//! | `decorators/repeat.rs` | runs the child `num_cycles` times while it succeeds |
//! | `decorators/timeout.rs` | halts the child and fails when it takes longer than `duration` |
//! | `decorators/delay.rs` | waits `duration`, then runs the child |
//! | `decorators/run_once.rs` | runs the child once; later ticks return its first result |
//! | `decorators/keep_running_until_failure.rs` | runs the child again each time it succeeds; fails when it fails |
//! | `decorators/subtree.rs` | runs another tree of the library in its own blackboard scope |
//! | `leaves/always_success.rs`, `leaves/always_failure.rs` | succeed, or fail, at once |
//! | `leaves/wait.rs` | succeeds after `duration` |
//! | `leaves/set.rs` | writes a value to a blackboard key |
//! | `leaves/check.rs` | compares a blackboard key with a value |
//! | `leaves/log.rs` | writes a message to the log |
//!
//! To add a built-in node: write its file, add its `spec` to the list in `builtins.rs`, its
//! variant to `Kind` and its arms to the dispatch in `kind.rs`, and its row to the catalogue
//! in docs/tree-format.md (a test checks that the catalogue and the registry agree).

pub mod action;
pub mod blackboard;
pub mod build;
mod builtins;
pub mod clock;
mod controls;
mod decorators;
pub mod diagnostic;
pub mod error;
pub mod fields;
pub mod graph;
mod kind;
mod leaves;
pub mod limits;
pub mod loader;
pub mod observe;
pub mod ports;
pub mod read;
pub mod reason;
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
pub use clock::{Clock, ClockKind, ClockSleep, WallClock};
pub use build::{BuildOptions, build, check};
pub use diagnostic::{Diagnostic, Severity};
pub use error::{ActionError, EngineError, NodeError};
pub use loader::{Library, LoadError};
pub use observe::{BackendEvent, EventSource, Observer, RunEnd, TraceWriter, Transition, Write};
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
