//! `wait`: succeeds after `duration`.
//!
//! An action on the tree's clock (the backend's time, docs/tree-format.md "Time"): it reports
//! `Running` meanwhile, and a halt cancels the wait.
//! BehaviorTree.CPP v4 calls it `Sleep` (port `msec`).

use std::time::Duration;

use crate::action::FnAction;
use crate::ports::{Direction, PortSpec};
use crate::registry::NodeSpec;
use crate::status::Status;
use crate::value::PortType;

pub(crate) fn spec() -> NodeSpec {
    NodeSpec::action("wait", "Succeed after `duration`.")
        .port(PortSpec::typed("duration", Direction::In, PortType::Duration).doc("time to wait"))
        .with_action(|cfg| {
            let clock = cfg.clock.clone();
            Ok(Box::new(FnAction::new(move |ports: crate::Ports| {
                let clock = clock.clone();
                async move {
                    let d: Duration = ports.get("duration")?;
                    clock.sleep(d).await;
                    Ok(Status::Success)
                }
            })))
        })
}
