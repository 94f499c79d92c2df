//! The node catalogue of docs/tree-format.md agrees with the registry: every built-in node of
//! `Registry::default()` has a row with its kind and exactly its ports (in order, each written
//! `` `name` ``, `` `name` (default) `` or `` `name` (out) ``), and the table names no node the
//! registry lacks.

use std::collections::BTreeMap;
use std::path::PathBuf;

use reel_engine::{Direction, NodeSpec, Registry};

/// One row's facts, for each node it names.
struct Row {
    kind: String,
    ports: Vec<String>,
}

fn doc_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..").join("docs").join("tree-format.md")
}

/// Splits at commas outside parentheses and backticks.
fn split_top_level(cell: &str) -> Vec<String> {
    let (mut out, mut cur, mut depth, mut quoted) = (Vec::new(), String::new(), 0i32, false);
    for ch in cell.chars() {
        match ch {
            '`' => quoted = !quoted,
            '(' if !quoted => depth += 1,
            ')' if !quoted => depth -= 1,
            ',' if !quoted && depth == 0 => {
                out.push(std::mem::take(&mut cur).trim().to_string());
                continue;
            }
            _ => {}
        }
        cur.push(ch);
    }
    if !cur.trim().is_empty() {
        out.push(cur.trim().to_string());
    }
    out
}

/// `` `name` `` → `name`; `` `name` (`==`) `` → `name (==)`.
fn normalise_port(entry: &str) -> Result<String, String> {
    let rest = entry.strip_prefix('`').ok_or_else(|| format!("port entry `{entry}` does not start with a `name` in backticks"))?;
    let (name, after) = rest.split_once('`').ok_or_else(|| format!("port entry `{entry}` has an unclosed backtick"))?;
    let after = after.trim();
    if after.is_empty() {
        return Ok(name.to_string());
    }
    let inner = after
        .strip_prefix('(')
        .and_then(|a| a.strip_suffix(')'))
        .ok_or_else(|| format!("port entry `{entry}`: after the name expected `(default)` or `(out)`, found `{after}`"))?;
    Ok(format!("{name} ({})", inner.trim().trim_matches('`')))
}

/// The rows of the table under `## Node catalogue`, by node name.
fn parse_catalogue(text: &str) -> Result<BTreeMap<String, Row>, String> {
    let start = text.find("\n## Node catalogue").ok_or("no `## Node catalogue` section")?;
    let section = &text[start + 1..];
    let section = &section[..section[3..].find("\n## ").map_or(section.len(), |i| i + 3)];
    let mut lines = section.lines().skip_while(|l| !l.starts_with('|'));
    let header = lines.next().ok_or("the `## Node catalogue` section has no table")?;
    let columns: Vec<&str> = header.trim().trim_matches('|').split('|').map(str::trim).collect();
    if columns.first() != Some(&"node") || columns.get(1) != Some(&"kind") || columns.get(2) != Some(&"ports") {
        return Err(format!("the catalogue table's columns should start `node | kind | ports`, found `{header}`"));
    }
    let mut rows = BTreeMap::new();
    for line in lines.skip(1).take_while(|l| l.starts_with('|')) {
        let cells: Vec<&str> = line.trim().trim_matches('|').split('|').map(str::trim).collect();
        if cells.len() < 3 {
            return Err(format!("catalogue row with fewer than 3 cells: `{line}`"));
        }
        let ports = split_top_level(cells[2]).iter().map(|e| normalise_port(e)).collect::<Result<Vec<_>, _>>()?;
        let names: Vec<&str> = cells[0].split(',').map(|n| n.trim().trim_matches('`')).collect();
        for name in names {
            if name.is_empty() {
                return Err(format!("catalogue row without a node name: `{line}`"));
            }
            if rows.insert(name.to_string(), Row { kind: cells[1].to_string(), ports: ports.clone() }).is_some() {
                return Err(format!("`{name}` has two rows in the catalogue"));
            }
        }
    }
    if rows.is_empty() {
        return Err("the catalogue table has no rows".into());
    }
    Ok(rows)
}

/// A spec's ports as the table writes them.
fn expected_ports(spec: &NodeSpec) -> Vec<String> {
    spec.ports
        .iter()
        .map(|p| match (p.direction, &p.default) {
            (Direction::Out, _) => format!("{} (out)", p.name),
            (Direction::InOut, _) => format!("{} (inout)", p.name),
            (Direction::In, Some(d)) => format!("{} ({d})", p.name),
            (Direction::In, None) => p.name.clone(),
        })
        .collect()
}

#[test]
fn catalogue_matches_registry() {
    let path = doc_path();
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!("cannot read the node catalogue {}: {e}; this test checks docs/tree-format.md against Registry::default()", path.display())
    });
    let rows = parse_catalogue(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let registry = Registry::default();
    let mut problems = Vec::new();
    for spec in registry.specs() {
        let Some(row) = rows.get(&spec.name) else {
            problems.push(format!("`{}` is a built-in node but has no row in the catalogue", spec.name));
            continue;
        };
        if row.kind != spec.category.as_str() {
            problems.push(format!("`{}`: kind is `{}` in the catalogue, `{}` in the registry", spec.name, row.kind, spec.category.as_str()));
        }
        let want = expected_ports(spec);
        if row.ports != want {
            problems.push(format!("`{}`: ports are {:?} in the catalogue, {:?} in the registry", spec.name, row.ports, want));
        }
    }
    for name in rows.keys() {
        if registry.get(name).is_none() {
            problems.push(format!("`{name}` is in the catalogue but not a built-in node"));
        }
    }
    assert!(problems.is_empty(), "{} disagrees with Registry::default():\n  {}", path.display(), problems.join("\n  "));
}

#[test]
fn port_entries_parse() {
    assert_eq!(split_top_level("`a` (1), `b`, `c` (`==`)"), vec!["`a` (1)", "`b`", "`c` (`==`)"]);
    assert_eq!(normalise_port("`op` (`==`)").unwrap(), "op (==)");
    assert_eq!(normalise_port("`attempt` (out)").unwrap(), "attempt (out)");
    assert!(normalise_port("op").is_err());
}
