//! Checking a case's run against its expectations: the final status, the reason (a code
//! exactly, or part of the message), blackboard values (with tolerances on numbers and poses),
//! the mock's commands in order (with tolerances on poses and angles), simulator events by their
//! `type` (`0`, `">= 1"`), and the run's time on its clock.

use reel_engine::value::{PortType, Value, parse_angle_rad, parse_duration, parse_length_m};
use reel_engine::yaml::{Node, NodeKind, Span};
use reel_engine::{Observer, Status, Transition};
use reel_robot::mock::{Command, Recorded};

use super::file::Expect;

/// What a run did, as the checks need it.
#[derive(Default)]
pub struct Record {
    /// Why the run's last failure happened: (node, message, code) of the node where the last
    /// chain of failures started (the first of them with a message, if any has one).
    pub reason: Option<(String, String, Option<String>)>,
    /// A chain of failures is going up the tree (nothing started or succeeded since).
    failing: bool,
}

/// Keeps the run's last failure reason.
#[derive(Clone, Default)]
pub struct Recorder(pub std::sync::Arc<std::sync::Mutex<Record>>);

impl Observer for Recorder {
    fn on_transition(&mut self, t: &Transition<'_>) {
        let Ok(mut r) = self.0.lock() else { return };
        match t.to {
            Status::Failure => {
                let this = (t.node.path.to_string(), t.note.unwrap_or("").to_string(), t.code.map(str::to_string));
                // The chain goes up: a failure of a node that is not an ancestor of where it
                // started (a catch child, a later branch) starts a new one.
                let ancestor = r.reason.as_ref().is_some_and(|(n, _, _)| n.starts_with(&format!("{}/", t.node.path)));
                let replace = !r.failing || !ancestor || r.reason.as_ref().is_some_and(|(_, m, _)| m.is_empty() && t.note.is_some());
                if replace {
                    r.reason = Some(this);
                }
                r.failing = true;
            }
            Status::Running | Status::Success if t.from != t.to => r.failing = false,
            _ => {}
        }
    }
}

/// How a case's run ended.
pub enum Ended {
    Status(Status),
    /// A fatal error, a budget, or the case's `max_time`.
    Error(String),
}

/// Everything a check looks at.
pub struct Run<'a> {
    pub ended: &'a Ended,
    pub record: &'a Record,
    pub blackboard: &'a reel_engine::Blackboard,
    pub commands: Option<&'a [Recorded]>,
    /// Simulator events as (type, arm).
    pub events: Option<&'a [(String, String)]>,
    pub elapsed_s: f64,
}

/// The failed expectations, one message each.
pub fn check(e: &Expect, run: &Run<'_>) -> Vec<String> {
    let mut out = Vec::new();
    let (status, error) = match run.ended {
        Ended::Status(s) => (s.as_str(), None),
        Ended::Error(m) => ("error", Some(m.as_str())),
    };
    if let Some((want, _)) = &e.status
        && want != status
    {
        let why = match (error, &run.record.reason) {
            (Some(m), _) => format!(": {m}"),
            (None, Some((node, msg, _))) if status == "failure" => format!(" (`{node}` failed{})", if msg.is_empty() { String::new() } else { format!(": {msg}") }),
            _ => String::new(),
        };
        out.push(format!("expected status {want}, got {status}{why}"));
    }
    if let Some((want, _)) = &e.reason {
        let got = match (error, &run.record.reason) {
            (Some(m), _) => Some((None, m.to_string())),
            (None, Some((node, msg, code))) => Some((code.clone(), format!("`{node}` failed{}", if msg.is_empty() { String::new() } else { format!(": {msg}") }))),
            (None, None) => None,
        };
        match got {
            Some((code, msg)) if code.as_deref() == Some(want.as_str()) || msg.contains(want.as_str()) => {}
            Some((code, msg)) => out.push(format!("expected reason `{want}` (a code, or part of the message), got {msg}{}", code.map(|c| format!(" [code {c}]")).unwrap_or_default())),
            None => out.push(format!("expected reason `{want}`, but nothing failed")),
        }
    }
    for (key, _, want) in &e.blackboard {
        let got = run.blackboard.find(key).and_then(|s| run.blackboard.get(s));
        if let Err(m) = value_matches(got.as_ref(), want) {
            out.push(format!("blackboard `{key}`: {m}"));
        }
    }
    if !e.commands.is_empty() {
        match run.commands {
            Some(log) => out.extend(commands_match(log, &e.commands)),
            None => out.push("expected mock commands, but the case did not run on the mock".into()),
        }
    }
    if let Some(events) = run.events {
        for (kind, _, want) in &e.events {
            let n = events.iter().filter(|(k, _)| k == kind).count();
            if let Ok((op, k)) = parse_count(want)
                && !op.holds(n as f64, k as f64)
            {
                out.push(format!("expected `{kind}` events {} {k}, got {n}", op.as_str()));
            }
        }
    }
    if let Some(t) = &e.time
        && let Ok((op, limit)) = parse_time(t)
        && !op.holds(run.elapsed_s, limit)
    {
        out.push(format!("expected the run to take {} {limit} s on its clock, it took {:.3} s", op.as_str(), run.elapsed_s));
    }
    out
}

/// A comparison of a count or a time.
#[derive(Clone, Copy)]
pub enum Op {
    Eq,
    Lt,
    Le,
    Gt,
    Ge,
}

impl Op {
    fn holds(self, x: f64, y: f64) -> bool {
        match self {
            Op::Eq => x == y,
            Op::Lt => x < y,
            Op::Le => x <= y,
            Op::Gt => x > y,
            Op::Ge => x >= y,
        }
    }
    fn as_str(self) -> &'static str {
        match self {
            Op::Eq => "==",
            Op::Lt => "<",
            Op::Le => "<=",
            Op::Gt => ">",
            Op::Ge => ">=",
        }
    }
}

fn split_op(t: &str) -> (Op, &str) {
    let t = t.trim();
    for (p, op) in [("<=", Op::Le), (">=", Op::Ge), ("==", Op::Eq), ("<", Op::Lt), (">", Op::Gt)] {
        if let Some(rest) = t.strip_prefix(p) {
            return (op, rest.trim());
        }
    }
    (Op::Eq, t)
}

/// `0`, `3`, `">= 1"`, `"< 2"`.
pub fn parse_count(n: &Node) -> Result<(Op, u64), String> {
    let t = n.as_str().ok_or_else(|| format!("expected a count like `0` or `\">= 1\"`, found {}", n.shape()))?;
    let (op, num) = split_op(t);
    num.parse::<u64>().map(|k| (op, k)).map_err(|_| format!("expected a count like `0` or `\">= 1\"`, found `{t}`"))
}

/// `"< 20s"`, `"<= 1.5s"`.
pub fn parse_time(n: &Node) -> Result<(Op, f64), String> {
    let t = n.as_str().ok_or_else(|| format!("expected a comparison like `\"< 20s\"`, found {}", n.shape()))?;
    let (op, d) = split_op(t);
    parse_duration(d).map(|d| (op, d.as_secs_f64()))
}

/// A number written with or without a unit (metres, radians, seconds).
fn number(n: &Node) -> Result<f64, String> {
    let t = n.as_str().ok_or_else(|| format!("expected a number, found {}", n.shape()))?.trim();
    if let Ok(x) = t.parse::<f64>() {
        return Ok(x);
    }
    parse_length_m(t).or_else(|_| parse_angle_rad(t)).or_else(|_| parse_duration(t).map(|d| d.as_secs_f64())).map_err(|_| format!("expected a number (units allowed), found `{t}`"))
}

/// `{value: X, tolerance: T}` or just `X`.
fn with_tolerance(want: &Node) -> Result<(&Node, Option<f64>, Option<f64>), String> {
    match (want.get("value"), want.as_map()) {
        (Some(v), Some(entries)) => {
            for (k, _) in entries {
                if !["value", "tolerance", "angle_tolerance"].contains(&k.name.as_str()) {
                    return Err(format!("unknown field `{}` (value, tolerance, angle_tolerance)", k.name));
                }
            }
            let tol = want.get("tolerance").map(number).transpose()?;
            let atol = want.get("angle_tolerance").map(number).transpose()?;
            Ok((v, tol, atol))
        }
        _ => Ok((want, None, None)),
    }
}

/// Does `got` match the expected literal? `~` expects the key unset.
pub fn value_matches(got: Option<&Value>, want: &Node) -> Result<(), String> {
    let (want, tol, atol) = with_tolerance(want)?;
    let Some(got) = got else {
        return if want.is_null() { Ok(()) } else { Err(format!("expected `{}`, but it has no value", text(want))) };
    };
    if want.is_null() {
        return Err(format!("expected no value, got {}", got.display()));
    }
    let close = |a: f64, b: f64, t: Option<f64>| (a - b).abs() <= t.unwrap_or(1e-9 * b.abs().max(1.0));
    let ok = match got {
        Value::Bool(b) => matches!(PortType::Bool.parse_literal(want), Ok(Value::Bool(w)) if w == *b),
        Value::Int(i) => number(want).is_ok_and(|w| close(*i as f64, w, tol)),
        Value::Float(x) => number(want).is_ok_and(|w| close(*x, w, tol)),
        Value::Str(s) => want.as_str() == Some(s),
        Value::Duration(d) => number(want).is_ok_and(|w| close(d.as_secs_f64(), w, tol)),
        Value::Pose(p) => match PortType::Pose.parse_literal(want) {
            Ok(Value::Pose(w)) => pose_close(p, &w, tol.unwrap_or(1e-6), atol.unwrap_or(1e-6), want),
            Ok(_) => false,
            Err(e) => return Err(format!("the expected pose: {e}")),
        },
        Value::List(items) => match want.as_seq() {
            Some(ws) if ws.len() == items.len() => {
                for (i, (g, w)) in items.iter().zip(ws).enumerate() {
                    let mut w = w.clone();
                    if let Some(t) = tol {
                        w = tolerance_node(w, t);
                    }
                    value_matches(Some(g), &w).map_err(|e| format!("item {i}: {e}"))?;
                }
                true
            }
            _ => false,
        },
        Value::Any(a) => want.as_str() == Some(a.type_name),
    };
    if ok { Ok(()) } else { Err(format!("expected `{}`{}, got {}", text(want), tol.map(|t| format!(" ± {t}")).unwrap_or_default(), got.display())) }
}

fn tolerance_node(value: Node, tol: f64) -> Node {
    let span = value.span;
    let key = |name: &str| reel_engine::yaml::Key { name: name.into(), span };
    let t = Node { kind: NodeKind::Scalar(tol.to_string(), reel_engine::yaml::ScalarStyle::Plain), span };
    Node { kind: NodeKind::Map(vec![(key("value"), value), (key("tolerance"), t)]), span }
}

/// Translation within `tol` (m); the rotation within `atol` (rad) when the expected pose gives one.
fn pose_close(got: &reel_engine::Pose, want: &reel_engine::Pose, tol: f64, atol: f64, written: &Node) -> bool {
    let d = (0..3).map(|i| (got.xyz_m[i] - want.xyz_m[i]).powi(2)).sum::<f64>().sqrt();
    let has_rotation = written.as_seq().is_some_and(|s| s.len() > 3) || written.get("rpy").is_some() || written.get("quat").is_some();
    let dot = (0..4).map(|i| got.quat_xyzw[i] * want.quat_xyzw[i]).sum::<f64>().abs().min(1.0);
    d <= tol && (!has_rotation || 2.0 * dot.acos() <= atol)
}

fn text(n: &Node) -> String {
    match &n.kind {
        NodeKind::Scalar(s, _) => s.clone(),
        NodeKind::Seq(items) => format!("[{}]", items.iter().map(text).collect::<Vec<_>>().join(", ")),
        NodeKind::Map(entries) => format!("{{{}}}", entries.iter().map(|(k, v)| format!("{}: {}", k.name, text(v))).collect::<Vec<_>>().join(", ")),
    }
}

const COMMANDS: [&str; 8] = ["move_cp", "servo_cp", "jaw_move", "hold", "enable", "home", "cancelled", "slipped"];

/// An expected command: `{arm: psm1, move_cp: [x, y, z], tolerance: 1mm}` (`~` for any goal),
/// `{jaw_move: 60deg}`, `{arm: psm2, hold: ~}`: checked when the test file is read.
pub fn check_command_syntax(n: &Node) -> Result<(), (Span, String)> {
    let Some(entries) = n.as_map() else { return Err((n.span, format!("a command is a mapping like `{{arm: psm1, move_cp: [0, 0, 100mm]}}`, found {}", n.shape()))) };
    let mut kinds = 0;
    for (k, v) in entries {
        match k.name.as_str() {
            "arm" => {
                if !matches!(v.as_str().map(str::to_ascii_lowercase).as_deref(), Some("psm1" | "psm2")) {
                    return Err((v.span, format!("`arm`: expected psm1 or psm2, found `{}`", text(v))));
                }
            }
            "tolerance" => {
                number(v).map_err(|e| (v.span, format!("`tolerance`: {e}")))?;
            }
            "move_cp" | "servo_cp" => {
                kinds += 1;
                if !v.is_null() {
                    PortType::Pose.parse_literal(v).map_err(|e| (v.span, format!("`{}`: {e}", k.name)))?;
                }
            }
            "jaw_move" => {
                kinds += 1;
                if !v.is_null() {
                    PortType::Angle.parse_literal(v).map_err(|e| (v.span, format!("`jaw_move`: {e}")))?;
                }
            }
            c if COMMANDS.contains(&c) => kinds += 1,
            other => {
                let sug = reel_engine::registry::suggest(other, COMMANDS.into_iter().chain(["arm", "tolerance"])).map(|s| format!(" (did you mean `{s}`?)")).unwrap_or_default();
                return Err((k.span, format!("unknown field `{other}`{sug}; commands: {}", COMMANDS.join(", "))));
            }
        }
    }
    if kinds != 1 {
        return Err((n.span, format!("a command names exactly one of {}", COMMANDS.join(", "))));
    }
    Ok(())
}

fn command_matches(r: &Recorded, want: &Node) -> bool {
    if let Some(a) = want.get("arm").and_then(|a| a.as_str())
        && !r.arm.name().eq_ignore_ascii_case(a)
    {
        return false;
    }
    let tol = want.get("tolerance").and_then(|t| number(t).ok());
    let Some(entries) = want.as_map() else { return false };
    let Some((k, v)) = entries.iter().find(|(k, _)| COMMANDS.contains(&k.name.as_str())) else { return false };
    if r.command.name() != k.name {
        return false;
    }
    match &r.command {
        Command::MoveCp { .. } | Command::ServoCp { .. } if v.is_null() => true,
        Command::MoveCp { goal: p } | Command::ServoCp { setpoint: p } => match PortType::Pose.parse_literal(v) {
            Ok(Value::Pose(w)) => {
                let q = p.rotation.coords;
                let got = reel_engine::Pose { xyz_m: [p.translation.x, p.translation.y, p.translation.z], quat_xyzw: [q.x, q.y, q.z, q.w] };
                pose_close(&got, &w, tol.unwrap_or(1e-6), tol.map(|_| 0.01).unwrap_or(1e-6), v)
            }
            _ => false,
        },
        Command::JawMove { angle_rad } => v.is_null() || matches!(PortType::Angle.parse_literal(v), Ok(Value::Float(w)) if (w - angle_rad).abs() <= tol.unwrap_or(1e-6)),
        _ => true,
    }
}

/// Commands listed when an expected one is missing.
const MAX_LISTED: usize = 40;

/// The expected commands as a subsequence of the log, in order.
fn commands_match(log: &[Recorded], want: &[Node]) -> Vec<String> {
    let mut at = 0;
    for (i, w) in want.iter().enumerate() {
        match log[at..].iter().position(|r| command_matches(r, w)) {
            Some(k) => at += k + 1,
            None => {
                let mut got: Vec<String> = log.iter().take(MAX_LISTED).map(describe).collect();
                if log.len() > MAX_LISTED {
                    got.push(format!("… and {} more", log.len() - MAX_LISTED));
                }
                return vec![format!(
                    "expected command {} `{}` (after the ones before it), not received; the mock received:\n      {}",
                    i + 1,
                    text(w),
                    if got.is_empty() { "nothing".to_string() } else { got.join("\n      ") }
                )];
            }
        }
    }
    Vec::new()
}

fn describe(r: &Recorded) -> String {
    let what = match &r.command {
        Command::MoveCp { goal: p } | Command::ServoCp { setpoint: p } => {
            format!("{} [{:.1}mm, {:.1}mm, {:.1}mm]", r.command.name(), p.translation.x * 1e3, p.translation.y * 1e3, p.translation.z * 1e3)
        }
        Command::JawMove { angle_rad } => format!("jaw_move {:.1}deg", angle_rad.to_degrees()),
        c => c.name().to_string(),
    };
    format!("{:8.3} s  {}  {what}", r.t_s, r.arm.name().to_ascii_lowercase())
}
