//! Values that could only fail (or run forever, or overflow) at run time are refused when the
//! tree is checked, with the error at the value and naming the port.

use reel_engine::diagnostic::{Severity, render_all};
use reel_engine::{BuildOptions, Library, Registry, check};

#[test]
fn out_of_range_values_are_errors_at_the_value() {
    // (the node, the expected message, the text the error points at)
    let cases = [
        ("retry: {max_attempts: 3, delay: 1ms, backoff: 1e30, child: always_failure}", "port `backoff` of `retry`: must be between 0 and 1000000, found 1e30", "1e30"),
        ("retry: {max_attempts: 3, delay: 1ms, backoff: -2, child: always_failure}", "port `backoff` of `retry`: must be between 0 and 1000000, found -2", "-2"),
        ("retry: {max_attempts: -5, child: always_failure}", "port `max_attempts` of `retry`: must be at least -1, found -5", "-5"),
        ("repeat: {num_cycles: -7, child: always_success}", "port `num_cycles` of `repeat`: must be at least -1, found -7", "-7"),
        ("parallel: {success_count: 3, children: [always_success, always_success]}", "port `success_count` of `parallel`: `success_count: 3` cannot be reached with 2 children", "3,"),
        ("parallel: {failure_count: -4, children: [always_success, always_success]}", "`failure_count: -4` cannot be reached with 2 children", "-4"),
        ("wait: {name: a/b, duration: 1ms}", "node name `a/b` contains `/`", "a/b"),
        ("wait: {name: \"w#2\", duration: 1ms}", "node name `w#2` contains `#`", "\"w#2"),
        ("wait: {name: \"**\", duration: 1ms}", "node name `**` contains `*`", "\"**"),
        ("check: {key: \"{n}\", op: \"=~\", value: 1}", "port `op` of `check`: `=~` is not one of ==, !=, <, <=, >, >=", "\"=~"),
        ("wait: {duration: 1e30s}", "duration `1e30s` is longer than the limit", "1e30s"),
    ];
    for (node, want, token) in cases {
        let src = format!("blackboard:\n  n: 1\ntrees:\n  main: {{{node}}}\n");
        let at = format!("4:{}", "  main: {".len() + node.find(token).unwrap() + 1);
        let lib = Library::load_str("tree.yaml", &src);
        let diags = check(&lib, &Registry::default(), &BuildOptions::default());
        let text = render_all(&diags, &lib.sources);
        assert!(text.contains(want), "{node}: expected `{want}` in\n{text}");
        assert!(text.contains(&format!("tree.yaml:{at}")), "{node}: expected the error at {at}\n{text}");
    }
}

#[test]
fn values_within_range_are_accepted() {
    for node in [
        "retry: {max_attempts: -1, delay: 1ms, backoff: 2, max_delay: 1s, child: always_success}",
        "repeat: {num_cycles: 0, child: always_success}",
        "parallel: {success_count: -1, failure_count: 2, children: [always_success, always_success]}",
        "check: {key: \"{n}\", op: \">=\", value: 1}",
        "wait: {name: settle-1_b, duration: 24h}",
    ] {
        let src = format!("blackboard:\n  n: 1\ntrees:\n  main: {{{node}}}\n");
        let lib = Library::load_str("tree.yaml", &src);
        let diags = check(&lib, &Registry::default(), &BuildOptions::default());
        let errors: Vec<_> = diags.iter().filter(|d| d.severity == Severity::Error).cloned().collect();
        assert!(errors.is_empty(), "{node}:\n{}", render_all(&errors, &lib.sources));
    }
}
