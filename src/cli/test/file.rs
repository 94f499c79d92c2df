//! The test file format of `reel test` (docs/testing.md): a top-level `cases:` list, each case a
//! tree (a file, one of its trees, or a single node written in place), a backend, inputs,
//! substitution rules and expectations. Read with positions, so every error names the file,
//! line and column, the field and the value.

use std::path::{Path, PathBuf};
use std::time::Duration;

use reel_engine::diagnostic::{Diagnostic, Sources};
use reel_engine::fields::Fields;
use reel_engine::registry::suggest;
use reel_engine::yaml::{self, Node, Span};

/// A test file, checked.
pub struct TestFile {
    pub path: PathBuf,
    pub text: String,
    pub cases: Vec<Case>,
}

/// Where a case's tree comes from.
#[derive(Clone)]
pub enum TreeSource {
    /// A tree file (relative to the test file).
    File(PathBuf),
    /// A single node written in the case (`node:`), run as a one-node tree: a skill alone.
    Node(Node),
}

/// The robot a case runs on.
#[derive(Clone, Debug, PartialEq)]
pub enum BackendSpec {
    None,
    Mock(PathBuf),
    Scene(PathBuf, u64),
}

/// One case.
pub struct Case {
    pub name: String,
    pub span: Span,
    pub tree: TreeSource,
    /// One tree of the file to run (`run:`), with its inputs.
    pub run: Option<String>,
    pub inputs: Vec<(String, Node)>,
    pub backend: BackendSpec,
    pub substitute: Option<Node>,
    pub expect: Expect,
    /// Stop the run after this much time on its clock (default 10 min).
    pub max_time: Duration,
}

/// What a case expects of its run.
#[derive(Default)]
pub struct Expect {
    /// `success`, `failure`, or `error` (the run stopped on a fatal error).
    pub status: Option<(String, Span)>,
    /// A reason code (exactly) or part of the failure's message (or of the error's).
    pub reason: Option<(String, Span)>,
    /// Key → expected value (`~`: unset); a mapping `{value: …, tolerance: …}` for tolerance.
    pub blackboard: Vec<(String, Span, Node)>,
    /// Commands the mock must have received, in this order (others may come between).
    pub commands: Vec<Node>,
    /// Simulator event type → count (`0`, `">= 1"`).
    pub events: Vec<(String, Span, Node)>,
    /// The run's time on its clock (`"< 20s"`).
    pub time: Option<Node>,
}

/// The simulator's event kinds this version knows (others are accepted with a warning: the
/// simulator may have added some).
pub const KNOWN_EVENTS: [&str; 9] = ["capture", "needle_grasp", "pinch", "release", "slip", "empty_close", "tool_tissue", "tool_prop", "tool_collision"];

const TOP: [&str; 3] = ["tree", "backend", "cases"];
const CASE: [&str; 9] = ["name", "tree", "node", "run", "inputs", "backend", "substitute", "expect", "max_time"];
const EXPECT: [&str; 6] = ["status", "reason", "blackboard", "commands", "events", "time"];

/// Problems of a test file: errors (nothing runs) and warnings.
pub struct Problems {
    pub sources: Sources,
    pub diagnostics: Vec<Diagnostic>,
}

impl TestFile {
    /// Reads and checks a test file.
    pub fn load(path: &Path) -> Result<(TestFile, Problems), Problems> {
        let mut sources = Sources::default();
        let text = match reel_engine::read::read_text(path) {
            Ok(t) => t,
            Err(e) => return Err(Problems { sources, diagnostics: vec![Diagnostic::global(e.to_string())] }),
        };
        let id = sources.add(path.to_path_buf(), text.clone());
        let mut p = Fields::new(id, path);
        let cases = match yaml::parse(&text) {
            Ok(doc) => top(&mut p, &doc),
            Err(e) => {
                p.diags.push(Diagnostic::error(id, e.span, format!("invalid YAML: {}", e.message)));
                Vec::new()
            }
        };
        let problems = Problems { sources, diagnostics: p.diags };
        if problems.diagnostics.iter().any(|d| d.severity == reel_engine::Severity::Error) {
            return Err(problems);
        }
        Ok((TestFile { path: path.to_path_buf(), text, cases }, problems))
    }
}

// The readers of a test file's parts; `Fields` gives `error`, `known`, `text`, `file`, `duration`.
fn file_cases(p: &mut Fields, doc: &Node) -> Vec<Case> {
    let mut out = Vec::new();
    let default_tree = doc.get("tree").and_then(|t| p.file(t, "tree")).map(TreeSource::File);
    let default_backend = match doc.get("backend") {
        Some(b) => backend(p, b),
        None => Some(BackendSpec::None),
    };
    let Some(cases) = doc.get("cases") else {
        p.error(doc.span, "a test file needs `cases:` (a list of cases)");
        return out;
    };
    let Some(items) = cases.as_seq() else {
        p.error(cases.span, format!("`cases` must be a list of cases, found {}", cases.shape()));
        return out;
    };
    let mut names: Vec<(String, Span)> = Vec::new();
    for item in items {
        if let Some(c) = case(p, item, default_tree.clone(), default_backend.clone().unwrap_or(BackendSpec::None)) {
            if let Some((_, first)) = names.iter().find(|(n, _)| *n == c.name) {
                let d = Diagnostic::error(p.id, c.span, format!("two cases are named `{}`", c.name)).with_related(p.id, *first, "first here");
                p.diags.push(d);
            }
            names.push((c.name.clone(), c.span));
            out.push(c);
        }
    }
    out
}

fn top(p: &mut Fields, doc: &Node) -> Vec<Case> {
    if !p.known(doc, "a test file", &TOP) {
        return Vec::new();
    }
    file_cases(p, doc)
}

fn backend(p: &mut Fields, node: &Node) -> Option<BackendSpec> {
    if node.as_str() == Some("none") {
        return Some(BackendSpec::None);
    }
    if !p.known(node, "`backend`", &["mock", "scene", "seed"]) {
        return None;
    }
    match (node.get("mock"), node.get("scene")) {
        (Some(m), None) => p.file(m, "backend.mock").map(BackendSpec::Mock),
        (None, Some(s)) => {
            let seed = match node.get("seed") {
                None => 0,
                Some(n) => match n.as_str().and_then(|t| t.parse::<u64>().ok()) {
                    Some(v) => v,
                    None => {
                        p.error(n.span, format!("`backend.seed`: expected a whole number, found `{}`", n.as_str().unwrap_or(n.shape())));
                        return None;
                    }
                },
            };
            p.file(s, "backend.scene").map(|p| BackendSpec::Scene(p, seed))
        }
        _ => {
            p.error(node.span, "`backend` is `none`, `{mock: FILE}` (a mock script) or `{scene: FILE, seed: N}` (the simulator)");
            None
        }
    }
}

fn case(p: &mut Fields, node: &Node, default_tree: Option<TreeSource>, default_backend: BackendSpec) -> Option<Case> {
    if !p.known(node, "a case", &CASE) {
        return None;
    }
    let Some(name_node) = node.get("name") else {
        p.error(node.span, "a case needs a `name:`");
        return None;
    };
    let name = p.text(name_node, "name")?;
    let span = name_node.span;
    let tree = match (node.get("tree"), node.get("node")) {
        (Some(_), Some(n)) => {
            p.error(n.span, format!("case `{name}`: `tree:` (a file) or `node:` (one node written here), not both"));
            return None;
        }
        (Some(t), None) => TreeSource::File(p.file(t, "tree")?),
        (None, Some(n)) => TreeSource::Node(n.clone()),
        (None, None) => match default_tree {
            Some(t) => t,
            None => {
                p.error(span, format!("case `{name}` has no tree: give `tree:` (a file) or `node:`, here or at the top of the file"));
                return None;
            }
        },
    };
    let run = match node.get("run") {
        Some(r) => Some(p.text(r, "run")?),
        None => None,
    };
    let inputs = match node.get("inputs") {
        None => Vec::new(),
        Some(i) => match i.as_map() {
            Some(entries) => entries.iter().map(|(k, v)| (k.name.clone(), v.clone())).collect(),
            None => {
                p.error(i.span, format!("`inputs` maps keys to values, found {}", i.shape()));
                return None;
            }
        },
    };
    let backend = match node.get("backend") {
        Some(b) => backend(p, b)?,
        None => default_backend,
    };
    let max_time = match node.get("max_time") {
        None => Duration::from_secs(600),
        Some(m) => match p.duration(m, "max_time")? {
            d if d.is_zero() => {
                p.error(m.span, "`max_time` must be more than 0");
                return None;
            }
            d => d,
        },
    };
    let expect = match node.get("expect") {
        Some(e) => expect(p, e, &backend)?,
        None => {
            p.error(span, format!("case `{name}` expects nothing: give `expect:` (status, reason, blackboard, commands, events, time)"));
            return None;
        }
    };
    Some(Case { name, span, tree, run, inputs, backend, substitute: node.get("substitute").cloned(), expect, max_time })
}

fn expect(p: &mut Fields, node: &Node, backend: &BackendSpec) -> Option<Expect> {
    if !p.known(node, "`expect`", &EXPECT) {
        return None;
    }
    let mut e = Expect::default();
    if let Some(s) = node.get("status") {
        let v = p.text(s, "expect.status")?;
        if !["success", "failure", "error"].contains(&v.as_str()) {
            let d = Diagnostic::error(p.id, s.span, format!("`expect.status`: expected success, failure or error, found `{v}`")).with_suggestion(suggest(&v, ["success", "failure", "error"].into_iter()));
            p.diags.push(d);
            return None;
        }
        e.status = Some((v, s.span));
    }
    if let Some(r) = node.get("reason") {
        e.reason = Some((p.text(r, "expect.reason")?, r.span));
    }
    if let Some(b) = node.get("blackboard") {
        match b.as_map() {
            Some(entries) => e.blackboard = entries.iter().map(|(k, v)| (k.name.clone(), k.span, v.clone())).collect(),
            None => p.error(b.span, format!("`expect.blackboard` maps keys to values, found {}", b.shape())),
        }
    }
    if let Some(c) = node.get("commands") {
        if !matches!(backend, BackendSpec::Mock(_)) {
            p.error(c.span, "`expect.commands` checks the commands the mock received: the case needs `backend: {mock: FILE}`");
        }
        match c.as_seq() {
            Some(items) => {
                for (i, item) in items.iter().enumerate() {
                    super::expect::check_command_syntax(item).unwrap_or_else(|(span, msg)| p.error(span, format!("`expect.commands[{i}]`: {msg}")));
                }
                e.commands = items.to_vec();
            }
            None => p.error(c.span, format!("`expect.commands` is a list of commands, found {}", c.shape())),
        }
    }
    if let Some(ev) = node.get("events") {
        if !matches!(backend, BackendSpec::Scene(..)) {
            p.error(ev.span, "`expect.events` checks the simulator's events: the case needs `backend: {scene: FILE}`");
        }
        match ev.as_map() {
            Some(entries) => {
                for (k, v) in entries {
                    if let Err(msg) = super::expect::parse_count(v) {
                        p.error(v.span, format!("`expect.events.{}`: {msg}", k.name));
                    }
                    if !KNOWN_EVENTS.contains(&k.name.as_str()) {
                        let help = match suggest(&k.name, KNOWN_EVENTS.into_iter()) {
                            Some(s) => format!("did you mean `{s}`?"),
                            None => format!("kinds this version knows: {}", KNOWN_EVENTS.join(", ")),
                        };
                        let id = p.id;
                        p.diags.push(Diagnostic::warning(id, k.span, format!("`{}` is not a simulator event kind this version knows; it is counted by its `type` all the same", k.name)).with_help(help));
                    }
                    e.events.push((k.name.clone(), k.span, v.clone()));
                }
            }
            None => p.error(ev.span, format!("`expect.events` maps event kinds to counts, found {}", ev.shape())),
        }
    }
    if let Some(t) = node.get("time") {
        if let Err(msg) = super::expect::parse_time(t) {
            p.error(t.span, format!("`expect.time`: {msg}"));
        }
        e.time = Some(t.clone());
    }
    Some(e)
}
