//! A YAML document tree that remembers where every value came from.
//!
//! serde YAML crates forget positions once a value is deserialised, but `reel check` must point
//! at the exact line and column of a misspelt node type or a bad port value. This module builds
//! a small tree ([`Node`]) from yaml-rust2's event parser, keeping a [`Span`] on every scalar,
//! sequence and mapping (and on every mapping key). Anchors and aliases are resolved; duplicate
//! mapping keys are an error.
//!
//! The tree is deliberately plain: scalars stay strings (with their quoting style) and the
//! consumer decides what type they are, so `0.5s`, `20mm` and `3` are parsed by the port that
//! receives them.

use std::collections::HashMap;
use std::fmt;

use yaml_rust2::parser::{Event, MarkedEventReceiver, Parser};
use yaml_rust2::scanner::{Marker, TScalarStyle};

mod budget;
mod positions;
use budget::Budget;
use positions::Positions;

/// A region of a source file: byte offsets plus the 1-based line and column of its start.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Span {
    /// Byte offset of the first character.
    pub start: usize,
    /// Byte offset one past the last character (>= start).
    pub end: usize,
    /// 1-based line of `start`.
    pub line: u32,
    /// 1-based column (in characters) of `start`.
    pub col: u32,
}

impl Span {
    /// A span covering `len` bytes from a position.
    pub fn new(start: usize, len: usize, line: u32, col: u32) -> Self {
        Span { start, end: start + len, line, col }
    }
}

impl fmt::Display for Span {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.line, self.col)
    }
}

/// How a scalar was written; quoted scalars are never read as numbers, booleans or null.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScalarStyle {
    Plain,
    Quoted,
    Block,
}

/// One value of a YAML document with its position.
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    pub kind: NodeKind,
    pub span: Span,
}

/// The three shapes of YAML values.
#[derive(Clone, Debug, PartialEq)]
pub enum NodeKind {
    Scalar(String, ScalarStyle),
    Seq(Vec<Node>),
    /// Entries in document order; keys are scalars (complex keys are rejected).
    Map(Vec<(Key, Node)>),
}

/// A mapping key and where it was written.
#[derive(Clone, Debug, PartialEq)]
pub struct Key {
    pub name: String,
    pub span: Span,
}

/// A YAML syntax error at a position.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct YamlError {
    pub message: String,
    pub span: Span,
}

impl Node {
    /// The scalar text, if this is a scalar.
    pub fn as_str(&self) -> Option<&str> {
        match &self.kind {
            NodeKind::Scalar(s, _) => Some(s),
            _ => None,
        }
    }

    /// The entries, if this is a mapping.
    pub fn as_map(&self) -> Option<&[(Key, Node)]> {
        match &self.kind {
            NodeKind::Map(m) => Some(m),
            _ => None,
        }
    }

    /// The items, if this is a sequence.
    pub fn as_seq(&self) -> Option<&[Node]> {
        match &self.kind {
            NodeKind::Seq(s) => Some(s),
            _ => None,
        }
    }

    /// True for a plain `null`, `~` or empty scalar.
    pub fn is_null(&self) -> bool {
        matches!(&self.kind, NodeKind::Scalar(s, ScalarStyle::Plain) if s.is_empty() || s == "~" || s == "null" || s == "Null" || s == "NULL")
    }

    /// The value under `key` of a mapping.
    pub fn get(&self, key: &str) -> Option<&Node> {
        self.as_map()?.iter().find(|(k, _)| k.name == key).map(|(_, v)| v)
    }

    /// The key entry (with its span) under `key` of a mapping.
    pub fn get_key(&self, key: &str) -> Option<&Key> {
        self.as_map()?.iter().find(|(k, _)| k.name == key).map(|(k, _)| k)
    }

    /// Follows a path of mapping keys and sequence indices (`["thread", "0", "length_m"]`).
    pub fn at_path<S: AsRef<str>>(&self, path: &[S]) -> Option<&Node> {
        let mut node = self;
        for seg in path {
            let seg = seg.as_ref();
            node = match &node.kind {
                NodeKind::Map(_) => node.get(seg)?,
                NodeKind::Seq(items) => items.get(seg.parse::<usize>().ok()?)?,
                NodeKind::Scalar(..) => return None,
            };
        }
        Some(node)
    }

    /// A short description of the node's shape for error messages.
    pub fn shape(&self) -> &'static str {
        match &self.kind {
            NodeKind::Scalar(..) => "a scalar",
            NodeKind::Seq(_) => "a list",
            NodeKind::Map(_) => "a mapping",
        }
    }
}

/// Parses one YAML document. An empty document is a null scalar; a second document (after
/// `---`) is an error, as are aliases, values and nesting beyond the limits of docs/limits.md.
pub fn parse(src: &str) -> Result<Node, YamlError> {
    let mut builder = Builder {
        src,
        stack: Vec::new(),
        anchors: HashMap::new(),
        root: None,
        error: None,
        positions: Positions::new(src),
        budget: Budget::default(),
        documents: 0,
    };
    let mut parser = Parser::new_from_str(src);
    if let Err(e) = parser.load(&mut builder, true) {
        let m = e.marker();
        let at = builder.position(m);
        return Err(YamlError { message: e.info().to_string(), span: Span::new(at.0, 0, at.1, at.2) });
    }
    if let Some(err) = builder.error {
        return Err(err);
    }
    Ok(builder.root.unwrap_or(Node {
        kind: NodeKind::Scalar(String::new(), ScalarStyle::Plain),
        span: Span::new(0, 0, 1, 1),
    }))
}

/// A list or mapping being built; `nodes` is the budget's count when it opened (its size, for
/// the aliases that copy it, is the count at its end minus this).
enum Frame {
    Seq { items: Vec<Node>, start: (usize, u32, u32), anchor: usize, nodes: usize },
    Map { entries: Vec<(Key, Node)>, keys: HashMap<String, u32>, pending_key: Option<Key>, start: (usize, u32, u32), anchor: usize, nodes: usize },
}

struct Builder<'s> {
    src: &'s str,
    stack: Vec<Frame>,
    /// Anchored values and their size in values.
    anchors: HashMap<usize, (Node, usize)>,
    root: Option<Node>,
    error: Option<YamlError>,
    positions: Positions<'s>,
    budget: Budget,
    documents: usize,
}

impl Builder<'_> {
    /// (byte offset, line, col) of a marker (yaml-rust2 counts characters; we report bytes).
    fn position(&mut self, m: &Marker) -> (usize, u32, u32) {
        self.positions.at(m.index())
    }

    fn scalar_len(&self, start: usize, value: &str, style: TScalarStyle) -> usize {
        match style {
            TScalarStyle::Plain => value.len(),
            TScalarStyle::SingleQuoted | TScalarStyle::DoubleQuoted => {
                // Find the closing quote on the source line; fall back to the value length + 2.
                let rest = &self.src[start..];
                let quote = rest.chars().next().unwrap_or('"');
                rest[quote.len_utf8()..].find(quote).map(|i| i + 2).unwrap_or(value.len() + 2)
            }
            TScalarStyle::Literal | TScalarStyle::Folded => 1,
        }
    }

    fn push_value(&mut self, node: Node) {
        if self.error.is_some() {
            return;
        }
        match self.stack.last_mut() {
            None => self.root = Some(node),
            Some(Frame::Seq { items, .. }) => items.push(node),
            Some(Frame::Map { entries, keys, pending_key, .. }) => match pending_key.take() {
                None => match &node.kind {
                    NodeKind::Scalar(s, _) => {
                        if let Some(first) = keys.get(s) {
                            self.error = Some(YamlError {
                                message: format!("duplicate key `{s}` (first written at line {first})"),
                                span: node.span,
                            });
                            return;
                        }
                        keys.insert(s.clone(), node.span.line);
                        *pending_key = Some(Key { name: s.clone(), span: node.span });
                    }
                    _ => {
                        self.error = Some(YamlError {
                            message: format!("mapping keys must be plain text, found {}", node.shape()),
                            span: node.span,
                        })
                    }
                },
                Some(key) => entries.push((key, node)),
            },
        }
    }
}

impl MarkedEventReceiver for Builder<'_> {
    fn on_event(&mut self, ev: Event, mark: Marker) {
        if self.error.is_some() {
            return;
        }
        let at = self.position(&mark);
        let here = Span::new(at.0, 1, at.1, at.2);
        let counted = match &ev {
            Event::Scalar(..) | Event::SequenceStart(..) | Event::MappingStart(..) => self.budget.node(),
            _ => Ok(()),
        };
        let nested = match &ev {
            Event::SequenceStart(..) | Event::MappingStart(..) => Budget::nest(self.stack.len() + 1),
            _ => Ok(()),
        };
        if let Err(message) = counted.and(nested) {
            self.error = Some(YamlError { message, span: here });
            return;
        }
        match ev {
            Event::Scalar(value, style, anchor, _tag) => {
                let len = self.scalar_len(at.0, &value, style);
                let st = match style {
                    TScalarStyle::Plain => ScalarStyle::Plain,
                    TScalarStyle::SingleQuoted | TScalarStyle::DoubleQuoted => ScalarStyle::Quoted,
                    TScalarStyle::Literal | TScalarStyle::Folded => ScalarStyle::Block,
                };
                let node = Node { kind: NodeKind::Scalar(value, st), span: Span::new(at.0, len, at.1, at.2) };
                if anchor > 0 {
                    self.anchors.insert(anchor, (node.clone(), 1));
                }
                self.push_value(node);
            }
            Event::SequenceStart(anchor, _) => {
                let nodes = self.budget.nodes();
                self.stack.push(Frame::Seq { items: Vec::new(), start: at, anchor, nodes })
            }
            Event::MappingStart(anchor, _) => {
                let nodes = self.budget.nodes();
                self.stack.push(Frame::Map { entries: Vec::new(), keys: HashMap::new(), pending_key: None, start: at, anchor, nodes })
            }
            Event::SequenceEnd | Event::MappingEnd => {
                let Some(frame) = self.stack.pop() else { return };
                let (kind, start, anchor, nodes) = match frame {
                    Frame::Seq { items, start, anchor, nodes } => (NodeKind::Seq(items), start, anchor, nodes),
                    Frame::Map { entries, start, anchor, nodes, .. } => (NodeKind::Map(entries), start, anchor, nodes),
                };
                let end = at.0.max(start.0);
                let node = Node { kind, span: Span { start: start.0, end, line: start.1, col: start.2 } };
                if anchor > 0 {
                    // The value itself was counted when it opened.
                    self.anchors.insert(anchor, (node.clone(), self.budget.nodes() - nodes + 1));
                }
                self.push_value(node);
            }
            Event::Alias(id) => match self.anchors.get(&id) {
                Some((_, size)) => {
                    // Ask the budget before copying: a copy that would exceed it is never made.
                    if let Err(message) = self.budget.alias(*size) {
                        self.error = Some(YamlError { message, span: here });
                        return;
                    }
                    let mut node = self.anchors[&id].0.clone();
                    node.span = here;
                    self.push_value(node)
                }
                None => self.error = Some(YamlError { message: "alias to an unknown anchor".into(), span: here }),
            },
            Event::DocumentStart => {
                self.documents += 1;
                if self.documents > 1 {
                    self.error = Some(YamlError {
                        message: "a second YAML document (after `---`): a file holds one document".into(),
                        span: Span::new(at.0, 3, at.1, at.2),
                    });
                }
            }
            Event::Nothing | Event::StreamStart | Event::StreamEnd | Event::DocumentEnd => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spans_point_at_keys_and_values() {
        let src = "trees:\n  main:\n    retyr: {max: 3}\n";
        let doc = parse(src).unwrap();
        let main = doc.at_path(&["trees", "main"]).unwrap();
        let (k, v) = &main.as_map().unwrap()[0];
        assert_eq!((k.name.as_str(), k.span.line, k.span.col), ("retyr", 3, 5));
        assert_eq!(&src[k.span.start..k.span.end], "retyr");
        let max = v.get("max").unwrap();
        assert_eq!((max.as_str(), max.span.line, max.span.col), (Some("3"), 3, 18));
    }

    #[test]
    fn duplicate_keys_are_rejected_with_position() {
        let err = parse("a: 1\nb: 2\na: 3\n").unwrap_err();
        assert!(err.message.contains("duplicate key `a`"), "{err:?}");
        assert_eq!((err.span.line, err.span.col), (3, 1));
    }

    #[test]
    fn syntax_errors_have_positions() {
        let err = parse("a: [1, 2\nb: 3\n").unwrap_err();
        assert!(err.span.line >= 1, "{err:?}");
    }

    #[test]
    fn aliases_are_resolved_and_quoted_scalars_marked() {
        let doc = parse("x: &p [1, 2]\ny: *p\nz: '3'\n").unwrap();
        assert_eq!(doc.get("y").unwrap().as_seq().unwrap().len(), 2);
        assert!(matches!(doc.get("z").unwrap().kind, NodeKind::Scalar(_, ScalarStyle::Quoted)));
    }

    /// A few hundred bytes of nested aliases would expand to billions of values; the copy
    /// that crosses the limit is refused before it is made.
    #[test]
    fn alias_bombs_and_deep_nesting_are_refused_with_positions() {
        let mut laughs = String::from("a: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n");
        for (prev, name) in "abcdefgh".chars().zip("bcdefghi".chars()) {
            laughs += &format!("{name}: &{name} [{}]\n", vec![format!("*{prev}"); 9].join(", "));
        }
        let too_many: String = format!("a: &a x\nb: [{}]\n", vec!["*a"; crate::limits::MAX_YAML_ALIASES + 1].join(", "));
        let deep = format!("{}{}", "[".repeat(crate::limits::MAX_YAML_DEPTH + 1), "]".repeat(crate::limits::MAX_YAML_DEPTH + 1));
        let cases: &[(&str, &str, u32)] = &[
            (&laughs, "aliases expand to more than", 5),
            (&too_many, "aliases in one document", 2),
            (&deep, "nested more than", 1),
        ];
        for (src, want, line) in cases {
            let err = parse(src).unwrap_err();
            assert!(err.message.contains(want), "{want}: {err:?}");
            assert_eq!(err.span.line, *line, "{want}: {err:?}");
        }
        // Within the limits, aliases still copy.
        let ok = format!("{}{}", "[".repeat(crate::limits::MAX_YAML_DEPTH), "]".repeat(crate::limits::MAX_YAML_DEPTH));
        assert!(parse(&ok).is_ok());
    }

    #[test]
    fn a_second_document_is_an_error_at_its_marker() {
        let err = parse("a: 1\n---\nb: 2\n").unwrap_err();
        assert!(err.message.contains("second YAML document"), "{err:?}");
        assert_eq!((err.span.line, err.span.col), (2, 1));
        // An explicit marker before the only document is fine.
        assert_eq!(parse("---\na: 1\n").unwrap().get("a").and_then(Node::as_str), Some("1"));
    }

    #[test]
    fn multibyte_text_keeps_byte_offsets() {
        let src = "a: \"é\"\nb: x\n";
        let doc = parse(src).unwrap();
        let b = doc.get("b").unwrap();
        assert_eq!(&src[b.span.start..b.span.end], "x");
        assert_eq!((b.span.line, b.span.col), (2, 4));
    }
}
