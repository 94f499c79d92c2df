//! `reel trials` end to end (the smoke test docs/trials.md describes): a few trials per setup,
//! the tables' shape, determinism whatever `--jobs`, shards merged into the same table,
//! `--resume` continuing a cut-short run exactly, and bad input refused with the value named.
//! Success rates are not asserted here (they are the trials' result, not a property of the
//! command).

mod common;
use common::reel;

const TREE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/trees/grasp_thread.yaml");

/// The CSV without the wall-time column (the only field that depends on the machine).
fn table(dir: &std::path::Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("trials.csv")).unwrap().lines().map(|l| l.rsplit_once(',').unwrap().0.to_string()).collect()
}

/// Two trials per setup from seed 5 (unless `extra` names `--n`).
fn run(out: &std::path::Path, extra: &[&str]) -> (i32, String, String) {
    let mut args = vec!["trials", "--tree", TREE, "--setup", "all", "--seed", "5", "--quiet", "--out", out.to_str().unwrap()];
    if !extra.contains(&"--n") {
        args.extend_from_slice(&["--n", "2"]);
    }
    args.extend_from_slice(extra);
    reel(&args)
}

#[test]
fn trials_give_the_same_table_at_any_jobs_and_from_merged_shards() {
    let d = tempfile::tempdir().unwrap();
    let (one, two) = (d.path().join("one"), d.path().join("two"));
    let (code, out, err) = run(&one, &["--jobs", "1"]);
    assert_eq!(code, 0, "{out}\n{err}");
    for name in ["trials.jsonl", "trials.csv", "summary.txt", "summary.json", "success.svg", "success.png", "drag.svg", "drag.png", "failures.svg", "failures.png"] {
        let p = one.join(name);
        assert!(p.is_file() && std::fs::metadata(&p).unwrap().len() > 0, "{name} written");
    }
    // Table I's shape: one row per setup, two trials each, intervals printed.
    for setup in ["easy", "medium", "hard", "occlusion"] {
        let row = out.lines().find(|l| l.starts_with("grasp_thread") && l.split_whitespace().nth(1) == Some(setup)).unwrap_or_else(|| panic!("no {setup} row in\n{out}"));
        assert_eq!(row.split_whitespace().nth(2), Some("2"), "{row}");
        assert!(row.contains('[') && row.contains('–'), "{row}");
    }
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(one.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["rows"].as_array().unwrap().len(), 4);
    let lines = std::fs::read_to_string(one.join("trials.jsonl")).unwrap();
    let records: Vec<serde_json::Value> = lines.lines().skip(1).map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(records.len(), 8);
    assert_eq!(records.iter().map(|r| r["seed"].as_u64().unwrap()).collect::<Vec<_>>(), [5, 6, 5, 6, 5, 6, 5, 6]);
    for r in &records {
        // A grasp that pinched tissue is never a grasp success.
        if r["tissue_pinches"].as_u64().unwrap() > 0 {
            assert_eq!(r["grasp_success"], false, "{r}");
        }
        assert!(r["sim_time_s"].as_f64().unwrap() > 0.0);
    }

    let (code, out, err) = run(&two, &["--jobs", "2"]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert_eq!(table(&one), table(&two), "the same seeds give the same table with --jobs 2");

    let (s1, s2, merged) = (d.path().join("s1"), d.path().join("s2"), d.path().join("merged"));
    assert_eq!(run(&s1, &["--shard", "1/2"]).0, 0);
    assert_eq!(run(&s2, &["--shard", "2/2"]).0, 0);
    let (code, out, err) = reel(&["trials", "merge", s1.to_str().unwrap(), s2.to_str().unwrap(), "--out", merged.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert_eq!(std::fs::read_to_string(merged.join("summary.txt")).unwrap(), std::fs::read_to_string(one.join("summary.txt")).unwrap());
    let (code, _, err) = reel(&["trials", "merge", s1.to_str().unwrap(), s1.to_str().unwrap(), "--out", d.path().join("m2").to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("also in another directory"), "{err}");

    // A run cut short after three trials (the fourth line half written) continues exactly.
    let cut = d.path().join("cut");
    std::fs::create_dir_all(&cut).unwrap();
    let mut kept: Vec<&str> = lines.lines().take(4).collect();
    let half = &lines.lines().nth(4).unwrap()[..20];
    kept.push(half);
    std::fs::write(cut.join("trials.jsonl"), kept.join("\n")).unwrap();
    let (code, _, err) = run(&cut, &[]);
    assert_ne!(code, 0, "an output directory with results is refused without --resume");
    assert!(err.contains("already holds") && err.contains("--resume"), "{err}");
    let (code, out, err) = run(&cut, &["--resume"]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(out.contains("(5 this run)"), "{out}");
    assert_eq!(table(&cut), table(&one));
    let (code, _, err) = run(&cut, &["--resume", "--n", "3"]);
    assert_ne!(code, 0);
    assert!(err.contains("different run"), "{err}");
}

#[test]
fn bad_trial_arguments_are_refused_with_the_value() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("o");
    for (args, expect) in [
        (vec!["--shard", "3/2"], "--shard 3/2"),
        (vec!["--shard", "x"], "--shard x"),
        (vec!["--jobs", "0"], "--jobs must be between 1 and 256, got 0"),
        (vec!["--n", "0"], "--n must be at least 1"),
        (vec!["--resume"], "has no trials.jsonl"),
    ] {
        let (code, _, err) = run(&out, &args);
        assert_ne!(code, 0, "{args:?}");
        assert!(err.contains(expect), "{args:?}: {err}");
    }
    let (code, _, err) = reel(&["trials", "--tree", "no-such.yaml", "--out", out.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("--tree no-such.yaml: no such file"), "{err}");
    let (code, _, err) = reel(&["trials", "--tree", TREE, "--setup", "hardest", "--out", out.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("hardest"), "{err}");
    assert!(!out.join("trials.jsonl").exists(), "nothing was started");
    let (code, _, err) = reel(&["trials", "--tree", TREE, "--ablate", "circular-lift", "--out", out.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("does not read `lift`"), "an ablation a tree cannot take is refused: {err}");
}

#[test]
fn an_ablation_runs_beside_its_tree_on_the_same_seeds() {
    let d = tempfile::tempdir().unwrap();
    let tree = concat!(env!("CARGO_MANIFEST_DIR"), "/trees/needle_pickup_open_loop.yaml");
    let (code, out, err) = reel(&["trials", "--tree", tree, "--ablate", "pinch", "--setup", "easy", "--n", "1", "--quiet", "--out", d.path().to_str().unwrap()]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(out.lines().any(|l| l.starts_with("needle_pickup_open_loop ") && l.contains("easy")), "{out}");
    assert!(out.lines().any(|l| l.starts_with("needle_pickup_open_loop -pinch") && l.contains("easy")), "{out}");
    assert!(out.contains("needle_pickup_open_loop vs needle_pickup_open_loop -pinch: 1 seeds"), "{out}");
}
