//! The results of `reel test` as JUnit XML (`--junit FILE`): one `testsuite` per test file, one
//! `testcase` per case, a `failure` with the failed expectations.

use std::time::Duration;

use super::CaseResult;

fn esc(s: &str) -> String {
    s.chars()
        .map(|c| match c {
            '&' => "&amp;".to_string(),
            '<' => "&lt;".to_string(),
            '>' => "&gt;".to_string(),
            '"' => "&quot;".to_string(),
            '\'' => "&apos;".to_string(),
            c if (c as u32) < 0x20 && c != '\n' && c != '\t' => format!("&#{};", c as u32),
            c => c.to_string(),
        })
        .collect()
}

/// The XML document.
pub fn report(results: &[CaseResult], total: Duration) -> String {
    let failures = results.iter().filter(|r| !r.failures.is_empty()).count();
    let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    out.push_str(&format!("<testsuites name=\"reel test\" tests=\"{}\" failures=\"{failures}\" time=\"{:.3}\">\n", results.len(), total.as_secs_f64()));
    let mut files: Vec<&str> = Vec::new();
    for r in results {
        if !files.contains(&r.file.as_str()) {
            files.push(&r.file);
        }
    }
    for f in files {
        let cases: Vec<&CaseResult> = results.iter().filter(|r| r.file == f).collect();
        let failed = cases.iter().filter(|r| !r.failures.is_empty()).count();
        let time: f64 = cases.iter().map(|r| r.time.as_secs_f64()).sum();
        out.push_str(&format!("  <testsuite name=\"{}\" tests=\"{}\" failures=\"{failed}\" errors=\"0\" time=\"{time:.3}\">\n", esc(f), cases.len()));
        for r in cases {
            let class = f.trim_end_matches(".yaml").replace(['/', '\\'], ".");
            out.push_str(&format!("    <testcase name=\"{}\" classname=\"{}\" time=\"{:.3}\"", esc(&r.name), esc(&class), r.time.as_secs_f64()));
            if r.failures.is_empty() {
                out.push_str("/>\n");
            } else {
                let first = r.failures[0].lines().next().unwrap_or("");
                out.push_str(&format!(">\n      <failure message=\"{}\">{}</failure>\n    </testcase>\n", esc(first), esc(&r.failures.join("\n"))));
            }
        }
        out.push_str("  </testsuite>\n");
    }
    out.push_str("</testsuites>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failures_are_escaped_and_counted() {
        let results = vec![
            CaseResult { file: "trees/tests/a.yaml".into(), name: "ok one".into(), time: Duration::from_millis(10), failures: vec![] },
            CaseResult { file: "trees/tests/a.yaml".into(), name: "bad <one>".into(), time: Duration::from_millis(20), failures: vec!["expected status success, got failure & more".into()] },
        ];
        let xml = report(&results, Duration::from_millis(40));
        assert!(xml.contains("<testsuites name=\"reel test\" tests=\"2\" failures=\"1\""), "{xml}");
        assert!(xml.contains("<testcase name=\"bad &lt;one&gt;\" classname=\"trees.tests.a\""), "{xml}");
        assert!(xml.contains("<failure message=\"expected status success, got failure &amp; more\">"), "{xml}");
    }
}
