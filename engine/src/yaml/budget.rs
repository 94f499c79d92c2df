//! What one YAML document may cost: aliases, the values they copy, all values, and nesting
//! (the limits of [`crate::limits`], listed in docs/limits.md).
//!
//! A few hundred bytes of nested aliases ("billion laughs") expand to billions of values, and
//! a deep enough nesting overflows the stack of whatever walks the document; the builder asks
//! the budget before it copies or nests anything, so such a file costs only the error.

use crate::limits::{MAX_YAML_ALIAS_COPIES, MAX_YAML_ALIASES, MAX_YAML_DEPTH, MAX_YAML_NODES};

#[derive(Default)]
pub(super) struct Budget {
    nodes: usize,
    aliases: usize,
    copies: usize,
}

impl Budget {
    /// Values built so far (for the size of an anchored value: the count at its end minus the
    /// count at its start).
    pub(super) fn nodes(&self) -> usize {
        self.nodes
    }

    /// One more value.
    pub(super) fn node(&mut self) -> Result<(), String> {
        self.nodes += 1;
        if self.nodes > MAX_YAML_NODES {
            return Err(format!("the document has more than {MAX_YAML_NODES} values (the limit of one YAML document, see docs/limits.md)"));
        }
        Ok(())
    }

    /// An alias that copies a value of `size` values.
    pub(super) fn alias(&mut self, size: usize) -> Result<(), String> {
        self.aliases += 1;
        if self.aliases > MAX_YAML_ALIASES {
            return Err(format!("more than {MAX_YAML_ALIASES} aliases in one document (see docs/limits.md)"));
        }
        self.copies = self.copies.saturating_add(size);
        if self.copies > MAX_YAML_ALIAS_COPIES {
            return Err(format!(
                "aliases expand to more than {MAX_YAML_ALIAS_COPIES} values (the limit on what aliases may copy, see docs/limits.md)"
            ));
        }
        self.nodes = self.nodes.saturating_add(size);
        if self.nodes > MAX_YAML_NODES {
            return Err(format!("the document has more than {MAX_YAML_NODES} values (the limit of one YAML document, see docs/limits.md)"));
        }
        Ok(())
    }

    /// A list or mapping opened at nesting `depth` (1 = the document's top value).
    pub(super) fn nest(depth: usize) -> Result<(), String> {
        if depth > MAX_YAML_DEPTH {
            return Err(format!("lists and mappings nested more than {MAX_YAML_DEPTH} deep (see docs/limits.md)"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_limit_is_an_error_that_names_it() {
        let mut b = Budget::default();
        assert!(b.alias(10).is_ok());
        let e = b.alias(MAX_YAML_ALIAS_COPIES).unwrap_err();
        assert!(e.contains("aliases expand to more than"), "{e}");

        let mut b = Budget::default();
        let e = (0..=MAX_YAML_ALIASES).map(|_| b.alias(0)).find_map(Result::err).unwrap();
        assert!(e.contains("aliases in one document"), "{e}");

        assert!(Budget::nest(MAX_YAML_DEPTH).is_ok());
        assert!(Budget::nest(MAX_YAML_DEPTH + 1).unwrap_err().contains("nested more than"));
    }
}
