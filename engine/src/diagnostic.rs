//! Diagnostics of tree files: errors and warnings with a file, a span and a hint, rendered
//! codespan-style (`--> file:line:col`, the source line, a caret under the span).

use std::fmt::Write as _;
use std::path::PathBuf;

use crate::limits::SNIPPET_CHARS;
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
    /// The paths of every file read.
    pub fn paths(&self) -> impl Iterator<Item = &std::path::Path> {
        self.files.iter().map(|(p, _)| p.as_path())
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
    let mut span = span;
    let last = text.trim_end_matches('\n').len();
    // A position at the end of the file (an unclosed bracket) shows the last line. (Counting
    // lines only then: every other diagnostic costs the length of its own line, not the file.)
    if span.start >= last {
        let line_count = text.lines().count().max(1);
        if span.line as usize > line_count {
            span.line = line_count as u32;
            span.col = text.lines().last().map(|l| l.chars().count() as u32 + 1).unwrap_or(1);
            span.start = last;
            span.end = span.start;
        }
    }
    let _ = writeln!(out, "  --> {}", sources.location(file, span));
    let mut start = span.start.min(text.len());
    while !text.is_char_boundary(start) {
        start -= 1;
    }
    let line_start = text[..start].rfind('\n').map(|i| i + 1).unwrap_or(0);
    let line_end = text[line_start..].find('\n').map(|i| line_start + i).unwrap_or(text.len());
    let line = text[line_start..line_end].trim_end_matches('\r');
    let num = span.line.to_string();
    let pad = " ".repeat(num.len());
    let _ = writeln!(out, " {pad} |");
    let col = span.col.saturating_sub(1) as usize;
    // Width in characters of the span on this line (at least one caret).
    let end = span.end.min(line_start + line.len()).max(start);
    let width = text.get(start..end).map(|s| s.chars().count()).unwrap_or(1).max(1);
    let (shown, col, width) = window(line, col, width);
    let _ = writeln!(out, " {num} | {shown}");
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

/// A source line cut to [`SNIPPET_CHARS`] characters around the span at character `col`
/// (`…` where it was cut), with the span's column and width in what is shown: a 1 MB line in a
/// tree file gives a line of error message, not a megabyte.
fn window(line: &str, col: usize, width: usize) -> (String, usize, usize) {
    let chars = line.chars().count();
    if chars <= SNIPPET_CHARS {
        return (line.to_string(), col, width);
    }
    let from = col.saturating_sub(SNIPPET_CHARS / 3).min(chars - SNIPPET_CHARS);
    let to = from + SNIPPET_CHARS;
    let mut shown: String = line.chars().skip(from).take(SNIPPET_CHARS).collect();
    let mut col = col - from.min(col);
    if from > 0 {
        shown.insert(0, '…');
        col += 1;
    }
    if to < chars {
        shown.push('…');
    }
    (shown, col, width.min(SNIPPET_CHARS.saturating_sub(col)).max(1))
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_lines_are_cut_around_the_error() {
        // (characters before the error, the error's width): at the start, middle and end.
        for (before, wide) in [(0usize, 3usize), (500_000, 3), (999_990, 3), (10, 400)] {
            let line = format!("{}{}{}", "x".repeat(before), "^".repeat(wide), "y".repeat(1_000_000 - before));
            let mut sources = Sources::default();
            let id = sources.add("long.yaml".into(), format!("a: 1\n{line}\n"));
            let span = Span::new(5 + before, wide, 2, before as u32 + 1);
            let text = Diagnostic::error(id, span, "bad").render(&sources);
            assert!(text.len() < 4 * SNIPPET_CHARS, "{before}: {} bytes", text.len());
            // The caret row points at the carets of the cut line.
            let rows: Vec<&str> = text.lines().collect();
            let (src, marks) = (rows[3], rows[4]);
            let at = marks.find('^').unwrap(); // the caret row is ASCII: bytes are characters
            assert_eq!(src.chars().nth(at), Some('^'), "{before}:\n{text}");
        }
    }
}
