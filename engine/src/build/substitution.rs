//! Substitution rules applied while building: a matched node becomes a scripted action that
//! keeps the replaced node's ports, so its `outputs:` reach the keys the tree reads; rules that
//! match nothing are errors, with the closest node as "did you mean".

use super::Builder;
use crate::diagnostic::{Diagnostic, FileId};
use crate::kind::Kind;
use crate::ports::{Binding, BoundPort};
use crate::registry::{Category, suggest};
use crate::value::Value;
use crate::yaml::{Node, Span};

impl Builder<'_> {
    /// The index of the first rule matching the node at `path`, counting the match.
    pub(super) fn substitution_for(&mut self, path: &str, name: Option<&str>) -> Option<usize> {
        self.node_names.push((path.to_string(), name.map(str::to_string)));
        let i = self.opts.substitutions.iter().position(|s| s.matches(path, name))?;
        self.sub_hits[i] += 1;
        Some(i)
    }

    /// Builds the scripted stand-in for a node of type `ty` (its ports bound as the node's own,
    /// when the type is a known leaf) under rule `rule`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn build_substituted(&mut self, rule: usize, file: FileId, ty: &str, ty_span: Span, body: Option<&Node>, path: &str, name: Option<String>, depth: usize, scope: usize) -> usize {
        let sub = self.opts.substitutions[rule].clone();
        let spec = self.reg.get(ty).cloned();
        let leaf = spec.as_ref().is_some_and(|s| matches!(s.category, Category::Action | Category::Condition));
        let ports: Vec<BoundPort> = match (&spec, leaf) {
            (Some(spec), true) => {
                let map = body.filter(|b| b.as_map().is_some());
                self.bind_ports(file, ty, ty_span, &spec.ports, map, path, scope)
            }
            _ => Vec::new(),
        };
        let mut outputs: Vec<(String, Value)> = Vec::new();
        for (port, key_span, literal) in &sub.outputs {
            let (rf, _) = sub.origin.unwrap_or((file, ty_span));
            let Some(p) = ports.iter().find(|p| &p.name == port && p.direction.writes()) else {
                let outs: Vec<&str> = ports.iter().filter(|p| p.direction.writes()).map(|p| p.name.as_str()).collect();
                let help = match (suggest(port, outs.iter().copied()), leaf) {
                    (Some(s), _) => format!("did you mean `{s}`?"),
                    (None, false) => format!("`{ty}` is not a leaf known to this registry: only a leaf's outputs can be scripted"),
                    (None, true) if outs.is_empty() => format!("`{ty}` has no output ports"),
                    (None, true) => format!("outputs of `{ty}`: {}", outs.join(", ")),
                };
                self.diags.push(Diagnostic::error(rf, *key_span, format!("`{path}` (`{ty}`) has no output port `{port}`")).with_help(help));
                continue;
            };
            match p.ty.parse_literal(literal) {
                Ok(v) => {
                    if !matches!(p.binding, Binding::Key(_)) {
                        let d = Diagnostic::warning(rf, *key_span, format!("output `{port}` of `{path}` is not bound to a key in the tree: the scripted value goes nowhere"));
                        self.diags.push(d);
                    }
                    outputs.push((port.clone(), v));
                }
                Err(e) => self.diags.push(Diagnostic::error(rf, literal.span, format!("output `{port}` of `{path}` ({}): {e}", p.ty))),
            }
        }
        // Keys the replaced node would have written and the stand-in does not: their readers
        // find them unset, and the rule (not the tree) is the cause.
        if let Some(spec) = &spec {
            for port in spec.ports.iter().filter(|p| p.direction.writes()) {
                let Some((key, _)) = body.and_then(|b| b.get(&port.name)).and_then(super::binding::key_ref) else { continue };
                if sub.outputs.iter().any(|(o, ..)| *o == port.name) {
                    continue;
                }
                let (rf, rs) = sub.origin.unwrap_or((file, ty_span));
                let msg = format!("substitution rule `{}` replaces `{path}`, whose port `{}` writes key `{key}`: the stand-in does not write it", sub.pattern, port.name);
                let help = if leaf {
                    format!("script the value with `outputs: {{{}: VALUE}}`", port.name)
                } else {
                    format!("`{ty}` is not a leaf, so its outputs cannot be scripted: nodes that read `{key}` will find it unset")
                };
                self.diags.push(Diagnostic::warning(rf, rs, msg).with_help(help).with_related(file, ty_span, "the replaced node"));
            }
        }
        let info = self.info(file, ty, ty_span, path, name, depth);
        let action = sub.action(self.reg.clock.clone(), outputs);
        let slot = self.core.new_action_slot(action, vec![], self.halt_timeout);
        self.push(Kind::Action(Box::new(slot)), vec![], info, ports)
    }

    /// Errors for the rules that matched no node of the built tree; warnings for scripted
    /// reason codes no node registered (a tree testing for the real code would not see it).
    pub(super) fn unmatched_substitutions(&mut self, tree: &str) {
        for sub in &self.opts.substitutions {
            let Some(code) = sub.code.as_deref().filter(|c| !self.reg.has_reason_code(c)) else { continue };
            let msg = format!("substitution rule `{}` scripts the reason code `{code}`, which no node registers", sub.pattern);
            let help = match suggest(code, self.reg.reason_codes().map(|(c, _)| c)) {
                Some(s) => format!("did you mean `{s}`?"),
                None => format!("known codes: {}", self.reg.reason_codes().map(|(c, _)| c).collect::<Vec<_>>().join(", ")),
            };
            let d = match sub.origin {
                Some((f, s)) => Diagnostic::warning(f, s, msg),
                None => Diagnostic { severity: crate::diagnostic::Severity::Warning, ..Diagnostic::global(msg) },
            };
            self.diags.push(d.with_help(help));
        }
        for (i, sub) in self.opts.substitutions.iter().enumerate() {
            if self.sub_hits[i] > 0 {
                continue;
            }
            let candidates: Vec<&str> = self.node_names.iter().flat_map(|(p, n)| std::iter::once(p.as_str()).chain(n.as_deref())).collect();
            let last: Vec<&str> = self.node_names.iter().filter_map(|(p, _)| p.rsplit('/').next()).collect();
            let sug = suggest(&sub.pattern, candidates.iter().copied()).or_else(|| suggest(&sub.pattern, last.iter().copied()));
            let msg = format!("substitution rule `{}` matches no node of tree `{tree}`", sub.pattern);
            let help = match sug {
                Some(s) => format!("did you mean `{s}`?"),
                None => "`match` takes a node name, the last segment of a path, or a path pattern (`*` one segment, `**` any number)".into(),
            };
            let d = match sub.origin {
                Some((f, s)) => Diagnostic::error(f, s, msg),
                None => Diagnostic::global(msg),
            };
            self.diags.push(d.with_help(help));
        }
    }
}
