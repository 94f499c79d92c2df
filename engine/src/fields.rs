//! Reading the fields of a YAML file with positions, for the formats reel reads besides trees
//! (mock scripts, test files): unknown keys with "did you mean", text, files named relative to
//! the file, durations — each problem a [`Diagnostic`] at the value.

use std::path::{Path, PathBuf};
use std::time::Duration;

use crate::diagnostic::{Diagnostic, FileId};
use crate::yaml::{Node, Span};

/// The problems found so far in one file, and where its relative paths resolve.
pub struct Fields {
    pub id: FileId,
    pub dir: PathBuf,
    pub diags: Vec<Diagnostic>,
}

impl Fields {
    /// For the file `path`, known as `id` in its sources.
    pub fn new(id: FileId, path: &Path) -> Self {
        Fields { id, dir: path.parent().map(Path::to_path_buf).unwrap_or_default(), diags: Vec::new() }
    }

    pub fn error(&mut self, span: Span, msg: impl Into<String>) {
        self.diags.push(Diagnostic::error(self.id, span, msg));
    }

    /// A mapping whose keys are among `known`; false (and an error) when it is no mapping.
    pub fn known(&mut self, node: &Node, what: &str, known: &[&str]) -> bool {
        let Some(entries) = node.as_map() else {
            self.error(node.span, format!("{what} must be a mapping, found {}", node.shape()));
            return false;
        };
        for (k, _) in entries {
            if !known.contains(&k.name.as_str()) {
                self.diags.push(Diagnostic::unknown_field(self.id, k.span, &k.name, what, known));
            }
        }
        true
    }

    /// The text of a scalar field.
    pub fn text(&mut self, node: &Node, field: &str) -> Option<String> {
        match node.as_str() {
            Some(s) if !node.is_null() => Some(s.to_string()),
            _ => {
                self.error(node.span, format!("`{field}` must be text, found {}", if node.is_null() { "nothing" } else { node.shape() }));
                None
            }
        }
    }

    /// A file named relative to this one; it must exist.
    pub fn file(&mut self, node: &Node, field: &str) -> Option<PathBuf> {
        let name = self.text(node, field)?;
        let path = self.dir.join(&name);
        if !path.is_file() {
            self.error(node.span, format!("`{field}`: no file `{}`", path.display()));
            return None;
        }
        Some(path)
    }

    /// A duration (`250ms`, `2s`).
    pub fn duration(&mut self, node: &Node, field: &str) -> Option<Duration> {
        match node.as_str().map(crate::value::parse_duration) {
            Some(Ok(d)) => Some(d),
            Some(Err(e)) => {
                self.error(node.span, format!("`{field}`: {e}"));
                None
            }
            None => {
                self.error(node.span, format!("`{field}`: expected a duration like `250ms`, found {}", node.shape()));
                None
            }
        }
    }
}
