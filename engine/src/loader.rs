//! Reading tree files: the top-level format, `include:` of other files, and the library of
//! named trees they define.
//!
//! ```yaml
//! main: pickup                 # the tree `reel run` starts (optional with one tree)
//! library: false               # true: a file only for `include:`, with no tree to run
//! include: [grasp.yaml]        # paths relative to this file
//! blackboard:                  # initial values of the main tree's keys (optional)
//!   max_attempts: 3
//! trees:
//!   pickup:
//!     sequence: [ ... ]
//! ```
//! See docs/tree-format.md for the node syntax.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use crate::diagnostic::{Diagnostic, FileId, Severity, Sources, render_all};
use crate::registry::suggest;
use crate::yaml::{self, Node, Span};

/// A named tree as written in a file.
#[derive(Clone, Debug)]
pub struct TreeDef {
    pub name: String,
    pub file: FileId,
    /// Span of the tree's name in `trees:`.
    pub name_span: Span,
    pub root: Node,
}

/// Every tree of a set of files, with their sources and the problems found so far.
#[derive(Clone, Debug, Default)]
pub struct Library {
    pub sources: Sources,
    pub trees: BTreeMap<String, TreeDef>,
    /// The `main:` of the first file that names one.
    pub main: Option<(String, FileId, Span)>,
    /// `blackboard:` initial values of the first file (for its main tree).
    pub initial: Vec<(String, FileId, Node)>,
    /// Inputs of the tree that runs, whichever it is (`reel run --set`, a test case's
    /// `inputs:`); they override `blackboard:`.
    pub inputs: Vec<(String, FileId, Node)>,
    /// The first file says `library: true`: it is only for `include:` and has no tree to run.
    pub library: bool,
    /// Where the first file's `trees:` is (for "which tree?" errors).
    pub trees_at: Option<(FileId, Span)>,
    pub diagnostics: Vec<Diagnostic>,
    /// Files given on the command line (not through `include:`).
    pub roots: Vec<FileId>,
    canonical: Vec<(PathBuf, FileId)>,
}

/// Loading or building failed; holds everything needed to render the errors.
#[derive(Clone, Debug)]
pub struct LoadError {
    pub diagnostics: Vec<Diagnostic>,
    pub sources: Sources,
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(render_all(&self.diagnostics, &self.sources).trim_end())
    }
}

impl std::error::Error for LoadError {}

const TOP_KEYS: &[&str] = &["main", "library", "include", "blackboard", "trees"];

impl Library {
    /// Reads files (and everything they include).
    pub fn load_files<P: AsRef<Path>>(paths: &[P]) -> Library {
        let mut lib = Library::default();
        for p in paths {
            let mut stack = Vec::new();
            if let Some(id) = lib.load_file(p.as_ref(), &mut stack, None) {
                lib.roots.push(id);
            }
        }
        lib
    }

    /// Reads a tree file given as text (for tests and embedded trees); includes resolve
    /// relative to the current directory.
    pub fn load_str(name: &str, text: &str) -> Library {
        let mut lib = Library::default();
        let id = lib.sources.add(PathBuf::from(name), text.to_string());
        lib.roots.push(id);
        let mut stack = vec![PathBuf::from(name)];
        lib.parse_file(id, Path::new("."), &mut stack);
        lib
    }

    pub fn has_errors(&self) -> bool {
        self.diagnostics.iter().any(|d| d.severity == Severity::Error)
    }

    fn load_file(&mut self, path: &Path, stack: &mut Vec<PathBuf>, from: Option<(FileId, Span)>) -> Option<FileId> {
        let canon = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
        if let Some(pos) = stack.iter().position(|p| *p == canon) {
            let cwd = std::env::current_dir().unwrap_or_default();
            let cycle: Vec<String> = stack[pos..]
                .iter()
                .chain(std::iter::once(&canon))
                .map(|p| p.strip_prefix(&cwd).unwrap_or(p).display().to_string())
                .collect();
            let d = match from {
                Some((f, s)) => Diagnostic::error(f, s, format!("include cycle: {}", cycle.join(" -> "))),
                None => Diagnostic::global(format!("include cycle: {}", cycle.join(" -> "))),
            };
            self.diagnostics.push(d);
            return None;
        }
        if let Some((_, id)) = self.canonical.iter().find(|(p, _)| *p == canon) {
            return Some(*id); // already loaded (a diamond include)
        }
        let text = match crate::read::read_text(path) {
            Ok(t) => t,
            Err(e) => {
                let msg = e.to_string();
                self.diagnostics.push(match from {
                    Some((f, s)) => Diagnostic::error(f, s, msg),
                    None => Diagnostic::global(msg),
                });
                return None;
            }
        };
        let id = self.sources.add(path.to_path_buf(), text);
        self.canonical.push((canon.clone(), id));
        stack.push(canon);
        let dir = path.parent().map(|p| p.to_path_buf()).unwrap_or_else(|| PathBuf::from("."));
        self.parse_file(id, &dir, stack);
        stack.pop();
        Some(id)
    }

    fn parse_file(&mut self, id: FileId, dir: &Path, stack: &mut Vec<PathBuf>) {
        let doc = match yaml::parse(self.sources.text(id)) {
            Ok(d) => d,
            Err(e) => {
                self.diagnostics.push(Diagnostic::error(id, e.span, format!("invalid YAML: {}", e.message)));
                return;
            }
        };
        let Some(entries) = doc.as_map() else {
            if doc.is_null() {
                self.diagnostics.push(Diagnostic::error(id, doc.span, "empty tree file: expected a mapping with `trees:`"));
            } else {
                self.diagnostics.push(Diagnostic::error(id, doc.span, format!("a tree file is a mapping with `trees:`, found {}", doc.shape())));
            }
            return;
        };
        for (k, _) in entries {
            if !TOP_KEYS.contains(&k.name.as_str()) {
                self.diagnostics.push(
                    Diagnostic::error(id, k.span, format!("unknown top-level key `{}` (expected main, library, include, blackboard, trees)", k.name))
                        .with_suggestion(suggest(&k.name, TOP_KEYS.iter().copied())),
                );
            }
        }
        if let Some(inc) = doc.get("include") {
            let items: Vec<&Node> = match &inc.kind {
                yaml::NodeKind::Seq(s) => s.iter().collect(),
                yaml::NodeKind::Scalar(..) if !inc.is_null() => vec![inc],
                _ => {
                    self.diagnostics.push(Diagnostic::error(id, inc.span, "`include` must be a file path or a list of paths"));
                    vec![]
                }
            };
            for item in items {
                match item.as_str() {
                    Some(p) => {
                        let path = dir.join(p);
                        self.load_file(&path, stack, Some((id, item.span)));
                    }
                    None => self.diagnostics.push(Diagnostic::error(id, item.span, "an include entry must be a file path")),
                }
            }
        }
        let is_root = stack.len() <= 1;
        if let Some(m) = doc.get("main") {
            match m.as_str() {
                Some(name) if self.main.is_none() && is_root => self.main = Some((name.to_string(), id, m.span)),
                Some(_) => {}
                None => self.diagnostics.push(Diagnostic::error(id, m.span, "`main` must be a tree name")),
            }
        }
        if let Some(l) = doc.get("library") {
            match l.as_str() {
                Some("true") if is_root && self.roots.len() <= 1 && self.trees_at.is_none() => self.library = true,
                Some("true" | "false") => {}
                _ => self.diagnostics.push(Diagnostic::error(id, l.span, "`library` must be true or false")),
            }
            if l.as_str() == Some("true") && doc.get("main").is_some() {
                let d = Diagnostic::error(id, l.span, "a file with `library: true` has no tree to run; it cannot also name a `main:`")
                    .with_help("remove `main:`, or `library: true` if the file is meant to be run");
                self.diagnostics.push(d);
            }
        }
        if let Some(bb) = doc.get("blackboard") {
            match bb.as_map() {
                Some(entries) if stack.len() <= 1 => {
                    for (k, v) in entries {
                        self.initial.push((k.name.clone(), id, v.clone()));
                    }
                }
                Some(_) => {}
                None => self.diagnostics.push(Diagnostic::error(id, bb.span, "`blackboard` must map keys to values")),
            }
        }
        match doc.get("trees") {
            None => self.diagnostics.push(Diagnostic::error(id, Span::new(0, 0, 1, 1), "missing `trees:` (a mapping of tree names to root nodes)")),
            Some(t) => match t.as_map() {
                None => self.diagnostics.push(Diagnostic::error(id, t.span, format!("`trees` must map names to nodes, found {}", t.shape()))),
                Some(entries) => {
                    if is_root && self.trees_at.is_none() {
                        self.trees_at = Some((id, doc.get_key("trees").map(|k| k.span).unwrap_or(t.span)));
                    }
                    for (k, v) in entries {
                        if let Some(prev) = self.trees.get(&k.name) {
                            let d = Diagnostic::error(id, k.span, format!("duplicate tree name `{}`", k.name))
                                .with_related(prev.file, prev.name_span, "first defined here");
                            self.diagnostics.push(d);
                            continue;
                        }
                        self.trees.insert(k.name.clone(), TreeDef { name: k.name.clone(), file: id, name_span: k.span, root: v.clone() });
                    }
                }
            },
        }
    }

    /// The tree to run: `--tree`, else `main:`, else the only tree of the first file.
    pub fn main_tree(&self, requested: Option<&str>) -> Result<String, Diagnostic> {
        if let Some(r) = requested {
            if self.trees.contains_key(r) {
                return Ok(r.to_string());
            }
            let known = self.trees.keys().map(|s| s.as_str()).collect::<Vec<_>>().join(", ");
            return Err(Diagnostic::global(format!("no tree named `{r}` (trees: {known})")).with_suggestion(suggest(r, self.trees.keys().map(|s| s.as_str()))));
        }
        let first = self.roots.first().copied();
        let own: Vec<&String> = self.trees.values().filter(|t| Some(t.file) == first).map(|t| &t.name).collect();
        let names = own.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", ");
        let at = |msg: String| match self.trees_at {
            Some((f, s)) => Diagnostic::error(f, s, msg),
            None => Diagnostic::global(msg),
        };
        if self.library {
            return Err(at(format!("this file is a library (`library: true`): it has no tree to run; choose one with --tree ({names})")));
        }
        if let Some((name, file, span)) = &self.main {
            if self.trees.contains_key(name) {
                return Ok(name.clone());
            }
            return Err(Diagnostic::error(*file, *span, format!("`main` names an unknown tree `{name}`"))
                .with_suggestion(suggest(name, self.trees.keys().map(|s| s.as_str()))));
        }
        match own.as_slice() {
            [one] => Ok((*one).clone()),
            [] => Err(at("the file defines no tree".into())),
            many => Err(at(format!("the file defines {} trees ({names}) and no `main:`, so `reel run` cannot choose one", many.len())).with_help(format!(
                "name the tree to run with `main: {}`, or mark a file that is only included by others with `library: true`",
                many[0]
            ))),
        }
    }

    /// Adds an input `key=value` (`reel run --set`): the value is YAML (`psm2`, `[5mm, 0, 0]`),
    /// typed by the ports that use the key when the tree is built. `label` names where it came
    /// from in messages (`--set`); errors point into the text itself.
    pub fn add_input(&mut self, label: &str, assignment: &str) {
        let id = self.sources.add(PathBuf::from(label), assignment.to_string());
        let Some((key, value)) = assignment.split_once('=') else {
            let d = Diagnostic::error(id, Span::new(0, assignment.len(), 1, 1), format!("expected KEY=VALUE, found `{assignment}`")).with_help("e.g. `--set arm=psm2` or `--set offset=[5mm,0,0]`");
            self.diagnostics.push(d);
            return;
        };
        let key = key.trim();
        let offset = assignment.len() - value.len();
        if key.is_empty() || key.starts_with('{') {
            let d = Diagnostic::error(id, Span::new(0, offset.saturating_sub(1).max(1), 1, 1), format!("expected a key name before `=`, found `{key}`")).with_help("write the key without braces: `--set arm=psm2`");
            self.diagnostics.push(d);
            return;
        }
        match yaml::parse(value) {
            Ok(mut node) => {
                shift(&mut node, offset);
                self.inputs.push((key.to_string(), id, node));
            }
            Err(e) => {
                let mut span = e.span;
                span.start += offset;
                span.end += offset;
                span.col += offset as u32;
                span.line = 1;
                self.diagnostics.push(Diagnostic::error(id, span, format!("invalid value for `{key}`: {}", e.message)));
            }
        }
    }
}

/// Moves the spans of a value parsed on its own to where it sits in a one-line text.
fn shift(node: &mut Node, by: usize) {
    node.span.start += by;
    node.span.end += by;
    node.span.col += by as u32;
    match &mut node.kind {
        yaml::NodeKind::Seq(items) => items.iter_mut().for_each(|i| shift(i, by)),
        yaml::NodeKind::Map(entries) => entries.iter_mut().for_each(|(k, v)| {
            k.span.start += by;
            k.span.end += by;
            k.span.col += by as u32;
            shift(v, by)
        }),
        yaml::NodeKind::Scalar(..) => {}
    }
}
