//! Node syntax: a YAML node (`type`, `type: {ports}`, `control: [children]`) to a node of the
//! arena, with its path, ports, children and state; substitution rules apply here.

use std::collections::HashMap;

use super::Builder;
use crate::diagnostic::{Diagnostic, FileId};
use crate::observe::NodeStats;
use crate::ports::{BoundPort, Ports};
use crate::registry::{Category, Factory, NodeConfig, suggest};
use crate::status::Status;
use crate::kind::Kind;
use crate::limits::MAX_TREE_DEPTH;
use crate::tree_core::{Node as RtNode, NodeInfo};
use crate::value::{PortType, Value};
use crate::yaml::{Node, NodeKind, Span};

/// Characters with a meaning in node paths (`a/b`, `wait#2`) and substitution patterns (`**`).
const PATH_CHARS: &[char] = &['/', '#', '*'];

impl Builder<'_> {
    /// The (type, type span, body) of a node.
    fn split<'n>(&mut self, file: FileId, node: &'n Node) -> Option<(&'n str, Span, Option<&'n Node>)> {
        match &node.kind {
            NodeKind::Scalar(s, _) if !node.is_null() => Some((s.as_str(), node.span, None)),
            NodeKind::Map(entries) if entries.len() == 1 => {
                let (k, v) = &entries[0];
                Some((k.name.as_str(), k.span, if v.is_null() { None } else { Some(v) }))
            }
            NodeKind::Map(entries) if entries.is_empty() => {
                self.err(file, node.span, "empty node: expected `type: {ports}`");
                None
            }
            NodeKind::Map(entries) => {
                let keys: Vec<&str> = entries.iter().map(|(k, _)| k.name.as_str()).collect();
                self.err(file, entries[1].0.span, format!("a node is a mapping with one key, its type; found {} keys ({})", keys.len(), keys.join(", ")))
                    .help = Some("ports go one level deeper: `retry: {max_attempts: 3, child: ...}`".into());
                None
            }
            _ => {
                self.err(file, node.span, format!("expected a node (`type` or `type: {{ports}}`), found {}", node.shape()));
                None
            }
        }
    }

    /// The path segment of a node: its `name`, else its type.
    fn segment(&mut self, file: FileId, node: &Node) -> String {
        let Some((ty, _, body)) = self.split_quiet(node) else { return "?".into() };
        let _ = file;
        body.and_then(|b| b.get("name")).and_then(|n| n.as_str()).unwrap_or(ty).to_string()
    }

    pub(super) fn split_quiet<'n>(&self, node: &'n Node) -> Option<(&'n str, Span, Option<&'n Node>)> {
        match &node.kind {
            NodeKind::Scalar(s, _) => Some((s.as_str(), node.span, None)),
            NodeKind::Map(entries) if entries.len() == 1 => Some((entries[0].0.name.as_str(), entries[0].0.span, Some(&entries[0].1))),
            _ => None,
        }
    }

    /// Builds a node and its subtree; returns its index in the arena.
    pub(super) fn build_node(&mut self, file: FileId, node: &Node, parent_path: &str, segment: &str, depth: usize, scope: usize) -> Option<usize> {
        let (ty, ty_span, body) = self.split(file, node)?;
        if depth > MAX_TREE_DEPTH {
            self.err(file, ty_span, format!("nodes nested more than {MAX_TREE_DEPTH} deep, subtree calls included (see docs/limits.md)"));
            return None;
        }
        let path = if depth == 0 { parent_path.to_string() } else { format!("{parent_path}/{segment}") };
        let name = body.and_then(|b| b.get("name")).and_then(|n| n.as_str()).map(|s| s.to_string());
        if let Some(rule) = self.substitution_for(&path, name.as_deref()) {
            return Some(self.build_substituted(rule, file, ty, ty_span, body, &path, name, depth, scope));
        }
        let Some(spec) = self.reg.get(ty).cloned() else {
            let sug = self.reg.suggest(ty);
            let is_tree = self.lib.trees.contains_key(ty);
            let d = self.err(file, ty_span, format!("unknown node type `{ty}`"));
            if is_tree {
                d.help = Some(format!("`{ty}` is a tree: use `subtree: {ty}`"));
            } else if let Some(s) = sug {
                d.help = Some(format!("did you mean `{s}`?"));
            }
            return None;
        };
        if spec.category == Category::Subtree {
            return self.build_subtree(file, ty_span, body, &path, name, depth, scope);
        }
        // Body: a list of children for controls, or a mapping.
        let (map, list_children): (Option<&Node>, Option<&[Node]>) = match body.map(|b| &b.kind) {
            None => (None, None),
            Some(NodeKind::Map(_)) => (body, None),
            Some(NodeKind::Seq(items)) if matches!(spec.category, Category::Control { .. }) => (None, Some(items.as_slice())),
            Some(_) => {
                let b = body.unwrap();
                let hint = match spec.category {
                    Category::Control { .. } => "a list of children or a mapping with `children:`",
                    Category::Decorator => "a mapping with `child:`",
                    _ => "a mapping of ports",
                };
                self.err(file, b.span, format!("`{ty}` takes {hint}, found {}", b.shape()));
                return None;
            }
        };
        // Unknown keys.
        let mut allowed: Vec<&str> = spec.ports.iter().map(|p| p.name.as_str()).collect();
        allowed.push("name");
        match spec.category {
            Category::Control { .. } => allowed.push("children"),
            Category::Decorator => allowed.push("child"),
            Category::Action => allowed.push("halt_timeout"),
            _ => {}
        }
        if let Some(entries) = map.and_then(|m| m.as_map()) {
            for (k, _) in entries {
                if !allowed.contains(&k.name.as_str()) {
                    let sug = suggest(&k.name, allowed.iter().copied());
                    let d = self.err(file, k.span, format!("unknown port `{}` of `{ty}`", k.name));
                    d.help = Some(match sug {
                        Some(s) => format!("did you mean `{s}`?"),
                        None if spec.ports.is_empty() => format!("`{ty}` has no ports"),
                        None => format!("ports of `{ty}`: {}", spec.ports.iter().map(|p| p.name.as_str()).collect::<Vec<_>>().join(", ")),
                    });
                }
            }
        }
        if let Some(n) = map.and_then(|m| m.get("name")) {
            match n.as_str() {
                None => {
                    self.err(file, n.span, "`name` must be text");
                }
                Some(text) => {
                    if let Some(c) = text.chars().find(|c| PATH_CHARS.contains(c)) {
                        self.err(file, n.span, format!("node name `{text}` contains `{c}`, which node paths and substitution patterns use"))
                            .help = Some("`/` separates path segments, `#` numbers siblings of the same name, `*` matches in patterns; use `_` or `-`".into());
                    }
                }
            }
        }
        let ports = self.bind_ports(file, ty, ty_span, &spec.ports, map, &path, scope);
        let info = self.info(file, ty, ty_span, &path, name.clone(), depth);
        // Children.
        let child_nodes: Vec<&Node> = match spec.category {
            Category::Control { .. } => match (list_children, map.and_then(|m| m.get("children"))) {
                (Some(items), _) => items.iter().collect(),
                (None, Some(c)) => match c.as_seq() {
                    Some(items) => items.iter().collect(),
                    None => {
                        self.err(file, c.span, format!("`children` must be a list, found {}", c.shape()));
                        vec![]
                    }
                },
                (None, None) => vec![],
            },
            Category::Decorator => match map.and_then(|m| m.get("child")) {
                Some(c) => vec![c],
                None => vec![],
            },
            _ => vec![],
        };
        match spec.category {
            Category::Control { min, max } => {
                let n = child_nodes.len();
                if n < min || max.is_some_and(|m| n > m) {
                    let want = match max {
                        Some(m) if m == min => format!("exactly {min}"),
                        Some(m) => format!("{min} to {m}"),
                        None => format!("at least {min}"),
                    };
                    self.err(file, ty_span, format!("`{ty}` needs {want} children, found {n}"));
                }
            }
            Category::Decorator if child_nodes.is_empty() => {
                self.err(file, ty_span, format!("`{ty}` needs a `child:`"));
            }
            _ => {}
        }
        // Sibling segments, made unique.
        let mut segs: Vec<String> = child_nodes.iter().map(|c| self.segment(file, c)).collect();
        let mut counts: HashMap<String, usize> = HashMap::new();
        for s in &segs {
            *counts.entry(s.clone()).or_default() += 1;
        }
        let mut seen: HashMap<String, usize> = HashMap::new();
        for s in segs.iter_mut() {
            if counts[s.as_str()] > 1 {
                let k = seen.entry(s.clone()).or_default();
                *k += 1;
                *s = format!("{s}#{k}");
            }
        }
        // Duplicate explicit names among siblings.
        let mut named: HashMap<String, Span> = HashMap::new();
        for c in &child_nodes {
            if let Some((_, _, Some(b))) = self.split_quiet(c)
                && let Some(n) = b.get("name")
                    && let Some(s) = n.as_str()
                        && let Some(prev) = named.insert(s.to_string(), n.span) {
                            let d = Diagnostic::error(file, n.span, format!("duplicate node name `{s}` among siblings")).with_related(file, prev, "first used here");
                            self.diags.push(d);
                        }
        }
        let mut children = Vec::with_capacity(child_nodes.len());
        for (c, seg) in child_nodes.iter().zip(segs.iter()) {
            if let Some(id) = self.build_node(file, c, &path, seg, depth + 1, scope) {
                children.push(id);
            }
        }
        if let Some(check) = spec.children_check
            && let Err((port, msg)) = check(&ports, child_nodes.len())
        {
            let at = map.and_then(|m| m.get(port)).map(|v| v.span).unwrap_or(ty_span);
            self.err(file, at, format!("port `{port}` of `{ty}`: {msg}"));
        }
        let kind = match spec.factory.clone() {
            Factory::Builtin(make) => make(children.len()),
            Factory::Unset => unreachable!("the registry holds only specs with a factory"),
            Factory::Condition(f) => match f(&NodeConfig { path: &path, name: name.as_deref(), clock: &self.reg.clock }) {
                Ok(c) => Kind::Condition(c),
                Err(e) => {
                    self.err(file, ty_span, format!("cannot create `{ty}`: {e}"));
                    return None;
                }
            },
            Factory::Action(f) => match f(&NodeConfig { path: &path, name: name.as_deref(), clock: &self.reg.clock }) {
                Ok(a) => {
                    let ht = match map.and_then(|m| m.get("halt_timeout")) {
                        None => self.halt_timeout,
                        Some(v) => match PortType::Duration.parse_literal(v) {
                            Ok(Value::Duration(d)) => d,
                            Ok(_) => self.halt_timeout,
                            Err(e) => {
                                self.err(file, v.span, format!("`halt_timeout`: {e}"));
                                self.halt_timeout
                            }
                        },
                    };
                    Kind::Action(Box::new(self.core.new_action_slot(a, spec.resources.clone(), ht)))
                }
                Err(e) => {
                    self.err(file, ty_span, format!("cannot create `{ty}`: {e}"));
                    return None;
                }
            },
        };
        Some(self.push(kind, children, info, ports))
    }

    pub(super) fn info(&self, file: FileId, ty: &str, span: Span, path: &str, name: Option<String>, depth: usize) -> NodeInfo {
        NodeInfo { path: path.into(), type_name: ty.into(), name, location: self.lib.sources.location(file, span), depth }
    }

    pub(super) fn push(&mut self, kind: Kind, children: Vec<usize>, info: NodeInfo, ports: Vec<BoundPort>) -> usize {
        let p = Ports { path: info.path.clone(), ports: ports.into(), bb: self.core.bb.clone() };
        self.core.nodes.push(RtNode {
            kind,
            children: children.into(),
            status: Status::Idle,
            ports: p,
            info,
            stats: NodeStats::default(),
            executions: 0,
            reason: None,
        });
        self.core.nodes.len() - 1
    }
}
