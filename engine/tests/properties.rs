//! Property tests: random trees never panic; after a run (finished or interrupted) no action
//! is running; a resource is never held by two actions at once. And random YAML never
//! panics the loader.

mod common;

use std::time::Duration;

use common::{Log, registry};
use proptest::prelude::*;
use reel_engine::{BuildOptions, Library, RunOptions, build, check};

#[derive(Clone, Debug)]
enum N {
    Act { after_ms: u32, fail: bool, res: u8, cleanup_ms: u32 },
    Const(bool),
    Control(&'static str, Vec<N>),
    Decorator(&'static str, String, Box<N>),
}

fn yaml(n: &N, id: &mut usize) -> String {
    match n {
        N::Act { after_ms, fail, res, cleanup_ms } => {
            *id += 1;
            let res = ["", "psm1", "psm2"][*res as usize % 3];
            format!(
                "{{act: {{id: a{id}, after: {after_ms}ms, result: {}, res: \"{res}\", cleanup: {cleanup_ms}ms}}}}",
                if *fail { "failure" } else { "success" }
            )
        }
        N::Const(true) => "always_success".into(),
        N::Const(false) => "always_failure".into(),
        N::Control(t, children) => {
            let kids: Vec<String> = children.iter().map(|c| yaml(c, id)).collect();
            let extra = if *t == "parallel" { "success_count: 1, " } else if *t == "recovery" { "retries: 2, " } else { "" };
            format!("{{{t}: {{{extra}children: [{}]}}}}", kids.join(", "))
        }
        N::Decorator(t, params, child) => format!("{{{t}: {{{params}child: {}}}}}", yaml(child, id)),
    }
}

fn leaf() -> impl Strategy<Value = N> {
    prop_oneof![
        (0u32..40, any::<bool>(), 0u8..3, 0u32..15).prop_map(|(after_ms, fail, res, cleanup_ms)| N::Act { after_ms, fail, res, cleanup_ms }),
        any::<bool>().prop_map(N::Const),
    ]
}

fn node() -> impl Strategy<Value = N> {
    leaf().prop_recursive(4, 24, 4, |inner| {
        prop_oneof![
            (
                prop::sample::select(vec!["sequence", "sequence_with_memory", "reactive_sequence", "fallback", "reactive_fallback", "parallel", "try_catch"]),
                prop::collection::vec(inner.clone(), 2..4)
            )
                .prop_map(|(t, c)| N::Control(t, c)),
            (prop::sample::select(vec!["if_then_else", "while_do_else", "recovery"]), prop::collection::vec(inner.clone(), 2..3))
                .prop_map(|(t, c)| N::Control(t, c)),
            (
                prop::sample::select(vec![
                    ("inverter", ""),
                    ("force_success", ""),
                    ("force_failure", ""),
                    ("retry", "max_attempts: 3, delay: 5ms, "),
                    ("repeat", "num_cycles: 2, "),
                    ("timeout", "duration: 25ms, "),
                    ("delay", "duration: 5ms, "),
                    ("run_once", ""),
                ]),
                inner
            )
                .prop_map(|((t, p), c)| N::Decorator(t, p.to_string(), Box::new(c))),
        ]
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn random_trees_run_halt_and_never_double_hold(tree in node(), stop_ms in 1u64..200) {
        let mut id = 0;
        let src = format!("trees:\n  t: {}\n", yaml(&tree, &mut id));
        let log = Log::default();
        let reg = registry(&log);
        let lib = Library::load_str("p.yaml", &src);
        let (mut t, _) = build(&lib, &reg, &BuildOptions::default()).map_err(|e| TestCaseError::fail(format!("{e}\n{src}")))?;
        let rt = tokio::runtime::Builder::new_current_thread().enable_time().start_paused(true).build().unwrap();
        let out = rt.block_on(async {
            t.run_with(RunOptions { max_ticks: Some(100_000), ..Default::default() }, tokio::time::sleep(Duration::from_millis(stop_ms))).await
        });
        // A try_catch's catch that never finishes by itself (a reactive_sequence restarting its
        // first action every tick) overruns its halt deadline: the run reports that, and the
        // properties below must hold all the same.
        let overran = matches!(&out, Err(reel_engine::EngineError::HaltOverrun { .. }));
        prop_assert!(out.is_ok() || overran, "run failed: {:?}\n{}", out.err(), src);
        prop_assert!(!t.anything_active(), "an action is still active after the run\n{src}");
        prop_assert!(t.held_resources().is_empty(), "resources still held: {:?}\n{src}", t.held_resources());
        prop_assert_eq!(log.holding_now(), 0, "a test action still holds its resource\n{}", src);
        prop_assert!(*log.max_holders.lock().unwrap() <= 1, "a resource was held twice at once\n{}", src);
    }

    #[test]
    fn loader_never_panics_on_arbitrary_text(text in "\\PC{0,200}") {
        let lib = Library::load_str("fuzz.yaml", &text);
        let _ = check(&lib, &reel_engine::Registry::default(), &BuildOptions::default());
    }

    /// Substitution rules (`--substitute`) of arbitrary shape: diagnostics, never a panic.
    #[test]
    fn substitution_rules_never_panic(
        lines in prop::collection::vec(
            (0usize..4, prop::sample::select(vec!["substitute:", "- ", "match:", "status:", "statuses:", "after:", "outputs:", "reason:", "code:", "&a", "*a", "---", "{", "["]), prop::sample::select(vec!["", " failure", " [success, failure]", " 1e30s", " -1s", " \"**\"", " \"a/**/b\"", " {x: 1}", " ~", " \"{k}\""])),
            0..12
        )
    ) {
        let text: String = lines.iter().map(|(ind, k, v)| format!("{}{}{}\n", "  ".repeat(*ind), k, v)).collect();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("rules.yaml");
        std::fs::write(&path, &text).unwrap();
        let mut lib = Library::load_str("t.yaml", "trees:\n  t: {sequence: [always_success, {wait: {name: w, duration: 1ms}}]}\n");
        if let Ok(subs) = reel_engine::Substitution::load_into(&mut lib.sources, &path) {
            let _ = build(&lib, &reel_engine::Registry::default(), &BuildOptions { substitutions: subs, ..Default::default() });
        }
    }

    #[test]
    fn loader_never_panics_on_yaml_shaped_text(
        lines in prop::collection::vec(
            (0usize..4, prop::sample::select(vec!["trees:", "main:", "include:", "- ", "sequence:", "retry:", "child:", "children:", "max_attempts:", "{", "}", "[", "]", "\"{k}\"", "3", "1s", "subtree:", "tree:", "ports:", "wait:", "duration:", "&a", "*a", "t:", "name:", ": x", "- always_success"]), prop::sample::select(vec!["", " 1", " [a, b]", " {x: 1}", " ~", " \"{k}\"", " retry", " t"])),
            0..14
        )
    ) {
        let text: String = lines.iter().map(|(ind, k, v)| format!("{}{}{}\n", "  ".repeat(*ind), k, v)).collect();
        let lib = Library::load_str("fuzz.yaml", &text);
        let diags = check(&lib, &reel_engine::Registry::default(), &BuildOptions::default());
        for d in &diags {
            let _ = d.render(&lib.sources);
        }
    }
}
