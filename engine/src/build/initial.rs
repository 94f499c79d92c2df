//! Initial values of a tree's keys: the file's `blackboard:` (main tree only) and inputs (`reel
//! run --set key=value`, the `inputs:` of a `reel test` case). Each is parsed with the type of
//! the ports that use its key once the tree is built, so `offset: [5mm, 0, 0]` becomes a list of
//! lengths, and a value of the wrong type is an error at its position; a key no port uses is a
//! warning (a typo, most likely) with "did you mean".

use super::Builder;
use crate::diagnostic::{Diagnostic, FileId};
use crate::registry::suggest;
use crate::value::PortType;
use crate::yaml::Node;

impl Builder<'_> {
    /// Gives the keys their slots in the tree's own scope; `what` names the source in messages.
    pub(super) fn declare_initial(&mut self, values: &[(String, FileId, Node)], what: &str) {
        for (k, file, v) in values {
            let slot = self.slot(0, k);
            // A later source (an input) overrides an earlier one (`blackboard:`).
            self.pending_initial.retain(|(s, ..)| *s != slot);
            self.initialised.insert(slot);
            self.pending_initial.push((slot, format!("{what} `{k}`"), *file, v.clone()));
        }
        // Declaring is not using: keys only an initial value names must not count as used.
        for (k, ..) in values {
            self.scopes[0].used.remove(k);
        }
    }

    /// Parses and sets the declared initial values (after the tree is built).
    pub(super) fn set_initial(&mut self, tree: &str) {
        let pending = std::mem::take(&mut self.pending_initial);
        for (slot, label, file, v) in pending {
            let users: Vec<usize> = (0..self.uses.len()).filter(|&i| self.uses[i].slot == slot).collect();
            if users.is_empty() {
                let key = self.core.bb.key_name(slot);
                let used: Vec<&str> = self.scopes[0].used.iter().map(String::as_str).collect();
                let d = Diagnostic::warning(file, v.span, format!("{label} is not used by tree `{tree}`")).with_suggestion(suggest(&key, used.into_iter()));
                self.diags.push(d);
            }
            // The type of the first port with a concrete type that writes the key, else reads it.
            let reference = users
                .iter()
                .copied()
                .find(|&i| self.uses[i].dir.writes() && self.uses[i].ty != PortType::Any)
                .or_else(|| users.iter().copied().find(|&i| self.uses[i].ty != PortType::Any));
            let (ty, unit) = match reference {
                Some(i) => (self.uses[i].ty.clone(), self.uses[i].unit),
                None => (PortType::Any, None),
            };
            match ty.parse_literal_in(&v, unit) {
                Ok(val) => self.core.bb.set(slot, val),
                Err(e) => {
                    let mut d = Diagnostic::error(file, v.span, format!("{label}: {e}"));
                    if let Some(i) = reference {
                        let u = &self.uses[i];
                        d = d.with_related(u.file, u.span, format!("{} by `{}` (port `{}`)", u.ty, u.node, u.port));
                    }
                    self.diags.push(d);
                }
            }
        }
    }
}
