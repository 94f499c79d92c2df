//! Every node type against expected status and event sequences (tokio's paused clock, so
//! delays and timeouts are exact and instant).

mod common;

use std::time::Duration;

use common::{Log, file, registry};
use reel_engine::{Status, tree_from_str};

struct Case {
    name: &'static str,
    tree: &'static str,
    status: Status,
    events: &'static [&'static str],
    /// Virtual time the run takes (None: don't care).
    elapsed_ms: Option<u64>,
}

const S: Status = Status::Success;
const F: Status = Status::Failure;

fn cases() -> Vec<Case> {
    vec![
        Case { name: "sequence all succeed", tree: "sequence: [{act: {id: a}}, {act: {id: b}}]", status: S, events: &["a:start", "a:success", "b:start", "b:success"], elapsed_ms: Some(20) },
        Case { name: "sequence stops at failure", tree: "sequence: [{act: {id: a, result: failure}}, {act: {id: b}}]", status: F, events: &["a:start", "a:failure"], elapsed_ms: None },
        Case { name: "sequence_with_memory", tree: "sequence_with_memory: [{act: {id: a}}, {act: {id: b}}]", status: S, events: &["a:start", "a:success", "b:start", "b:success"], elapsed_ms: None },
        Case {
            name: "sequence_with_memory resumes at the failed child under retry",
            tree: "retry: {max_attempts: 2, attempt: \"{attempt}\", child: {sequence_with_memory: [{act: {id: a}}, {fallback: [{check: {key: \"{attempt}\", value: 2}}, {act: {id: b, result: failure}}]}]}}",
            status: S,
            events: &["a:start", "a:success", "b:start", "b:failure"],
            elapsed_ms: None,
        },
        Case { name: "fallback first success wins", tree: "fallback: [{act: {id: a, result: failure}}, {act: {id: b}}, {act: {id: c}}]", status: S, events: &["a:start", "a:failure", "b:start", "b:success"], elapsed_ms: Some(20) },
        Case { name: "fallback all fail", tree: "fallback: [always_failure, {act: {id: b, result: failure}}]", status: F, events: &["b:start", "b:failure"], elapsed_ms: None },
        Case { name: "reactive_fallback", tree: "reactive_fallback: [always_failure, {act: {id: b}}]", status: S, events: &["b:start", "b:success"], elapsed_ms: None },
        Case { name: "parallel all succeed", tree: "parallel: [{act: {id: a, after: 10ms}}, {act: {id: b, after: 30ms}}]", status: S, events: &["a:start", "b:start", "a:success", "b:success"], elapsed_ms: Some(30) },
        Case { name: "parallel one success needed halts the other", tree: "parallel: {success_count: 1, children: [{act: {id: a, after: 10ms}}, {act: {id: b, after: 30ms}}]}", status: S, events: &["a:start", "b:start", "a:success", "b:halt", "b:cleaned"], elapsed_ms: Some(10) },
        Case { name: "parallel failure threshold", tree: "parallel: {failure_count: 1, children: [{act: {id: a, result: failure}}, {act: {id: b, after: 50ms}}]}", status: F, events: &["a:start", "b:start", "a:failure", "b:halt", "b:cleaned"], elapsed_ms: Some(10) },
        Case { name: "if_then_else then", tree: "if_then_else: [always_success, {act: {id: then}}, {act: {id: else}}]", status: S, events: &["then:start", "then:success"], elapsed_ms: None },
        Case { name: "if_then_else else", tree: "if_then_else: [always_failure, {act: {id: then}}, {act: {id: else}}]", status: S, events: &["else:start", "else:success"], elapsed_ms: None },
        Case { name: "if_then_else no else fails", tree: "if_then_else: [always_failure, {act: {id: then}}]", status: F, events: &[], elapsed_ms: None },
        Case { name: "while_do_else else branch", tree: "while_do_else: [always_failure, {act: {id: do}}, {act: {id: else}}]", status: S, events: &["else:start", "else:success"], elapsed_ms: None },
        Case { name: "inverter", tree: "inverter: {child: {act: {id: a}}}", status: F, events: &["a:start", "a:success"], elapsed_ms: None },
        Case { name: "force_success", tree: "force_success: {child: {act: {id: a, result: failure}}}", status: S, events: &["a:start", "a:failure"], elapsed_ms: None },
        Case { name: "force_failure", tree: "force_failure: {child: always_success}", status: F, events: &[], elapsed_ms: None },
        Case { name: "retry counts attempts", tree: "retry: {max_attempts: 3, child: {act: {id: a, result: failure}}}", status: F, events: &["a:start", "a:failure", "a:start", "a:failure", "a:start", "a:failure"], elapsed_ms: Some(30) },
        Case { name: "retry with delay and backoff", tree: "retry: {max_attempts: 3, delay: 100ms, backoff: 2.0, child: {act: {id: a, result: failure}}}", status: F, events: &["a:start", "a:failure", "a:start", "a:failure", "a:start", "a:failure"], elapsed_ms: Some(30 + 100 + 200) },
        Case { name: "retry stops at success", tree: "retry: {max_attempts: 5, attempt: \"{attempt}\", child: {fallback: [{check: {key: \"{attempt}\", value: 1}}, {act: {id: a}}]}}", status: S, events: &[], elapsed_ms: Some(0) },
        Case { name: "repeat cycles", tree: "repeat: {num_cycles: 3, child: {act: {id: a}}}", status: S, events: &["a:start", "a:success", "a:start", "a:success", "a:start", "a:success"], elapsed_ms: Some(30) },
        Case { name: "repeat stops at failure", tree: "repeat: {num_cycles: 3, child: {act: {id: a, result: failure}}}", status: F, events: &["a:start", "a:failure"], elapsed_ms: None },
        Case { name: "timeout halts a slow child", tree: "timeout: {duration: 50ms, child: {act: {id: a, after: 1s}}}", status: F, events: &["a:start", "a:halt", "a:cleaned"], elapsed_ms: Some(50) },
        Case { name: "timeout lets a fast child finish", tree: "timeout: {duration: 50ms, child: {act: {id: a, after: 20ms}}}", status: S, events: &["a:start", "a:success"], elapsed_ms: Some(20) },
        Case { name: "delay waits first", tree: "delay: {duration: 0.5s, child: {act: {id: a}}}", status: S, events: &["a:start", "a:success"], elapsed_ms: Some(510) },
        Case { name: "wait leaf", tree: "wait: {duration: 250ms}", status: S, events: &[], elapsed_ms: Some(250) },
        Case { name: "run_once", tree: "sequence: [{repeat: {num_cycles: 2, child: {run_once: {child: {act: {id: a}}}}}}]", status: S, events: &["a:start", "a:success"], elapsed_ms: None },
        Case { name: "keep_running_until_failure", tree: "keep_running_until_failure: {child: {sequence: [{act: {id: a}}, {check: {key: \"{out}\", value: 0}}]}}", status: F, events: &["a:start", "a:success"], elapsed_ms: None },
        Case { name: "recovery retries the task after recovery", tree: "recovery: {retries: 2, children: [{act: {id: task, result: failure}}, {act: {id: fix}}]}", status: F, events: &["task:start", "task:failure", "fix:start", "fix:success", "task:start", "task:failure", "fix:start", "fix:success", "task:start", "task:failure"], elapsed_ms: None },
        Case { name: "recovery fails when recovery fails", tree: "recovery: {retries: 5, children: [{act: {id: task, result: failure}}, {act: {id: fix, result: failure}}]}", status: F, events: &["task:start", "task:failure", "fix:start", "fix:failure"], elapsed_ms: None },
        Case { name: "try_catch runs catch on failure", tree: "try_catch: [{act: {id: a}}, {act: {id: b, result: failure}}, {act: {id: catch}}]", status: F, events: &["a:start", "a:success", "b:start", "b:failure", "catch:start", "catch:success"], elapsed_ms: None },
        Case { name: "try_catch success skips catch", tree: "try_catch: [{act: {id: a}}, {act: {id: catch}}]", status: S, events: &["a:start", "a:success"], elapsed_ms: None },
        Case { name: "try_catch catch runs when halted", tree: "timeout: {duration: 20ms, child: {try_catch: [{act: {id: a, after: 1s}}, {act: {id: catch, after: 30ms}}]}}", status: F, events: &["a:start", "a:halt", "a:cleaned", "catch:start", "catch:success"], elapsed_ms: Some(50) },
        Case { name: "set and check", tree: "sequence: [{set: {key: \"{x}\", value: 20mm}}, {check: {key: \"{x}\", value: 20mm}}]", status: S, events: &[], elapsed_ms: None },
        Case { name: "check op", tree: "sequence: [{set: {key: \"{n}\", value: 2}}, {check: {key: \"{n}\", op: \"<\", value: 3}}]", status: S, events: &[], elapsed_ms: None },
        Case { name: "subtree remaps keys", tree: "", status: S, events: &["inner:start", "inner:success"], elapsed_ms: None },
    ]
}

#[tokio::test(start_paused = true)]
async fn node_semantics_table() {
    let mut failures = Vec::new();
    for case in cases() {
        let log = Log::default();
        let reg = registry(&log);
        let src = if case.name == "subtree remaps keys" {
            "main: t\ntrees:\n  t:\n    sequence: [{subtree: {tree: inner, ports: {result: \"{r}\"}}}, {check: {key: \"{r}\", value: 1}}]\n  inner:\n    act: {id: inner, out: \"{result}\"}\n".to_string()
        } else {
            file(case.tree)
        };
        let mut tree = match tree_from_str(&src, &reg) {
            Ok(t) => t,
            Err(e) => {
                failures.push(format!("{}: load failed:\n{e}", case.name));
                continue;
            }
        };
        let t0 = tokio::time::Instant::now();
        let out = tree.run().await.unwrap_or_else(|e| panic!("{}: {e}", case.name));
        let ms = (tokio::time::Instant::now() - t0).as_millis() as u64;
        let ev = log.events();
        if out.status != case.status || ev != case.events || case.elapsed_ms.is_some_and(|m| m != ms) {
            failures.push(format!("{}: got {} {:?} in {ms} ms, want {} {:?} in {:?} ms", case.name, out.status, ev, case.status, case.events, case.elapsed_ms));
        }
        assert!(!tree.anything_active(), "{}: something still active after the run", case.name);
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

/// Reactive nodes re-check conditions and halt the running branch when one flips.
#[tokio::test(start_paused = true)]
async fn reactive_sequence_halts_running_action_when_condition_flips() {
    let log = Log::default();
    let reg = registry(&log);
    let src = "blackboard: {go: true}\n".to_string() + &file("reactive_sequence: [{flag: {value: \"{go}\"}}, {act: {id: a, after: 1s, cleanup: 20ms}}]");
    let lib = reel_engine::Library::load_str("t.yaml", &src);
    let (mut tree, _) = reel_engine::build(&lib, &reg, &Default::default()).unwrap();
    assert_eq!(tree.tick_once().unwrap(), Status::Running);
    tokio::time::sleep(Duration::from_millis(100)).await;
    assert_eq!(tree.tick_once().unwrap(), Status::Running);
    let bb = tree.blackboard().clone();
    bb.set(bb.find("go").unwrap(), reel_engine::Value::Bool(false));
    assert_eq!(tree.tick_once().unwrap(), Status::Failure);
    tree.halt_and_drain().await.unwrap();
    assert_eq!(log.events(), ["a:start", "a:halt", "a:cleaned"]);
    assert!(!tree.anything_active());
}

/// The case of BehaviorTree.CPP issue #1031: a reactive fallback switching from one branch to
/// another that uses the same arm must not start the new command before the old one stopped.
#[tokio::test(start_paused = true)]
async fn reactive_switch_never_runs_two_holders_of_one_resource() {
    let log = Log::default();
    let reg = registry(&log);
    let src = "blackboard: {urgent: false}\n".to_string()
        + &file("reactive_fallback:\n  - sequence: [{flag: {value: \"{urgent}\"}}, {act: {id: B, after: 100ms, res: psm1}}]\n  - act: {id: A, after: 1s, res: psm1, cleanup: 50ms}");
    let lib = reel_engine::Library::load_str("t.yaml", &src);
    let (mut tree, _) = reel_engine::build(&lib, &reg, &Default::default()).unwrap();
    let bb = tree.blackboard().clone();
    let flip = async move {
        tokio::time::sleep(Duration::from_millis(200)).await;
        bb.set(bb.find("urgent").unwrap(), reel_engine::Value::Bool(true));
    };
    // Flip the condition while A runs; keep ticking at 100 Hz so the reactive node sees it.
    let opts = reel_engine::RunOptions { max_rate_hz: Some(100.0), ..Default::default() };
    let (out, _) = tokio::join!(tree.run_with(opts, std::future::pending()), flip);
    let out = out.unwrap();
    assert_eq!(out.status, Status::Success);
    assert_eq!(log.events(), ["A:start", "A:halt", "A:cleaned", "B:start", "B:success"]);
    assert_eq!(*log.max_holders.lock().unwrap(), 1, "psm1 was held by two actions at once");
}

/// Two actions of a parallel that need one arm run one after the other.
#[tokio::test(start_paused = true)]
async fn parallel_actions_on_one_resource_are_serialised() {
    let log = Log::default();
    let reg = registry(&log);
    let mut tree = tree_from_str(&file("parallel: [{act: {id: a, after: 30ms, res: psm1}}, {act: {id: b, after: 30ms, res: psm1}}, {act: {id: c, after: 30ms, res: psm2}}]"), &reg).unwrap();
    let t0 = tokio::time::Instant::now();
    let out = tree.run().await.unwrap();
    assert_eq!(out.status, Status::Success);
    assert_eq!((tokio::time::Instant::now() - t0).as_millis(), 60);
    assert_eq!(*log.max_holders.lock().unwrap(), 1);
}

/// A halt whose cleanup overruns its deadline is an error naming the node.
#[tokio::test(start_paused = true)]
async fn halt_overrun_names_the_node() {
    let log = Log::default();
    let reg = registry(&log);
    let mut tree = tree_from_str(&file("timeout: {duration: 10ms, child: {act: {name: slowpoke, id: a, after: 1s, cleanup: 10s, halt_timeout: 100ms}}}"), &reg).unwrap();
    let err = tree.run().await.unwrap_err().to_string();
    assert!(err.contains("t/slowpoke") && err.contains("did not finish within 100ms"), "{err}");
}

/// Ctrl-C (any shutdown future) halts running actions and runs their cleanup before returning.
#[tokio::test(start_paused = true)]
async fn shutdown_halts_cleanly() {
    let log = Log::default();
    let reg = registry(&log);
    let mut tree = tree_from_str(&file("try_catch: [{act: {id: work, after: 10s, cleanup: 5ms, res: psm1}}, {act: {id: retract, after: 20ms, res: psm1}}]"), &reg).unwrap();
    let out = tree.run_with(Default::default(), tokio::time::sleep(Duration::from_millis(100))).await.unwrap();
    assert!(out.interrupted);
    assert_eq!(log.events(), ["work:start", "work:halt", "work:cleaned", "retract:start", "retract:success"]);
    assert!(!tree.anything_active());
}

/// A tree that never waits (an endless retry of an instant failure, an endless repeat of an
/// instant success) still lets a shutdown through, on a runtime with one thread.
#[tokio::test]
async fn busy_trees_do_not_starve_a_shutdown() {
    let log = Log::default();
    let reg = registry(&log);
    for node in ["retry: {max_attempts: -1, child: always_failure}", "repeat: {num_cycles: -1, child: always_success}"] {
        let mut tree = tree_from_str(&file(node), &reg).unwrap();
        let shutdown = tokio::time::sleep(Duration::from_millis(50));
        let out = tokio::time::timeout(Duration::from_secs(10), tree.run_with(Default::default(), shutdown)).await;
        let out = out.unwrap_or_else(|_| panic!("{node}: the shutdown was starved")).unwrap();
        assert!(out.interrupted && out.ticks > 1, "{node}: {out:?}");
    }
}

/// A fatal action error stops the tree with the node path; a recoverable one is a failure.
#[tokio::test(start_paused = true)]
async fn fatal_errors_stop_the_tree() {
    let log = Log::default();
    let reg = registry(&log);
    let mut tree = tree_from_str(&file("fallback: [{act: {name: boom, id: a, result: fatal}}, always_success]"), &reg).unwrap();
    let err = tree.run().await.unwrap_err().to_string();
    assert!(err.contains("t/boom") && err.contains("scripted fatal"), "{err}");
}

/// The attempt number of retry is visible to the child and as an output.
#[tokio::test(start_paused = true)]
async fn retry_attempt_is_visible_to_the_child() {
    let log = Log::default();
    let reg = registry(&log);
    let mut tree = tree_from_str(&file("retry: {max_attempts: 5, attempt: \"{n}\", child: {check: {key: \"{n}\", op: \">=\", value: 3}}}"), &reg).unwrap();
    assert_eq!(tree.run().await.unwrap().status, Status::Success);
    let bb = tree.blackboard();
    assert_eq!(bb.get(bb.find("n").unwrap()).unwrap().display(), "3");
}

/// Runs a tree with a trace writer; returns the final status, the trace text and its lines.
async fn run_traced(tree: &mut reel_engine::Tree) -> (Status, String, Vec<serde_json::Value>) {
    let buf = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    struct W(std::sync::Arc<std::sync::Mutex<Vec<u8>>>);
    impl std::io::Write for W {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            self.0.lock().unwrap().extend_from_slice(b);
            Ok(b.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    tree.add_observer(Box::new(reel_engine::TraceWriter::new(W(buf.clone()))));
    let status = tree.run().await.unwrap().status;
    let text = String::from_utf8(buf.lock().unwrap().clone()).unwrap();
    let lines = text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    (status, text, lines)
}

/// Trace lines are JSON with time, node path, status and attempt.
#[tokio::test(start_paused = true)]
async fn trace_records_transitions() {
    let log = Log::default();
    let reg = registry(&log);
    let mut tree = tree_from_str(&file("retry: {max_attempts: 2, child: {act: {name: a, id: a, result: failure}}}"), &reg).unwrap();
    let (_, _, lines) = run_traced(&mut tree).await;
    let a: Vec<(String, u64)> = lines
        .iter()
        .filter(|l| l["node"] == "t/a" && l["status"] != l["from"])
        .map(|l| (l["status"].as_str().unwrap().to_string(), l["attempt"].as_u64().unwrap()))
        .collect();
    assert_eq!(a, [("running".into(), 1), ("failure".into(), 1), ("running".into(), 2), ("failure".into(), 2)]);
    let fail = lines.iter().find(|l| l["node"] == "t/a" && l["status"] == "failure").unwrap();
    assert_eq!(fail["note"], "scripted");
    assert!(lines.iter().all(|l| l["t"].is_number()));
}

/// A condition that fails with a reason reports it with its failure transition (the console
/// and the trace show why), not as a separate note.
#[tokio::test(start_paused = true)]
async fn a_condition_failure_carries_its_reason() {
    let log = Log::default();
    let mut reg = registry(&log);
    reg.add_condition(reel_engine::NodeSpec::condition("refuse", "fails with a reason"), |_| Ok(Box::new(|_: &reel_engine::Ports| Err(reel_engine::ActionError::failure("no safe grasp point")))));
    let mut tree = tree_from_str(&file("retry: {max_attempts: 2, child: {refuse: {}}}"), &reg).unwrap();
    let (status, text, lines) = run_traced(&mut tree).await;
    assert_eq!(status, Status::Failure);
    let fails: Vec<&serde_json::Value> = lines.iter().filter(|l| l["type"] == "refuse" && l["status"] == "failure").collect();
    assert_eq!(fails.len(), 2, "{text}");
    assert!(fails.iter().all(|l| l["note"] == "no safe grasp point"), "{text}");
    assert!(lines.iter().all(|l| !(l["type"] == "refuse" && l["status"] == l["from"])), "no separate note lines: {text}");
}

/// Per-node statistics count ticks, successes and failures.
#[tokio::test(start_paused = true)]
async fn statistics_count() {
    let log = Log::default();
    let reg = registry(&log);
    let mut tree = tree_from_str(&file("retry: {max_attempts: 3, child: {act: {id: a, result: failure}}}"), &reg).unwrap();
    tree.run().await.unwrap();
    let stats = tree.stats();
    let a = stats.iter().find(|r| r.path == "t/act").unwrap();
    assert_eq!((a.failures, a.successes), (3, 0));
    assert!((a.running_s - 0.03).abs() < 1e-9, "{}", a.running_s);
    assert_eq!(stats[0].failures, 1);
}

/// A reactive node that restarts and halts an action on every tick must not spin: the loop
/// sleeps until something progresses (found by the property test).
#[tokio::test(start_paused = true)]
async fn reactive_restart_and_halt_does_not_busy_loop() {
    let log = Log::default();
    let reg = registry(&log);
    let mut tree = tree_from_str(
        &file("reactive_fallback: [{parallel: {success_count: 1, children: [{act: {id: a1, after: 1ms}}, always_failure]}}, {act: {id: a2, after: 1ms}}]"),
        &reg,
    )
    .unwrap();
    let out = tree.run().await.unwrap();
    assert_eq!(out.status, Status::Success);
    assert!(out.ticks <= 3, "{} ticks", out.ticks);
}

/// The trace tells the whole run: blackboard writes before the status of the node that made
/// them (initial values first, with no node), halts with their cause, and how the run ended.
#[tokio::test(start_paused = true)]
async fn trace_records_writes_halt_causes_and_the_end() {
    let log = Log::default();
    let reg = registry(&log);
    let src = "blackboard: {limit: 2}\n".to_string()
        + &file("sequence:\n  - act: {name: count, id: c, out: \"{n}\"}\n  - timeout: {duration: 50ms, child: {act: {name: slow, id: s, after: 1s}}}");
    let lib = reel_engine::Library::load_str("t.yaml", &src);
    let (mut tree, _) = reel_engine::build(&lib, &reg, &Default::default()).unwrap();
    let (status, text, lines) = run_traced(&mut tree).await;
    assert_eq!(status, Status::Failure);
    let kinds: Vec<String> = lines.iter().map(|l| l["event"].as_str().map(str::to_string).unwrap_or_else(|| format!("{} {}", l["node"].as_str().unwrap(), l["status"].as_str().unwrap()))).collect();
    assert_eq!(kinds.first().map(String::as_str), Some("write"), "the initial value first: {text}");
    assert!(lines[0]["key"] == "limit" && lines[0]["node"].is_null() && lines[0]["value"] == 2, "{text}");
    let n = lines.iter().position(|l| l["event"] == "write" && l["key"] == "n").expect("the write of `n`");
    let done = lines.iter().position(|l| l["node"] == "t/count" && l["status"] == "success").unwrap();
    assert!(n < done, "the value before the status of the node that wrote it: {text}");
    assert_eq!(lines[n]["node"], "t/count");
    let halt = lines.iter().find(|l| l["node"] == "t/timeout/slow" && l["status"] == "idle").expect("the halt");
    assert_eq!(halt["note"], "`t/timeout` timed out after 50ms", "{text}");
    let fail = lines.iter().find(|l| l["node"] == "t/timeout" && l["status"] == "failure").unwrap();
    assert_eq!((fail["code"].as_str(), fail["note"].as_str()), (Some("timeout"), Some("timed out after 50ms")));
    let end = lines.last().unwrap();
    assert_eq!((end["event"].as_str(), end["status"].as_str(), end["interrupted"].as_bool()), (Some("end"), Some("failure"), Some(false)), "{text}");
}
