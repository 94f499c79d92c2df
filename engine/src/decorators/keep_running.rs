//! `keep_running_until_failure` (BehaviorTree.CPP v4): re-run the child each time it
//! succeeds (reporting `Running`); fail when it fails.

use crate::status::Status;
use crate::tree_core::{TickResult, TreeCore};

pub(crate) fn tick(tree: &mut TreeCore, id: usize) -> TickResult {
    let c = tree.child(id, 0);
    match tree.tick(c)? {
        Status::Running => Ok(Status::Running),
        Status::Success => {
            tree.halt(c);
            tree.retick = true;
            Ok(Status::Running)
        }
        _ => {
            tree.halt(c);
            Ok(Status::Failure)
        }
    }
}
