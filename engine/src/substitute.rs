//! Substitution rules: replace nodes matched by name or path pattern with scripted nodes, to
//! test a tree's recovery logic without the robot (`reel run --substitute rules.yaml`, the
//! `substitute:` of a `reel test` case, or [`crate::BuildOptions::substitutions`] from Rust).
//!
//! ```yaml
//! substitute:
//!   - match: grasp_thread            # a node name, or a path pattern (`*` = one segment,
//!     status: failure                #  `**` = any number of segments)
//!     after: 0.2s                    # running for this long first (default 0), tree's clock
//!     reason: jaw closed on nothing  # the failure's message (and `code:`, a reason code)
//!   - match: "pickup/**/select_grasp"
//!     statuses: [failure, success]   # one per execution; the last repeats
//!     outputs: {grasp: [0, 0, 0.1m]} # written to the node's output ports when it succeeds
//! ```
//!
//! A rule that matches no node of the tree is an error (a renamed node would otherwise run
//! for real); so is an output the node does not have or a value of the wrong type.

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

use crate::action::{Action, ActionFuture};
use crate::clock::Clock;
use crate::diagnostic::{Diagnostic, FileId, Sources};
use crate::error::ActionError;
use crate::loader::LoadError;
use crate::ports::Ports;
use crate::status::Status;
use crate::value::{Value, parse_duration};
use crate::yaml::{self, Node, Span};

/// One rule.
#[derive(Clone, Debug)]
pub struct Substitution {
    /// A node name or a `/`-separated path pattern.
    pub pattern: String,
    /// Statuses for successive executions (the last repeats).
    pub statuses: Vec<Status>,
    pub after: Duration,
    /// Literals for the replaced node's output ports (port name, value as written), parsed
    /// with the ports' types when the tree is built, written when the node succeeds.
    pub outputs: Vec<(String, Span, Node)>,
    /// The message of a scripted failure, and its reason code.
    pub reason: Option<String>,
    pub code: Option<String>,
    /// The file and position of the rule's `match:` (for "matches no node").
    pub origin: Option<(FileId, Span)>,
    /// Executions so far, shared by every node the rule replaced.
    count: Arc<AtomicUsize>,
}

const FIELDS: [&str; 7] = ["match", "status", "statuses", "after", "outputs", "reason", "code"];

impl Substitution {
    pub fn new(pattern: &str, statuses: Vec<Status>, after: Duration) -> Self {
        Substitution {
            pattern: pattern.into(),
            statuses,
            after,
            outputs: Vec::new(),
            reason: None,
            code: None,
            origin: None,
            count: Arc::new(AtomicUsize::new(0)),
        }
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

    /// The scripted node replacing a matched one; `outputs` are the parsed output values.
    pub(crate) fn action(&self, clock: Arc<dyn Clock>, outputs: Vec<(String, Value)>) -> Box<dyn Action> {
        Box::new(Scripted {
            statuses: self.statuses.clone(),
            after: self.after,
            count: self.count.clone(),
            clock,
            outputs: outputs.into(),
            failure: ActionError {
                fatal: false,
                message: self.reason.clone().unwrap_or_else(|| format!("scripted failure (substitution rule `{}`)", self.pattern)),
                code: Some(self.code.clone().map(Into::into).unwrap_or(crate::reason::SUBSTITUTED.into())),
            },
        })
    }

    /// Reads a rules file into `sources` (so errors in it, and later "matches no node", render
    /// with its lines).
    pub fn load_into(sources: &mut Sources, path: &std::path::Path) -> Result<Vec<Substitution>, Vec<Diagnostic>> {
        let text = crate::read::read_text(path).map_err(|e| vec![Diagnostic::global(e.to_string())])?;
        let id = sources.add(path.to_path_buf(), text);
        let mut diags = Vec::new();
        let rules = match yaml::parse(sources.text(id)) {
            Ok(doc) => match doc.get("substitute") {
                Some(list) => parse_rules(id, list, &mut diags),
                None => {
                    diags.push(Diagnostic::error(id, doc.span, "expected `substitute:` with a list of rules"));
                    vec![]
                }
            },
            Err(e) => {
                diags.push(Diagnostic::error(id, e.span, format!("invalid YAML: {}", e.message)));
                vec![]
            }
        };
        if diags.is_empty() { Ok(rules) } else { Err(diags) }
    }

    /// Reads a rules file on its own (its errors render with its own sources).
    pub fn load_file(path: &std::path::Path) -> Result<Vec<Substitution>, LoadError> {
        let mut sources = Sources::default();
        Self::load_into(&mut sources, path).map_err(|diagnostics| LoadError { diagnostics, sources })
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

/// Parses a `substitute:` list (of a rules file, or of a `reel test` case).
pub fn parse_rules(id: FileId, list: &Node, diags: &mut Vec<Diagnostic>) -> Vec<Substitution> {
    let Some(items) = list.as_seq() else {
        diags.push(Diagnostic::error(id, list.span, format!("`substitute` must be a list of rules, found {}", list.shape())));
        return vec![];
    };
    items.iter().filter_map(|rule| parse_rule(id, rule, diags)).collect()
}

fn parse_rule(id: FileId, rule: &Node, diags: &mut Vec<Diagnostic>) -> Option<Substitution> {
    let Some(entries) = rule.as_map() else {
        diags.push(Diagnostic::error(id, rule.span, "a rule is a mapping with `match:` and `status:` or `statuses:`"));
        return None;
    };
    for (k, _) in entries {
        if !FIELDS.contains(&k.name.as_str()) {
            diags.push(Diagnostic::unknown_field(id, k.span, &k.name, "a substitution rule", &FIELDS));
        }
    }
    let Some(m) = rule.get("match") else {
        diags.push(Diagnostic::error(id, rule.span, "a rule needs `match:` (a node name or path pattern)"));
        return None;
    };
    let Some(pattern) = m.as_str() else {
        diags.push(Diagnostic::error(id, m.span, format!("`match` must be a node name or path pattern, found {}", m.shape())));
        return None;
    };
    let parse_status = |n: &Node, diags: &mut Vec<Diagnostic>| -> Option<Status> {
        match n.as_str().and_then(Status::parse) {
            Some(s @ (Status::Success | Status::Failure | Status::Running)) => Some(s),
            _ => {
                diags.push(Diagnostic::error(id, n.span, format!("expected success, failure or running, found `{}`", n.as_str().unwrap_or(n.shape()))));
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
                diags.push(Diagnostic::error(id, a.span, format!("`after`: {e}")));
                return None;
            }
            None => {
                diags.push(Diagnostic::error(id, a.span, "`after` must be a duration like 0.2s"));
                return None;
            }
        },
    };
    let text = |field: &str, diags: &mut Vec<Diagnostic>| -> Option<String> {
        let n = rule.get(field)?;
        match n.as_str() {
            Some(s) => Some(s.to_string()),
            None => {
                diags.push(Diagnostic::error(id, n.span, format!("`{field}` must be text, found {}", n.shape())));
                None
            }
        }
    };
    let reason = text("reason", diags);
    let code = text("code", diags);
    let outputs = match rule.get("outputs") {
        None => Vec::new(),
        Some(o) => match o.as_map() {
            Some(entries) => entries.iter().map(|(k, v)| (k.name.clone(), k.span, v.clone())).collect(),
            None => {
                diags.push(Diagnostic::error(id, o.span, format!("`outputs` maps output ports to values, found {}", o.shape())));
                Vec::new()
            }
        },
    };
    let mut s = Substitution::new(pattern, statuses, after);
    s.outputs = outputs;
    s.reason = reason;
    s.code = code;
    s.origin = Some((id, m.span));
    Some(s)
}

/// The node that replaces a matched one.
struct Scripted {
    statuses: Vec<Status>,
    after: Duration,
    count: Arc<AtomicUsize>,
    clock: Arc<dyn Clock>,
    outputs: Arc<[(String, Value)]>,
    failure: ActionError,
}

impl Action for Scripted {
    fn start(&mut self, ports: Ports) -> ActionFuture {
        let n = self.count.fetch_add(1, Ordering::Relaxed);
        let status = self.statuses[n.min(self.statuses.len() - 1)];
        let wait = (!self.after.is_zero()).then(|| self.clock.sleep(self.after));
        let outputs = self.outputs.clone();
        let failure = self.failure.clone();
        Box::pin(async move {
            if let Some(w) = wait {
                w.await;
            }
            match status {
                Status::Running => std::future::pending().await,
                Status::Failure => Err(failure),
                s => {
                    for (port, v) in outputs.iter() {
                        ports.set_value(port, v.clone())?;
                    }
                    Ok(s)
                }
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
