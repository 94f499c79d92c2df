//! Running the `reel` binary from the end-to-end tests.

#![allow(dead_code)]

use std::process::Command;

/// Runs `reel ARGS` in the repository root: (exit code, stdout, stderr).
pub fn reel(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_reel")).args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().expect("run reel");
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// The JSON lines of a trace file.
pub fn trace_lines(path: &std::path::Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(path).unwrap().lines().map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}"))).collect()
}
