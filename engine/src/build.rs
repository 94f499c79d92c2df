//! Instantiating a tree from the library: node syntax, port binding, blackboard scopes,
//! subtrees, substitutions, and the load-time type check.
//!
//! Node syntax (docs/tree-format.md has the full reference):
//! ```yaml
//! - always_success                      # a leaf without ports
//! - wait: {duration: 0.5s}              # ports as a mapping
//! - sequence: [a, b]                    # a control: its children as a list
//! - retry: {max_attempts: 3, child: X}  # a decorator: ports and `child`
//! - sequence: {name: root, children: [a, b]}
//! - subtree: {tree: grasp, ports: {thread: "{thread}"}}
//! ```
//! A port value `"{key}"` (or unquoted `{key}`) binds a blackboard key; anything else is a
//! literal parsed into the port's type.

use std::collections::{HashMap, HashSet};
use std::time::Duration;

use crate::blackboard::{Blackboard, SlotId};
use crate::diagnostic::{Diagnostic, FileId, Severity};
use crate::loader::{Library, LoadError, TreeDef};
use crate::observe::NodeStats;
use crate::ports::{Binding, BoundPort, Direction, PortSpec, Ports};
use crate::registry::{Category, Factory, NodeConfig, Registry, suggest};
use crate::runner::Tree;
use crate::status::Status;
use crate::substitute::Substitution;
use crate::tree::{Kind, Node as RtNode, NodeInfo, TreeCore};
use crate::value::{PortType, Value};
use crate::yaml::{Node, NodeKind, Span};

/// Options of [`build`].
#[derive(Clone, Default)]
pub struct BuildOptions {
    /// The tree to instantiate (default: the library's main tree).
    pub tree: Option<String>,
    /// Nodes to replace by scripted ones.
    pub substitutions: Vec<Substitution>,
    /// Default halt deadline of actions (default 2 s).
    pub halt_timeout: Option<Duration>,
}

enum Entry {
    Slot(SlotId),
    Literal(FileId, Node),
}

struct Scope {
    keys: HashMap<String, Entry>,
    /// Remapped names not yet used (name → span), for "unknown port of subtree".
    unused_remaps: HashMap<String, (FileId, Span)>,
    used: HashSet<String>,
    /// Fall back to the parent scope for unmapped keys.
    autoremap: Option<usize>,
    prefix: String,
}

struct SlotUse {
    slot: SlotId,
    ty: PortType,
    dir: Direction,
    file: FileId,
    span: Span,
    node: String,
    port: String,
}

struct Builder<'a> {
    lib: &'a Library,
    reg: &'a Registry,
    opts: &'a BuildOptions,
    core: TreeCore,
    diags: Vec<Diagnostic>,
    scopes: Vec<Scope>,
    uses: Vec<SlotUse>,
    /// Slots given initial values in `blackboard:`.
    initialised: HashSet<SlotId>,
    stack: Vec<String>,
    halt_timeout: Duration,
}

/// Builds the runnable tree. Warnings are returned with the tree; errors fail the build.
pub fn build(lib: &Library, reg: &Registry, opts: &BuildOptions) -> Result<(Tree, Vec<Diagnostic>), LoadError> {
    let fail = |diags: Vec<Diagnostic>| LoadError { diagnostics: diags, sources: lib.sources.clone() };
    let mut diags = lib.diagnostics.clone();
    if lib.has_errors() {
        return Err(fail(diags));
    }
    let name = match lib.main_tree(opts.tree.as_deref()) {
        Ok(n) => n,
        Err(d) => {
            diags.push(d);
            return Err(fail(diags));
        }
    };
    let (core, mut more) = build_core(lib, reg, opts, &name, true);
    diags.append(&mut more);
    if diags.iter().any(|d| d.severity == Severity::Error) {
        return Err(fail(diags));
    }
    Ok((Tree::new(core, name), diags))
}

/// Checks every tree of the library (the main tree and any tree not reached from it),
/// returning all diagnostics, deduplicated.
pub fn check(lib: &Library, reg: &Registry, opts: &BuildOptions) -> Vec<Diagnostic> {
    let mut diags = lib.diagnostics.clone();
    let mut names: Vec<String> = Vec::new();
    if !lib.trees.is_empty() {
        match lib.main_tree(opts.tree.as_deref()) {
            Ok(main) => names.push(main),
            Err(d) if lib.main.is_some() || opts.tree.is_some() => diags.push(d),
            Err(_) => {} // several trees and no `main:` is fine for a library file
        }
    }
    for n in lib.trees.keys() {
        if !names.contains(n) {
            names.push(n.clone());
        }
    }
    for (i, n) in names.iter().enumerate() {
        // Only the main tree's blackboard gets initial values; other trees are checked as
        // subtrees would be, without "nothing writes" warnings for their interface keys.
        let (_, mut d) = build_core(lib, reg, opts, n, i == 0);
        diags.append(&mut d);
    }
    let mut seen = HashSet::new();
    // The same problem found from several roots (a recursion seen from each tree in it) once.
    diags.retain(|d| seen.insert((d.file.map(|f| f.0), d.span.start, d.message.split(':').next().unwrap_or("").to_string())));
    diags.sort_by_key(|d| (d.file.map(|f| f.0), d.span.start));
    diags
}

fn build_core(lib: &Library, reg: &Registry, opts: &BuildOptions, name: &str, is_main: bool) -> (TreeCore, Vec<Diagnostic>) {
    let mut b = Builder {
        lib,
        reg,
        opts,
        core: TreeCore::new(Blackboard::new()),
        diags: Vec::new(),
        scopes: vec![Scope { keys: HashMap::new(), unused_remaps: HashMap::new(), used: HashSet::new(), autoremap: None, prefix: String::new() }],
        uses: Vec::new(),
        initialised: HashSet::new(),
        stack: vec![name.to_string()],
        halt_timeout: opts.halt_timeout.unwrap_or(Duration::from_secs(2)),
    };
    if is_main {
        for (k, file, v) in &lib.initial {
            let slot = b.slot(0, k);
            match PortType::Any.parse_literal(v) {
                Ok(val) => {
                    b.core.bb.set(slot, val);
                    b.initialised.insert(slot);
                }
                Err(e) => b.diags.push(Diagnostic::error(*file, v.span, format!("blackboard `{k}`: {e}"))),
            }
        }
    }
    let def = &lib.trees[name];
    b.build_node(def.file, &def.root, name, name, 0, 0);
    if !is_main {
        // A tree checked on its own: its keys are its interface, written by whoever uses it.
        b.uses.iter().map(|u| u.slot).collect::<Vec<_>>().into_iter().for_each(|s| {
            b.initialised.insert(s);
        });
    }
    b.type_check();
    (b.core, b.diags)
}

/// `{key}` written as a string, or `{key}` unquoted (a one-entry mapping with a null value).
fn key_ref(node: &Node) -> Option<(String, Span)> {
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
    fn slot(&mut self, scope: usize, key: &str) -> SlotId {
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
    fn lookup(&mut self, scope: usize, key: &str) -> Option<&Entry> {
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

    fn err(&mut self, file: FileId, span: Span, msg: impl Into<String>) -> &mut Diagnostic {
        self.diags.push(Diagnostic::error(file, span, msg));
        self.diags.last_mut().unwrap()
    }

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

    fn split_quiet<'n>(&self, node: &'n Node) -> Option<(&'n str, Span, Option<&'n Node>)> {
        match &node.kind {
            NodeKind::Scalar(s, _) => Some((s.as_str(), node.span, None)),
            NodeKind::Map(entries) if entries.len() == 1 => Some((entries[0].0.name.as_str(), entries[0].0.span, Some(&entries[0].1))),
            _ => None,
        }
    }

    /// Builds a node and its subtree; returns its index in the arena.
    fn build_node(&mut self, file: FileId, node: &Node, parent_path: &str, segment: &str, depth: usize, scope: usize) -> Option<usize> {
        let (ty, ty_span, body) = self.split(file, node)?;
        let path = if depth == 0 { parent_path.to_string() } else { format!("{parent_path}/{segment}") };
        let name = body.and_then(|b| b.get("name")).and_then(|n| n.as_str()).map(|s| s.to_string());
        if let Some(sub) = self.opts.substitutions.iter().find(|s| s.matches(&path, name.as_deref())) {
            let sub = sub.clone();
            let info = self.info(file, ty, ty_span, &path, name.clone(), depth);
            return Some(self.push(Kind::Action(Box::new(self.core.new_action_slot(sub.action(), vec![], self.halt_timeout))), vec![], info, Vec::new()));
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
        if let Some(n) = map.and_then(|m| m.get("name"))
            && n.as_str().is_none() {
                self.err(file, n.span, "`name` must be text");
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
        let kind = match spec.factory.clone() {
            Factory::Builtin => builtin_kind(ty, children.len()),
            Factory::Condition(_) if ty == "always_success" => Kind::Constant(Status::Success),
            Factory::Condition(_) if ty == "always_failure" => Kind::Constant(Status::Failure),
            Factory::Condition(f) => match f(&NodeConfig { path: &path, name: name.as_deref() }) {
                Ok(c) => Kind::Condition(c, None),
                Err(e) => {
                    self.err(file, ty_span, format!("cannot create `{ty}`: {e}"));
                    return None;
                }
            },
            Factory::Action(f) => match f(&NodeConfig { path: &path, name: name.as_deref() }) {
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

    fn info(&self, file: FileId, ty: &str, span: Span, path: &str, name: Option<String>, depth: usize) -> NodeInfo {
        NodeInfo { path: path.into(), type_name: ty.into(), name, location: self.lib.sources.location(file, span), depth }
    }

    fn push(&mut self, kind: Kind, children: Vec<usize>, info: NodeInfo, ports: Vec<BoundPort>) -> usize {
        let p = Ports { path: info.path.clone(), ports: ports.into(), bb: self.core.bb.clone() };
        self.core.nodes.push(RtNode {
            kind,
            children: children.into(),
            status: Status::Idle,
            ports: p,
            info,
            stats: NodeStats::default(),
            executions: 0,
        });
        self.core.nodes.len() - 1
    }

    #[allow(clippy::too_many_arguments)]
    fn bind_ports(&mut self, file: FileId, ty: &str, ty_span: Span, specs: &[PortSpec], map: Option<&Node>, path: &str, scope: usize) -> Vec<BoundPort> {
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
                            match spec.ty.parse_literal(v) {
                                Ok(val) => Binding::Literal(val),
                                Err(e) => {
                                    self.err(file, v.span, format!("port `{}` of `{ty}`: {e}", spec.name));
                                    Binding::Unbound
                                }
                            }
                        }
                    }
                },
                None => match &spec.default {
                    Some(d) => match spec.ty.parse_text(d, false) {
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
            out.push(BoundPort { name: spec.name.clone(), direction: spec.direction, ty: spec.ty.clone(), binding });
        }
        out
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
            return match spec.ty.parse_literal(&n) {
                Ok(v) => Binding::Literal(v),
                Err(e) => {
                    self.err(lf, n.span, format!("`{key}` (read by `{path}` port `{}`): {e}", spec.name));
                    Binding::Unbound
                }
            };
        }
        let slot = self.slot(scope, key);
        self.uses.push(SlotUse { slot, ty: spec.ty.clone(), dir: spec.direction, file, span, node: path.to_string(), port: spec.name.clone() });
        Binding::Key(slot)
    }

    #[allow(clippy::too_many_arguments)]
    fn build_subtree(&mut self, file: FileId, ty_span: Span, body: Option<&Node>, path: &str, name: Option<String>, depth: usize, scope: usize) -> Option<usize> {
        let (tree_node, ports_node, autoremap) = match body.map(|b| &b.kind) {
            Some(NodeKind::Scalar(..)) => (body.unwrap(), None, false),
            Some(NodeKind::Map(entries)) => {
                for (k, _) in entries {
                    if !["tree", "ports", "autoremap", "name"].contains(&k.name.as_str()) {
                        let d = self.err(file, k.span, format!("unknown field `{}` of `subtree`", k.name));
                        d.help = Some(match suggest(&k.name, ["tree", "ports", "autoremap", "name"].into_iter()) {
                            Some(s) => format!("did you mean `{s}`?"),
                            None => "fields of `subtree`: tree, ports, autoremap, name; keys are remapped under `ports:`".into(),
                        });
                    }
                }
                let b = body.unwrap();
                let Some(t) = b.get("tree") else {
                    self.err(file, ty_span, "`subtree` needs `tree:` (the name of the tree to run)");
                    return None;
                };
                let auto = match b.get("autoremap") {
                    None => false,
                    Some(a) => match a.as_str() {
                        Some("true") => true,
                        Some("false") => false,
                        _ => {
                            self.err(file, a.span, "`autoremap` must be true or false");
                            false
                        }
                    },
                };
                (t, b.get("ports"), auto)
            }
            _ => {
                self.err(file, ty_span, "`subtree` needs a tree name: `subtree: NAME` or `subtree: {tree: NAME, ports: {...}}`");
                return None;
            }
        };
        let Some(tree_name) = tree_node.as_str() else {
            self.err(file, tree_node.span, "`tree` must be a tree name");
            return None;
        };
        let Some(def) = self.lib.trees.get(tree_name) else {
            let sug = suggest(tree_name, self.lib.trees.keys().map(|s| s.as_str()));
            let d = self.err(file, tree_node.span, format!("unknown subtree `{tree_name}`"));
            if let Some(s) = sug {
                d.help = Some(format!("did you mean `{s}`?"));
            }
            return None;
        };
        if self.stack.iter().any(|t| t == tree_name) {
            let chain = format!("{} -> {tree_name}", self.stack.join(" -> "));
            self.err(file, tree_node.span, format!("recursive subtree: {chain}"));
            return None;
        }
        let def: TreeDef = def.clone();
        let mut new_scope = Scope {
            keys: HashMap::new(),
            unused_remaps: HashMap::new(),
            used: HashSet::new(),
            autoremap: autoremap.then_some(scope),
            prefix: format!("{path}:"),
        };
        let mut remap_spans = Vec::new();
        if let Some(p) = ports_node {
            match p.as_map() {
                None => {
                    self.err(file, p.span, "`ports` must map the subtree's keys to `{key}` or literals");
                }
                Some(entries) => {
                    for (k, v) in entries {
                        let entry = match key_ref(v) {
                            Some((outer, _)) => Entry::Slot(self.slot(scope, &outer)),
                            None => Entry::Literal(file, v.clone()),
                        };
                        new_scope.keys.insert(k.name.clone(), entry);
                        new_scope.unused_remaps.insert(k.name.clone(), (file, k.span));
                        remap_spans.push(k.name.clone());
                    }
                }
            }
        }
        self.scopes.push(new_scope);
        let sid = self.scopes.len() - 1;
        self.stack.push(tree_name.to_string());
        let info = self.info(file, "subtree", ty_span, path, name, depth);
        let child = self.build_node(def.file, &def.root, path, tree_name, depth + 1, sid);
        self.stack.pop();
        let unused: Vec<(String, (FileId, Span))> = self.scopes[sid].unused_remaps.drain().collect();
        let used: Vec<String> = self.scopes[sid].used.iter().cloned().collect();
        for (k, (f, s)) in unused {
            let sug = suggest(&k, used.iter().map(|s| s.as_str()));
            let d = self.err(f, s, format!("subtree `{tree_name}` has no port (key) `{k}`"));
            d.help = Some(match sug {
                Some(x) => format!("did you mean `{x}`?"),
                None if used.is_empty() => format!("`{tree_name}` uses no blackboard keys"),
                None => {
                    let mut u = used.clone();
                    u.sort();
                    format!("keys of `{tree_name}`: {}", u.join(", "))
                }
            });
        }
        let child = child?;
        Some(self.push(Kind::Subtree, vec![child], info, Vec::new()))
    }

    /// Every key that connects ports must carry one type; keys read but never written warn.
    fn type_check(&mut self) {
        let mut by_slot: HashMap<SlotId, Vec<usize>> = HashMap::new();
        for (i, u) in self.uses.iter().enumerate() {
            by_slot.entry(u.slot).or_default().push(i);
        }
        let mut slots: Vec<_> = by_slot.into_iter().collect();
        slots.sort_by_key(|(s, _)| *s);
        for (slot, idxs) in slots {
            // The reference type: the first writer with a concrete type, else the first reader.
            let reference = idxs
                .iter()
                .copied()
                .find(|&i| self.uses[i].dir.writes() && self.uses[i].ty != PortType::Any)
                .or_else(|| idxs.iter().copied().find(|&i| self.uses[i].ty != PortType::Any));
            if let Some(r) = reference {
                for &i in &idxs {
                    if i == r {
                        continue;
                    }
                    let (a, b) = (&self.uses[r], &self.uses[i]);
                    if !a.ty.compatible(&b.ty) {
                        let key = self.core.bb.key_name(slot);
                        let d = Diagnostic::error(
                            b.file,
                            b.span,
                            format!("type mismatch on key `{key}`: port `{}` of `{}` is {}, but `{}` of `{}` is {}", b.port, b.node, b.ty, a.port, a.node, a.ty),
                        )
                        .with_related(a.file, a.span, format!("{} here", a.ty));
                        self.diags.push(d);
                    }
                }
            }
            let written = self.initialised.contains(&slot) || idxs.iter().any(|&i| self.uses[i].dir.writes());
            if !written {
                let u = &self.uses[idxs[0]];
                let key = self.core.bb.key_name(slot);
                let d = Diagnostic::warning(u.file, u.span, format!("key `{key}` is read by `{}` (port `{}`) but nothing writes it", u.node, u.port))
                    .with_help("write it with an output port, `set`, or the file's `blackboard:` section");
                self.diags.push(d);
            }
        }
    }
}

fn builtin_kind(ty: &str, n_children: usize) -> Kind {
    match ty {
        "sequence" => Kind::Sequence { memory: false, current: 0 },
        "sequence_with_memory" => Kind::Sequence { memory: true, current: 0 },
        "reactive_sequence" => Kind::ReactiveSequence,
        "fallback" => Kind::Fallback { current: 0 },
        "reactive_fallback" => Kind::ReactiveFallback,
        "parallel" => Kind::Parallel { done: vec![Status::Idle; n_children], successes: 0, failures: 0 },
        "if_then_else" => Kind::IfThenElse { branch: None },
        "while_do_else" => Kind::WhileDoElse,
        "recovery" => Kind::Recovery { retries: 0, recovering: false },
        "try_catch" => Kind::TryCatch(Default::default()),
        "inverter" => Kind::Inverter,
        "force_success" => Kind::ForceSuccess,
        "force_failure" => Kind::ForceFailure,
        "retry" => Kind::Retry(Default::default()),
        "repeat" => Kind::Repeat { cycles: 0 },
        "timeout" => Kind::Timeout { timer: None },
        "delay" => Kind::Delay { timer: None, elapsed: false },
        "run_once" => Kind::RunOnce { result: None },
        "keep_running_until_failure" => Kind::KeepRunningUntilFailure,
        other => unreachable!("builtin `{other}` without a kind"),
    }
}

