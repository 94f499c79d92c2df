//! The load-time type check: every key that connects ports carries one type; a key read but
//! never written is a warning.

use std::collections::HashMap;

use super::Builder;
use crate::blackboard::SlotId;
use crate::diagnostic::Diagnostic;
use crate::value::PortType;

impl Builder<'_> {
    /// Every key that connects ports must carry one type; keys read but never written warn.
    pub(super) fn type_check(&mut self) {
        let mut by_slot: HashMap<SlotId, Vec<usize>> = HashMap::new();
        for (i, u) in self.uses.iter().enumerate() {
            by_slot.entry(u.slot).or_default().push(i);
        }
        let mut slots: Vec<_> = by_slot.into_iter().collect();
        slots.sort_by_key(|(s, _)| *s);
        for (slot, idxs) in slots {
            // The reference type: the first writer with a concrete type, else the first reader.
            let reference = idxs
                .iter()
                .copied()
                .find(|&i| self.uses[i].dir.writes() && self.uses[i].ty != PortType::Any)
                .or_else(|| idxs.iter().copied().find(|&i| self.uses[i].ty != PortType::Any));
            if let Some(r) = reference {
                for &i in &idxs {
                    if i == r {
                        continue;
                    }
                    let (a, b) = (&self.uses[r], &self.uses[i]);
                    if !a.ty.compatible(&b.ty) {
                        let key = self.core.bb.key_name(slot);
                        let d = Diagnostic::error(
                            b.file,
                            b.span,
                            format!("type mismatch on key `{key}`: port `{}` of `{}` is {}, but `{}` of `{}` is {}", b.port, b.node, b.ty, a.port, a.node, a.ty),
                        )
                        .with_related(a.file, a.span, format!("{} here", a.ty));
                        self.diags.push(d);
                    }
                }
            }
            let written = self.initialised.contains(&slot) || idxs.iter().any(|&i| self.uses[i].dir.writes());
            if !written {
                let u = &self.uses[idxs[0]];
                let key = self.core.bb.key_name(slot);
                let d = Diagnostic::warning(u.file, u.span, format!("key `{key}` is read by `{}` (port `{}`) but nothing writes it", u.node, u.port))
                    .with_help("write it with an output port, `set`, or the file's `blackboard:` section");
                self.diags.push(d);
            }
        }
    }
}
