//! Reason codes a tree can branch on: `failure_reason` writes the code and message of the
//! failure inside its child, `reason_is` tests it, and a code no node registered is a load
//! error with the nearest known one.

use reel_engine::diagnostic::render_all;
use reel_engine::{ActionError, BuildOptions, Direction, Library, NodeSpec, PortSpec, PortType, Ports, Registry, Status, Value, check, tree_from_str};

/// The built-ins plus `fail_with: {code: C}`, a condition failing with reason code C (two codes
/// registered, as a skill library registers its own).
fn registry() -> Registry {
    let mut r = Registry::default();
    r.add_condition(NodeSpec::condition("fail_with", "fails with a code").port(PortSpec::typed("code", Direction::In, PortType::String)), |_| {
        Ok(Box::new(|p: &Ports| -> Result<bool, ActionError> {
            let code: String = p.get("code")?;
            Err(ActionError::failure(format!("it went wrong ({code})")).with_code(code))
        }))
    });
    r.add_reason_codes(&[("slipped", "the thread slipped"), ("empty_grasp", "the jaw closed on nothing")]);
    r
}

fn text(tree: &reel_engine::Tree, key: &str) -> Option<String> {
    let bb = tree.blackboard();
    match bb.get(bb.find(key)?)? {
        Value::Str(s) => Some(s.to_string()),
        other => panic!("`{key}` is {other:?}"),
    }
}

const BRANCH: &str = r#"
trees:
  t:
    fallback:
      - failure_reason:
          code: "{why}"
          message: "{msg}"
          child:
            sequence: [always_success, {fail_with: {code: CODE}}]
      - sequence:
          - reason_is: {code: "{why}", codes: [empty_grasp]}
          - set: {key: "{handled}", value: empty}
      - sequence:
          - reason_is: {code: "{why}", codes: [slipped, timeout]}
          - set: {key: "{handled}", value: slip_or_timeout}
"#;

#[tokio::test]
async fn a_tree_branches_on_the_code_of_the_failure() {
    let reg = registry();
    for (code, handled) in [("empty_grasp", Some("empty")), ("slipped", Some("slip_or_timeout")), ("timeout", Some("slip_or_timeout")), ("missing_input", None)] {
        let mut tree = tree_from_str(&BRANCH.replace("CODE", code), &reg).unwrap();
        let status = tree.run().await.unwrap().status;
        assert_eq!(status, if handled.is_some() { Status::Success } else { Status::Failure }, "{code}");
        assert_eq!(text(&tree, "why").as_deref(), Some(code));
        assert_eq!(text(&tree, "msg").as_deref(), Some(format!("it went wrong ({code})").as_str()));
        assert_eq!(text(&tree, "handled").as_deref(), handled, "{code}");
    }
}

#[tokio::test]
async fn a_failure_without_a_reason_writes_an_empty_code_and_an_old_reason_does_not_leak() {
    // The first failure_reason sees `slipped`; the second one's child fails without a reason
    // (a constant), after that: it must not report the earlier `slipped`.
    let src = r#"
trees:
  t:
    sequence:
      - force_success: {child: {failure_reason: {code: "{first}", child: {fail_with: {code: slipped}}}}}
      - force_success: {child: {failure_reason: {code: "{second}", child: always_failure}}}
      - failure_reason: {code: "{third}", child: always_success}
"#;
    let mut tree = tree_from_str(src, &registry()).unwrap();
    assert_eq!(tree.run().await.unwrap().status, Status::Success);
    assert_eq!(text(&tree, "first").as_deref(), Some("slipped"));
    assert_eq!(text(&tree, "second").as_deref(), Some(""));
    assert_eq!(text(&tree, "third"), None, "success writes nothing");
}

#[test]
fn an_unknown_code_is_a_load_error_with_the_nearest_known_one() {
    let src = "trees:\n  t:\n    reason_is: {code: \"{why}\", codes: [empty_grasp, slipd]}\n";
    let lib = Library::load_str("tree.yaml", src);
    let diags = check(&lib, &registry(), &BuildOptions::default());
    let text = render_all(&diags, &lib.sources);
    assert!(text.contains("unknown reason code `slipd`"), "{text}");
    assert!(text.contains("did you mean `slipped`?"), "{text}");
    assert!(text.contains("tree.yaml:3:"), "{text}");
    // the engine's own codes are known too
    let ok = Library::load_str("tree.yaml", "trees:\n  t:\n    reason_is: {code: \"{why}\", codes: [missing_input, timeout, substituted]}\n");
    let d = check(&ok, &registry(), &BuildOptions::default());
    let rendered = render_all(&d, &ok.sources);
    assert!(!rendered.contains("unknown reason code"), "{rendered}");
}

#[test]
fn a_substitution_scripting_an_unregistered_code_is_warned_about() {
    let lib = Library::load_str("tree.yaml", "trees:\n  t:\n    sequence: [{fail_with: {code: slipped}}]\n");
    let mut rule = reel_engine::Substitution::new("fail_with", vec![Status::Failure], std::time::Duration::ZERO);
    rule.code = Some("slipd".into());
    let opts = BuildOptions { substitutions: vec![rule], ..Default::default() };
    let (_, diags) = reel_engine::build(&lib, &registry(), &opts).expect("a warning, not an error");
    let text = render_all(&diags, &lib.sources);
    assert!(text.contains("scripts the reason code `slipd`, which no node registers"), "{text}");
    assert!(text.contains("did you mean `slipped`?"), "{text}");
    assert!(diags.iter().all(|d| d.severity == reel_engine::Severity::Warning), "{text}");
}
