//! `open_jaw` and `close_jaw` (CRTK `jaw/move_jp`). A jaw closing on a thread stops where it
//! touches it; `close_jaw` reports the measured angle so a tree can check the grasp.
//! A halt holds the arm (and its jaw) where it is.

use reel_engine::{Direction, FnAction, NodeSpec, PortSpec, PortType, Ports, Registry, Status};

use super::{ARM, MovingArm, SkillContext, failure};

fn jaw_node(reg: &mut Registry, ctx: &SkillContext, name: &str, doc: &str, default_angle: &str) {
    let spec = NodeSpec::action(name, doc)
        .port(PortSpec::typed("arm", Direction::In, ARM).doc("psm1 or psm2"))
        .port(PortSpec::typed("angle", Direction::In, PortType::Angle).default(default_angle).doc("jaw angle (dVRK: about -20deg closed, 60deg open)"))
        .port(PortSpec::typed("measured", Direction::Out, PortType::Angle).doc("jaw angle after the move"))
        .resource_from_port("arm");
    let ctx = ctx.clone();
    reg.add_action(spec, move |_| {
        let ctx = ctx.clone();
        let moving = MovingArm::default();
        let m2 = moving.clone();
        Ok(Box::new(FnAction::with_cleanup(
            move |ports: Ports| {
                let ctx = ctx.clone();
                let moving = moving.clone();
                async move {
                    let arm = ctx.arm(&ports)?;
                    let angle: f64 = ports.get("angle")?;
                    moving.start(&arm);
                    let r = arm.jaw_move(angle).await;
                    moving.finish();
                    r.map_err(failure)?;
                    ports.set("measured", arm.jaw_measured().map_err(failure)?)?;
                    Ok(Status::Success)
                }
            },
            move || m2.hold_on_halt(),
        )))
    });
}

pub fn register(reg: &mut Registry, ctx: &SkillContext) {
    jaw_node(reg, ctx, "open_jaw", "Open an arm's jaw.", "60deg");
    jaw_node(reg, ctx, "close_jaw", "Close an arm's jaw (it stops on whatever it grasps).", "-20deg");
}
