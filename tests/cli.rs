//! End-to-end tests of the `reel` command line.

use std::process::Command;

fn reel(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_reel")).args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().expect("run reel");
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn check_reports_errors_with_positions_and_suggestions() {
    let (code, _, err) = reel(&["check", "tests/data/bad.yaml"]);
    assert_ne!(code, 0);
    assert!(err.contains("tests/data/bad.yaml:5:9"), "{err}");
    assert!(err.contains("did you mean `retry`?"), "{err}");
    assert!(err.contains("tests/data/bad.yaml:8:16") && err.contains("did you mean `duration`?"), "{err}");
    assert!(err.contains("      - retyr:"), "the source line is shown: {err}");
}

#[test]
fn check_knows_the_skills_reason_codes_and_suggests_the_nearest() {
    let (code, _, err) = reel(&["check", "tests/data/unknown_reason_code.yaml"]);
    assert_ne!(code, 0);
    assert!(err.contains("unknown reason code `empty_grsp`"), "{err}");
    assert!(err.contains("did you mean `empty_grasp`?"), "{err}");
    assert!(err.contains("tests/data/unknown_reason_code.yaml:9:"), "{err}");
    assert!(!err.contains("`slipped`"), "a skill's code is known: {err}");
}

/// Every tree file under trees/ (idioms and libraries included; substitution rules in `rules/`
/// and test files and mock scripts in `tests/` folders left out).
fn shipped_trees() -> Vec<std::path::PathBuf> {
    fn walk(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
        let mut entries: Vec<_> = std::fs::read_dir(dir).unwrap().filter_map(|e| e.ok().map(|e| e.path())).collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                if p.file_name().is_some_and(|n| n != "rules" && n != "tests") {
                    walk(&p, out);
                }
            } else if p.extension().is_some_and(|x| x == "yaml") {
                out.push(p);
            }
        }
    }
    let mut out = Vec::new();
    walk(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/trees")), &mut out);
    out
}

#[test]
fn check_accepts_the_shipped_trees() {
    let trees: Vec<String> = shipped_trees().iter().map(|p| p.display().to_string()).collect();
    assert!(trees.len() >= 10, "{trees:?}");
    let mut args = vec!["check"];
    args.extend(trees.iter().map(|s| s.as_str()));
    let (code, out, err) = reel(&args);
    assert_eq!(code, 0, "{out}{err}");
}

/// Each shipped tree that says how to run it (`# run: ARGS` and `# expect: STATUS` in its
/// header) runs that way and ends as it says: the idioms in trees/idioms/ teach by running.
#[test]
fn shipped_trees_run_as_their_headers_say() {
    let root = env!("CARGO_MANIFEST_DIR");
    let mut ran = Vec::new();
    for path in shipped_trees() {
        let text = std::fs::read_to_string(&path).unwrap();
        let header = |key: &str| text.lines().take_while(|l| l.starts_with('#')).find_map(|l| l.strip_prefix(key).map(|v| v.trim().to_string()));
        let Some(args) = header("# run:") else { continue };
        let expect = header("# expect:").unwrap_or_else(|| panic!("{}: `# run:` without `# expect:`", path.display()));
        let rel = path.strip_prefix(root).unwrap().display().to_string();
        let mut argv = vec!["run", rel.as_str(), "--quiet"];
        argv.extend(args.split_whitespace());
        let (code, out, err) = reel(&argv);
        let want = match expect.as_str() {
            "success" => 0,
            "failure" => 1,
            other => panic!("{rel}: unknown expectation `{other}`"),
        };
        assert_eq!(code, want, "{rel} (reel {}): expected {expect}\n{out}\n{err}", argv.join(" "));
        assert!(out.contains(&format!("finished: {expect}")), "{rel}: {out}");
        ran.push(rel);
    }
    for idiom in ["retry_with_backoff", "recovery_node", "try_catch_cleanup", "reactive_guard", "timeout", "parallel_arms", "include_subtree", "substitution"] {
        assert!(ran.iter().any(|r| r.ends_with(&format!("idioms/{idiom}.yaml"))), "idiom {idiom} not run: {ran:?}");
    }
}

#[test]
fn check_missing_file_fails_cleanly() {
    let (code, _, err) = reel(&["check", "tests/data/nope.yaml"]);
    assert_ne!(code, 0);
    assert!(err.contains("cannot read `tests/data/nope.yaml`"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn run_with_substitutions_recovers_and_traces() {
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("trace.jsonl");
    let (code, out, err) = reel(&["run", "tests/data/recovering.yaml", "--substitute", "tests/data/grasp_fails_twice.yaml", "--trace", trace.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("finished: success"), "{out}");
    let text = std::fs::read_to_string(&trace).unwrap();
    let all: Vec<serde_json::Value> = text.lines().map(|l| serde_json::from_str(l).expect("JSON line")).collect();
    // Status lines (the others have an `event`: the header, writes, backend events, the end).
    let lines: Vec<&serde_json::Value> = all.iter().filter(|l| l.get("event").is_none()).collect();
    let grasp_failures = lines.iter().filter(|l| l["node"].as_str().unwrap().ends_with("grasp_thread") && l["status"] == "failure").count();
    assert_eq!(grasp_failures, 2, "{text}");
    let attempts: Vec<u64> = lines
        .iter()
        .filter(|l| l["node"].as_str().unwrap().ends_with("grasp_thread") && l["status"] == "running")
        .map(|l| l["attempt"].as_u64().unwrap())
        .collect();
    assert_eq!(attempts, [1, 2, 3]);
    // The statistics table is printed at the end.
    assert!(out.contains("ticks") && out.contains("pickup/sequence/grasp_thread"), "{out}");
}

#[test]
fn run_exit_code_is_the_final_status() {
    let (code, out, _) = reel(&["run", "tests/data/recovering.yaml", "--substitute", "tests/data/always_fails.yaml"]);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("finished: failure"), "{out}");
}

#[test]
fn bad_flags_are_explained() {
    let (code, _, err) = reel(&["run", "tests/data/recovering.yaml", "--max-rate", "0"]);
    assert_eq!(code, 2);
    assert!(err.contains("--max-rate must be between"), "{err}");
    let (code, _, err) = reel(&["run", "tests/data/recovering.yaml", "--substitute", "tests/data/bad.yaml"]);
    assert_ne!(code, 0);
    assert!(err.contains("expected `substitute:`"), "{err}");
}

#[test]
fn schema_is_json_listing_node_types() {
    let (code, out, _) = reel(&["schema"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let names = v["$defs"]["node_types"]["enum"].as_array().unwrap();
    for n in ["sequence", "retry", "try_catch", "recovery", "subtree", "wait"] {
        assert!(names.iter().any(|x| x == n), "{n} missing");
    }
}

#[test]
fn graph_writes_dot() {
    let (code, out, err) = reel(&["graph", "tests/data/recovering.yaml"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.starts_with("digraph") && out.contains("grasp_thread"), "{out}");
}

#[test]
fn ctrl_c_halts_the_tree_and_runs_cleanup_before_exit() {
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("trace.jsonl");
    let child = Command::new(env!("CARGO_BIN_EXE_reel"))
        // No robot: the wall clock, so the 30 s wait really takes 30 s (on the simulator's clock
        // it would be over in a moment).
        .args(["run", "tests/data/long_with_cleanup.yaml", "--backend", "none", "--trace", trace.to_str().unwrap()])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the long action is running (its start is in the trace), then interrupt.
    let t0 = std::time::Instant::now();
    while !std::fs::read_to_string(&trace).unwrap_or_default().contains("long_work") {
        assert!(t0.elapsed().as_secs() < 20, "the tree never started");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let status = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(status.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(&trace).unwrap();
    let halted = text.lines().any(|l| l.contains("long_work") && l.contains("\"from\":\"running\"") && l.contains("\"status\":\"idle\""));
    let cleaned = text.lines().any(|l| l.contains("retract") && l.contains("\"status\":\"success\""));
    assert!(halted && cleaned, "{text}");
}

#[test]
fn eval_reconstruct_sim_prints_a_table_and_writes_json() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("sim.json");
    let pictures = dir.path().join("pictures/sim");
    let (code, out, err) = reel(&["eval", "reconstruct-sim", "--scene", "scenes/medium-7.yaml", "--noise", "0,5", "--quiet", "--json", json.to_str().unwrap(), "--pictures", pictures.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("medium-7") && out.contains("summary: 2 cases, 0 failed"), "{out}");
    assert!(out.contains(&format!("pictures: 2 in {}", pictures.display())), "{out}");
    let rows: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 2);
    for r in rows {
        assert_eq!(r["ok"], true, "{r}");
        let mean = r["mean_curve_error_mm"].as_f64().unwrap();
        assert!(mean > 0.0 && mean < 2.0, "{r}");
    }
    assert_eq!(rows[1]["noise_std"], 5.0);
    // one picture per case, named in the JSON, a PNG
    for (r, name) in rows.iter().zip(["medium-7_noise0_blur0.png", "medium-7_noise5_blur0.png"]) {
        let p = pictures.join(name);
        assert_eq!(r["picture"].as_str(), Some(p.to_str().unwrap()), "{r}");
        assert!(is_png(&p), "{}", p.display());
    }
}

fn is_png(p: &std::path::Path) -> bool {
    std::fs::read(p).is_ok_and(|b| b.len() > 1000 && b.starts_with(b"\x89PNG"))
}

#[test]
fn the_pickup_records_the_grasp_selection_and_a_picture_of_the_cone_before_each_handoff() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("rec");
    let (code, out, err) = reel(&["run", "trees/needle_pickup_open_loop.yaml", "--scene", "scenes/easy-7.yaml", "--record", rec.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(out.contains(&format!("fishing: 1 picture(s) of the cone under the holder in {}", rec.display())), "{out}");
    for name in ["reconstruct_001.png", "select_grasp_001.png", "fishing_001.png"] {
        assert!(is_png(&rec.join(name)), "{name}");
    }
}

#[test]
fn run_records_a_picture_of_every_reconstruction_attempt() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("rec");
    let (code, out, err) = reel(&["run", "trees/grasp_thread.yaml", "--scene", "scenes/easy-7.yaml", "--record", rec.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}\n{err}");
    let attempts = out.lines().filter(|l| l.contains("success") && l.trim_end().ends_with("grasp_once/reconstruct")).count();
    assert!(attempts >= 1, "{out}");
    assert!(out.contains(&format!("perception: {attempts} picture(s) of reconstruction attempts in {}", rec.display())), "{out}");
    for n in 1..=attempts {
        assert!(is_png(&rec.join(format!("reconstruct_{n:03}.png"))), "picture {n}");
        assert!(is_png(&rec.join(format!("select_grasp_{n:03}.png"))), "grasp picture {n}");
    }
    assert!(out.contains(&format!("grasp selection: {attempts} picture(s) of ranked candidates in {}", rec.display())), "{out}");
    // a directory that cannot be made is refused, by name, before the tree starts
    let file = dir.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let bad = file.join("rec");
    let (code, out, err) = reel(&["run", "trees/grasp_thread.yaml", "--scene", "scenes/easy-7.yaml", "--record", bad.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains(bad.to_str().unwrap()) && !out.contains("running tree"), "{out}\n{err}");
}

#[test]
fn eval_reconstruct_sim_rejects_bad_input_by_name() {
    let (code, _, err) = reel(&["eval", "reconstruct-sim", "--scene", "scenes/medium-7.yaml", "--noise", "1,-2"]);
    assert_eq!(code, 2);
    assert!(err.contains("--noise") && err.contains("-2"), "{err}");
    let (code, _, err) = reel(&["eval", "reconstruct-sim", "--scene", "tests/data/no-such-scene.yaml"]);
    assert_eq!(code, 2);
    assert!(err.contains("no-such-scene.yaml") && err.contains("No such file"), "{err}");
}

#[test]
fn a_library_subtree_runs_alone_with_inputs_given_on_the_command_line() {
    let base = ["run", "trees/idioms/lib/arm_moves.yaml", "--tree", "nudge", "--mock", "examples/tests/mocks/arms.yaml", "--set", "arm=psm1", "--set", "back=[-5mm,0,0]"];
    let mut args = base.to_vec();
    args.extend(["--set", "offset=[5mm,0,0]"]);
    let (code, out, err) = reel(&args);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(out.contains("tree `nudge` finished: success"), "{out}");
    assert!(out.contains("reached") && out.contains("xyz [-0.005, 0.0, 0.1]"), "the blackboard at the end: {out}");
    // An input without its unit is refused, pointing into the flag.
    let mut args = base.to_vec();
    args.extend(["--set", "offset=[5,0,0]"]);
    let (code, out, err) = reel(&args);
    assert_eq!(code, 2, "{out}");
    assert!(err.contains("input `offset`: length `5` needs a unit") && err.contains("--> --set:1:8"), "{err}");
    // A library names no tree to run.
    let (code, _, err) = reel(&["run", "trees/idioms/lib/arm_moves.yaml", "--backend", "none"]);
    assert_eq!(code, 2);
    assert!(err.contains("this file is a library (`library: true`): it has no tree to run; choose one with --tree (nudge)"), "{err}");
}

#[test]
fn check_reports_the_data_flow_holes() {
    let dir = tempfile::tempdir().unwrap();
    let two = dir.path().join("two.yaml");
    std::fs::write(&two, "trees:\n  a: always_success\n  b: always_failure\n").unwrap();
    let (code, _, err) = reel(&["check", two.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("the file defines 2 trees (a, b) and no `main:`"), "{err}");
    let flow = dir.path().join("flow.yaml");
    std::fs::write(
        &flow,
        "blackboard:\n  offset: [5mm, 0, 0]\ntrees:\n  t:\n    try_catch:\n      - capture_stereo: {frame: \"{frame}\"}\n      - reconstruct: {frame: \"{frame}\", thread: \"{thread}\", tissue: \"{tissue}\"}\n      - select_grasp: {thread: \"{thread}\", tissue: \"{tissue}\", grasp: \"{grasp}\", pre_grasp: \"{pre}\"}\n      - move_arm: {arm: psm1, goal: \"{grasp}\"}\n      - sequence:\n          - move_arm_by: {arm: psm1, offset: \"{offset}\"}\n          - move_arm: {name: back, arm: psm1, goal: \"{pre}\"}\n          - move_arm_by: {name: up, arm: psm1, offset: [0, 0, -15mm]}\n",
    )
    .unwrap();
    let (code, _, err) = reel(&["check", flow.to_str().unwrap()]);
    assert_eq!(code, 0, "a warning, not an error: {err}");
    assert!(err.contains("warning: key `pre` may be read before it is written: `t/sequence/back` (port `goal`) reads it when `t/capture_stereo` fails and `t` runs its catch, before `t/select_grasp` writes it"), "{err}");
    let unitless = dir.path().join("unitless.yaml");
    std::fs::write(&unitless, "trees:\n  t:\n    move_arm_by: {arm: psm1, offset: [0, 0, -15]}\n").unwrap();
    let (code, _, err) = reel(&["check", unitless.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("error: port `offset` of `move_arm_by`: length `-15` needs a unit") && err.contains("unitless.yaml:3:45"), "{err}");
}

#[test]
fn scene_stats_measures_generated_scenes_against_the_setup_definitions() {
    let json = std::env::temp_dir().join(format!("reel-scene-stats-{}.jsonl", std::process::id()));
    let (code, out, err) = reel(&["scene", "stats", "--setup", "occlusion", "--n", "2", "--seed", "3", "--json", json.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("occlusion: 2 scenes (seeds 3–4)"), "{out}");
    for row in ["visible length (mm)", "highest visible point (mm)", "crossings", "hidden by gauze (%)"] {
        assert!(out.contains(row), "{row} missing: {out}");
    }
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&json).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 2);
    assert_eq!(lines[0]["seed"], 3);
    // the gauze of an Occlusion scene hides part of the thread
    assert!(lines.iter().all(|l| l["stats"]["occluded_fraction"].as_f64().unwrap() > 0.0), "{lines:?}");
    let _ = std::fs::remove_file(&json);
    let (code, _, err) = reel(&["scene", "stats", "--setup", "eassy"]);
    assert_ne!(code, 0);
    assert!(err.contains("eassy") && err.contains("easy"), "{err}");
}
