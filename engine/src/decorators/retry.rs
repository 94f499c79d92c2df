//! `retry`: runs its child again after each failure until it succeeds, at most
//! `max_attempts` times (-1 = forever).
//!
//! This is BehaviorTree.CPP v4 `RetryUntilSuccessful` (whose `num_attempts` is `max_attempts`
//! here), extended: an optional `delay` between attempts multiplied by `backoff` after each failure
//! (capped by `max_delay`), and the current attempt number (1-based) written to the `attempt`
//! output before each attempt, so the child can read it. Without a delay, a child that fails at
//! once is retried within the same tick (as BehaviorTree.CPP does), except with
//! `max_attempts: -1`, where the node yields (reports `Running` and asks for another tick) after
//! every failed attempt so an endless retry can still be halted.

use std::time::Duration;

use crate::graph;
use crate::kind::Kind;
use crate::registry::{Category, NodeSpec};
use crate::ports::{Direction, PortSpec};
use crate::status::Status;
use crate::tree_core::{TickResult, Timer, TreeCore};
use crate::value::PortType;

pub(crate) fn spec() -> NodeSpec {
    NodeSpec::builtin(
        "retry",
        Category::Decorator,
        "Run the child until it succeeds, at most max_attempts times, with an optional delay and back-off between attempts.",
        |_| Kind::Retry(State::default()),
    )
    .port(PortSpec::typed("max_attempts", Direction::In, PortType::Int).range(-1.0, f64::INFINITY).doc("attempts before failing (-1 = forever)"))
    .port(PortSpec::typed("delay", Direction::In, PortType::Duration).default("0s").doc("wait before the second attempt"))
    .port(PortSpec::typed("backoff", Direction::In, PortType::Float).default("1.0").range(0.0, 1e6).doc("delay multiplier after each failed attempt"))
    .port(PortSpec::typed("max_delay", Direction::In, PortType::Duration).optional().doc("upper bound of the delay"))
    .port(PortSpec::typed("attempt", Direction::Out, PortType::Int).doc("current attempt number (1-based), written before each attempt"))
    .graph(graph::DECORATOR)
}

/// The attempts of this execution and the wait before the next one.
#[derive(Default)]
pub(crate) struct State {
    /// Failed attempts so far.
    failed: u32,
    /// The attempt number written for the attempt in progress (0 = none yet).
    announced: u32,
    next_delay: Option<Duration>,
    timer: Timer,
}

impl State {
    pub(crate) fn reset(&mut self) {
        *self = State::default();
    }
}

fn st(tree: &mut TreeCore, id: usize) -> &mut State {
    match tree.kind(id) {
        Kind::Retry(s) => s,
        _ => unreachable!(),
    }
}

/// The delay after `d`: times `backoff`, bounded by `max_delay` and by the longest duration a
/// tree may hold (docs/limits.md) before it is made a duration, so no back-off overflows.
fn next_delay(d: Duration, backoff: f64, max_delay: Option<Duration>) -> Duration {
    let ceiling = max_delay.map(|m| m.as_secs_f64()).unwrap_or(f64::INFINITY).min(crate::limits::MAX_DURATION_S);
    let next = (d.as_secs_f64() * backoff.max(0.0)).min(ceiling);
    Duration::try_from_secs_f64(next).unwrap_or(Duration::ZERO)
}

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    let ports = tree.nodes[id].ports.clone();
    let read = || -> Result<(i64, Duration, f64, Option<Duration>), crate::error::NodeError> {
        Ok((ports.get("max_attempts")?, ports.get("delay")?, ports.get("backoff")?, ports.get_opt("max_delay")?))
    };
    let (max, delay, backoff, max_delay) = match read() {
        Ok(v) => v,
        Err(e) => return tree.input_error(id, e),
    };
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
            if let Err(e) = ports.set_value("attempt", crate::value::Value::Int(attempt as i64)) {
                return tree.input_error(id, e);
            }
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
                    s.next_delay = Some(next_delay(d, backoff, max_delay));
                    let timer = tree.timer(d);
                    st(tree, id).timer = Some(timer);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn back_off_is_bounded_before_it_becomes_a_duration() {
        let ms = Duration::from_millis;
        let day = Duration::from_secs_f64(crate::limits::MAX_DURATION_S);
        // (delay, backoff, max_delay, next)
        let cases = [
            (ms(100), 2.0, None, ms(200)),
            (ms(100), 2.0, Some(ms(150)), ms(150)),
            (ms(1), 1e30, None, day),
            (ms(1), 1e30, Some(ms(500)), ms(500)),
            (day, 1e6, None, day),
            (ms(100), f64::INFINITY, None, day),
            (ms(100), f64::NAN, None, Duration::ZERO),
            (ms(100), 0.0, None, Duration::ZERO),
        ];
        for (d, backoff, max, want) in cases {
            assert_eq!(next_delay(d, backoff, max), want, "{d:?} × {backoff} (max {max:?})");
        }
    }
}
