//! `reel check` error classes: each rendered diagnostic (file:line:col, the source line, a
//! caret, and "did you mean") is a snapshot.

use reel_engine::diagnostic::render_all;
use reel_engine::{BuildOptions, Library, Registry, check};

fn diagnose(lib: &Library) -> String {
    let diags = check(lib, &Registry::default(), &BuildOptions::default());
    assert!(!diags.is_empty(), "expected a diagnostic");
    render_all(&diags, &lib.sources)
}

fn from_str(src: &str) -> String {
    diagnose(&Library::load_str("tree.yaml", src))
}

macro_rules! snap {
    ($name:ident, $src:expr) => {
        #[test]
        fn $name() {
            insta::assert_snapshot!(from_str($src));
        }
    };
}

snap!(unknown_node_type_suggests, "trees:\n  main:\n    sequence:\n      - retyr:\n          max_attempts: 3\n          child: always_success\n");
snap!(unknown_port_suggests, "trees:\n  main:\n    retry:\n      max_attempt: 3\n      child: always_success\n");
snap!(missing_required_port, "trees:\n  main:\n    timeout:\n      child: always_success\n");
snap!(literal_of_wrong_type, "trees:\n  main:\n    wait: {duration: fast}\n");
snap!(
    key_type_mismatch_between_ports,
    "trees:\n  main:\n    sequence:\n      - retry: {max_attempts: 2, attempt: \"{n}\", child: always_success}\n      - wait: {duration: \"{n}\"}\n"
);
snap!(unknown_subtree_suggests, "main: main\ntrees:\n  main:\n    subtree: grasp_threed\n  grasp_thread:\n    always_success\n");
snap!(recursive_subtree, "main: main\ntrees:\n  main:\n    subtree: a\n  a:\n    sequence: [{subtree: b}]\n  b:\n    subtree: a\n");
snap!(duplicate_node_names, "trees:\n  main:\n    sequence:\n      - wait: {name: pause, duration: 1s}\n      - wait: {name: pause, duration: 2s}\n");
snap!(key_read_but_never_written, "trees:\n  main:\n    check: {key: \"{grasped}\", value: true}\n");
snap!(malformed_yaml, "trees:\n  main:\n    sequence: [always_success\n");
snap!(node_with_two_keys, "trees:\n  main:\n    sequence:\n      - wait: {duration: 1s}\n        always_success: {}\n");
snap!(too_few_children, "trees:\n  main:\n    if_then_else: [always_success]\n");
snap!(output_port_given_a_literal, "trees:\n  main:\n    retry: {max_attempts: 2, attempt: 3, child: always_success}\n");
snap!(unknown_top_level_key, "main: main\ntree:\n  main: always_success\n");
snap!(unknown_main_tree, "main: mian\ntrees:\n  main: always_success\n");
snap!(subtree_port_that_does_not_exist, "main: main\ntrees:\n  main:\n    subtree: {tree: inner, ports: {resutl: \"{r}\"}}\n  inner:\n    set: {key: \"{result}\", value: 1}\n");
snap!(duplicate_yaml_key, "trees:\n  main:\n    wait: {duration: 1s, duration: 2s}\n");

fn fixture(name: &str) -> Library {
    Library::load_files(&[format!("tests/fixtures/{name}")])
}

#[test]
fn include_cycle() {
    insta::assert_snapshot!(diagnose(&fixture("cycle_a.yaml")));
}

#[test]
fn missing_include_file() {
    let out = diagnose(&fixture("missing_include.yaml"));
    // The OS error text varies; the position and file name must not.
    let first = out.lines().take(6).collect::<Vec<_>>().join("\n");
    insta::assert_snapshot!(first.replace("No such file or directory (os error 2)", "<not found>"));
}

#[test]
fn duplicate_tree_names_across_files() {
    insta::assert_snapshot!(diagnose(&fixture("dup_tree.yaml")));
}

#[test]
fn includes_resolve_relative_to_the_file() {
    let lib = Library::load_files(&["tests/fixtures/common.yaml"]);
    let diags = check(&lib, &Registry::default(), &BuildOptions::default());
    assert!(diags.is_empty(), "{}", render_all(&diags, &lib.sources));
}

#[test]
fn missing_file_on_the_command_line() {
    let lib = Library::load_files(&["tests/fixtures/nope.yaml"]);
    let out = diagnose(&lib);
    assert!(out.contains("cannot read `tests/fixtures/nope.yaml`"), "{out}");
}
