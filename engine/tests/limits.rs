//! Hostile or careless tree files reach a limit of docs/limits.md and get an error that names
//! it, at the place it was reached: never a stack overflow, an abort or a hang.

use reel_engine::diagnostic::render_all;
use reel_engine::limits::{MAX_SUBTREE_DEPTH, MAX_TREE_DEPTH};
use reel_engine::{BuildOptions, Library, Registry, build, check};

/// Twenty trees each calling the next twice: a million copies of the leaf.
fn doubling() -> String {
    let mut s = String::from("main: t0\ntrees:\n");
    for i in 0..20 {
        s += &format!("  t{i}:\n    sequence: [{{subtree: t{n}}}, {{subtree: t{n}}}]\n", n = i + 1);
    }
    s + "  t20: always_success\n"
}

/// A chain of `n` subtree calls.
fn chain(n: usize) -> String {
    let mut s = String::from("main: t0\ntrees:\n");
    for i in 0..n {
        s += &format!("  t{i}:\n    subtree: t{}\n", i + 1);
    }
    s + &format!("  t{n}: always_success\n")
}

/// `trees` trees, each `per` inverters nested in one another around a call of the next: a
/// built tree about `trees * (per + 1)` nodes deep.
fn nested(trees: usize, per: usize) -> String {
    let mut s = String::from("main: t0\ntrees:\n");
    for i in 0..trees {
        let mut node = if i + 1 < trees { format!("{{subtree: t{}}}", i + 1) } else { "always_success".into() };
        for _ in 0..per {
            node = format!("{{inverter: {{child: {node}}}}}");
        }
        s += &format!("  t{i}:\n    {node}\n");
    }
    s
}

/// The nine-by-nine "billion laughs" under a key no tree reads.
fn laughs() -> String {
    let mut s = String::from("blackboard:\n  a: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n");
    for (prev, name) in "abcdefgh".chars().zip("bcdefghi".chars()) {
        s += &format!("  {name}: &{name} [{}]\n", vec![format!("*{prev}"); 9].join(", "));
    }
    s + "trees:\n  main: always_success\n"
}

#[test]
fn each_limit_is_an_error_that_names_it() {
    let cases: Vec<(&str, String, String)> = vec![
        ("subtree bomb", doubling(), "the subtree calls of tree `t0` expand to about".into()),
        ("3,000 nested subtree calls", chain(3000), format!("subtree calls nested more than {MAX_SUBTREE_DEPTH} deep: t0 -> t1 -> t2 -> …")),
        ("deep nesting of nodes", nested(10, MAX_TREE_DEPTH / 10 + 1), format!("nodes nested more than {MAX_TREE_DEPTH} deep")),
        ("billion laughs in an unused key", laughs(), "aliases expand to more than".into()),
        ("second document", "trees:\n  main: always_success\n---\ntrees: {}\n".into(), "second YAML document".into()),
    ];
    for (what, src, want) in cases {
        let lib = Library::load_str("tree.yaml", &src);
        let diags = check(&lib, &Registry::default(), &BuildOptions::default());
        let text = render_all(&diags, &lib.sources);
        assert!(text.contains(&want), "{what}: expected `{want}` in\n{text}");
        assert!(text.contains("tree.yaml:"), "{what}: the error has a position\n{text}");
        assert!(build(&lib, &Registry::default(), &BuildOptions::default()).is_err(), "{what}: a run is refused too");
    }
}

#[test]
fn within_the_limits_deep_trees_still_build() {
    for src in [chain(MAX_SUBTREE_DEPTH - 1), nested(2, 50)] {
        let lib = Library::load_str("tree.yaml", &src);
        if let Err(e) = build(&lib, &Registry::default(), &BuildOptions::default()) {
            panic!("{e}");
        }
    }
}

#[test]
fn a_byte_order_mark_is_not_part_of_the_first_key() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bom.yaml");
    std::fs::write(&p, "\u{feff}main: t\ntrees:\n  t: always_success\n").unwrap();
    let lib = Library::load_files(&[&p]);
    let diags = check(&lib, &Registry::default(), &BuildOptions::default());
    assert!(diags.is_empty(), "{}", render_all(&diags, &lib.sources));
}

/// `n` children `wait: {name, duration}` of one sequence, the case that was quadratic.
fn waits(n: usize) -> String {
    let mut s = String::from("trees:\n  main:\n    sequence:\n");
    for i in 0..n {
        s += &format!("      - wait: {{name: w{i}, duration: 1ms}}\n");
    }
    s
}

/// `n` retries each writing its attempt for a check to read: as many keys as blocks.
fn blocks(n: usize) -> String {
    let mut s = String::from("trees:\n  main:\n    sequence:\n");
    for i in 0..n {
        s += &format!("      - retry: {{max_attempts: 2, attempt: \"{{a{i}}}\", child: {{check: {{key: \"{{a{i}}}\", op: \">=\", value: 1}}}}}}\n");
    }
    s
}

fn check_seconds(src: &str) -> f64 {
    let lib = Library::load_str("tree.yaml", src);
    let t0 = std::time::Instant::now();
    let diags = check(&lib, &Registry::default(), &BuildOptions::default());
    let s = t0.elapsed().as_secs_f64();
    assert!(!diags.iter().any(|d| d.severity == reel_engine::diagnostic::Severity::Error), "{}", render_all(&diags, &lib.sources));
    s
}

/// Four times the nodes take about four times as long, not sixteen (best of three, so a busy
/// machine does not decide).
#[test]
fn checking_grows_linearly_with_the_number_of_nodes() {
    for (what, make) in [("waits", waits as fn(usize) -> String), ("blocks with their own keys", blocks)] {
        let (small, large) = (make(2_000), make(8_000));
        let best = |src: &str| (0..3).map(|_| check_seconds(src)).fold(f64::INFINITY, f64::min);
        let ratio = best(&large) / best(&small);
        assert!(ratio < 8.0, "{what}: 4× the nodes took {ratio:.1}× as long");
    }
}

/// Past its budget of nodes × followed keys, the read-before-write walk is skipped with a
/// warning (here 4,001 nodes × 2,000 keys that `set` reads after `retry` writes them).
#[test]
fn the_read_before_write_walk_has_a_budget() {
    let mut src = String::from("trees:\n  main:\n    sequence:\n");
    for i in 0..2_000 {
        src += &format!("      - retry: {{max_attempts: 2, attempt: \"{{a{i}}}\", child: {{set: {{key: \"{{b{i}}}\", value: \"{{a{i}}}\"}}}}}}\n");
    }
    let lib = Library::load_str("tree.yaml", &src);
    let diags = check(&lib, &Registry::default(), &BuildOptions::default());
    let text = render_all(&diags, &lib.sources);
    assert!(text.contains("the check for keys read before they are written was skipped") && text.contains("docs/limits.md"), "{text}");
    assert!(diags.iter().all(|d| d.severity == reel_engine::diagnostic::Severity::Warning), "{text}");
}
