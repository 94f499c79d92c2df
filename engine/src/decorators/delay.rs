//! `delay` (BehaviorTree.CPP v4 `Delay`): wait `duration`, then run the child and report
//! its status.

use std::time::Duration;

use crate::status::Status;
use crate::tree_core::{Kind, TickResult, TreeCore};

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    let (mut timer, elapsed) = match tree.kind(id) {
        Kind::Delay { timer, elapsed } => (timer.take(), *elapsed),
        _ => unreachable!(),
    };
    if !elapsed {
        if timer.is_none() {
            let d: Duration = tree.nodes[id].ports.get("duration").map_err(|e| Box::new(e.into()))?;
            timer = Some(Box::pin(tokio::time::sleep(d)));
        }
        let mut t = timer.unwrap();
        if !tree.poll_timer(&mut t) {
            if let Kind::Delay { timer, .. } = tree.kind(id) {
                *timer = Some(t);
            }
            return Ok(Status::Running);
        }
        if let Kind::Delay { elapsed, .. } = tree.kind(id) {
            *elapsed = true;
        }
    }
    let c = tree.child(id, 0);
    let st = tree.tick(c)?;
    if st != Status::Running {
        tree.halt(c);
        tree.reset_kind(id);
    }
    Ok(st)
}
