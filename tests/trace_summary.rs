//! `reel trace summary FILE`: what happened in a run, from its trace alone.

mod common;

use common::reel;

#[test]
fn a_summary_tells_the_run_from_its_trace() {
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("t.jsonl");
    let (code, out, _) = reel(&["run", "trees/grasp_thread.yaml", "--mock", "trees/tests/mocks/miss_once.yaml", "--quiet", "--trace", trace.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}");
    let (code, out, err) = reel(&["trace", "summary", trace.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    for want in [
        "tree `grasp_thread` from trees/grasp_thread.yaml (23 nodes)",
        "backend: mock, scene trees/tests/mocks/../../../scenes/easy-7.yaml seed 0, mock script trees/tests/mocks/miss_once.yaml",
        "clock mock (simulated)",
        "result: success at",
        "phases (mock time, s):",
        "success  grasp_thread/attempts  (2 attempts)",
        "failure  attempts/subtree/grasp_once/approach/grasped",
        "backend events: mock",
        "last value of each key:",
    ] {
        assert!(out.contains(want), "missing `{want}` in:\n{out}");
    }
}

#[test]
fn a_summary_names_failures_with_their_reasons_and_codes_and_a_fatal_error() {
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("t.jsonl");
    let (code, out, _) = reel(&["run", "trees/demo.yaml", "--backend", "none", "--quiet", "--trace", trace.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}");
    let (_, out, _) = reel(&["trace", "summary", trace.to_str().unwrap()]);
    assert!(out.contains("demo/fallback/work_with_cleanup/timeout: timed out after 200ms [timeout]"), "{out}");
    assert!(out.contains("demo/fallback/work_with_cleanup/timeout/too_slow: `demo/fallback/work_with_cleanup/timeout` timed out after 200ms"), "{out}");
    // A run stopped by a fatal error: the summary says which. (A literal unknown op is refused
    // when the tree is checked; one read from a key is found only when the check runs.)
    let tree = dir.path().join("fatal.yaml");
    std::fs::write(&tree, "trees:\n  t:\n    check: {key: \"{k}\", value: 1, op: \"{o}\"}\n").unwrap();
    std::fs::write(dir.path().join("set.yaml"), "").unwrap();
    let (code, _, err) = reel(&["run", tree.to_str().unwrap(), "--backend", "none", "--set", "k=1", "--set", "o=~=", "--trace", trace.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    let (_, out, _) = reel(&["trace", "summary", trace.to_str().unwrap()]);
    assert!(out.contains("result: stopped with an error") && out.contains("fatal error: t: unknown op `~=` (use ==, !=, <, <=, >, >=)"), "{out}");
}

#[test]
fn a_trace_cut_short_is_summarised_and_a_bad_file_refused() {
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("t.jsonl");
    std::fs::write(&trace, "{\"event\":\"header\",\"tree\":\"t\",\"file\":\"t.yaml\"}\n{\"t\":0.5,\"node\":\"t\",\"type\":\"wait\",\"from\":\"idle\",\"status\":\"running\",\"attempt\":1}\n{\"t\":0.7,\"no").unwrap();
    let (code, out, err) = reel(&["trace", "summary", trace.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("the last line is cut short"), "{err}");
    assert!(out.contains("result: none recorded (the run was killed, or is still running)"), "{out}");
    std::fs::write(&trace, "not json\n{}\n").unwrap();
    let (code, _, err) = reel(&["trace", "summary", trace.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains(":1: not a trace line"), "{err}");
}
