//! `parallel` (BehaviorTree.CPP v4 `Parallel`): tick all children; succeed when
//! `success_count` of them succeeded, fail when `failure_count` failed (or success became
//! impossible). Negative counts are relative to the number of children: -1 = all.
//! Defaults: success_count -1, failure_count 1. Finished children are not ticked again;
//! when the node finishes, the children still running are halted.

use crate::status::Status;
use crate::tree_core::{Kind, TickResult, TreeCore};

fn threshold(t: i64, n: usize) -> usize {
    if t < 0 { (n as i64 + t + 1).max(0) as usize } else { t as usize }
}

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    let n = tree.child_count(id);
    let ports = tree.nodes[id].ports.clone();
    let need_s = threshold(ports.get::<i64>("success_count").map_err(|e| Box::new(e.into()))?, n);
    let need_f = threshold(ports.get::<i64>("failure_count").map_err(|e| Box::new(e.into()))?, n);
    for i in 0..n {
        let done = match tree.kind(id) {
            Kind::Parallel { done, .. } => done[i],
            _ => unreachable!(),
        };
        if done.is_done() {
            continue;
        }
        let c = tree.child(id, i);
        let st = tree.tick(c)?;
        if let Kind::Parallel { done, successes, failures } = tree.kind(id) {
            match st {
                Status::Success => *successes += 1,
                Status::Failure => *failures += 1,
                _ => {}
            }
            done[i] = st;
        }
    }
    let (s, f) = match tree.kind(id) {
        Kind::Parallel { successes, failures, .. } => (*successes, *failures),
        _ => unreachable!(),
    };
    let result = if s >= need_s {
        Status::Success
    } else if f >= need_f.max(1) || n - f < need_s {
        Status::Failure
    } else {
        return Ok(Status::Running);
    };
    tree.halt_children(id, 0);
    tree.reset_kind(id);
    Ok(result)
}
