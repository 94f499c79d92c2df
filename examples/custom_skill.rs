//! How to add a skill: register an async action with typed ports and a resource, then run a
//! YAML tree that uses it. Run with `cargo run --example custom_skill`.
//!
//! The action "moves" an arm in steps (a stand-in for a robot command), writes its progress to
//! an output port as it goes, and on halt runs a cleanup (here: "stop at the current setpoint").

use std::time::Duration;

use reel_engine::{ActionError, Direction, FnAction, NodeSpec, PortSpec, PortType, Ports, Registry, Status, tree_from_str};

fn register_move_steps(registry: &mut Registry) {
    let spec = NodeSpec::action("move_steps", "Move an arm in `steps` steps of `step_time` each.")
        .port(PortSpec::typed("arm", Direction::In, PortType::String).doc("which arm (also the resource held)"))
        .port(PortSpec::typed("steps", Direction::In, PortType::Int).default("3"))
        .port(PortSpec::typed("step_time", Direction::In, PortType::Duration).default("100ms"))
        .port(PortSpec::typed("done_steps", Direction::Out, PortType::Int).doc("progress, written after each step"))
        // The engine never lets two running actions hold one arm.
        .resource_from_port("arm");
    registry.add_action(spec, |_config| {
        Ok(Box::new(FnAction::with_cleanup(
            |ports: Ports| async move {
                let arm: String = ports.get("arm")?;
                let steps: i64 = ports.get("steps")?;
                let dt: Duration = ports.get("step_time")?;
                if steps < 0 {
                    return Err(ActionError::failure(format!("steps must be >= 0, got {steps}")));
                }
                for i in 1..=steps {
                    tokio::time::sleep(dt).await; // the engine re-ticks when this wakes
                    ports.set("done_steps", i)?;
                    println!("  {arm}: step {i}/{steps}");
                }
                Ok(Status::Success)
            },
            || async {
                println!("  cleanup: stopping at the current setpoint");
            },
        )))
    });
}

const TREE: &str = r#"
main: demo
trees:
  demo:
    fallback:
      - timeout:
          duration: 250ms
          child:
            move_steps: {name: too_slow, arm: psm1, steps: 10}
      - move_steps: {arm: psm1, steps: 2, done_steps: "{progress}"}
"#;

#[tokio::main]
async fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut registry = Registry::default();
    register_move_steps(&mut registry);
    let mut tree = tree_from_str(TREE, &registry)?;
    let outcome = tree.run().await?;
    println!("finished: {}", outcome.status);
    // The timeout halts the first move (its cleanup runs); the fallback's short move succeeds.
    assert_eq!(outcome.status, Status::Success);
    Ok(())
}
