//! The engine on the simulator's clock: the same tree, scene and seed give the same trace —
//! every simulated-time stamp, status, reason and value — whether the run is paced at real
//! time or runs as fast as it can, and whether or not the machine is busy.

mod common;

use common::{reel, trace_lines};

/// A trace without what is allowed to differ: wall-time stamps and the pace in the header.
fn comparable(path: &std::path::Path) -> Vec<serde_json::Value> {
    trace_lines(path)
        .into_iter()
        .map(|mut l| {
            let o = l.as_object_mut().unwrap();
            o.remove("wall");
            if o.get("event").and_then(|e| e.as_str()) == Some("header") {
                o.remove("time_scale");
            }
            l
        })
        .collect()
}

/// Keeps both cores busy while alive.
struct Load(Vec<std::thread::JoinHandle<()>>, std::sync::Arc<std::sync::atomic::AtomicBool>);

impl Load {
    fn start() -> Load {
        let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let threads = (0..2)
            .map(|_| {
                let stop = stop.clone();
                std::thread::spawn(move || {
                    let mut x = 0u64;
                    while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                        x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
                    }
                })
            })
            .collect();
        Load(threads, stop)
    }
}

impl Drop for Load {
    fn drop(&mut self) {
        self.1.store(true, std::sync::atomic::Ordering::Relaxed);
        for t in self.0.drain(..) {
            let _ = t.join();
        }
    }
}

fn run(tree: &str, scene: &str, trace: &std::path::Path, extra: &[&str]) {
    let mut args = vec!["run", tree, "--scene", scene, "--quiet", "--trace", trace.to_str().unwrap()];
    args.extend(extra);
    let (code, out, err) = reel(&args);
    assert_eq!(code, 0, "reel {}\n{out}\n{err}", args.join(" "));
}

#[test]
fn grasp_thread_gives_the_same_trace_at_real_time_under_load_as_at_full_speed() {
    let dir = tempfile::tempdir().unwrap();
    let (fast, paced) = (dir.path().join("fast.jsonl"), dir.path().join("paced.jsonl"));
    run("trees/grasp_thread.yaml", "scenes/easy-7.yaml", &fast, &[]);
    {
        let _load = Load::start();
        run("trees/grasp_thread.yaml", "scenes/easy-7.yaml", &paced, &["--time-scale", "1"]);
    }
    let (a, b) = (comparable(&fast), comparable(&paced));
    assert!(a.iter().any(|l| l["event"] == "write" && l["key"].as_str().unwrap().ends_with(":thread")), "the trace has the values");
    assert!(a.iter().any(|l| l["event"] == "backend" && l["kind"] == "capture"), "and the simulator's events");
    let first_diff = a.iter().zip(&b).position(|(x, y)| x != y);
    assert!(a.len() == b.len() && first_diff.is_none(), "traces differ at line {first_diff:?}:\n{:?}\n{:?}", first_diff.map(|i| &a[i]), first_diff.map(|i| &b[i]));
    // The paced run took its simulated time in wall time; the trace says both.
    let end = b.iter().find(|l| l["event"] == "end").unwrap();
    let wall = trace_lines(&paced).into_iter().find(|l| l["event"] == "end").unwrap()["wall"].as_f64().unwrap();
    assert!(wall >= 0.9 * end["t"].as_f64().unwrap(), "paced at real time: {wall} s of wall time for {} s simulated", end["t"]);
}

#[test]
fn two_arms_moving_together_give_the_same_trace_at_any_pace() {
    let dir = tempfile::tempdir().unwrap();
    let (fast, paced) = (dir.path().join("fast.jsonl"), dir.path().join("paced.jsonl"));
    run("trees/idioms/parallel_arms.yaml", "scenes/default.yaml", &fast, &[]);
    {
        let _load = Load::start();
        run("trees/idioms/parallel_arms.yaml", "scenes/default.yaml", &paced, &["--time-scale", "3"]);
    }
    assert_eq!(comparable(&fast), comparable(&paced));
}

#[test]
fn a_timeout_measures_simulated_time_at_any_pace() {
    // The idiom's 300 ms timeout around an 80 mm move fires at 0.3 s of simulated time, paced or
    // not (it used to need `--time-scale 1` to mean simulated time at all).
    let dir = tempfile::tempdir().unwrap();
    let (fast, paced) = (dir.path().join("fast.jsonl"), dir.path().join("paced.jsonl"));
    run("trees/idioms/timeout.yaml", "scenes/default.yaml", &fast, &[]);
    run("trees/idioms/timeout.yaml", "scenes/default.yaml", &paced, &["--time-scale", "2"]);
    let a = comparable(&fast);
    assert_eq!(a, comparable(&paced));
    let timed_out = a.iter().find(|l| l["node"] == "timeout/fallback/timeout" && l["status"] == "failure").expect("the timeout fired");
    assert_eq!(timed_out["code"], "timeout");
    assert!((timed_out["t"].as_f64().unwrap() - 0.3).abs() < 0.015, "{timed_out}");
}

#[test]
fn a_wait_advances_the_simulation_by_its_duration() {
    let dir = tempfile::tempdir().unwrap();
    let tree = dir.path().join("wait.yaml");
    std::fs::write(&tree, "trees:\n  t:\n    wait: {duration: 2s}\n").unwrap();
    let (code, out, err) = reel(&["run", tree.to_str().unwrap(), "--scene", "scenes/default.yaml"]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(out.contains("finished: success (") && out.contains("2.000 s on the sim clock"), "{out}");
    // The scene settles for 1 s before the tree starts: the world is 2 s further on.
    assert!(out.contains("simulation: 3.00 s simulated"), "{out}");
}
