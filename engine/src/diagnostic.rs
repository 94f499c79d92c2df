//! Diagnostics of tree files: errors and warnings with a file, a span and a hint, rendered
//! codespan-style (`--> file:line:col`, the source line, a caret under the span).

use std::fmt::Write as _;
use std::path::PathBuf;

use crate::yaml::Span;

/// How bad a diagnostic is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    Warning,
    Error,
}

/// Index of a file in [`Sources`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FileId(pub usize);

/// The text of every file read while loading.
#[derive(Clone, Debug, Default)]
pub struct Sources {
    files: Vec<(PathBuf, String)>,
}

impl Sources {
    pub fn add(&mut self, path: PathBuf, text: String) -> FileId {
        self.files.push((path, text));
        FileId(self.files.len() - 1)
    }
    pub fn path(&self, id: FileId) -> &std::path::Path {
        &self.files[id.0].0
    }
    pub fn text(&self, id: FileId) -> &str {
        &self.files[id.0].1
    }
    pub fn find(&self, path: &std::path::Path) -> Option<FileId> {
        self.files.iter().position(|(p, _)| p == path).map(FileId)
    }
    /// `file:line:col` of a span.
    pub fn location(&self, file: FileId, span: Span) -> String {
        format!("{}:{}:{}", self.path(file).display(), span.line, span.col)
    }
}

/// One problem found in a tree file.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Diagnostic {
    pub severity: Severity,
    pub message: String,
    #[serde(skip)]
    pub file: Option<FileId>,
    #[serde(skip)]
    pub span: Span,
    /// "did you mean …" and similar.
    pub help: Option<String>,
    /// Another place that matters (first definition, the writer of a key).
    #[serde(skip)]
    pub related: Option<(FileId, Span, String)>,
}

impl Diagnostic {
    pub fn error(file: FileId, span: Span, message: impl Into<String>) -> Self {
        Diagnostic { severity: Severity::Error, message: message.into(), file: Some(file), span, help: None, related: None }
    }
    pub fn warning(file: FileId, span: Span, message: impl Into<String>) -> Self {
        Diagnostic { severity: Severity::Warning, ..Self::error(file, span, message) }
    }
    /// An error not tied to a position (a missing command-line file).
    pub fn global(message: impl Into<String>) -> Self {
        Diagnostic { severity: Severity::Error, message: message.into(), file: None, span: Span::default(), help: None, related: None }
    }
    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }
    pub fn with_suggestion(self, suggestion: Option<String>) -> Self {
        match suggestion {
            Some(s) => self.with_help(format!("did you mean `{s}`?")),
            None => self,
        }
    }
    /// "unknown field `name` of WHAT", with "did you mean" or else the fields it has.
    pub fn unknown_field(file: FileId, span: Span, name: &str, what: &str, known: &[&str]) -> Self {
        let help = match crate::registry::suggest(name, known.iter().copied()) {
            Some(s) => format!("did you mean `{s}`?"),
            None => format!("fields of {what}: {}", known.join(", ")),
        };
        Diagnostic::error(file, span, format!("unknown field `{name}` of {what}")).with_help(help)
    }
    pub fn with_related(mut self, file: FileId, span: Span, note: impl Into<String>) -> Self {
        self.related = Some((file, span, note.into()));
        self
    }

    /// Renders the diagnostic with its source line.
    pub fn render(&self, sources: &Sources) -> String {
        let mut out = String::new();
        let sev = match self.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
        };
        let _ = writeln!(out, "{sev}: {}", self.message);
        if let Some(file) = self.file {
            snippet(&mut out, sources, file, self.span, None);
        }
        if let Some((file, span, note)) = &self.related {
            snippet(&mut out, sources, *file, *span, Some(note));
        }
        if let Some(h) = &self.help {
            let _ = writeln!(out, "   = help: {h}");
        }
        out
    }
}

fn snippet(out: &mut String, sources: &Sources, file: FileId, span: Span, note: Option<&str>) {
    let text = sources.text(file);
    // A position at the end of the file (an unclosed bracket) shows the last line.
    let line_count = text.lines().count().max(1);
    let mut span = span;
    if span.line as usize > line_count {
        span.line = line_count as u32;
        span.col = text.lines().last().map(|l| l.chars().count() as u32 + 1).unwrap_or(1);
        span.start = text.trim_end_matches('\n').len();
        span.end = span.start;
    }
    let _ = writeln!(out, "  --> {}", sources.location(file, span));
    let Some(line) = text.lines().nth(span.line.saturating_sub(1) as usize) else { return };
    let num = span.line.to_string();
    let pad = " ".repeat(num.len());
    let _ = writeln!(out, " {pad} |");
    let _ = writeln!(out, " {num} | {line}");
    let col = span.col.saturating_sub(1) as usize;
    // Width in characters of the span on this line (at least one caret).
    let line_start = text[..span.start.min(text.len())].rfind('\n').map(|i| i + 1).unwrap_or(0);
    let line_end = line_start + line.len();
    let end = span.end.min(line_end).max(span.start);
    let width = text.get(span.start..end).map(|s| s.chars().count()).unwrap_or(1).max(1);
    let carets = "^".repeat(width);
    match note {
        Some(n) => {
            let _ = writeln!(out, " {pad} | {}{carets} {n}", " ".repeat(col));
        }
        None => {
            let _ = writeln!(out, " {pad} | {}{carets}", " ".repeat(col));
        }
    }
}

/// Renders a list of diagnostics, errors and warnings, with a closing count.
pub fn render_all(diags: &[Diagnostic], sources: &Sources) -> String {
    let mut out = String::new();
    for d in diags {
        out.push_str(&d.render(sources));
        out.push('\n');
    }
    let errors = diags.iter().filter(|d| d.severity == Severity::Error).count();
    let warnings = diags.len() - errors;
    if !diags.is_empty() {
        let _ = writeln!(out, "{errors} error(s), {warnings} warning(s)");
    }
    out
}
