//! Graphviz output of an instantiated tree (subtrees expanded, shaped by category).

use std::fmt::Write as _;

use crate::tree::Tree;

fn escape(s: &str) -> String {
    s.replace('\\', "\\\\").replace('"', "\\\"")
}

/// The tree as a `digraph` in dot syntax.
pub fn to_dot(tree: &Tree) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "digraph \"{}\" {{", escape(tree.name()));
    let _ = writeln!(out, "  rankdir=TB; node [fontname=\"Helvetica\", fontsize=11];");
    for (i, (info, children)) in tree.structure().iter().enumerate() {
        let ty = &*info.type_name;
        let shape = match ty {
            "sequence" | "sequence_with_memory" | "reactive_sequence" => "box, style=\"rounded,filled\", fillcolor=\"#dbe9f6\"",
            "fallback" | "reactive_fallback" => "box, style=\"rounded,filled\", fillcolor=\"#f6e7db\"",
            "parallel" | "if_then_else" | "while_do_else" | "recovery" | "try_catch" => "box, style=\"rounded,filled\", fillcolor=\"#e6dbf6\"",
            "subtree" => "folder",
            _ if children.len() == 1 => "diamond",
            _ => "ellipse",
        };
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
