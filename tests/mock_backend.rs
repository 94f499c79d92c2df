//! `reel run --backend mock --mock FILE`: the scriptable mock robot from the command line, on
//! virtual time, with its command log written out; errors in a script name the file, line,
//! column, field and value.

mod common;

use common::{reel, trace_lines};

#[test]
fn a_tree_runs_on_a_scripted_mock_and_its_commands_are_written_out() {
    let dir = tempfile::tempdir().unwrap();
    let (log, trace) = (dir.path().join("commands.jsonl"), dir.path().join("trace.jsonl"));
    let (code, out, err) = reel(&[
        "run", "trees/grasp_thread.yaml", "--mock", "trees/tests/mocks/miss_once.yaml", "--mock-log", log.to_str().unwrap(), "--trace", trace.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(out.contains("on the mock robot from trees/tests/mocks/miss_once.yaml, mock clock"), "{out}");
    assert!(out.contains("finished: success"), "{out}");
    assert!(out.lines().any(|l| l.trim_start().starts_with("attempt") && l.trim_end().ends_with(" 2")), "the second attempt held: {out}");
    let commands = trace_lines(&log);
    let jaw: Vec<f64> = commands.iter().filter(|c| c["command"] == "jaw_move").map(|c| c["angle_rad"].as_f64().unwrap().to_degrees().round()).collect();
    assert_eq!(jaw, [60.0, -20.0, 60.0, 60.0, -20.0], "{commands:?}");
    assert!(commands.iter().all(|c| c["arm"] == "psm1" && c["t"].is_number()), "{commands:?}");
    assert!(out.contains(&format!("mock robot: {} command(s) received, written to {}", commands.len(), log.display())), "{out}");
    // The trace has them too, as backend events, and its header names the mock.
    let t = trace_lines(&trace);
    assert_eq!(t[0]["backend"], "mock");
    assert_eq!(t.iter().filter(|l| l["event"] == "backend" && l["source"] == "mock").count(), commands.len());
}

#[test]
fn errors_in_a_mock_script_name_the_position_the_field_and_the_value() {
    let dir = tempfile::tempdir().unwrap();
    let script = dir.path().join("mock.yaml");
    std::fs::write(&script, "arms:\n  psm1:\n    moves: [succeed, {fualt: 300ms}]\n    jaw: [{slip: soon}]\n").unwrap();
    let (code, out, err) = reel(&["run", "trees/idioms/parallel_arms.yaml", "--mock", script.to_str().unwrap()]);
    assert_eq!(code, 2, "{out}");
    let f = script.display().to_string();
    assert!(err.contains(&format!("{f}:3:23")) && err.contains("`psm1.moves[1]`: unknown outcome `fualt`") && err.contains("did you mean `fault`?"), "{err}");
    assert!(err.contains(&format!("{f}:4:18")) && err.contains("`psm1.jaw[0]`: expected duration like `0.5s` or `500ms`, found `soon`"), "{err}");
    assert!(!out.contains("running tree"), "nothing ran: {out}");
    let (code, _, err) = reel(&["run", "trees/idioms/parallel_arms.yaml", "--mock", "tests/data/no-such-mock.yaml"]);
    assert_eq!(code, 2);
    assert!(err.contains("cannot read mock script `tests/data/no-such-mock.yaml`"), "{err}");
}

#[test]
fn mock_flags_are_explained() {
    let (code, _, err) = reel(&["run", "trees/idioms/parallel_arms.yaml", "--backend", "mock"]);
    assert_eq!(code, 2);
    assert!(err.contains("--backend mock needs its script: --mock FILE"), "{err}");
    let (code, _, err) = reel(&["run", "trees/idioms/parallel_arms.yaml", "--mock", "examples/tests/mocks/arms.yaml", "--time-scale", "1"]);
    assert_eq!(code, 2);
    assert!(err.contains("the mock robot runs on virtual time"), "{err}");
    let (code, _, err) = reel(&["run", "trees/idioms/parallel_arms.yaml", "--mock", "examples/tests/mocks/arms.yaml", "--scene", "scenes/easy-7.yaml"]);
    assert_eq!(code, 2);
    assert!(err.contains("--scene is for the simulator"), "{err}");
    let (code, _, err) = reel(&["run", "trees/demo.yaml", "--backend", "none", "--mock-log", "/tmp/x.jsonl"]);
    assert_eq!(code, 2);
    assert!(err.contains("--mock-log writes the mock robot's commands"), "{err}");
}

#[test]
fn a_scripted_busy_move_is_halted_by_a_timeout_in_virtual_time() {
    // A 20 s timeout on a move that never ends fires at 20 s of the mock's (virtual) time.
    let dir = tempfile::tempdir().unwrap();
    let tree = dir.path().join("t.yaml");
    std::fs::write(&tree, "trees:\n  t:\n    timeout: {duration: 20s, child: {move_arm_by: {arm: psm1, offset: [0, 0, 5mm]}}}\n").unwrap();
    let (code, out, err) = reel(&["run", tree.to_str().unwrap(), "--mock", "examples/tests/mocks/busy.yaml"]);
    assert_eq!(code, 1, "{out}\n{err}");
    assert!(out.contains("timed out after 20s") && out.contains("finished: failure") && out.contains("20.000 s on the mock clock"), "{out}");
}
