//! Subtree calls: another tree of the library run in its own blackboard scope, its keys
//! remapped to the caller's keys or to literals (`ports:`), unmapped keys private unless
//! `autoremap`; recursion is an error.

use super::Builder;
use super::binding::{Entry, Scope, key_ref};
use crate::diagnostic::FileId;
use crate::limits::MAX_SUBTREE_DEPTH;
use crate::loader::TreeDef;
use crate::registry::suggest;
use crate::kind::Kind;
use crate::yaml::{Node, NodeKind, Span};

impl Builder<'_> {
    #[allow(clippy::too_many_arguments)]
    pub(super) fn build_subtree(&mut self, file: FileId, ty_span: Span, body: Option<&Node>, path: &str, name: Option<String>, depth: usize, scope: usize) -> Option<usize> {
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
        if self.stack.len() > MAX_SUBTREE_DEPTH {
            let st = &self.stack;
            let chain = format!("{} -> … -> {} -> {tree_name}", st[..3].join(" -> "), st[st.len() - 2..].join(" -> "));
            self.err(file, tree_node.span, format!("subtree calls nested more than {MAX_SUBTREE_DEPTH} deep: {chain} (see docs/limits.md)"));
            return None;
        }
        let def: TreeDef = def.clone();
        let mut new_scope = Scope::new(autoremap.then_some(scope), format!("{path}:"));
        let mut remap_spans = Vec::new();
        if let Some(p) = ports_node {
            match p.as_map() {
                None => {
                    self.err(file, p.span, "`ports` must map the subtree's keys to `{key}` or literals");
                }
                Some(entries) => {
                    for (k, v) in entries {
                        let entry = match key_ref(v) {
                            // A key the caller itself got as a literal passes the literal on, so
                            // `arm: psm2` given to a subtree reaches the subtrees it calls.
                            Some((outer, _)) => match self.lookup(scope, &outer) {
                                Some(Entry::Literal(f, n)) => Entry::Literal(*f, n.clone()),
                                _ => Entry::Slot(self.slot(scope, &outer)),
                            },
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

}
