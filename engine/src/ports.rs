//! Port declarations (what a node reads and writes) and the bound ports a node instance uses.
//!
//! A [`PortSpec`] is declared once per node type in the registry; when a tree is loaded each
//! port of each node instance is bound to a blackboard slot (`{key}`), a literal parsed into the
//! port's type, or the declared default. [`Ports`] is what a running node reads and writes
//! through; errors name the node path, the key and the expected and actual types.

use std::sync::Arc;

use crate::blackboard::{Blackboard, SlotId};
use crate::error::NodeError;
use crate::value::{PortType, PortValue, Value};

/// Data direction of a port.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    In,
    Out,
    InOut,
}

impl Direction {
    pub fn reads(self) -> bool {
        matches!(self, Direction::In | Direction::InOut)
    }
    pub fn writes(self) -> bool {
        matches!(self, Direction::Out | Direction::InOut)
    }
    pub fn as_str(self) -> &'static str {
        match self {
            Direction::In => "in",
            Direction::Out => "out",
            Direction::InOut => "inout",
        }
    }
}

/// One declared port of a node type.
#[derive(Clone, Debug)]
pub struct PortSpec {
    pub name: String,
    pub direction: Direction,
    pub ty: PortType,
    /// A default literal (as written in YAML), used when the port is not given.
    pub default: Option<String>,
    /// Required ports without a default must be given.
    pub required: bool,
    pub doc: String,
    /// The unit of bare numbers written for this port (`mm` for a length, `deg` for an angle);
    /// without one, lengths and angles other than 0 must carry their unit.
    pub unit: Option<&'static str>,
    /// The node handles this input being unset (as `check` does with `key`): `reel check` does
    /// not warn when it may be read before anything wrote it.
    pub unset_ok: bool,
    /// The values a number port accepts (inclusive), checked when the tree is built for
    /// literals and defaults, and when the node reads a key.
    pub range: Option<(f64, f64)>,
    /// The only texts a string port accepts, checked when the tree is built for literals and
    /// defaults (the node still checks what it reads from a key).
    pub choices: Option<&'static [&'static str]>,
    /// Its literals (a text, or a list of texts) are reason codes: `reel check` refuses one the
    /// registry does not know, suggesting the nearest.
    pub reason_codes: bool,
}

impl PortSpec {
    fn new(name: &str, direction: Direction, ty: PortType) -> Self {
        PortSpec { name: name.into(), direction, ty, default: None, required: true, doc: String::new(), unit: None, unset_ok: false, range: None, choices: None, reason_codes: false }
    }
    /// An input port of Rust type `T`.
    pub fn input<T: PortValue>(name: &str) -> Self {
        Self::new(name, Direction::In, T::port_type())
    }
    /// An output port of Rust type `T` (optional: unbound outputs are discarded).
    pub fn output<T: PortValue>(name: &str) -> Self {
        PortSpec { required: false, ..Self::new(name, Direction::Out, T::port_type()) }
    }
    pub fn inout<T: PortValue>(name: &str) -> Self {
        Self::new(name, Direction::InOut, T::port_type())
    }
    /// A port of an explicit type (lengths, angles: `PortType::Length` for an `f64`).
    pub fn typed(name: &str, direction: Direction, ty: PortType) -> Self {
        PortSpec { required: direction.reads(), ..Self::new(name, direction, ty) }
    }
    pub fn default(mut self, literal: &str) -> Self {
        self.default = Some(literal.into());
        self.required = false;
        self
    }
    pub fn optional(mut self) -> Self {
        self.required = false;
        self
    }
    pub fn doc(mut self, doc: &str) -> Self {
        self.doc = doc.into();
        self
    }
    /// Bare numbers written for this port are in `unit` (`mm`, `cm`, `m`, `deg`, `rad`).
    pub fn unit(mut self, unit: &'static str) -> Self {
        self.unit = Some(unit);
        self
    }
    /// Literals of this port are reason codes, checked against the registry at load time.
    pub fn reason_codes(mut self) -> Self {
        self.reason_codes = true;
        self
    }
    /// The node handles the input unset (no "may be read before it is written" warning).
    pub fn unset_ok(mut self) -> Self {
        self.unset_ok = true;
        self
    }
    /// The only texts a string port accepts (see [`PortSpec::choices`]).
    pub fn one_of(mut self, choices: &'static [&'static str]) -> Self {
        self.choices = Some(choices);
        self
    }
    /// The values a number port accepts, `min..=max` (see [`out_of_range`]).
    pub fn range(mut self, min: f64, max: f64) -> Self {
        self.range = Some((min, max));
        self
    }
}

/// Why a literal is refused by a port's [`PortSpec::range`] or [`PortSpec::choices`], if it is.
pub fn refused(value: &Value, spec: &PortSpec) -> Option<String> {
    if let (Some(choices), Value::Str(s)) = (spec.choices, value)
        && !choices.iter().any(|c| *c == &**s)
    {
        return Some(format!("`{s}` is not one of {}", choices.join(", ")));
    }
    out_of_range(value, spec.range)
}

/// Why a number read by a port with a [`PortSpec::range`] is refused, if it is.
pub fn out_of_range(value: &Value, range: Option<(f64, f64)>) -> Option<String> {
    let (lo, hi) = range?;
    let x = match value {
        Value::Int(i) => *i as f64,
        Value::Float(f) => *f,
        _ => return None,
    };
    if x >= lo && x <= hi {
        return None;
    }
    // `1e30`, not thirty-one digits.
    let shown = match value {
        Value::Float(f) if f.abs() >= 1e15 || (*f != 0.0 && f.abs() < 1e-6) => format!("{f:e}"),
        _ => value.display(),
    };
    Some(if hi == f64::INFINITY || hi >= i64::MAX as f64 {
        format!("must be at least {lo}, found {shown}")
    } else {
        format!("must be between {lo} and {hi}, found {shown}")
    })
}

/// How a node instance's port was bound at load time.
#[derive(Clone, Debug)]
pub enum Binding {
    Key(SlotId),
    Literal(Value),
    Unbound,
}

/// A port of a node instance.
#[derive(Clone, Debug)]
pub struct BoundPort {
    pub name: String,
    pub direction: Direction,
    pub ty: PortType,
    pub binding: Binding,
    /// See [`PortSpec::range`].
    pub range: Option<(f64, f64)>,
}

/// The ports of one node instance with access to the blackboard. Cheap to clone (three
/// reference counts); actions keep a clone in their future to write outputs as they progress.
#[derive(Clone)]
pub struct Ports {
    pub(crate) path: Arc<str>,
    pub(crate) ports: Arc<[BoundPort]>,
    pub(crate) bb: Blackboard,
}

impl Ports {
    /// The node's path in the tree (for messages).
    pub fn node_path(&self) -> &str {
        &self.path
    }

    fn port(&self, name: &str) -> Result<&BoundPort, NodeError> {
        self.ports.iter().find(|p| p.name == name).ok_or_else(|| NodeError::UnknownPort {
            node: self.path.to_string(),
            port: name.to_string(),
        })
    }

    /// The raw value of an input port, `None` if unbound or the key is not yet set; a number
    /// outside the port's range is an error.
    pub fn get_value(&self, name: &str) -> Result<Option<Value>, NodeError> {
        let v = self.get_unchecked(name)?;
        let p = self.port(name)?;
        if let (Some(v), Binding::Key(slot)) = (&v, &p.binding)
            && let Some(message) = out_of_range(v, p.range)
        {
            return Err(NodeError::Conversion { node: self.path.to_string(), port: name.to_string(), key: self.bb.key_name(*slot), message });
        }
        Ok(v)
    }

    fn get_unchecked(&self, name: &str) -> Result<Option<Value>, NodeError> {
        let p = self.port(name)?;
        match &p.binding {
            Binding::Literal(v) => Ok(Some(v.clone())),
            Binding::Unbound => Ok(None),
            Binding::Key(slot) => {
                let v = self.bb.get(*slot);
                // Scalars written by an untyped `set` (or of a neighbouring type) are converted
                // through their text by the reading port's type: "20mm" → a length, 3 → 3 s.
                match v {
                    Some(v) if needs_conversion(&v, &p.ty) => p.ty.parse_text(&v.display(), false).map(Some).map_err(|e| {
                        NodeError::Conversion {
                            node: self.path.to_string(),
                            port: name.to_string(),
                            key: self.bb.key_name(*slot),
                            message: e,
                        }
                    }),
                    v => Ok(v),
                }
            }
        }
    }

    /// Reads an input port; an error names the node, port, key and types when absent or wrong.
    pub fn get<T: PortValue>(&self, name: &str) -> Result<T, NodeError> {
        match self.get_opt(name)? {
            Some(v) => Ok(v),
            None => {
                let p = self.port(name)?;
                Err(NodeError::MissingInput {
                    node: self.path.to_string(),
                    port: name.to_string(),
                    key: match p.binding {
                        Binding::Key(s) => Some(self.bb.key_name(s)),
                        _ => None,
                    },
                })
            }
        }
    }

    /// Reads an input port that may be unset.
    pub fn get_opt<T: PortValue>(&self, name: &str) -> Result<Option<T>, NodeError> {
        let Some(v) = self.get_value(name)? else { return Ok(None) };
        match T::from_value(&v) {
            Some(t) => Ok(Some(t)),
            None => {
                let p = self.port(name)?;
                Err(NodeError::TypeMismatch {
                    node: self.path.to_string(),
                    port: name.to_string(),
                    key: match p.binding {
                        Binding::Key(s) => Some(self.bb.key_name(s)),
                        _ => None,
                    },
                    expected: T::port_type().to_string(),
                    actual: v.port_type().to_string(),
                })
            }
        }
    }

    /// Writes an output port (a no-op when the port is not bound to a key).
    pub fn set<T: PortValue>(&self, name: &str, value: T) -> Result<(), NodeError> {
        self.set_value(name, value.into_value())
    }

    pub fn set_value(&self, name: &str, value: Value) -> Result<(), NodeError> {
        let p = self.port(name)?;
        if !p.direction.writes() {
            return Err(NodeError::NotAnOutput { node: self.path.to_string(), port: name.to_string() });
        }
        if let Binding::Key(slot) = p.binding {
            let actual = value.port_type();
            if !actual.compatible(&p.ty) {
                return Err(NodeError::TypeMismatch {
                    node: self.path.to_string(),
                    port: name.to_string(),
                    key: Some(self.bb.key_name(slot)),
                    expected: p.ty.to_string(),
                    actual: actual.to_string(),
                });
            }
            self.bb.set_by(slot, value, Some(&self.path));
        }
        Ok(())
    }

    /// True when the port is bound to a key or literal (given in the tree or by default).
    pub fn is_bound(&self, name: &str) -> bool {
        self.port(name).map(|p| !matches!(p.binding, Binding::Unbound)).unwrap_or(false)
    }
}

fn needs_conversion(v: &Value, ty: &PortType) -> bool {
    matches!(v, Value::Str(_) | Value::Int(_) | Value::Float(_) | Value::Bool(_)) && !v.port_type().compatible(ty)
}
