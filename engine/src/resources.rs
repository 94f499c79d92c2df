//! Resources held by running actions ("psm1", "psm2", "camera").
//!
//! An action acquires all its resources at once when it starts and keeps them until it finishes
//! or, if halted, until its cleanup has finished. A start that finds a resource held waits
//! (the node reports `Running` without starting) and is retried when the holder lets go. So two
//! actions never hold one resource, and a reactive node that switches branches (the case of
//! BehaviorTree.CPP issue #1031) cannot run the new branch's arm command before the old one has
//! stopped: the new action waits for the old one's halt.

use std::sync::Arc;

/// Which node holds which resource.
#[derive(Default, Debug)]
pub struct ResourceTable {
    held: Vec<(Arc<str>, usize)>,
}

impl ResourceTable {
    /// The holder of a resource, if any.
    pub fn holder(&self, name: &str) -> Option<usize> {
        self.held.iter().find(|(n, _)| &**n == name).map(|(_, h)| *h)
    }

    /// Acquires all of `names` for `node`, or none: returns the first conflict (resource, holder).
    pub fn try_acquire(&mut self, node: usize, names: &[Arc<str>]) -> Result<(), (Arc<str>, usize)> {
        for n in names {
            if let Some(h) = self.holder(n)
                && h != node {
                    return Err((n.clone(), h));
                }
        }
        for n in names {
            if self.holder(n).is_none() {
                self.held.push((n.clone(), node));
            }
        }
        Ok(())
    }

    /// Releases everything `node` holds; true if it held anything.
    pub fn release(&mut self, node: usize) -> bool {
        let before = self.held.len();
        self.held.retain(|(_, h)| *h != node);
        before != self.held.len()
    }

    /// All (resource, holder) pairs.
    pub fn held(&self) -> &[(Arc<str>, usize)] {
        &self.held
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_or_nothing() {
        let mut t = ResourceTable::default();
        let a: Arc<str> = "psm1".into();
        let b: Arc<str> = "psm2".into();
        t.try_acquire(1, &[a.clone()]).unwrap();
        assert_eq!(t.try_acquire(2, &[b.clone(), a.clone()]).unwrap_err().1, 1);
        assert_eq!(t.holder("psm2"), None, "a failed acquire takes nothing");
        assert!(t.release(1));
        t.try_acquire(2, &[b, a]).unwrap();
        assert_eq!(t.held().len(), 2);
    }
}
