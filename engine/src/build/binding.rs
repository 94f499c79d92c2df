//! Port binding: each declared port of a node bound to a blackboard key (`"{key}"`), a literal
//! parsed into the port's type, or its default; and the blackboard scopes keys resolve in
//! (one per subtree call, falling back to the caller's with `autoremap`).

use std::collections::{HashMap, HashSet};

use super::Builder;
use crate::blackboard::SlotId;
use crate::diagnostic::FileId;
use crate::ports::{Binding, BoundPort, Direction, PortSpec, refused};
use crate::value::PortType;
use crate::yaml::{Node, NodeKind, Span};

/// What a key of a scope stands for.
pub(super) enum Entry {
    Slot(SlotId),
    Literal(FileId, Node),
}

/// The keys of one tree instance: the main tree's, or one subtree call's.
pub(super) struct Scope {
    pub(super) keys: HashMap<String, Entry>,
    /// Remapped names not yet used (name → span), for "unknown port of subtree".
    pub(super) unused_remaps: HashMap<String, (FileId, Span)>,
    pub(super) used: HashSet<String>,
    /// Fall back to the parent scope for unmapped keys.
    pub(super) autoremap: Option<usize>,
    /// Prefix of the blackboard names of its slots (the subtree call's path and `:`).
    pub(super) prefix: String,
}

impl Scope {
    pub(super) fn new(autoremap: Option<usize>, prefix: String) -> Self {
        Scope { keys: HashMap::new(), unused_remaps: HashMap::new(), used: HashSet::new(), autoremap, prefix }
    }
}

/// One port bound to a key, for the type check.
pub(super) struct SlotUse {
    pub(super) slot: SlotId,
    pub(super) ty: PortType,
    pub(super) dir: Direction,
    pub(super) file: FileId,
    pub(super) span: Span,
    pub(super) node: String,
    pub(super) port: String,
    /// The unit the port gives bare numbers (see [`PortSpec::unit`]).
    pub(super) unit: Option<&'static str>,
    /// Reading it before anything wrote it is fine (an optional port, or one the node
    /// handles unset, like `check`'s `key`).
    pub(super) unset_ok: bool,
}

/// `{key}` written as a string, or `{key}` unquoted (a one-entry mapping with a null value).
pub(super) fn key_ref(node: &Node) -> Option<(String, Span)> {
    match &node.kind {
        NodeKind::Scalar(s, _) => {
            let inner = s.strip_prefix('{')?.strip_suffix('}')?.trim();
            (!inner.is_empty()).then(|| (inner.to_string(), node.span))
        }
        NodeKind::Map(entries) if entries.len() == 1 && entries[0].1.is_null() => Some((entries[0].0.name.clone(), node.span)),
        _ => None,
    }
}


impl Builder<'_> {
    pub(super) fn slot(&mut self, scope: usize, key: &str) -> SlotId {
        match self.lookup(scope, key) {
            Some(Entry::Slot(s)) => *s,
            _ => {
                let name = format!("{}{key}", self.scopes[scope].prefix);
                let s = self.core.bb.add_slot(&name);
                self.scopes[scope].keys.insert(key.to_string(), Entry::Slot(s));
                s
            }
        }
    }

    /// Finds a key in a scope (following autoremap), marking remaps used.
    pub(super) fn lookup(&mut self, scope: usize, key: &str) -> Option<&Entry> {
        let mut sc = scope;
        loop {
            self.scopes[sc].unused_remaps.remove(key);
            self.scopes[sc].used.insert(key.to_string());
            if self.scopes[sc].keys.contains_key(key) {
                return self.scopes[sc].keys.get(key);
            }
            match self.scopes[sc].autoremap {
                Some(p) => sc = p,
                None => return None,
            }
        }
    }
    #[allow(clippy::too_many_arguments)]
    pub(super) fn bind_ports(&mut self, file: FileId, ty: &str, ty_span: Span, specs: &[PortSpec], map: Option<&Node>, path: &str, scope: usize) -> Vec<BoundPort> {
        let mut out = Vec::with_capacity(specs.len());
        for spec in specs {
            let given = map.and_then(|m| m.get(&spec.name));
            let binding = match given {
                Some(v) => match key_ref(v) {
                    Some((key, span)) => self.bind_key(file, span, &key, spec, path, scope),
                    None => {
                        if spec.direction.writes() && spec.direction != Direction::InOut {
                            self.err(file, v.span, format!("output port `{}` of `{ty}` must name a key, e.g. `\"{{{}}}\"`", spec.name, spec.name));
                            Binding::Unbound
                        } else {
                            match spec.ty.parse_literal_in(v, spec.unit) {
                                Ok(val) => match refused(&val, spec) {
                                    None => {
                                        if spec.reason_codes {
                                            self.check_reason_codes(file, v, ty, &spec.name);
                                        }
                                        Binding::Literal(val)
                                    }
                                    Some(e) => {
                                        self.err(file, v.span, format!("port `{}` of `{ty}`: {e}", spec.name)).help =
                                            (!spec.doc.is_empty()).then(|| format!("`{}`: {}", spec.name, spec.doc));
                                        Binding::Unbound
                                    }
                                },
                                Err(e) => {
                                    self.err(file, spec.ty.error_span(v, spec.unit), format!("port `{}` of `{ty}`: {e}", spec.name));
                                    Binding::Unbound
                                }
                            }
                        }
                    }
                },
                None => match &spec.default {
                    Some(d) => match spec.ty.parse_text_in(d, spec.unit) {
                        Ok(v) => Binding::Literal(v),
                        Err(e) => {
                            self.err(file, ty_span, format!("default of port `{}` of `{ty}` is invalid: {e}", spec.name));
                            Binding::Unbound
                        }
                    },
                    None if spec.required => {
                        let d = self.err(file, ty_span, format!("`{ty}` is missing required port `{}` ({})", spec.name, spec.ty));
                        if !spec.doc.is_empty() {
                            d.help = Some(format!("`{}`: {}", spec.name, spec.doc));
                        }
                        Binding::Unbound
                    }
                    None => Binding::Unbound,
                },
            };
            out.push(BoundPort { name: spec.name.clone(), direction: spec.direction, ty: spec.ty.clone(), binding, range: spec.range });
        }
        out
    }

    /// Every text of a reason-code literal (one text or a list) is a registered code.
    fn check_reason_codes(&mut self, file: FileId, v: &Node, ty: &str, port: &str) {
        let items: Vec<&Node> = match v.as_seq() {
            Some(items) => items.iter().collect(),
            None => vec![v],
        };
        for item in items {
            let Some(code) = item.as_str() else { continue };
            if self.reg.has_reason_code(code) {
                continue;
            }
            let suggestion = crate::registry::suggest(code, self.reg.reason_codes().map(|(c, _)| c));
            let known: Vec<&str> = self.reg.reason_codes().map(|(c, _)| c).collect();
            let d = self.err(file, item.span, format!("port `{port}` of `{ty}`: unknown reason code `{code}`"));
            d.help = Some(match suggestion {
                Some(s) => format!("did you mean `{s}`?"),
                None => format!("known codes: {}", known.join(", ")),
            });
        }
    }

    fn bind_key(&mut self, file: FileId, span: Span, key: &str, spec: &PortSpec, path: &str, scope: usize) -> Binding {
        // A key remapped to a literal by an enclosing subtree call.
        let literal = match self.lookup(scope, key) {
            Some(Entry::Literal(f, n)) => Some((*f, n.clone())),
            _ => None,
        };
        if let Some((lf, n)) = literal {
            if spec.direction.writes() {
                self.err(file, span, format!("port `{}` writes key `{key}`, but the subtree call binds it to a literal", spec.name))
                    .related = Some((lf, n.span, "bound here".into()));
                return Binding::Unbound;
            }
            return match spec.ty.parse_literal_in(&n, spec.unit) {
                Ok(v) => match refused(&v, spec) {
                    None => Binding::Literal(v),
                    Some(e) => {
                        self.err(lf, n.span, format!("`{key}` (read by `{path}` port `{}`): {e}", spec.name));
                        Binding::Unbound
                    }
                },
                Err(e) => {
                    self.err(lf, n.span, format!("`{key}` (read by `{path}` port `{}`): {e}", spec.name));
                    Binding::Unbound
                }
            };
        }
        let slot = self.slot(scope, key);
        let unset_ok = !spec.required || spec.unset_ok;
        self.uses.push(SlotUse { slot, ty: spec.ty.clone(), dir: spec.direction, file, span, node: path.to_string(), port: spec.name.clone(), unit: spec.unit, unset_ok });
        Binding::Key(slot)
    }
}
