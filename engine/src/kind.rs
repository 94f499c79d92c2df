//! [`Kind`]: what a node of the arena is, with its per-execution state, and the dispatch of
//! tick, halt and reset to the node's file.
//!
//! One variant per built-in node (its state type is the `State` of its node file) plus the
//! registered leaves. The dispatch is a plain `match` that calls the node file's functions:
//! no virtual call, no allocation, which keeps a tick cheap (see `benches/tick.rs`). A new
//! built-in node needs a variant here and an arm in [`tick`] (and in [`reset`] if it has state,
//! in [`halt`] if its halt is not the usual one), besides its file and its line in
//! `builtins.rs`.

use crate::action::Condition;
use crate::controls::{fallback, if_then_else, parallel, reactive_fallback, reactive_sequence, recovery, sequence, sequence_with_memory, try_catch, while_do_else};
use crate::decorators::{delay, failure_reason, force_failure, force_success, inverter, keep_running_until_failure, repeat, retry, run_once, subtree, timeout};
use crate::status::Status;
use crate::tree_core::{ActionSlot, TickResult, TreeCore};

pub(crate) enum Kind {
    Sequence(sequence::State),
    SequenceWithMemory(sequence::State),
    ReactiveSequence,
    Fallback(sequence::State),
    ReactiveFallback,
    Parallel(parallel::State),
    IfThenElse(if_then_else::State),
    WhileDoElse,
    Recovery(recovery::State),
    TryCatch(try_catch::State),
    Inverter,
    ForceSuccess,
    ForceFailure,
    Retry(retry::State),
    Repeat(repeat::State),
    Timeout(timeout::State),
    FailureReason(failure_reason::State),
    Delay(delay::State),
    RunOnce(run_once::State),
    KeepRunningUntilFailure,
    Subtree,
    /// `always_success` / `always_failure`: built in so they cost no call.
    Constant(Status),
    /// A registered condition.
    Condition(Box<dyn Condition>),
    /// A registered action (or a substituted node).
    Action(Box<ActionSlot>),
}

/// Ticks node `id` according to its kind, counting a new execution when it starts from idle
/// (counted here rather than in the caller so the tick indexes the arena once: measurably
/// cheaper per node).
pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    let n = &mut tree.nodes[id];
    if n.status == Status::Idle {
        n.executions += 1;
    }
    match &n.kind {
        Kind::Constant(s) => Ok(*s),
        Kind::Sequence(_) => sequence::tick(tree, id),
        Kind::SequenceWithMemory(_) => sequence_with_memory::tick(tree, id),
        Kind::ReactiveSequence => reactive_sequence::tick(tree, id),
        Kind::Fallback(_) => fallback::tick(tree, id),
        Kind::ReactiveFallback => reactive_fallback::tick(tree, id),
        Kind::Parallel(_) => parallel::tick(tree, id),
        Kind::IfThenElse(_) => if_then_else::tick(tree, id),
        Kind::WhileDoElse => while_do_else::tick(tree, id),
        Kind::Recovery(_) => recovery::tick(tree, id),
        Kind::TryCatch(_) => try_catch::tick(tree, id),
        Kind::Inverter => inverter::tick(tree, id),
        Kind::ForceSuccess => force_success::tick(tree, id),
        Kind::ForceFailure => force_failure::tick(tree, id),
        Kind::Retry(_) => retry::tick(tree, id),
        Kind::Repeat(_) => repeat::tick(tree, id),
        Kind::Timeout(_) => timeout::tick(tree, id),
        Kind::FailureReason(_) => failure_reason::tick(tree, id),
        Kind::Delay(_) => delay::tick(tree, id),
        Kind::RunOnce(_) => run_once::tick(tree, id),
        Kind::KeepRunningUntilFailure => keep_running_until_failure::tick(tree, id),
        Kind::Subtree => subtree::tick(tree, id),
        Kind::Condition(..) => tree.tick_condition(id),
        Kind::Action(_) => tree.tick_action(id),
    }
}

/// Stops a running node. The usual halt of a control or decorator: clear its state, halt its
/// children.
pub(crate) fn halt(tree: &mut TreeCore, id: usize) {
    match &tree.nodes[id].kind {
        Kind::Action(_) => tree.halt_action(id),
        Kind::TryCatch(_) => try_catch::halt(tree, id),
        Kind::Condition(..) | Kind::Constant(_) => {}
        _ => {
            reset(tree, id);
            tree.halt_children(id, 0);
        }
    }
}

/// Clears the per-execution state of a control or decorator (a finished node going back to
/// idle, or the first step of a halt).
pub(crate) fn reset(tree: &mut TreeCore, id: usize) {
    match &mut tree.nodes[id].kind {
        Kind::Sequence(s) | Kind::Fallback(s) => s.reset(),
        // sequence_with_memory keeps its position across halts (BehaviorTree.CPP v4 too); it
        // starts again from the first child only after it succeeded.
        Kind::Parallel(s) => s.reset(),
        Kind::IfThenElse(s) => s.reset(),
        Kind::Recovery(s) => s.reset(),
        Kind::TryCatch(s) => s.reset(),
        Kind::Retry(s) => s.reset(),
        Kind::Repeat(s) => s.reset(),
        Kind::Timeout(s) => s.reset(),
        Kind::FailureReason(s) => s.reset(),
        Kind::Delay(s) => s.reset(),
        // run_once keeps its result for the node's lifetime; the others have no state.
        _ => {}
    }
}
