//! The size of each tree with its subtree calls expanded, computed from the YAML before
//! anything is built, so a tree whose calls would add more than
//! [`MAX_SUBTREE_VALUES`](crate::limits::MAX_SUBTREE_VALUES) costs only the error
//! (docs/limits.md): twenty trees each calling the next twice would expand to a million copies.
//!
//! The size of a tree is its YAML values (an upper bound of its nodes: ports and names
//! counted too) plus the size of every tree it calls, once per call. The walk is iterative,
//! so a chain of thousands of subtree calls does not overflow the stack; a recursive call
//! (an error found by the builder) counts nothing.

use std::collections::HashMap;

use crate::loader::Library;
use crate::yaml::{Node, NodeKind};

/// YAML values of a tree's own text, and the trees it calls (once per call).
fn own(root: &Node) -> (usize, Vec<&str>) {
    let mut values = 0usize;
    let mut calls = Vec::new();
    let mut stack = vec![root];
    while let Some(n) = stack.pop() {
        values += 1;
        match &n.kind {
            NodeKind::Scalar(..) => {}
            NodeKind::Seq(items) => stack.extend(items),
            NodeKind::Map(entries) => {
                for (k, v) in entries {
                    if k.name == "subtree" {
                        match v.as_str().or_else(|| v.get("tree").and_then(Node::as_str)) {
                            Some(callee) => calls.push(callee),
                            None => {}
                        }
                    }
                    stack.push(v);
                }
            }
        }
    }
    (values, calls)
}

/// The size of every tree of the library: (its own values, with its calls expanded), saturating.
pub(super) fn expanded_sizes(lib: &Library) -> HashMap<&str, (usize, usize)> {
    let totals = totals(lib);
    lib.trees.iter().map(|(name, def)| (name.as_str(), (own(&def.root).0, totals.get(name.as_str()).copied().unwrap_or(0)))).collect()
}

fn totals(lib: &Library) -> HashMap<&str, usize> {
    let own: HashMap<&str, (usize, Vec<&str>)> = lib.trees.iter().map(|(name, def)| (name.as_str(), own(&def.root))).collect();
    let mut size: HashMap<&str, usize> = HashMap::new();
    // Trees whose size is being computed (on the walk's path): a call back to one is recursion.
    let mut open: HashMap<&str, ()> = HashMap::new();
    for &start in own.keys() {
        if size.contains_key(start) {
            continue;
        }
        // (tree, whether its callees are done): post-order without recursion.
        let mut stack = vec![(start, false)];
        while let Some((t, callees_done)) = stack.pop() {
            if size.contains_key(t) {
                continue;
            }
            let Some((values, calls)) = own.get(t) else {
                size.insert(t, 0); // an unknown tree: the builder reports it
                continue;
            };
            if callees_done {
                let total = calls.iter().fold(*values, |acc, c| acc.saturating_add(size.get(c).copied().unwrap_or(0)));
                open.remove(t);
                size.insert(t, total);
                continue;
            }
            open.insert(t, ());
            stack.push((t, true));
            for c in calls {
                if !size.contains_key(c) && !open.contains_key(c) {
                    stack.push((c, false));
                }
            }
        }
    }
    size
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_multiply_through_calls_without_recursing() {
        // Twenty trees each calling the next twice: 2^20 copies of the leaf.
        let mut doubling = String::from("main: t0\ntrees:\n");
        for i in 0..20 {
            doubling += &format!("  t{i}:\n    sequence: [{{subtree: t{n}}}, {{subtree: {{tree: t{n}}}}}]\n", n = i + 1);
        }
        doubling += "  t20: always_success\n";
        let lib = Library::load_str("doubling.yaml", &doubling);
        let sizes = expanded_sizes(&lib);
        assert_eq!(sizes["t20"], (1, 1));
        assert!(sizes["t0"].1 > 1 << 20, "{:?}", sizes["t0"]);

        // A chain of 3,000 calls: two values per link (`subtree: next`).
        let mut chain = String::from("main: c0\ntrees:\n");
        for i in 0..3000 {
            chain += &format!("  c{i}:\n    subtree: c{}\n", i + 1);
        }
        chain += "  c3000: always_success\n";
        let lib = Library::load_str("chain.yaml", &chain);
        assert_eq!(expanded_sizes(&lib)["c0"], (2, 2 * 3000 + 1));

        // A recursion ends (the builder reports it).
        let lib = Library::load_str("rec.yaml", "main: a\ntrees:\n  a:\n    subtree: b\n  b:\n    subtree: a\n");
        let sizes = expanded_sizes(&lib);
        assert!(sizes["a"].1 >= 2 && sizes["b"].1 >= 2, "{sizes:?}");
    }
}
