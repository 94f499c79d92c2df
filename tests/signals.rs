//! `reel run` and signals: SIGINT, SIGTERM and SIGHUP halt the tree, run its cleanup, finish
//! the trace and print the statistics, then exit with 128 + the signal; a second signal
//! aborts the cleanup. Each test signals only the `reel` it spawned.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Starts `reel run TREE --backend none --trace TRACE`, its output to files in `dir`.
fn spawn(dir: &Path, tree: &Path) -> Child {
    let trace = dir.join("trace.jsonl");
    Command::new(env!("CARGO_BIN_EXE_reel"))
        .args(["run", tree.to_str().unwrap(), "--backend", "none", "--trace", trace.to_str().unwrap()])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::fs::File::create(dir.join("out.txt")).unwrap())
        .stderr(std::fs::File::create(dir.join("err.txt")).unwrap())
        .spawn()
        .unwrap()
}

fn wait_for_trace(dir: &Path, text: &str) {
    let t0 = Instant::now();
    while !std::fs::read_to_string(dir.join("trace.jsonl")).unwrap_or_default().contains(text) {
        assert!(t0.elapsed() < Duration::from_secs(30), "`{text}` never appeared in the trace");
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn kill(child: &Child, signal: &str) {
    assert!(Command::new("kill").args([&format!("-{signal}"), &child.id().to_string()]).status().unwrap().success());
}

/// Waits for the child (at most 30 s) and returns its exit code.
fn exit_code(child: &mut Child) -> Option<i32> {
    let t0 = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status.code();
        }
        if t0.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            panic!("reel did not exit after the signal");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

const BUSY: &str = "trees:\n  busy:\n    retry: {max_attempts: -1, child: always_failure}\n";
const LONG: &str = "trees:\n  long:\n    try_catch:\n      - wait: {name: long_work, duration: 30s}\n      - wait: {name: retract, duration: 50ms}\n";

#[test]
fn each_signal_halts_cleans_up_and_exits_with_its_code() {
    for (tree, started, cleaned) in [(LONG, "long_work", Some("retract")), (BUSY, "always_failure", None)] {
        for (signal, code) in [("INT", 130), ("TERM", 143), ("HUP", 129)] {
            let dir = tempfile::tempdir().unwrap();
            let file = dir.path().join("tree.yaml");
            std::fs::write(&file, tree).unwrap();
            let mut child = spawn(dir.path(), &file);
            wait_for_trace(dir.path(), started);
            kill(&child, signal);
            let what = format!("SIG{signal} to {started}");
            assert_eq!(exit_code(&mut child), Some(code), "{what}: {}", std::fs::read_to_string(dir.path().join("err.txt")).unwrap());
            let out = std::fs::read_to_string(dir.path().join("out.txt")).unwrap();
            let err = std::fs::read_to_string(dir.path().join("err.txt")).unwrap();
            assert!(err.contains(&format!("SIG{signal}: halting the tree")), "{what}: {err}");
            assert!(out.contains(&format!("interrupted by SIG{signal}")) && out.contains("running s"), "{what}: statistics missing");
            let trace = std::fs::read_to_string(dir.path().join("trace.jsonl")).unwrap();
            let last: serde_json::Value = serde_json::from_str(trace.lines().last().unwrap()).unwrap();
            assert_eq!(last["interrupted"], true, "{what}: the trace ends with the run's end: {last}");
            if let Some(c) = cleaned {
                assert!(trace.lines().any(|l| l.contains(c) && l.contains("\"status\":\"success\"")), "{what}: the cleanup did not run");
            }
        }
    }
}

#[test]
fn a_second_signal_aborts_the_cleanup() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("tree.yaml");
    std::fs::write(&file, LONG.replace("retract, duration: 50ms", "retract, duration: 30s")).unwrap();
    let mut child = spawn(dir.path(), &file);
    wait_for_trace(dir.path(), "long_work");
    kill(&child, "INT");
    wait_for_trace(dir.path(), "retract");
    kill(&child, "TERM");
    assert_eq!(exit_code(&mut child), Some(143));
    let err = std::fs::read_to_string(dir.path().join("err.txt")).unwrap();
    assert!(err.contains("SIGTERM: aborted during cleanup"), "{err}");
}

/// True once the process catches SIGINT (bit 2 of `SigCgt` in /proc/PID/status).
fn catches_sigint(pid: u32) -> bool {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    status.lines().find_map(|l| l.strip_prefix("SigCgt:")).and_then(|m| u64::from_str_radix(m.trim(), 16).ok()).is_some_and(|m| m & 0b10 != 0)
}

/// A signal while the simulator settles its scene (before the tree runs) is not lost and does
/// not kill the process silently: the run starts, halts at once and writes its trace.
#[test]
fn a_signal_before_the_run_starts_halts_it_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("trace.jsonl");
    let mut child = Command::new(env!("CARGO_BIN_EXE_reel"))
        .args(["run", "tests/data/long_with_cleanup.yaml", "--trace", trace.to_str().unwrap()])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(dir.path().join("err.txt")).unwrap())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while !catches_sigint(child.id()) {
        assert!(t0.elapsed() < Duration::from_secs(30), "the handlers were never installed");
        std::thread::sleep(Duration::from_millis(1));
    }
    kill(&child, "INT");
    assert_eq!(exit_code(&mut child), Some(130), "{}", std::fs::read_to_string(dir.path().join("err.txt")).unwrap());
    let text = std::fs::read_to_string(&trace).unwrap();
    let last: serde_json::Value = serde_json::from_str(text.lines().last().unwrap()).unwrap();
    assert_eq!((last["event"].as_str(), last["interrupted"].as_bool()), (Some("end"), Some(true)), "{text}");
}
