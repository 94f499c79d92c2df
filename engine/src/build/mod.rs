//! The builder: instantiating a tree of the library as a node arena ([`build`]), or checking
//! every tree of it ([`check`]).
//!
//! | file | what it holds |
//! |---|---|
//! | `mod.rs` | the entry points, [`BuildOptions`] and the builder's state |
//! | `node.rs` | node syntax: a YAML node to an arena node (type, body, children, paths, substitutions) |
//! | `binding.rs` | port binding: keys, literals and defaults, and the blackboard scopes they resolve in |
//! | `subtree.rs` | subtree calls: their own scope, key remapping, recursion |
//! | `substitution.rs` | substitution rules: scripted stand-ins with the replaced node's ports, unmatched rules |
//! | `initial.rs` | initial values (`blackboard:`, inputs such as `reel run --set`), typed by the ports that use them |
//! | `type_check.rs` | the load-time type check over every key that connects ports |
//! | `data_flow.rs` | keys a node may read before anything wrote them, and on which path |
//! | `size.rs` | each tree's size with its subtree calls expanded, before anything is built |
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

mod binding;
mod data_flow;
mod initial;
mod node;
mod size;
mod subtree;
mod substitution;
mod type_check;

use std::collections::{HashMap, HashSet};
use std::time::Duration;

use crate::blackboard::{Blackboard, SlotId};
use crate::diagnostic::{Diagnostic, FileId, Severity};
use crate::limits::MAX_SUBTREE_VALUES;
use crate::loader::{Library, LoadError};
use crate::registry::Registry;
use crate::substitute::Substitution;
use crate::tree::Tree;
use crate::tree_core::TreeCore;
use crate::yaml::{Node, Span};
use binding::{Scope, SlotUse};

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
    /// Initial values waiting for the type of the ports that use their key.
    pending_initial: Vec<(SlotId, String, FileId, Node)>,
    /// Nodes each substitution rule replaced.
    sub_hits: Vec<usize>,
    /// Path and name of every node built (for "did you mean" of unmatched rules).
    node_names: Vec<(String, Option<String>)>,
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
    let initial = !lib.library && lib.main_tree(None).is_ok_and(|m| m == name);
    let sizes = size::expanded_sizes(lib);
    let (core, mut more) = build_core(lib, reg, opts, &name, if initial { Initial::Main } else { Initial::InputsOnly }, &sizes);
    diags.append(&mut more);
    if diags.iter().any(|d| d.severity == Severity::Error) {
        return Err(fail(diags));
    }
    Ok((Tree::new(core, name), diags))
}

/// Checks every tree of the library (the main tree and any tree not reached from it),
/// returning all diagnostics, deduplicated.
///
/// A file `reel run` could be given must name its tree: several trees and no `main:` is an
/// error. A file meant only to be included says so with `library: true`; all its trees are
/// then checked as subtrees (their keys are their interface, written by the caller).
/// Substitution rules are not checked here (they belong to a run): see [`build`].
pub fn check(lib: &Library, reg: &Registry, opts: &BuildOptions) -> Vec<Diagnostic> {
    let mut diags = lib.diagnostics.clone();
    let opts = &BuildOptions { substitutions: Vec::new(), ..opts.clone() };
    let mut names: Vec<String> = Vec::new();
    let mut main = None;
    if !lib.trees.is_empty() && (!lib.library || opts.tree.is_some()) {
        match lib.main_tree(opts.tree.as_deref()) {
            Ok(m) => {
                names.push(m.clone());
                main = Some(m);
            }
            // A file whose every tree was rejected (a duplicate) has its errors already.
            Err(_) if lib.has_errors() && !lib.trees.values().any(|t| Some(t.file) == lib.roots.first().copied()) => {}
            Err(d) => diags.push(d),
        }
    }
    for n in lib.trees.keys() {
        if !names.contains(n) {
            names.push(n.clone());
        }
    }
    let sizes = size::expanded_sizes(lib);
    for n in &names {
        // Only the main tree's blackboard gets initial values; other trees are checked as
        // subtrees would be, without "nothing writes" warnings for their interface keys.
        let how = if main.as_deref() == Some(n.as_str()) { Initial::Main } else { Initial::Interface };
        let (_, mut d) = build_core(lib, reg, opts, n, how, &sizes);
        diags.append(&mut d);
    }
    let mut seen = HashSet::new();
    // The same problem found from several roots (a recursion seen from each tree in it) once.
    diags.retain(|d| seen.insert((d.file.map(|f| f.0), d.span.start, d.message.split(':').next().unwrap_or("").to_string())));
    diags.sort_by_key(|d| (d.file.map(|f| f.0), d.span.start));
    diags
}

/// Which initial values a tree gets.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Initial {
    /// The file's main tree: `blackboard:` and the inputs.
    Main,
    /// Another tree run on its own (`--tree`): the inputs only.
    InputsOnly,
    /// A tree checked as a subtree: every key it uses is its interface.
    Interface,
}

fn build_core(lib: &Library, reg: &Registry, opts: &BuildOptions, name: &str, how: Initial, sizes: &HashMap<&str, (usize, usize)>) -> (TreeCore, Vec<Diagnostic>) {
    let mut b = Builder {
        lib,
        reg,
        opts,
        core: TreeCore::new(Blackboard::new(), reg.clock.clone()),
        diags: Vec::new(),
        scopes: vec![Scope::new(None, String::new())],
        uses: Vec::new(),
        initialised: HashSet::new(),
        pending_initial: Vec::new(),
        sub_hits: vec![0; opts.substitutions.len()],
        node_names: Vec::new(),
        stack: vec![name.to_string()],
        halt_timeout: opts.halt_timeout.unwrap_or(Duration::from_secs(2)),
    };
    if how == Initial::Main {
        b.declare_initial(&lib.initial, "blackboard");
    }
    if how != Initial::Interface {
        b.declare_initial(&lib.inputs, "input");
    }
    let def = &lib.trees[name];
    let added = sizes.get(name).map(|(own, all)| all - own).unwrap_or(0);
    if added > MAX_SUBTREE_VALUES {
        let d = Diagnostic::error(def.file, def.name_span, format!(
            "the subtree calls of tree `{name}` expand to about {added} values, more than the limit of {MAX_SUBTREE_VALUES} (see docs/limits.md)"
        ))
        .with_help("subtrees that call subtrees multiply: call a shared subtree fewer times, or loop with `repeat`");
        b.diags.push(d);
        return (b.core, b.diags);
    }
    b.build_node(def.file, &def.root, name, name, 0, 0);
    if how == Initial::Interface {
        // A tree checked on its own: its keys are its interface, written by whoever uses it.
        b.uses.iter().map(|u| u.slot).collect::<Vec<_>>().into_iter().for_each(|s| {
            b.initialised.insert(s);
        });
    }
    b.set_initial(name);
    b.type_check();
    b.data_flow();
    if !b.opts.substitutions.is_empty() {
        b.unmatched_substitutions(name);
    }
    (b.core, b.diags)
}

impl Builder<'_> {
    /// Records an error; the caller may add help or a related location.
    fn err(&mut self, file: FileId, span: Span, msg: impl Into<String>) -> &mut Diagnostic {
        self.diags.push(Diagnostic::error(file, span, msg));
        self.diags.last_mut().unwrap()
    }
}
