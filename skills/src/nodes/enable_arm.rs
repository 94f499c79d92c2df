//! `enable_arm`: enable and home an arm (CRTK `state_command enable`, then `home`), waiting for
//! ENABLED and homed-and-idle as the dVRK's own tools do.

use reel_engine::{NodeSpec, PortSpec, Ports, Registry, Status};

use super::{ARM, SkillContext, add_simple_action, failure};

pub fn register(reg: &mut Registry, ctx: &SkillContext) {
    let spec = NodeSpec::action("enable_arm", "Enable and home an arm; succeeds when it is ready for motion.")
        .port(PortSpec::typed("arm", reel_engine::Direction::In, ARM).doc("psm1 or psm2"))
        .resource_from_port("arm");
    add_simple_action(reg, spec, ctx, |ctx: SkillContext, ports: Ports| async move {
        let arm = ctx.arm(&ports)?;
        if arm.operating_state().is_ready() {
            return Ok(Status::Success);
        }
        arm.enable().await.map_err(failure)?;
        arm.home().await.map_err(failure)?;
        Ok(Status::Success)
    });
}
