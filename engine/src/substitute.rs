//! Substitution rules: replace nodes matched by name or path pattern with scripted nodes, to
//! test a tree's recovery logic without the robot (`reel run --substitute rules.yaml`, or
//! [`crate::BuildOptions::substitutions`] from Rust).
//!
//! ```yaml
//! substitute:
//!   - match: grasp_thread            # a node name, or a path pattern (`*` = one segment,
//!     status: failure                #  `**` = any number of segments)
//!     after: 0.2s                    # running for this long first (default 0)
//!   - match: "pickup/**/reconstruct"
//!     statuses: [failure, success]   # one per execution; the last repeats
//! ```

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

use crate::action::{Action, ActionFuture};
use crate::diagnostic::{Diagnostic, FileId, Sources};
use crate::error::ActionError;
use crate::loader::LoadError;
use crate::ports::Ports;
use crate::status::Status;
use crate::value::parse_duration;
use crate::yaml::{self, Node};

/// One rule.
#[derive(Clone, Debug)]
pub struct Substitution {
    /// A node name or a `/`-separated path pattern.
    pub pattern: String,
    /// Statuses for successive executions (the last repeats).
    pub statuses: Vec<Status>,
    pub after: Duration,
    /// Executions so far, shared by every node the rule replaced.
    count: Arc<AtomicUsize>,
}

impl Substitution {
    pub fn new(pattern: &str, statuses: Vec<Status>, after: Duration) -> Self {
        Substitution { pattern: pattern.into(), statuses, after, count: Arc::new(AtomicUsize::new(0)) }
    }

    /// Does the rule apply to the node at `path` with `name`?
    pub fn matches(&self, path: &str, name: Option<&str>) -> bool {
        if !self.pattern.contains('/') && !self.pattern.contains('*') {
            return name == Some(self.pattern.as_str()) || path.rsplit('/').next() == Some(self.pattern.as_str());
        }
        let pat: Vec<&str> = self.pattern.split('/').collect();
        let segs: Vec<&str> = path.split('/').collect();
        glob(&pat, &segs)
    }

    pub(crate) fn action(&self) -> Box<dyn Action> {
        Box::new(Scripted { statuses: self.statuses.clone(), after: self.after, count: self.count.clone() })
    }

    /// Reads a rules file.
    pub fn load_file(path: &std::path::Path) -> Result<Vec<Substitution>, LoadError> {
        let mut sources = Sources::default();
        let text = std::fs::read_to_string(path).map_err(|e| LoadError {
            diagnostics: vec![Diagnostic::global(format!("cannot read `{}`: {e}", path.display()))],
            sources: Sources::default(),
        })?;
        let id = sources.add(path.to_path_buf(), text);
        let mut diags = Vec::new();
        let rules = parse_rules(&sources, id, &mut diags);
        if diags.is_empty() { Ok(rules) } else { Err(LoadError { diagnostics: diags, sources }) }
    }
}

fn glob(pat: &[&str], segs: &[&str]) -> bool {
    match (pat.first(), segs.first()) {
        (None, None) => true,
        (Some(&"**"), _) => glob(&pat[1..], segs) || (!segs.is_empty() && glob(pat, &segs[1..])),
        (Some(p), Some(s)) => seg_match(p, s) && glob(&pat[1..], &segs[1..]),
        _ => false,
    }
}

/// `*` within a segment matches any run of characters.
fn seg_match(p: &str, s: &str) -> bool {
    if !p.contains('*') {
        return p == s;
    }
    let parts: Vec<&str> = p.split('*').collect();
    let mut rest = s;
    for (i, part) in parts.iter().enumerate() {
        if i == 0 {
            let Some(r) = rest.strip_prefix(part) else { return false };
            rest = r;
        } else if i == parts.len() - 1 {
            return rest.ends_with(part);
        } else {
            match rest.find(part) {
                Some(k) => rest = &rest[k + part.len()..],
                None => return false,
            }
        }
    }
    true
}

fn parse_rules(sources: &Sources, id: FileId, diags: &mut Vec<Diagnostic>) -> Vec<Substitution> {
    let doc = match yaml::parse(sources.text(id)) {
        Ok(d) => d,
        Err(e) => {
            diags.push(Diagnostic::error(id, e.span, format!("invalid YAML: {}", e.message)));
            return vec![];
        }
    };
    let Some(list) = doc.get("substitute").and_then(|s| s.as_seq()) else {
        diags.push(Diagnostic::error(id, doc.span, "expected `substitute:` with a list of rules"));
        return vec![];
    };
    let mut out = Vec::new();
    for rule in list {
        if let Some(r) = parse_rule(id, rule, diags) {
            out.push(r);
        }
    }
    out
}

fn parse_rule(id: FileId, rule: &Node, diags: &mut Vec<Diagnostic>) -> Option<Substitution> {
    let Some(entries) = rule.as_map() else {
        diags.push(Diagnostic::error(id, rule.span, "a rule is a mapping with `match:` and `status:` or `statuses:`"));
        return None;
    };
    for (k, _) in entries {
        if !["match", "status", "statuses", "after"].contains(&k.name.as_str()) {
            diags.push(
                Diagnostic::error(id, k.span, format!("unknown field `{}` of a substitution rule", k.name))
                    .with_suggestion(crate::registry::suggest(&k.name, ["match", "status", "statuses", "after"].into_iter())),
            );
        }
    }
    let Some(pattern) = rule.get("match").and_then(|m| m.as_str()) else {
        diags.push(Diagnostic::error(id, rule.span, "a rule needs `match:` (a node name or path pattern)"));
        return None;
    };
    let parse_status = |n: &Node, diags: &mut Vec<Diagnostic>| -> Option<Status> {
        match n.as_str().and_then(Status::parse) {
            Some(s @ (Status::Success | Status::Failure | Status::Running)) => Some(s),
            _ => {
                diags.push(Diagnostic::error(id, n.span, format!("expected success, failure or running, found `{}`", n.as_str().unwrap_or("?"))));
                None
            }
        }
    };
    let statuses: Vec<Status> = match (rule.get("status"), rule.get("statuses")) {
        (Some(s), None) => vec![parse_status(s, diags)?],
        (None, Some(list)) => match list.as_seq() {
            Some(items) if !items.is_empty() => items.iter().map(|i| parse_status(i, diags)).collect::<Option<_>>()?,
            _ => {
                diags.push(Diagnostic::error(id, list.span, "`statuses` must be a non-empty list"));
                return None;
            }
        },
        _ => {
            diags.push(Diagnostic::error(id, rule.span, "a rule needs exactly one of `status:` or `statuses:`"));
            return None;
        }
    };
    let after = match rule.get("after") {
        None => Duration::ZERO,
        Some(a) => match a.as_str().map(parse_duration) {
            Some(Ok(d)) => d,
            Some(Err(e)) => {
                diags.push(Diagnostic::error(id, a.span, e));
                return None;
            }
            None => {
                diags.push(Diagnostic::error(id, a.span, "`after` must be a duration like 0.2s"));
                return None;
            }
        },
    };
    Some(Substitution::new(pattern, statuses, after))
}

/// The node that replaces a matched one.
struct Scripted {
    statuses: Vec<Status>,
    after: Duration,
    count: Arc<AtomicUsize>,
}

impl Action for Scripted {
    fn start(&mut self, _ports: Ports) -> ActionFuture {
        let n = self.count.fetch_add(1, Ordering::Relaxed);
        let status = self.statuses[n.min(self.statuses.len() - 1)];
        let after = self.after;
        Box::pin(async move {
            if !after.is_zero() {
                tokio::time::sleep(after).await;
            }
            match status {
                Status::Running => std::future::pending().await,
                Status::Failure => Err(ActionError::failure("scripted failure (substitution rule)")),
                s => Ok(s),
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pattern_table() {
        let cases = [
            ("grasp", "main/seq/grasp", Some("grasp"), true),
            ("grasp", "main/seq/grasp", None, true),
            ("grasp", "main/seq/grasp_thread", None, false),
            ("main/*/grasp", "main/seq/grasp", None, true),
            ("main/**/grasp", "main/a/b/c/grasp", None, true),
            ("main/**", "main/a/b", None, true),
            ("main/*", "main/a/b", None, false),
            ("**/grasp*", "main/a/grasp_thread", None, true),
        ];
        for (p, path, name, want) in cases {
            assert_eq!(Substitution::new(p, vec![Status::Success], Duration::ZERO).matches(path, name), want, "{p} vs {path}");
        }
    }
}
