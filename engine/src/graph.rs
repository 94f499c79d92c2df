//! Graphviz output of an instantiated tree (subtrees expanded, shaped by node type).
//!
//! Each built-in node's spec picks one of the styles below; other nodes are ellipses.

use std::collections::HashMap;
use std::fmt::Write as _;

use crate::tree::Tree;

/// Graphviz node attributes of the sequence family.
pub(crate) const SEQUENCE: &str = "box, style=\"rounded,filled\", fillcolor=\"#dbe9f6\"";
/// Graphviz node attributes of the fallback family.
pub(crate) const FALLBACK: &str = "box, style=\"rounded,filled\", fillcolor=\"#f6e7db\"";
/// Graphviz node attributes of the other controls.
pub(crate) const CONTROL: &str = "box, style=\"rounded,filled\", fillcolor=\"#e6dbf6\"";
/// Graphviz node attributes of decorators.
pub(crate) const DECORATOR: &str = "diamond";
/// Graphviz node attributes of a subtree call.
pub(crate) const SUBTREE: &str = "folder";
/// Graphviz node attributes of leaves and any node without a style.
const LEAF: &str = "ellipse";

fn escape(s: &str) -> String {
    s.replace('\\', "\\\\").replace('"', "\\\"")
}

/// The tree as a `digraph` in dot syntax.
pub fn to_dot(tree: &Tree) -> String {
    let styles: HashMap<String, &str> = crate::builtins::specs().filter_map(|s| Some((s.name, s.graph_style?))).collect();
    let mut out = String::new();
    let _ = writeln!(out, "digraph \"{}\" {{", escape(tree.name()));
    let _ = writeln!(out, "  rankdir=TB; node [fontname=\"Helvetica\", fontsize=11];");
    for (i, (info, children)) in tree.structure().iter().enumerate() {
        let ty = &*info.type_name;
        let shape = styles.get(ty).copied().unwrap_or(LEAF);
        let label = match &info.name {
            Some(n) if n != ty => format!("{n}\\n[{ty}]"),
            _ => ty.to_string(),
        };
        let _ = writeln!(out, "  n{i} [label=\"{}\", shape={shape}, tooltip=\"{}\"];", escape(&label).replace("\\\\n", "\\n"), escape(&info.path));
        for c in children {
            let _ = writeln!(out, "  n{i} -> n{c};");
        }
    }
    out.push_str("}\n");
    out
}
