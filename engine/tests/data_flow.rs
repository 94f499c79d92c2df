//! Data flow through the builder and its checks: literals reaching nested subtrees, keys read
//! before any write (and what happens when it happens), units, typed initial values and inputs,
//! `main:` ambiguity and libraries, substitution rules that match nothing or write outputs.

mod common;

use std::time::Duration;

use common::{Log, registry};
use reel_engine::diagnostic::render_all;
use reel_engine::{BuildOptions, Direction, FnAction, Library, NodeSpec, Observer, PortSpec, PortType, Ports, Registry, Severity, Status, Substitution, Transition, Value};

fn check_text(src: &str, reg: &Registry) -> String {
    let lib = Library::load_str("tree.yaml", src);
    render_all(&reel_engine::check(&lib, reg, &BuildOptions::default()), &lib.sources)
}

/// `nudge: {offset: [dx, dy, dz]}` (a list of lengths) writes `got` (the list, in metres).
fn registry_with_lengths(log: &Log) -> Registry {
    let mut r = registry(log);
    let spec = NodeSpec::action("nudge", "moves by an offset")
        .port(PortSpec::typed("offset", Direction::In, PortType::List(Box::new(PortType::Length))))
        .port(PortSpec::typed("got", Direction::Out, PortType::List(Box::new(PortType::Length))));
    r.add_action(spec, |_| {
        Ok(Box::new(FnAction::new(|p: Ports| async move {
            let v: Vec<f64> = p.get("offset")?;
            p.set("got", v)?;
            Ok(Status::Success)
        })))
    });
    let spec = NodeSpec::action("nudge_mm", "moves by an offset given in mm").port(PortSpec::typed("offset", Direction::In, PortType::List(Box::new(PortType::Length))).unit("mm"));
    r.add_action(spec, |_| Ok(Box::new(FnAction::new(|_p: Ports| async move { Ok(Status::Success) }))));
    r
}

#[derive(Clone, Default)]
struct Notes(std::sync::Arc<std::sync::Mutex<Vec<String>>>);

impl Observer for Notes {
    fn on_transition(&mut self, t: &Transition<'_>) {
        if t.to == Status::Failure {
            self.0.lock().unwrap().push(format!("{} {} {}", t.node.path, t.code.unwrap_or("-"), t.note.unwrap_or("")));
        }
    }
}

#[tokio::test(start_paused = true)]
async fn a_literal_reaches_a_subtree_nested_in_a_subtree() {
    let log = Log::default();
    let src = "main: outer\ntrees:\n  outer:\n    subtree: {tree: middle, ports: {arm: psm2}}\n  middle:\n    subtree: {tree: inner, ports: {arm: \"{arm}\"}}\n  inner:\n    act: {id: \"{arm}\"}\n";
    let report = check_text(src, &registry(&log));
    assert!(!report.contains("nothing writes"), "the literal is seen: {report}");
    let lib = Library::load_str("tree.yaml", src);
    let (mut tree, warnings) = reel_engine::build(&lib, &registry(&log), &BuildOptions::default()).unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(tree.run().await.unwrap().status, Status::Success);
    assert_eq!(log.events(), ["psm2:start", "psm2:success"]);
}

const CATCH_READS_LATER_KEY: &str = "main: t\ntrees:\n  t:\n    try_catch:\n      - act: {id: a, result: failure}\n      - set: {key: \"{arm}\", value: psm1}\n      - act: {id: \"{arm}\"}\n";

#[test]
fn check_warns_of_a_key_read_before_it_is_written_and_says_on_which_path() {
    let report = check_text(CATCH_READS_LATER_KEY, &registry(&Log::default()));
    assert!(
        report.contains("warning: key `arm` may be read before it is written: `t/act#2` (port `id`) reads it when `t/act#1` fails and `t` runs its catch, before `t/set` writes it"),
        "{report}"
    );
    assert!(report.contains("tree.yaml:7:19"), "points at the reading port: {report}");
    // Written before every path to the read: no warning.
    let ok = "main: t\ntrees:\n  t:\n    try_catch:\n      - set: {key: \"{arm}\", value: psm1}\n      - act: {id: a, result: failure}\n      - act: {id: \"{arm}\"}\n";
    assert!(!check_text(ok, &registry(&Log::default())).contains("may be read"));
    // A fallback's second branch reading what the first writes only on success.
    let fb = "main: t\ntrees:\n  t:\n    fallback:\n      - sequence: [{act: {id: a, result: failure}}, {set: {key: \"{k}\", value: 1}}]\n      - act: {id: \"{k}\"}\n";
    let report = check_text(fb, &registry(&Log::default()));
    assert!(report.contains("reads it when `t/sequence/act` fails, before `t/sequence/set` writes it"), "{report}");
}

#[tokio::test(start_paused = true)]
async fn a_missing_value_in_a_cleanup_branch_fails_that_node_not_the_run() {
    let log = Log::default();
    let lib = Library::load_str("tree.yaml", CATCH_READS_LATER_KEY);
    let (mut tree, _) = reel_engine::build(&lib, &registry(&log), &BuildOptions::default()).unwrap();
    let notes = Notes::default();
    tree.add_observer(Box::new(notes.clone()));
    let out = tree.run().await.expect("the run ends with a status, not an error");
    assert_eq!(out.status, Status::Failure);
    let notes = notes.0.lock().unwrap().clone();
    assert!(notes.iter().any(|n| n.starts_with("t/act#2 missing_input input `id` is not set (key `arm` has no value)")), "{notes:?}");
}

#[test]
fn a_length_without_a_unit_is_an_error_naming_the_port_and_the_value() {
    let reg = registry_with_lengths(&Log::default());
    let report = check_text("trees:\n  t:\n    nudge: {offset: [0, 0, 15]}\n", &reg);
    assert!(report.contains("error: port `offset` of `nudge`: length `15` needs a unit: `15mm`, `15cm` or `15m` (only 0 may be written without one)"), "{report}");
    assert!(report.contains("tree.yaml:3:28"), "the caret is under the value: {report}");
    assert!(!check_text("trees:\n  t:\n    nudge: {offset: [0, 0, 15mm]}\n", &reg).contains("error"));
    // A port that declares its unit takes bare numbers in it.
    assert!(!check_text("trees:\n  t:\n    nudge_mm: {offset: [0, 0, 15]}\n", &reg).contains("error"));
}

#[tokio::test(start_paused = true)]
async fn initial_blackboard_values_take_the_type_of_their_ports() {
    let reg = registry_with_lengths(&Log::default());
    let src = "blackboard:\n  offset: [5mm, 0, 0]\ntrees:\n  t:\n    nudge: {offset: \"{offset}\", got: \"{got}\"}\n";
    let lib = Library::load_str("tree.yaml", src);
    let (mut tree, _) = reel_engine::build(&lib, &reg, &BuildOptions::default()).unwrap();
    assert_eq!(tree.run().await.unwrap().status, Status::Success);
    let bb = tree.blackboard();
    assert_eq!(bb.get(bb.find("got").unwrap()).unwrap().display(), "[0.005, 0, 0]");
    // Of the wrong type: an error at the value, with the port that fixes its type.
    let report = check_text("blackboard:\n  offset: fast\ntrees:\n  t:\n    nudge: {offset: \"{offset}\"}\n", &reg);
    assert!(report.contains("error: blackboard `offset`: expected list<length> as a YAML list, found `fast`"), "{report}");
    assert!(report.contains("tree.yaml:2:11") && report.contains("list<length> by `t` (port `offset`)"), "{report}");
    // A key nothing uses: a typo, most likely.
    let report = check_text("blackboard:\n  ofset: [5mm, 0, 0]\ntrees:\n  t:\n    nudge: {offset: \"{offset}\"}\n", &reg);
    assert!(report.contains("warning: blackboard `ofset` is not used by tree `t`") && report.contains("did you mean `offset`?"), "{report}");
}

#[test]
fn inputs_override_the_blackboard_and_are_typed_with_positions() {
    let reg = registry_with_lengths(&Log::default());
    let src = "blackboard:\n  offset: [5mm, 0, 0]\ntrees:\n  t:\n    nudge: {offset: \"{offset}\"}\n";
    let mut lib = Library::load_str("tree.yaml", src);
    lib.add_input("--set", "offset=[1mm, 0, 2mm]");
    let (tree, _) = reel_engine::build(&lib, &reg, &BuildOptions::default()).unwrap();
    let bb = tree.blackboard();
    assert_eq!(bb.get(bb.find("offset").unwrap()).unwrap().display(), "[0.001, 0, 0.002]");
    let mut lib = Library::load_str("tree.yaml", src);
    lib.add_input("--set", "offset=[1, 0, 0]");
    let err = reel_engine::build(&lib, &reg, &BuildOptions::default()).err().unwrap().to_string();
    assert!(err.contains("input `offset`: length `1` needs a unit") && err.contains("--> --set:1:8"), "{err}");
    let mut lib = Library::load_str("tree.yaml", src);
    lib.add_input("--set", "offset");
    assert!(lib.has_errors() && render_all(&lib.diagnostics, &lib.sources).contains("expected KEY=VALUE, found `offset`"));
}

#[test]
fn two_trees_without_main_is_a_check_error_unless_the_file_is_a_library() {
    let reg = registry(&Log::default());
    let two = "trees:\n  a: always_success\n  b: always_failure\n";
    let report = check_text(two, &reg);
    assert!(report.contains("error: the file defines 2 trees (a, b) and no `main:`, so `reel run` cannot choose one"), "{report}");
    assert!(report.contains("mark a file that is only included by others with `library: true`"), "{report}");
    let lib_src = "library: true\ntrees:\n  a: always_success\n  b: always_failure\n";
    let lib = Library::load_str("lib.yaml", lib_src);
    let diags = reel_engine::check(&lib, &reg, &BuildOptions::default());
    assert!(diags.iter().all(|d| d.severity != Severity::Error), "{}", render_all(&diags, &lib.sources));
    let err = reel_engine::build(&lib, &reg, &BuildOptions::default()).err().unwrap().to_string();
    assert!(err.contains("this file is a library (`library: true`): it has no tree to run; choose one with --tree (a, b)"), "{err}");
    let opts = BuildOptions { tree: Some("b".into()), ..Default::default() };
    assert!(reel_engine::build(&lib, &reg, &opts).is_ok());
}

fn rules(text: &str, lib: &mut Library) -> Vec<Substitution> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rules.yaml");
    std::fs::write(&path, text).unwrap();
    Substitution::load_into(&mut lib.sources, &path).unwrap()
}

#[test]
fn a_substitution_rule_that_matches_nothing_is_an_error() {
    let reg = registry(&Log::default());
    let mut lib = Library::load_str("tree.yaml", "trees:\n  t:\n    act: {name: grasp_thread, id: g}\n");
    let substitutions = rules("substitute:\n  - match: grasp_threads\n    status: success\n", &mut lib);
    let err = reel_engine::build(&lib, &reg, &BuildOptions { substitutions, ..Default::default() }).err().unwrap().to_string();
    assert!(err.contains("error: substitution rule `grasp_threads` matches no node of tree `t`"), "{err}");
    assert!(err.contains("rules.yaml:2:12") && err.contains("did you mean `grasp_thread`?"), "{err}");
}

/// A rule that replaces the writer of a key without scripting it is the cause of its readers
/// finding it unset: the warning names the rule, the port and the key, at the rule.
#[test]
fn a_rule_that_drops_a_written_key_is_named_as_the_cause() {
    let reg = registry(&Log::default());
    // (the node replaced, the help expected)
    let cases = [
        ("retry: {name: r, max_attempts: 2, attempt: \"{n}\", child: always_success}", "`retry` is not a leaf, so its outputs cannot be scripted"),
        ("act: {name: r, id: c, out: \"{n}\"}", "script the value with `outputs: {out: VALUE}`"),
    ];
    for (node, help) in cases {
        let mut lib = Library::load_str("tree.yaml", &format!("trees:\n  t:\n    sequence:\n      - {node}\n      - check: {{key: \"{{n}}\", op: \">=\", value: 1}}\n"));
        let substitutions = rules("substitute:\n  - match: r\n    status: success\n", &mut lib);
        let (_, warnings) = reel_engine::build(&lib, &reg, &BuildOptions { substitutions, ..Default::default() }).unwrap();
        let text = render_all(&warnings, &lib.sources);
        let port = if node.starts_with("retry") { "attempt" } else { "out" };
        assert!(text.contains(&format!("substitution rule `r` replaces `t/r`, whose port `{port}` writes key `n`: the stand-in does not write it")), "{node}:\n{text}");
        assert!(text.contains("rules.yaml:2:") && text.contains(help), "{node}:\n{text}");
    }
}

#[tokio::test(start_paused = true)]
async fn a_substituted_node_writes_its_outputs_for_the_nodes_that_read_them() {
    let log = Log::default();
    let reg = registry(&log);
    let src = "trees:\n  t:\n    sequence:\n      - act: {name: count, id: c, out: \"{n}\"}\n      - check: {key: \"{n}\", value: 7}\n";
    let mut lib = Library::load_str("tree.yaml", src);
    let substitutions = rules("substitute:\n  - match: count\n    status: success\n    after: 50ms\n    outputs: {out: 7}\n", &mut lib);
    let (mut tree, _) = reel_engine::build(&lib, &reg, &BuildOptions { substitutions, ..Default::default() }).unwrap();
    let t0 = tokio::time::Instant::now();
    assert_eq!(tree.run().await.unwrap().status, Status::Success);
    assert_eq!(t0.elapsed(), Duration::from_millis(50));
    assert!(log.events().is_empty(), "the real node never ran: {:?}", log.events());
    let bb = tree.blackboard();
    assert!(matches!(bb.get(bb.find("n").unwrap()), Some(Value::Int(7))));
    // An output the node does not have, or of the wrong type: errors in the rules file.
    let mut lib = Library::load_str("tree.yaml", src);
    let substitutions = rules("substitute:\n  - match: count\n    status: success\n    outputs: {otu: 7, out: seven}\n", &mut lib);
    let err = reel_engine::build(&lib, &reg, &BuildOptions { substitutions, ..Default::default() }).err().unwrap().to_string();
    assert!(err.contains("`t/count` (`act`) has no output port `otu`") && err.contains("outputs of `act`: out"), "{err}");
    assert!(err.contains("output `out` of `t/count` (int): expected int, found `seven`") && err.contains("rules.yaml:4:28"), "{err}");
}

#[test]
fn the_node_path_example_of_the_tree_format_doc_is_what_the_builder_makes() {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/tree-format.md")).unwrap();
    let example = doc.split("```yaml\n").nth(1).and_then(|b| b.split("```").next()).expect("the doc's first YAML example");
    // The included file is not in the doc: a one-node stand-in for the tree it defines.
    let mut text: String = example.lines().filter(|l| !l.trim_start().starts_with("include:")).map(|l| format!("{l}\n")).collect();
    text.push_str("  grasp_once:\n    check: {key: \"{thread}\", value: 1}\n");
    let mut reg = registry(&Log::default());
    reg.add_action(NodeSpec::action("reconstruct", "stub").port(PortSpec::typed("thread", Direction::Out, PortType::Any)), |_| {
        Ok(Box::new(FnAction::new(|_p: Ports| async move { Ok(Status::Success) })))
    });
    let lib = Library::load_str("tree-format.md", &text);
    let (tree, _) = reel_engine::build(&lib, &reg, &BuildOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let paths: Vec<String> = tree.structure().into_iter().map(|(i, _)| i.path.to_string()).collect();
    let quoted = doc.split("A node's").nth(1).expect("the node path paragraph");
    let said: Vec<&str> = quoted.split('`').skip(1).step_by(2).filter(|s| s.starts_with("pickup/")).collect();
    assert!(!said.is_empty(), "the paragraph names example paths");
    for p in said {
        assert!(paths.iter().any(|x| x == p), "docs/tree-format.md names `{p}`; the builder makes {paths:?}");
    }
}
