//! Typed blackboard values, port types, and the literal syntax of tree files.
//!
//! A port declares a [`PortType`]; a literal written in YAML is parsed into a [`Value`] of that
//! type at load time (`0.5s` for a duration, `20mm` for a length, `30deg` for an angle, a list
//! `[x, y, z, roll, pitch, yaw]` for a pose). Rust code reads and writes values through
//! [`PortValue`], implemented for the built-in types and, with [`port_value!`](crate::port_value),
//! for any domain type (a thread estimate, a grasp candidate) carried as [`Value::Any`].

use std::any::Any;
use std::fmt;
use std::sync::Arc;
use std::time::Duration;

use crate::yaml::{Node, NodeKind, ScalarStyle};

/// A rigid transform: translation in metres and a unit quaternion (x, y, z, w).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Pose {
    pub xyz_m: [f64; 3],
    pub quat_xyzw: [f64; 4],
}

impl Pose {
    pub const IDENTITY: Pose = Pose { xyz_m: [0.0; 3], quat_xyzw: [0.0, 0.0, 0.0, 1.0] };

    /// From a translation and roll/pitch/yaw (rad, applied as Rz(yaw)·Ry(pitch)·Rx(roll)).
    pub fn from_xyz_rpy(xyz_m: [f64; 3], rpy_rad: [f64; 3]) -> Pose {
        let (r, p, y) = (rpy_rad[0] / 2.0, rpy_rad[1] / 2.0, rpy_rad[2] / 2.0);
        let (sr, cr, sp, cp, sy, cy) = (r.sin(), r.cos(), p.sin(), p.cos(), y.sin(), y.cos());
        let quat_xyzw = [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ];
        Pose { xyz_m, quat_xyzw }
    }
}

/// A value of a domain type the engine does not know, shared by reference.
#[derive(Clone)]
pub struct AnyValue {
    pub type_name: &'static str,
    pub value: Arc<dyn Any + Send + Sync>,
}

impl fmt::Debug for AnyValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "<{}>", self.type_name)
    }
}

/// A blackboard value.
#[derive(Clone, Debug)]
pub enum Value {
    Bool(bool),
    Int(i64),
    /// Floats, lengths (m) and angles (rad).
    Float(f64),
    Str(Arc<str>),
    Duration(Duration),
    Pose(Pose),
    List(Arc<[Value]>),
    Any(AnyValue),
}

impl Value {
    /// The port type this value naturally has (for error messages and `set` without a type).
    pub fn port_type(&self) -> PortType {
        match self {
            Value::Bool(_) => PortType::Bool,
            Value::Int(_) => PortType::Int,
            Value::Float(_) => PortType::Float,
            Value::Str(_) => PortType::String,
            Value::Duration(_) => PortType::Duration,
            Value::Pose(_) => PortType::Pose,
            Value::List(items) => PortType::List(Box::new(items.first().map(|v| v.port_type()).unwrap_or(PortType::Any))),
            Value::Any(a) => PortType::Custom(a.type_name),
        }
    }

    /// Compact text for logs and traces.
    pub fn display(&self) -> String {
        match self {
            Value::Bool(b) => b.to_string(),
            Value::Int(i) => i.to_string(),
            Value::Float(x) => format!("{x}"),
            Value::Str(s) => s.to_string(),
            Value::Duration(d) => format!("{}s", d.as_secs_f64()),
            Value::Pose(p) => format!("xyz {:?} quat {:?}", p.xyz_m, p.quat_xyzw),
            Value::List(l) => format!("[{}]", l.iter().map(|v| v.display()).collect::<Vec<_>>().join(", ")),
            Value::Any(a) => match summary_of(a) {
                Some(s) => format!("<{}: {s}>", a.type_name),
                None => format!("<{}>", a.type_name),
            },
        }
    }

    /// The value as JSON for traces, cut short where it is large: strings after
    /// [`SUMMARY_CHARS`] characters, lists after [`SUMMARY_ITEMS`] items, domain values as
    /// `{"type": …, "summary": …}` (the summary registered with [`register_summary`]).
    pub fn to_json_summary(&self) -> serde_json::Value {
        use serde_json::json;
        match self {
            Value::Bool(b) => json!(b),
            Value::Int(i) => json!(i),
            Value::Float(x) if x.is_finite() => json!(x),
            Value::Float(x) => json!(x.to_string()),
            Value::Str(s) => json!(truncate(s)),
            Value::Duration(d) => json!(format!("{}s", d.as_secs_f64())),
            Value::Pose(p) => json!({"xyz_m": p.xyz_m, "quat_xyzw": p.quat_xyzw}),
            Value::List(l) => {
                let mut items: Vec<serde_json::Value> = l.iter().take(SUMMARY_ITEMS).map(|v| v.to_json_summary()).collect();
                if l.len() > SUMMARY_ITEMS {
                    items.push(json!(format!("… {} more", l.len() - SUMMARY_ITEMS)));
                }
                serde_json::Value::Array(items)
            }
            Value::Any(a) => match summary_of(a) {
                Some(s) => json!({"type": a.type_name, "summary": truncate(&s)}),
                None => json!({"type": a.type_name}),
            },
        }
    }

    /// Loose equality used by the `check` leaf: numbers compare numerically.
    pub fn loosely_equals(&self, other: &Value) -> bool {
        match (self, other) {
            (Value::Bool(a), Value::Bool(b)) => a == b,
            (Value::Int(a), Value::Int(b)) => a == b,
            (Value::Int(_) | Value::Float(_), Value::Int(_) | Value::Float(_)) => {
                (self.as_f64().unwrap() - other.as_f64().unwrap()).abs() <= 1e-12
            }
            (Value::Str(a), Value::Str(b)) => a == b,
            (Value::Duration(a), Value::Duration(b)) => a == b,
            (Value::Pose(a), Value::Pose(b)) => a == b,
            (Value::List(a), Value::List(b)) => a.len() == b.len() && a.iter().zip(b.iter()).all(|(x, y)| x.loosely_equals(y)),
            (Value::Any(a), Value::Any(b)) => Arc::ptr_eq(&a.value, &b.value),
            _ => false,
        }
    }

    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Int(i) => Some(*i as f64),
            Value::Float(x) => Some(*x),
            _ => None,
        }
    }
}

/// The type of a port, checked at load time across every key that connects two ports.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum PortType {
    /// Accepts anything (untyped `set`, `log`).
    Any,
    Bool,
    Int,
    Float,
    /// Metres; literals take `mm`, `cm`, `m` suffixes.
    Length,
    /// Radians; literals take `deg` or `rad` suffixes.
    Angle,
    /// Literals take `ms`, `s`, `min` suffixes (a bare number is seconds).
    Duration,
    String,
    Pose,
    List(Box<PortType>),
    /// A domain type carried as [`Value::Any`], named by its Rust type name.
    Custom(&'static str),
    /// One of a fixed set of words (case-insensitive; stored lower-case), e.g. `psm1`/`psm2`.
    Choice(&'static [&'static str]),
}

impl fmt::Display for PortType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PortType::Any => f.write_str("any"),
            PortType::Bool => f.write_str("bool"),
            PortType::Int => f.write_str("int"),
            PortType::Float => f.write_str("float"),
            PortType::Length => f.write_str("length"),
            PortType::Angle => f.write_str("angle"),
            PortType::Duration => f.write_str("duration"),
            PortType::String => f.write_str("string"),
            PortType::Pose => f.write_str("pose"),
            PortType::List(t) => write!(f, "list<{t}>"),
            PortType::Custom(n) => f.write_str(n),
            PortType::Choice(c) => write!(f, "one of {}", c.join("|")),
        }
    }
}

impl PortType {
    /// Can a value written as `self` be read as `other`? Floats are interchangeable with lengths
    /// and angles (all are `f64`), but a length is never an angle; `any` matches everything.
    pub fn compatible(&self, other: &PortType) -> bool {
        use PortType::*;
        match (self, other) {
            (Any, _) | (_, Any) => true,
            (Float, Length | Angle | Int) | (Length | Angle | Int, Float) => true,
            (Choice(_), String) | (String, Choice(_)) => true,
            (List(a), List(b)) => a.compatible(b),
            (a, b) => a == b,
        }
    }

    /// The type named in a tree file (`type:` of `set`, and substitution rules).
    pub fn parse_name(s: &str) -> Option<PortType> {
        Some(match s {
            "any" => PortType::Any,
            "bool" => PortType::Bool,
            "int" => PortType::Int,
            "float" => PortType::Float,
            "length" => PortType::Length,
            "angle" => PortType::Angle,
            "duration" => PortType::Duration,
            "string" => PortType::String,
            "pose" => PortType::Pose,
            _ => {
                let inner = s.strip_prefix("list<")?.strip_suffix('>')?;
                PortType::List(Box::new(PortType::parse_name(inner)?))
            }
        })
    }

    /// A JSON Schema fragment for literals of this type.
    pub fn json_schema(&self) -> serde_json::Value {
        use serde_json::json;
        let key_ref = json!({"type": "string", "pattern": "^\\{[A-Za-z_][A-Za-z0-9_./]*\\}$"});
        let lit = match self {
            PortType::Any => json!({}),
            PortType::Bool => json!({"type": "boolean"}),
            PortType::Int => json!({"type": "integer"}),
            PortType::Float => json!({"type": "number"}),
            PortType::Length => json!({"anyOf": [{"const": 0}, {"type": "string", "pattern": "^-?[0-9.eE+-]+\\s*(um|mm|cm|m)$"}]}),
            PortType::Angle => json!({"anyOf": [{"const": 0}, {"type": "string", "pattern": "^-?[0-9.eE+-]+\\s*(deg|rad)$"}]}),
            PortType::Duration => json!({"anyOf": [{"type": "number"}, {"type": "string", "pattern": "^[0-9.eE+-]+\\s*(ms|s|min)$"}]}),
            PortType::String => json!({"type": "string"}),
            PortType::Pose => json!({"anyOf": [{"type": "array", "minItems": 3, "maxItems": 7}, {"type": "object"}]}),
            PortType::List(t) => json!({"type": "array", "items": t.json_schema()}),
            PortType::Custom(_) => return key_ref,
            PortType::Choice(c) => json!({"type": "string", "enum": c}),
        };
        json!({"anyOf": [lit, key_ref, {"type": "object", "maxProperties": 1}]})
    }

    /// Parses a literal written for a port whose bare numbers are in `unit` (see
    /// [`crate::PortSpec::unit`]); without a unit, like [`PortType::parse_literal`].
    pub fn parse_literal_in(&self, node: &Node, unit: Option<&str>) -> Result<Value, String> {
        match unit {
            Some(u) if self.takes_units() => self.parse_literal(&with_unit(node, u)),
            _ => self.parse_literal(node),
        }
    }

    /// Parses text (a default) for a port whose bare numbers are in `unit`.
    pub fn parse_text_in(&self, s: &str, unit: Option<&str>) -> Result<Value, String> {
        match unit {
            Some(u) if self.takes_units() && is_bare_number(s.trim()) => self.parse_text(&format!("{}{u}", s.trim()), false),
            _ => self.parse_text(s, false),
        }
    }

    /// Where in a literal that does not parse the problem is: the first list item that does
    /// not parse (a pose's coordinate), else the whole literal.
    pub fn error_span(&self, node: &Node, unit: Option<&str>) -> crate::yaml::Span {
        let Some(items) = node.as_seq() else { return node.span };
        let bad = match self {
            PortType::List(inner) => items.iter().find(|i| inner.parse_literal_in(i, unit).is_err()),
            PortType::Pose if matches!(items.len(), 3 | 6) => items.iter().enumerate().find(|(k, i)| if *k < 3 { scalar_length(i).is_err() } else { scalar_angle(i).is_err() }).map(|(_, i)| i),
            _ => None,
        };
        bad.map(|i| i.span).unwrap_or(node.span)
    }

    /// Lengths, angles and lists of them.
    fn takes_units(&self) -> bool {
        match self {
            PortType::Length | PortType::Angle => true,
            PortType::List(t) => t.takes_units(),
            _ => false,
        }
    }

    /// Parses a literal written in a tree file into a value of this type.
    pub fn parse_literal(&self, node: &Node) -> Result<Value, String> {
        match (&node.kind, self) {
            (NodeKind::Seq(items), PortType::List(inner)) => {
                let vals = items.iter().map(|i| inner.parse_literal(i)).collect::<Result<Vec<_>, _>>()?;
                Ok(Value::List(vals.into()))
            }
            (NodeKind::Seq(items), PortType::Pose) => parse_pose_list(items),
            (NodeKind::Map(_), PortType::Pose) => parse_pose_map(node),
            (NodeKind::Seq(items), PortType::Any) => {
                let vals = items.iter().map(|i| PortType::Any.parse_literal(i)).collect::<Result<Vec<_>, _>>()?;
                Ok(Value::List(vals.into()))
            }
            (NodeKind::Scalar(s, style), t) => self.parse_text(s, *style == ScalarStyle::Quoted).map_err(|e| {
                if matches!(t, PortType::List(_) | PortType::Pose) { format!("expected {t} as a YAML list, found `{s}`") } else { e }
            }),
            (_, t) => Err(format!("expected {t}, found {}", node.shape())),
        }
    }

    /// Parses text (a scalar literal, or a string value from the blackboard) into this type.
    pub fn parse_text(&self, s: &str, quoted: bool) -> Result<Value, String> {
        let t = s.trim();
        match self {
            PortType::Any => Ok(if quoted { Value::Str(s.into()) } else { guess_scalar(t) }),
            PortType::String => Ok(Value::Str(s.into())),
            PortType::Bool => match t {
                "true" | "True" | "TRUE" | "yes" | "on" => Ok(Value::Bool(true)),
                "false" | "False" | "FALSE" | "no" | "off" => Ok(Value::Bool(false)),
                _ => Err(format!("expected bool (true/false), found `{s}`")),
            },
            PortType::Int => t.parse::<i64>().map(Value::Int).map_err(|_| format!("expected int, found `{s}`")),
            PortType::Float => parse_number(t).map(Value::Float).ok_or_else(|| format!("expected float, found `{s}`")),
            PortType::Length => parse_length_m(t).map(Value::Float),
            PortType::Angle => parse_angle_rad(t).map(Value::Float),
            PortType::Duration => parse_duration(t).map(Value::Duration),
            PortType::Pose => Err(format!("expected pose as a YAML list [x, y, z(, roll, pitch, yaw)] or map, found `{s}`")),
            PortType::List(_) => Err(format!("expected {self} as a YAML list, found `{s}`")),
            PortType::Custom(n) => Err(format!("`{n}` values cannot be written as literals; bind the port to a key, e.g. `{{key}}`")),
            PortType::Choice(c) => {
                let low = t.to_ascii_lowercase();
                c.iter().find(|w| **w == low).map(|w| Value::Str((*w).into())).ok_or_else(|| {
                    let hint = crate::registry::suggest(&low, c.iter().copied()).map(|s| format!(" (did you mean `{s}`?)")).unwrap_or_default();
                    format!("expected one of {}, found `{s}`{hint}", c.join(", "))
                })
            }
        }
    }
}

/// `15`, `-0.5`, `1e-3`: a number without a unit.
fn is_bare_number(t: &str) -> bool {
    parse_number(t).is_some()
}

/// A copy of a literal with `unit` appended to its bare numbers (plain scalars, in lists too).
fn with_unit(node: &Node, unit: &str) -> Node {
    let kind = match &node.kind {
        NodeKind::Scalar(s, ScalarStyle::Plain) if is_bare_number(s.trim()) => NodeKind::Scalar(format!("{}{unit}", s.trim()), ScalarStyle::Plain),
        NodeKind::Seq(items) => NodeKind::Seq(items.iter().map(|i| with_unit(i, unit)).collect()),
        k => k.clone(),
    };
    Node { kind, span: node.span }
}

fn parse_number(t: &str) -> Option<f64> {
    let x: f64 = t.parse().ok()?;
    x.is_finite().then_some(x)
}

fn split_unit(t: &str) -> (&str, &str) {
    let idx = t.find(|c: char| c.is_ascii_alphabetic() && c != 'e' && c != 'E').unwrap_or(t.len());
    // `1e-3m`: an `e` followed by a digit or sign is an exponent, anything else starts a unit.
    (t[..idx].trim(), t[idx..].trim())
}

/// `20mm`, `2cm`, `0.02m`, `0` → metres. A length other than 0 must carry its unit: a bare
/// `15` could be millimetres as well as metres.
pub fn parse_length_m(t: &str) -> Result<f64, String> {
    let (num, unit) = split_unit(t);
    let x = parse_number(num).ok_or_else(|| format!("expected length like `20mm` or `0.02m`, found `{t}`"))?;
    let scale = match unit {
        "" if x == 0.0 => 1.0,
        "" => return Err(format!("length `{t}` needs a unit: `{t}mm`, `{t}cm` or `{t}m` (only 0 may be written without one)")),
        "m" => 1.0,
        "cm" => 1e-2,
        "mm" => 1e-3,
        "um" | "µm" => 1e-6,
        _ => return Err(format!("unknown length unit `{unit}` in `{t}` (use mm, cm or m)")),
    };
    Ok(x * scale)
}

/// `30deg`, `0.5rad`, `0` → radians. An angle other than 0 must carry its unit.
pub fn parse_angle_rad(t: &str) -> Result<f64, String> {
    let (num, unit) = split_unit(t);
    let x = parse_number(num).ok_or_else(|| format!("expected angle like `30deg` or `0.5rad`, found `{t}`"))?;
    match unit {
        "" if x == 0.0 => Ok(0.0),
        "" => Err(format!("angle `{t}` needs a unit: `{t}deg` or `{t}rad` (only 0 may be written without one)")),
        "rad" => Ok(x),
        "deg" | "°" => Ok(x.to_radians()),
        _ => Err(format!("unknown angle unit `{unit}` in `{t}` (use deg or rad)")),
    }
}

/// `500ms`, `0.5s`, `2min`, `0.5` (seconds) → a non-negative duration.
pub fn parse_duration(t: &str) -> Result<Duration, String> {
    let (num, unit) = split_unit(t);
    let x = parse_number(num).ok_or_else(|| format!("expected duration like `0.5s` or `500ms`, found `{t}`"))?;
    let secs = match unit {
        "" | "s" => x,
        "ms" => x * 1e-3,
        "us" | "µs" => x * 1e-6,
        "min" => x * 60.0,
        "h" => x * 3600.0,
        _ => return Err(format!("unknown duration unit `{unit}` in `{t}` (use ms, s or min)")),
    };
    if secs < 0.0 {
        return Err(format!("duration must not be negative, found `{t}`"));
    }
    if secs > crate::limits::MAX_DURATION_S {
        return Err(format!("duration `{t}` is longer than the limit of {} s (a day, see docs/limits.md)", crate::limits::MAX_DURATION_S));
    }
    Duration::try_from_secs_f64(secs).map_err(|_| format!("duration `{t}` is out of range"))
}

/// An untyped plain scalar: bool, int, float, or string.
fn guess_scalar(t: &str) -> Value {
    match t {
        "true" | "True" => return Value::Bool(true),
        "false" | "False" => return Value::Bool(false),
        _ => {}
    }
    if let Ok(i) = t.parse::<i64>() {
        return Value::Int(i);
    }
    if let Some(x) = parse_number(t) {
        return Value::Float(x);
    }
    Value::Str(t.into())
}

fn scalar_length(n: &Node) -> Result<f64, String> {
    n.as_str().ok_or_else(|| format!("expected a number, found {}", n.shape())).and_then(parse_length_m)
}

fn scalar_angle(n: &Node) -> Result<f64, String> {
    n.as_str().ok_or_else(|| format!("expected a number, found {}", n.shape())).and_then(parse_angle_rad)
}

fn parse_pose_list(items: &[Node]) -> Result<Value, String> {
    match items.len() {
        3 | 6 | 7 => {}
        n => return Err(format!("expected pose as [x, y, z], [x, y, z, roll, pitch, yaw] or [x, y, z, qx, qy, qz, qw], found a list of {n}")),
    }
    let xyz = [scalar_length(&items[0])?, scalar_length(&items[1])?, scalar_length(&items[2])?];
    if items.len() == 3 {
        return Ok(Value::Pose(Pose { xyz_m: xyz, quat_xyzw: Pose::IDENTITY.quat_xyzw }));
    }
    if items.len() == 6 {
        let rpy = [scalar_angle(&items[3])?, scalar_angle(&items[4])?, scalar_angle(&items[5])?];
        return Ok(Value::Pose(Pose::from_xyz_rpy(xyz, rpy)));
    }
    let q: Vec<f64> = items[3..].iter().map(|n| n.as_str().and_then(parse_number).ok_or("quaternion entries must be numbers".to_string())).collect::<Result<_, _>>()?;
    normalized_pose(xyz, [q[0], q[1], q[2], q[3]])
}

fn normalized_pose(xyz: [f64; 3], q: [f64; 4]) -> Result<Value, String> {
    let n = (q.iter().map(|x| x * x).sum::<f64>()).sqrt();
    if n < 1e-9 {
        return Err("quaternion has zero length".into());
    }
    Ok(Value::Pose(Pose { xyz_m: xyz, quat_xyzw: [q[0] / n, q[1] / n, q[2] / n, q[3] / n] }))
}

fn parse_pose_map(node: &Node) -> Result<Value, String> {
    let map = node.as_map().unwrap_or(&[]);
    for (k, _) in map {
        if !["xyz", "rpy", "quat"].contains(&k.name.as_str()) {
            return Err(format!("unknown pose field `{}` (expected xyz, rpy or quat)", k.name));
        }
    }
    let triple = |name: &str, f: fn(&Node) -> Result<f64, String>| -> Result<Option<[f64; 3]>, String> {
        match node.get(name) {
            None => Ok(None),
            Some(n) => {
                let items = n.as_seq().filter(|s| s.len() == 3).ok_or(format!("pose `{name}` must be a list of 3"))?;
                Ok(Some([f(&items[0])?, f(&items[1])?, f(&items[2])?]))
            }
        }
    };
    let xyz = triple("xyz", scalar_length)?.unwrap_or([0.0; 3]);
    if let Some(q) = node.get("quat") {
        let items = q.as_seq().filter(|s| s.len() == 4).ok_or("pose `quat` must be a list of 4 (x, y, z, w)")?;
        let q: Vec<f64> = items.iter().map(|n| n.as_str().and_then(parse_number).ok_or("quaternion entries must be numbers".to_string())).collect::<Result<_, _>>()?;
        return normalized_pose(xyz, [q[0], q[1], q[2], q[3]]);
    }
    let rpy = triple("rpy", scalar_angle)?.unwrap_or([0.0; 3]);
    Ok(Value::Pose(Pose::from_xyz_rpy(xyz, rpy)))
}

/// Conversion between Rust types and blackboard values.
pub trait PortValue: Sized + Send + Sync + 'static {
    /// The port type a port of this Rust type has unless declared otherwise.
    fn port_type() -> PortType;
    fn into_value(self) -> Value;
    /// `None` when the value has another type.
    fn from_value(v: &Value) -> Option<Self>;
}

macro_rules! simple_port_value {
    ($t:ty, $pt:expr, $var:ident, |$x:ident| $from:expr) => {
        impl PortValue for $t {
            fn port_type() -> PortType {
                $pt
            }
            fn into_value(self) -> Value {
                Value::$var(self.into())
            }
            fn from_value(v: &Value) -> Option<Self> {
                #[allow(unreachable_patterns)]
                match v {
                    Value::$var($x) => Some($from),
                    _ => None,
                }
            }
        }
    };
}

simple_port_value!(bool, PortType::Bool, Bool, |b| *b);
simple_port_value!(i64, PortType::Int, Int, |i| *i);
simple_port_value!(String, PortType::String, Str, |s| s.to_string());
simple_port_value!(Duration, PortType::Duration, Duration, |d| *d);
simple_port_value!(Pose, PortType::Pose, Pose, |p| *p);

impl PortValue for f64 {
    fn port_type() -> PortType {
        PortType::Float
    }
    fn into_value(self) -> Value {
        Value::Float(self)
    }
    fn from_value(v: &Value) -> Option<Self> {
        v.as_f64()
    }
}

impl PortValue for u32 {
    fn port_type() -> PortType {
        PortType::Int
    }
    fn into_value(self) -> Value {
        Value::Int(self as i64)
    }
    fn from_value(v: &Value) -> Option<Self> {
        match v {
            Value::Int(i) => u32::try_from(*i).ok(),
            _ => None,
        }
    }
}

impl PortValue for Value {
    fn port_type() -> PortType {
        PortType::Any
    }
    fn into_value(self) -> Value {
        self
    }
    fn from_value(v: &Value) -> Option<Self> {
        Some(v.clone())
    }
}

impl<T: PortValue> PortValue for Vec<T> {
    fn port_type() -> PortType {
        PortType::List(Box::new(T::port_type()))
    }
    fn into_value(self) -> Value {
        Value::List(self.into_iter().map(T::into_value).collect::<Vec<_>>().into())
    }
    fn from_value(v: &Value) -> Option<Self> {
        match v {
            Value::List(items) => items.iter().map(T::from_value).collect(),
            _ => None,
        }
    }
}

/// Makes a domain type usable as a port value (carried by reference as [`Value::Any`]):
/// `reel_engine::port_value!(ThreadEstimate);`
#[macro_export]
macro_rules! port_value {
    ($t:ty) => {
        impl $crate::value::PortValue for $t {
            fn port_type() -> $crate::value::PortType {
                $crate::value::PortType::Custom(stringify!($t))
            }
            fn into_value(self) -> $crate::value::Value {
                $crate::value::Value::Any($crate::value::AnyValue {
                    type_name: stringify!($t),
                    value: ::std::sync::Arc::new(self),
                })
            }
            fn from_value(v: &$crate::value::Value) -> Option<Self> {
                match v {
                    $crate::value::Value::Any(a) => a.value.downcast_ref::<$t>().cloned(),
                    _ => None,
                }
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::yaml;

    fn lit(t: PortType, src: &str) -> Result<Value, String> {
        let doc = yaml::parse(&format!("v: {src}")).unwrap();
        t.parse_literal(doc.get("v").unwrap())
    }

    #[test]
    fn literal_table() {
        let cases: &[(PortType, &str, &str)] = &[
            (PortType::Duration, "0.5s", "0.5s"),
            (PortType::Duration, "250ms", "0.25s"),
            (PortType::Duration, "2", "2s"),
            (PortType::Duration, "1min", "60s"),
            (PortType::Length, "20mm", "0.02"),
            (PortType::Length, "2cm", "0.02"),
            (PortType::Length, "0", "0"),
            (PortType::Length, "1e-3m", "0.001"),
            (PortType::Angle, "180deg", &"3.141592653589793"),
            (PortType::Int, "3", "3"),
            (PortType::Bool, "true", "true"),
            (PortType::String, "hello", "hello"),
            (PortType::Choice(&["psm1", "psm2"]), "PSM2", "psm2"),
            (PortType::List(Box::new(PortType::Length)), "[1mm, 2mm]", "[0.001, 0.002]"),
            (PortType::Pose, "[10mm, 0, 50mm]", "xyz [0.01, 0.0, 0.05] quat [0.0, 0.0, 0.0, 1.0]"),
        ];
        for (t, src, want) in cases {
            let v = lit(t.clone(), src).unwrap_or_else(|e| panic!("{t} {src}: {e}"));
            assert_eq!(&v.display(), want, "{t} {src}");
        }
    }

    #[test]
    fn bad_literals_are_explained() {
        let cases: &[(PortType, &str, &str)] = &[
            (PortType::Duration, "-1s", "must not be negative"),
            (PortType::Duration, "3 parsecs", "unknown duration unit"),
            (PortType::Length, "abc", "expected length"),
            (PortType::Length, "2 furlongs", "unknown length unit"),
            (PortType::Int, "2.5", "expected int"),
            (PortType::Pose, "[1, 2]", "found a list of 2"),
            (PortType::Length, "15", "length `15` needs a unit: `15mm`, `15cm` or `15m`"),
            (PortType::Angle, "0.5", "angle `0.5` needs a unit"),
            (PortType::Pose, "[0, 0, 15]", "length `15` needs a unit"),
            (PortType::List(Box::new(PortType::Length)), "[0, 0, 15]", "length `15` needs a unit"),
            (PortType::Pose, "{xyz: [1, 2, 3], foo: 1}", "unknown pose field `foo`"),
            (PortType::Choice(&["psm1", "psm2"]), "psm3", "expected one of psm1, psm2, found `psm3` (did you mean `psm1`?)"),
            (PortType::Custom("ThreadEstimate"), "x", "cannot be written as literals"),
        ];
        for (t, src, want) in cases {
            let e = lit(t.clone(), src).unwrap_err();
            assert!(e.contains(want), "{t} {src}: {e}");
        }
    }

    #[test]
    fn a_port_may_declare_the_unit_of_bare_numbers() {
        let node = crate::yaml::parse("[0, 1.5, 15]").unwrap();
        let lengths = PortType::List(Box::new(PortType::Length));
        assert_eq!(lengths.parse_literal_in(&node, Some("mm")).unwrap().display(), "[0, 0.0015, 0.015]");
        let deg = crate::yaml::parse("90").unwrap();
        assert!((PortType::Angle.parse_literal_in(&deg, Some("deg")).unwrap().as_f64().unwrap() - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert_eq!(PortType::Length.parse_text_in("20", Some("mm")).unwrap().display(), "0.02");
        // Units written out still win.
        let written = crate::yaml::parse("2cm").unwrap();
        assert_eq!(PortType::Length.parse_literal_in(&written, Some("mm")).unwrap().display(), "0.02");
    }

    #[test]
    fn rpy_pose_is_a_unit_quaternion_about_z() {
        let Value::Pose(p) = lit(PortType::Pose, "{xyz: [0, 0, 0], rpy: [0, 0, 90deg]}").unwrap() else { panic!() };
        let s = std::f64::consts::FRAC_1_SQRT_2;
        for (a, b) in p.quat_xyzw.iter().zip([0.0, 0.0, s, s]) {
            assert!((a - b).abs() < 1e-12, "{:?}", p.quat_xyzw);
        }
    }

    #[test]
    fn compatibility_rules() {
        assert!(PortType::Float.compatible(&PortType::Length));
        assert!(!PortType::Length.compatible(&PortType::Angle));
        assert!(PortType::Any.compatible(&PortType::Pose));
        assert!(!PortType::Pose.compatible(&PortType::String));
    }
}

/// Strings in traces are cut after this many characters.
pub const SUMMARY_CHARS: usize = 200;
/// Lists in traces are cut after this many items.
pub const SUMMARY_ITEMS: usize = 16;

fn truncate(s: &str) -> String {
    match s.char_indices().nth(SUMMARY_CHARS) {
        Some((i, _)) => format!("{}…", &s[..i]),
        None => s.to_string(),
    }
}

type Summarize = Box<dyn Fn(&(dyn Any + Send + Sync)) -> Option<String> + Send + Sync>;

fn summaries() -> &'static std::sync::RwLock<std::collections::HashMap<std::any::TypeId, Summarize>> {
    static S: std::sync::OnceLock<std::sync::RwLock<std::collections::HashMap<std::any::TypeId, Summarize>>> = std::sync::OnceLock::new();
    S.get_or_init(Default::default)
}

/// Registers how traces and views show a domain type carried on the blackboard (a short line:
/// "42 samples, 0.120 m"); without one they show its type name only.
pub fn register_summary<T: Send + Sync + 'static>(f: fn(&T) -> String) {
    let g: Summarize = Box::new(move |v| v.downcast_ref::<T>().map(f));
    if let Ok(mut m) = summaries().write() {
        m.insert(std::any::TypeId::of::<T>(), g);
    }
}

fn summary_of(a: &AnyValue) -> Option<String> {
    let inner: &(dyn Any + Send + Sync) = &*a.value;
    let m = summaries().read().ok()?;
    m.get(&Any::type_id(inner)).and_then(|f| f(inner))
}

/// The name of a domain type as shown in type errors and the schema: its Rust name with the
/// module paths left out (`reel_perception::ThreadEstimate` → `ThreadEstimate`,
/// `Vec<a::B>` → `Vec<B>`). Worked out once per type.
pub fn domain_type_name<T: ?Sized + 'static>() -> &'static str {
    use std::collections::HashMap;
    use std::sync::{Mutex, OnceLock};
    static NAMES: OnceLock<Mutex<HashMap<std::any::TypeId, &'static str>>> = OnceLock::new();
    let mut names = NAMES.get_or_init(Default::default).lock().unwrap_or_else(|p| p.into_inner());
    names.entry(std::any::TypeId::of::<T>()).or_insert_with(|| {
        let full = std::any::type_name::<T>();
        let mut out = String::with_capacity(full.len());
        let mut word = String::new();
        for c in full.chars() {
            if c.is_alphanumeric() || c == '_' || c == ':' {
                word.push(c);
            } else {
                out.push_str(word.rsplit("::").next().unwrap_or(&word));
                word.clear();
                out.push(c);
            }
        }
        out.push_str(word.rsplit("::").next().unwrap_or(&word));
        Box::leak(out.into_boxed_str())
    })
}

/// Shared, immutable reference to a domain value on the blackboard: use `Shared<T>` as the
/// port value of any `Send + Sync` type (no `Clone` needed, nothing copied between nodes). Its
/// port type is named by [`domain_type_name`].
///
/// ```
/// use reel_engine::PortValue;
/// struct ThreadEstimate { length_m: f64 }
/// let v = reel_engine::value::Shared::new(ThreadEstimate { length_m: 0.1 });
/// assert_eq!(v.length_m, 0.1);
/// assert_eq!(reel_engine::value::Shared::<ThreadEstimate>::port_type().to_string(), "ThreadEstimate");
/// ```
pub struct Shared<T>(pub Arc<T>);

impl<T> Shared<T> {
    pub fn new(value: T) -> Self {
        Shared(Arc::new(value))
    }
}

impl<T> Clone for Shared<T> {
    fn clone(&self) -> Self {
        Shared(self.0.clone())
    }
}

impl<T> std::ops::Deref for Shared<T> {
    type Target = T;
    fn deref(&self) -> &T {
        &self.0
    }
}

impl<T: fmt::Debug> fmt::Debug for Shared<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

impl<T: Send + Sync + 'static> PortValue for Shared<T> {
    fn port_type() -> PortType {
        PortType::Custom(domain_type_name::<T>())
    }
    fn into_value(self) -> Value {
        Value::Any(AnyValue { type_name: domain_type_name::<T>(), value: self.0 })
    }
    fn from_value(v: &Value) -> Option<Self> {
        match v {
            Value::Any(a) => a.value.clone().downcast::<T>().ok().map(Shared),
            _ => None,
        }
    }
}
