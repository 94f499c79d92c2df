//! `timeout` (BehaviorTree.CPP v4 `Timeout`): halt the child and fail if it has not finished
//! within `duration` of its start.

use std::time::Duration;

use crate::status::Status;
use crate::tree_core::{Kind, TickResult, TreeCore};

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    let mut timer = match tree.kind(id) {
        Kind::Timeout { timer } => timer.take(),
        _ => unreachable!(),
    };
    if timer.is_none() {
        let d: Duration = tree.nodes[id].ports.get("duration").map_err(|e| Box::new(e.into()))?;
        timer = Some(Box::pin(tokio::time::sleep(d)));
    }
    let mut t = timer.unwrap();
    if tree.poll_timer(&mut t) {
        tree.emit_note(id, "timed out: halting the child");
        let c = tree.child(id, 0);
        tree.halt(c);
        return Ok(Status::Failure);
    }
    let c = tree.child(id, 0);
    let st = tree.tick(c)?;
    if st == Status::Running {
        if let Kind::Timeout { timer } = tree.kind(id) {
            *timer = Some(t);
        }
    } else {
        tree.halt(c);
    }
    Ok(st)
}
