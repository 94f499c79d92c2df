//! The node registry: every node type a tree may use, with its ports and documentation.
//!
//! [`Registry::default`] holds the built-in nodes (the list in `builtins.rs`); leaves
//! (actions and conditions) are registered by name with their ports and resources, and a
//! factory that makes one instance per tree node.
//! `reel check` and `reel schema` read the registry, so a registered skill is checked and
//! completed in editors like the built-ins.

use std::collections::BTreeMap;
use std::sync::Arc;

use crate::action::{Action, Condition};
use crate::clock::{Clock, WallClock};
use crate::kind::Kind;
use crate::ports::PortSpec;
use crate::tree_core::ResourceRef;

/// What kind of node a type is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Category {
    /// Children: at least `min`, at most `max`.
    Control { min: usize, max: Option<usize> },
    Decorator,
    Action,
    Condition,
    Subtree,
}

impl Category {
    pub fn as_str(self) -> &'static str {
        match self {
            Category::Control { .. } => "control",
            Category::Decorator => "decorator",
            Category::Action => "action",
            Category::Condition => "condition",
            Category::Subtree => "subtree",
        }
    }
}

/// Facts available to a factory when a node is instantiated.
pub struct NodeConfig<'a> {
    pub path: &'a str,
    pub name: Option<&'a str>,
    /// The tree's clock: an action that waits uses it (not tokio's timers) so it waits in the
    /// backend's time.
    pub clock: &'a Arc<dyn Clock>,
}

pub type ActionFactory = Arc<dyn Fn(&NodeConfig) -> Result<Box<dyn Action>, String> + Send + Sync>;
pub type ConditionFactory = Arc<dyn Fn(&NodeConfig) -> Result<Box<dyn Condition>, String> + Send + Sync>;

/// Makes the fresh state of a built-in node instance from its number of children.
pub(crate) type MakeKind = fn(children: usize) -> Kind;

/// How a node type makes its instances.
#[derive(Clone)]
pub(crate) enum Factory {
    /// A spec from [`NodeSpec::action`] or [`NodeSpec::condition`] before
    /// [`Registry::add_action`] or [`Registry::add_condition`] gives it its factory; the
    /// registry never holds one.
    Unset,
    /// A built-in node: its node file makes its state.
    Builtin(MakeKind),
    Action(ActionFactory),
    Condition(ConditionFactory),
}

/// A node type.
#[derive(Clone)]
pub struct NodeSpec {
    pub name: String,
    pub category: Category,
    pub ports: Vec<PortSpec>,
    pub doc: String,
    pub resources: Vec<ResourceRef>,
    pub(crate) factory: Factory,
    /// Graphviz attributes of its nodes in `reel graph` (built-ins; see [`crate::graph`]).
    pub(crate) graph_style: Option<&'static str>,
    /// A load-time check of literal port values against the number of children (a built-in
    /// control's counts): the port at fault and why.
    pub(crate) children_check: Option<ChildrenCheck>,
}

/// See [`NodeSpec::children_check`].
pub(crate) type ChildrenCheck = fn(ports: &[crate::ports::BoundPort], children: usize) -> Result<(), (&'static str, String)>;

impl NodeSpec {
    fn new(name: &str, category: Category, doc: &str, factory: Factory) -> Self {
        NodeSpec { name: name.into(), category, ports: Vec::new(), doc: doc.into(), resources: Vec::new(), factory, graph_style: None, children_check: None }
    }
    /// A built-in node type; `make` gives the state of a new instance.
    pub(crate) fn builtin(name: &str, category: Category, doc: &str, make: MakeKind) -> Self {
        Self::new(name, category, doc, Factory::Builtin(make))
    }
    /// An action type; finish with [`Registry::add_action`].
    pub fn action(name: &str, doc: &str) -> Self {
        Self::new(name, Category::Action, doc, Factory::Unset)
    }
    /// A condition type; finish with [`Registry::add_condition`].
    pub fn condition(name: &str, doc: &str) -> Self {
        Self::new(name, Category::Condition, doc, Factory::Unset)
    }
    /// Gives an action type its factory (what [`Registry::add_action`] does before adding it).
    pub(crate) fn with_action<F>(mut self, factory: F) -> Self
    where
        F: Fn(&NodeConfig) -> Result<Box<dyn Action>, String> + Send + Sync + 'static,
    {
        self.category = Category::Action;
        self.factory = Factory::Action(Arc::new(factory));
        self
    }
    /// Gives a condition type its factory (what [`Registry::add_condition`] does before adding it).
    pub(crate) fn with_condition<F>(mut self, factory: F) -> Self
    where
        F: Fn(&NodeConfig) -> Result<Box<dyn Condition>, String> + Send + Sync + 'static,
    {
        self.category = Category::Condition;
        self.factory = Factory::Condition(Arc::new(factory));
        self
    }
    /// Checks literal port values against the number of children when a tree is built.
    pub(crate) fn check_children(mut self, check: ChildrenCheck) -> Self {
        self.children_check = Some(check);
        self
    }
    /// How `reel graph` draws its nodes (Graphviz node attributes).
    pub(crate) fn graph(mut self, style: &'static str) -> Self {
        self.graph_style = Some(style);
        self
    }
    pub fn port(mut self, p: PortSpec) -> Self {
        self.ports.push(p);
        self
    }
    /// A resource this action always holds while running.
    pub fn resource(mut self, name: &str) -> Self {
        self.resources.push(ResourceRef::Fixed(name.to_ascii_lowercase().into()));
        self
    }
    /// A resource named by the value of a string input port (e.g. `arm`).
    pub fn resource_from_port(mut self, port: &str) -> Self {
        self.resources.push(ResourceRef::Port(port.into()));
        self
    }
    pub fn find_port(&self, name: &str) -> Option<&PortSpec> {
        self.ports.iter().find(|p| p.name == name)
    }
}

/// All node types known to a loader, and the clock the trees built with them run on.
#[derive(Clone)]
pub struct Registry {
    pub(crate) specs: BTreeMap<String, NodeSpec>,
    pub(crate) clock: Arc<dyn Clock>,
    /// The reason codes failures may carry, with what each means (the engine's own and those
    /// skills register), so a tree naming a code (`reason_is`) is checked at load time.
    pub(crate) reason_codes: BTreeMap<String, String>,
}

impl Default for Registry {
    /// The built-in controls, decorators and leaves, on the wall clock.
    fn default() -> Self {
        Registry {
            specs: crate::builtins::specs().map(|s| (s.name.clone(), s)).collect(),
            clock: WallClock::shared(),
            reason_codes: crate::reason::ENGINE_CODES.iter().map(|(c, d)| (c.to_string(), d.to_string())).collect(),
        }
    }
}

impl Registry {
    /// The clock of the backend these nodes command: trees built with this registry take every
    /// timer and timestamp from it.
    pub fn set_clock(&mut self, clock: Arc<dyn Clock>) -> &mut Self {
        self.clock = clock;
        self
    }

    pub fn clock(&self) -> &Arc<dyn Clock> {
        &self.clock
    }

    /// Registers an action type.
    pub fn add_action<F>(&mut self, spec: NodeSpec, factory: F) -> &mut Self
    where
        F: Fn(&NodeConfig) -> Result<Box<dyn Action>, String> + Send + Sync + 'static,
    {
        self.add(spec.with_action(factory))
    }

    /// Registers a condition type.
    pub fn add_condition<F>(&mut self, spec: NodeSpec, factory: F) -> &mut Self
    where
        F: Fn(&NodeConfig) -> Result<Box<dyn Condition>, String> + Send + Sync + 'static,
    {
        self.add(spec.with_condition(factory))
    }

    fn add(&mut self, spec: NodeSpec) -> &mut Self {
        self.specs.insert(spec.name.clone(), spec);
        self
    }

    pub fn get(&self, name: &str) -> Option<&NodeSpec> {
        self.specs.get(name)
    }

    pub fn specs(&self) -> impl Iterator<Item = &NodeSpec> {
        self.specs.values()
    }

    /// Registers reason codes a node may give beside a failure message, each with what it
    /// means (a code registered twice keeps its first meaning).
    pub fn add_reason_codes(&mut self, codes: &[(&str, &str)]) -> &mut Self {
        for (c, d) in codes {
            self.reason_codes.entry(c.to_string()).or_insert_with(|| d.to_string());
        }
        self
    }

    /// The known reason codes with their meaning, sorted.
    pub fn reason_codes(&self) -> impl Iterator<Item = (&str, &str)> {
        self.reason_codes.iter().map(|(c, d)| (c.as_str(), d.as_str()))
    }

    /// Whether a reason code is known.
    pub fn has_reason_code(&self, code: &str) -> bool {
        self.reason_codes.contains_key(code)
    }

    /// The closest known type names, for "did you mean".
    pub fn suggest(&self, name: &str) -> Option<String> {
        suggest(name, self.specs.keys().map(|s| s.as_str()))
    }
}

/// The closest candidate by edit distance, if close enough to be a plausible typo.
pub fn suggest<'a>(name: &str, candidates: impl Iterator<Item = &'a str>) -> Option<String> {
    let mut best: Option<(f64, &str)> = None;
    for c in candidates {
        let score = strsim::jaro_winkler(name, c);
        let lev = strsim::levenshtein(name, c);
        let ok = score > 0.85 || lev <= (name.len().max(3) / 3).max(1);
        if ok && best.is_none_or(|(b, _)| score > b) {
            best = Some((score, c));
        }
    }
    best.map(|(_, c)| c.to_string())
}
