//! `reel test`: the test files shipped in trees/tests/ and examples/tests/ pass (CI runs them
//! here), a failed expectation is reported in the style of `cargo test` and in JUnit XML, and a
//! malformed test file is refused with its positions.

mod common;

use common::reel;

fn shipped() -> Vec<String> {
    let mut out = Vec::new();
    for dir in ["trees/tests", "examples/tests"] {
        let mut files: Vec<String> = std::fs::read_dir(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(dir))
            .unwrap()
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
            .map(|p| format!("{dir}/{}", p.file_name().unwrap().to_string_lossy()))
            .collect();
        files.sort();
        out.extend(files);
    }
    out
}

#[test]
fn the_shipped_test_files_pass() {
    let files = shipped();
    assert!(files.len() >= 3, "{files:?}");
    let dir = tempfile::tempdir().unwrap();
    let junit = dir.path().join("junit.xml");
    let mut args = vec!["test", "--junit", junit.to_str().unwrap()];
    args.extend(files.iter().map(String::as_str));
    let (code, out, err) = reel(&args);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(out.contains("test result: ok."), "{out}");
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(xml.contains("failures=\"0\"") && xml.matches("<testcase ").count() >= 15, "{xml}");
}

#[test]
fn a_failed_expectation_is_reported_like_cargo_test_and_in_junit() {
    let dir = tempfile::tempdir().unwrap();
    let root = env!("CARGO_MANIFEST_DIR");
    let file = dir.path().join("wrong.yaml");
    std::fs::write(
        &file,
        format!(
            "backend: {{mock: {root}/examples/tests/mocks/fault.yaml}}\ncases:\n  - name: expects the wrong thing\n    node: {{move_arm_by: {{arm: psm1, offset: [0, 0, 5mm]}}}}\n    expect:\n      status: success\n      commands:\n        - {{arm: psm2, move_cp: ~}}\n  - name: expects the right thing\n    node: {{move_arm_by: {{arm: psm1, offset: [0, 0, 5mm]}}}}\n    expect: {{status: failure, reason: FAULT}}\n"
        ),
    )
    .unwrap();
    let junit = dir.path().join("junit.xml");
    let (code, out, _) = reel(&["test", file.to_str().unwrap(), "--junit", junit.to_str().unwrap()]);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("expects the wrong thing ... FAILED") && out.contains("expects the right thing ... ok"), "{out}");
    assert!(out.contains("expected status success, got failure (`case` failed: PSM1: arm in FAULT during move_cp: scripted FAULT)"), "{out}");
    assert!(out.contains("expected command 1 `{arm: psm2, move_cp: ~}`") && out.contains("psm1  move_cp [-10.0mm, 0.0mm, 105.0mm]"), "{out}");
    assert!(out.contains("test result: FAILED. 1 passed; 1 failed"), "{out}");
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(xml.contains("tests=\"2\" failures=\"1\"") && xml.contains("<failure message=\"expected status success, got failure"), "{xml}");
    // --filter runs only what matches.
    let (code, out, _) = reel(&["test", file.to_str().unwrap(), "--filter", "right"]);
    assert_eq!(code, 0, "{out}");
    assert!(out.contains("1 passed; 0 failed; 1 filtered out"), "{out}");
}

#[test]
fn a_malformed_test_file_is_refused_with_positions() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("bad.yaml");
    std::fs::write(&file, "cases:\n  - name: one\n    node: always_success\n    expect: {staus: success}\n  - name: two\n    node: always_success\n    backend: {mock: nope.yaml}\n    expect: {status: success}\n  - name: three\n    node: always_success\n    expect: {status: sucess}\n").unwrap();
    let (code, out, err) = reel(&["test", file.to_str().unwrap()]);
    assert_eq!(code, 2, "{out}\n{err}");
    let f = file.display().to_string();
    assert!(err.contains(&format!("{f}:4:14")) && err.contains("unknown field `staus` of `expect`") && err.contains("did you mean `status`?"), "{err}");
    assert!(err.contains(&format!("{f}:7:21")) && err.contains("`backend.mock`: no file"), "{err}");
    assert!(err.contains("`expect.status`: expected success, failure or error, found `sucess`"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    // A case that expects nothing is refused: a test must check something.
    std::fs::write(&file, "cases:\n  - name: nothing\n    node: always_success\n").unwrap();
    let (code, _, err) = reel(&["test", file.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("case `nothing` expects nothing"), "{err}");
}
