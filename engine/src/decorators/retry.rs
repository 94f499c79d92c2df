//! `retry` (BehaviorTree.CPP v4 `RetryUntilSuccessful`, extended): run the child until it
//! succeeds, at most `max_attempts` times (-1 = forever).
//!
//! Extensions: an optional `delay` between attempts multiplied by `backoff` after each failure
//! (capped by `max_delay`), and the current attempt number (1-based) written to the `attempt`
//! output before each attempt, so the child can read it. Without a delay, a child that fails at
//! once is retried within the same tick (as BehaviorTree.CPP does), except with
//! `max_attempts: -1`, where the node yields (reports `Running` and asks for another tick) after
//! every failed attempt so an endless retry can still be halted.

use std::time::Duration;

use crate::status::Status;
use crate::tree_core::{Kind, TickResult, Timer, TreeCore};

#[derive(Default)]
pub(crate) struct RetryState {
    /// Failed attempts so far.
    failed: u32,
    /// The attempt number written for the attempt in progress (0 = none yet).
    announced: u32,
    next_delay: Option<Duration>,
    timer: Timer,
}

impl RetryState {
    pub(crate) fn reset(&mut self) {
        *self = RetryState::default();
    }
}

fn st(tree: &mut TreeCore, id: usize) -> &mut RetryState {
    match tree.kind(id) {
        Kind::Retry(s) => s,
        _ => unreachable!(),
    }
}

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    let ports = tree.nodes[id].ports.clone();
    let e = |e: crate::error::NodeError| Box::new(e.into());
    let max: i64 = ports.get("max_attempts").map_err(e)?;
    let delay: Duration = ports.get("delay").map_err(e)?;
    let backoff: f64 = ports.get("backoff").map_err(e)?;
    let max_delay: Option<Duration> = ports.get_opt("max_delay").map_err(e)?;
    loop {
        // Waiting between attempts?
        if let Some(mut t) = st(tree, id).timer.take()
            && !tree.poll_timer(&mut t) {
                st(tree, id).timer = Some(t);
                return Ok(Status::Running);
            }
        let s = st(tree, id);
        let attempt = s.failed + 1;
        if s.announced != attempt {
            s.announced = attempt;
            ports.set_value("attempt", crate::value::Value::Int(attempt as i64)).map_err(e)?;
        }
        let c = tree.child(id, 0);
        match tree.tick(c)? {
            Status::Running => return Ok(Status::Running),
            Status::Success => {
                tree.halt(c);
                st(tree, id).reset();
                return Ok(Status::Success);
            }
            _ => {
                tree.halt(c);
                let s = st(tree, id);
                s.failed += 1;
                if max >= 0 && s.failed as i64 >= max {
                    s.reset();
                    return Ok(Status::Failure);
                }
                let d = s.next_delay.unwrap_or(delay);
                if !d.is_zero() {
                    let mut next = d.mul_f64(backoff.max(0.0));
                    if let Some(m) = max_delay {
                        next = next.min(m);
                    }
                    s.next_delay = Some(next);
                    s.timer = Some(Box::pin(tokio::time::sleep(d)));
                    // Poll now so the timer registers its wake-up.
                    continue;
                }
                if max < 0 {
                    tree.retick = true;
                    return Ok(Status::Running);
                }
            }
        }
    }
}
