//! Hostile or careless inputs through the command line (docs/limits.md): each is refused with
//! an error that names the flag, the file or the limit, never a panic (exit 101), an abort or
//! a hang.

use std::process::Command;
use std::time::{Duration, Instant};

/// Runs `reel` and returns (exit code, stdout, stderr, wall time).
fn reel(args: &[&str]) -> (i32, String, String, Duration) {
    let t0 = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_reel")).args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().expect("run reel");
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned(), t0.elapsed())
}

#[test]
fn out_of_range_flags_name_the_flag_and_value() {
    let tree = "tests/data/recovering.yaml";
    let cases: &[(&[&str], &str)] = &[
        (&["run", tree, "--backend", "none", "--max-rate", "1e-300"], "--max-rate must be between 0.001 and 1000000 ticks per second (see docs/limits.md), got 1e-300"),
        (&["run", tree, "--backend", "none", "--max-rate", "0"], "--max-rate must be between"),
        (&["run", tree, "--time-scale", "1e-300"], "--time-scale must be between 0.001 and 1000000 times real time (see docs/limits.md), got 1e-300"),
        (&["run", tree, "--time-scale", "inf"], "--time-scale must be between"),
    ];
    for (args, want) in cases {
        let (code, out, err, _) = reel(args);
        assert_eq!(code, 2, "{args:?}: {out}{err}");
        assert!(err.contains(want), "{args:?}: expected `{want}` in {err}");
    }
}

#[test]
fn devices_and_fifos_are_refused_without_reading() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("fifo.yaml");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let including = |target: &str| {
        let p = dir.path().join(format!("includes-{}.yaml", target.replace('/', "_")));
        std::fs::write(&p, format!("include: [{target}]\ntrees:\n  main: always_success\n")).unwrap();
        p.display().to_string()
    };
    let (inc_zero, inc_fifo) = (including("/dev/zero"), including(&fifo.display().to_string()));
    let fifo = fifo.display().to_string();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["check", "/dev/zero"], "cannot read `/dev/zero`: it is a device, not a regular file"),
        (vec!["check", &inc_zero], "cannot read `/dev/zero`: it is a device"),
        (vec!["check", &inc_fifo], "it is a FIFO (named pipe), not a regular file"),
        (vec!["check", &fifo], "it is a FIFO (named pipe)"),
        (vec!["graph", "/dev/zero"], "it is a device"),
        (vec!["run", "tests/data/recovering.yaml", "--backend", "none", "--substitute", "/dev/zero"], "cannot read `/dev/zero`: it is a device"),
    ];
    for (args, want) in cases {
        let (code, out, err, took) = reel(&args);
        assert!(code != 0 && code != 101, "{args:?}: exit {code}\n{out}{err}");
        assert!(err.contains(want), "{args:?}: expected `{want}` in {err}");
        assert!(took < Duration::from_secs(20), "{args:?} took {took:?}");
    }
}

/// A node path of 64 KiB (a long `name`) printed in the statistics table after the run.
#[test]
fn a_very_long_node_path_prints_in_the_statistics_table() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("long.yaml");
    let name = "n".repeat(64 * 1024);
    std::fs::write(&p, format!("trees:\n  main:\n    sequence:\n      - wait: {{name: {name}, duration: 1ms}}\n")).unwrap();
    let (code, out, err, _) = reel(&["run", &p.display().to_string(), "--backend", "none"]);
    assert_eq!(code, 0, "{err}");
    let row = out.lines().find(|l| l.starts_with("main/nnn")).unwrap_or_else(|| panic!("no row for the long node:\n{}", &out[..out.len().min(2000)]));
    assert!(row.contains('…') && row.chars().count() < 200, "{row}");
}

#[test]
fn sim_step_wait_is_bounded() {
    let dir = tempfile::tempdir().unwrap();
    for (wait, ok) in [("1e300", false), ("-1", false), (".nan", false), ("0.01", true)] {
        let p = dir.path().join("steps.yaml");
        std::fs::write(&p, format!("steps:\n  - {{wait_s: {wait}}}\n")).unwrap();
        let (code, out, err, took) = reel(&["sim", "step", "scenes/default.yaml", "--script", &p.display().to_string()]);
        assert!(took < Duration::from_secs(120), "wait_s {wait} took {took:?}");
        if ok {
            assert_eq!(code, 0, "wait_s {wait}: {out}{err}");
        } else {
            assert!(code != 0 && code != 101, "wait_s {wait}: exit {code}\n{out}{err}");
            assert!(err.contains("wait_s must be between 0 and 600 s") && err.contains(":2:"), "wait_s {wait}: {err}");
        }
    }
}
