//! The records of a run: a trace that cannot be written fails the run and says what was lost;
//! an output pointed at one of the run's inputs is refused before anything is written.

use std::process::Command;

fn reel(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_reel")).args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().expect("run reel");
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn a_trace_on_a_full_disk_fails_the_run_and_says_what_was_lost() {
    // The tree succeeds; the record of it does not.
    let (code, out, err) = reel(&["run", "tests/data/recovering.yaml", "--backend", "none", "--trace", "/dev/full"]);
    assert!(code != 0 && code != 101, "exit {code}\n{out}{err}");
    assert!(err.contains("--trace `/dev/full`: writing failed after 0 line(s): No space left on device"), "{err}");
    assert!(err.contains("everything after is lost") && err.contains("(the tree finished: success)"), "{err}");
    // The mock robot's command log likewise.
    let (code, out, err) = reel(&["run", "trees/grasp_thread.yaml", "--mock", "trees/tests/mocks/miss_once.yaml", "--quiet", "--mock-log", "/dev/full"]);
    assert!(code != 0 && code != 101, "exit {code}\n{out}{err}");
    assert!(err.contains("--mock-log `/dev/full`: writing failed after 0 line(s): No space left on device"), "{err}");
}

#[test]
fn outputs_are_never_written_over_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let tree = dir.path().join("tree.yaml");
    let lib = dir.path().join("lib.yaml");
    let text = "include: [lib.yaml]\ntrees:\n  main: {subtree: inner}\n";
    std::fs::write(&tree, text).unwrap();
    std::fs::write(&lib, "library: true\ntrees:\n  inner: always_success\n").unwrap();
    let (tree_s, lib_s) = (tree.display().to_string(), lib.display().to_string());
    // The same file by another name counts too.
    let other_name = format!("{}/./tree.yaml", dir.path().display());
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["run", &tree_s, "--backend", "none", "--trace", &tree_s], "--trace"),
        (vec!["run", &tree_s, "--backend", "none", "--trace", &other_name], "--trace"),
        (vec!["run", &tree_s, "--backend", "none", "--trace", &lib_s], "--trace"),
        (vec!["run", &tree_s, "--mock", "examples/tests/mocks/arms.yaml", "--mock-log", "examples/tests/mocks/arms.yaml"], "--mock-log"),
    ];
    let mock_before = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/tests/mocks/arms.yaml")).unwrap();
    for (args, flag) in cases {
        let (code, out, err) = reel(&args);
        assert_eq!(code, 2, "{args:?}\n{out}{err}");
        assert!(err.contains(flag) && err.contains("an input of this run: writing it would destroy it"), "{args:?}: {err}");
    }
    assert_eq!(std::fs::read_to_string(&tree).unwrap(), text);
    assert!(std::fs::read_to_string(&lib).unwrap().contains("inner"));
    assert_eq!(std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/tests/mocks/arms.yaml")).unwrap(), mock_before);
}
