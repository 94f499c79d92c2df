//! Test nodes: scripted actions that log their life cycle and check resource exclusivity.

#![allow(dead_code)]

use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use reel_engine::{ActionError, Direction, FnAction, NodeSpec, PortSpec, PortType, Ports, Registry, Status};

/// Shared event log and resource-holder counts.
#[derive(Clone, Default)]
pub struct Log {
    pub events: Arc<Mutex<Vec<String>>>,
    holders: Arc<Mutex<HashMap<String, u32>>>,
    pub max_holders: Arc<Mutex<u32>>,
}

impl Log {
    pub fn push(&self, e: String) {
        self.events.lock().unwrap().push(e);
    }
    pub fn events(&self) -> Vec<String> {
        self.events.lock().unwrap().clone()
    }
    pub fn clear(&self) {
        self.events.lock().unwrap().clear();
    }
    fn hold(&self, res: &str, delta: i32) {
        let mut h = self.holders.lock().unwrap();
        let n = h.entry(res.to_string()).or_default();
        *n = (*n as i32 + delta) as u32;
        let mut m = self.max_holders.lock().unwrap();
        *m = (*m).max(*n);
    }
    pub fn holding_now(&self) -> u32 {
        self.holders.lock().unwrap().values().copied().max().unwrap_or(0)
    }
}

struct Held(Log, Option<String>);
impl Drop for Held {
    fn drop(&mut self) {
        if let Some(r) = &self.1 {
            self.0.hold(r, -1);
        }
    }
}

/// `act: {id: A, after: 10ms, result: success, res: psm1, cleanup: 5ms}`: logs `A:start`,
/// `A:success|failure`, and on halt `A:halt` … `A:cleaned`. `res` is held (counted) from
/// start until the work ends or the cleanup finishes. `flag: {value: "{k}"}` reads a bool.
pub fn registry(log: &Log) -> Registry {
    let mut r = Registry::default();
    let spec = NodeSpec::action("act", "scripted test action")
        .port(PortSpec::typed("id", Direction::In, PortType::String))
        .port(PortSpec::typed("after", Direction::In, PortType::Duration).default("10ms"))
        .port(PortSpec::typed("result", Direction::In, PortType::String).default("success"))
        .port(PortSpec::typed("cleanup", Direction::In, PortType::Duration).default("0s"))
        .port(PortSpec::typed("res", Direction::In, PortType::String).default(""))
        .port(PortSpec::typed("out", Direction::Out, PortType::Int))
        .resource_from_port("res");
    let l = log.clone();
    r.add_action(spec, move |_| {
        let log = l.clone();
        let log2 = l.clone();
        let state: Arc<Mutex<Option<(String, Duration, Option<Held>)>>> = Arc::default();
        let s2 = state.clone();
        Ok(Box::new(FnAction::with_cleanup(
            move |p: Ports| {
                let log = log.clone();
                let state = state.clone();
                async move {
                    let id: String = p.get("id")?;
                    let after: Duration = p.get("after")?;
                    let result: String = p.get("result")?;
                    let cleanup: Duration = p.get("cleanup")?;
                    let res: String = p.get("res")?;
                    let res = (!res.is_empty()).then_some(res);
                    if let Some(r) = &res {
                        log.hold(r, 1);
                    }
                    *state.lock().unwrap() = Some((id.clone(), cleanup, Some(Held(log.clone(), res))));
                    log.push(format!("{id}:start"));
                    tokio::time::sleep(after).await;
                    let held = state.lock().unwrap().take();
                    drop(held);
                    log.push(format!("{id}:{result}"));
                    p.set("out", 1i64)?;
                    match result.as_str() {
                        "success" => Ok(Status::Success),
                        "failure" => Err(ActionError::failure("scripted")),
                        "fatal" => Err(ActionError::fatal("scripted fatal")),
                        _ => Ok(Status::Running),
                    }
                }
            },
            move || {
                let log = log2.clone();
                let st = s2.lock().unwrap().take();
                async move {
                    if let Some((id, cleanup, held)) = st {
                        log.push(format!("{id}:halt"));
                        tokio::time::sleep(cleanup).await;
                        log.push(format!("{id}:cleaned"));
                        drop(held);
                    }
                }
            },
        )))
    });
    r.add_condition(
        NodeSpec::condition("flag", "reads a bool key").port(PortSpec::typed("value", Direction::In, PortType::Bool)),
        |_| Ok(Box::new(|p: &Ports| Ok(p.get::<bool>("value")?))),
    );
    r
}

/// Wraps one node in a file with a single tree.
pub fn file(node_yaml: &str) -> String {
    let indented: String = node_yaml.lines().map(|l| format!("    {l}\n")).collect();
    format!("trees:\n  t:\n{indented}")
}
