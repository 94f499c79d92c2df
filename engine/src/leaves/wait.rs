//! `wait`: an action that succeeds after `duration` (tokio timer; halting cancels it).

use std::time::Duration;

use crate::action::FnAction;
use crate::ports::{Direction, PortSpec};
use crate::registry::{NodeSpec, Registry};
use crate::status::Status;
use crate::value::PortType;

pub(crate) fn register(r: &mut Registry) {
    let spec = NodeSpec::action("wait", "Succeed after `duration`.")
        .port(PortSpec::typed("duration", Direction::In, PortType::Duration).doc("time to wait"));
    r.add_action(spec, |_| {
        Ok(Box::new(FnAction::new(|ports: crate::Ports| async move {
            let d: Duration = ports.get("duration")?;
            tokio::time::sleep(d).await;
            Ok(Status::Success)
        })))
    });
}
