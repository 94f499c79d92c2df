//! The blackboard: typed values in slots resolved at load time.
//!
//! Keys are interned when a tree is loaded: every `{key}` of every scope becomes a [`SlotId`]
//! (a subtree's remapped key shares its parent's slot; an unmapped key gets a private slot), so
//! scoping costs nothing at run time. The store is shared (`Arc<Mutex>`) so a running action's
//! future can write outputs as it progresses.

use std::sync::{Arc, Mutex};

use crate::value::Value;

/// Index of a blackboard slot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct SlotId(pub u32);

struct Inner {
    values: Vec<Option<Value>>,
    /// `scope/key` for messages.
    names: Vec<Arc<str>>,
    /// Writes not yet reported, kept only while someone observes the tree.
    log: Option<Vec<LoggedWrite>>,
}

/// A write kept for the observers of a tree (see [`crate::Observer::on_write`]).
pub(crate) struct LoggedWrite {
    pub(crate) slot: SlotId,
    pub(crate) node: Option<Arc<str>>,
    pub(crate) value: Value,
}

/// Shared key-value store of one tree instance.
#[derive(Clone)]
pub struct Blackboard {
    inner: Arc<Mutex<Inner>>,
}

impl Default for Blackboard {
    fn default() -> Self {
        Self::new()
    }
}

impl Blackboard {
    pub fn new() -> Self {
        Blackboard { inner: Arc::new(Mutex::new(Inner { values: Vec::new(), names: Vec::new(), log: None })) }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Inner> {
        // A panic while holding the lock cannot leave values half-written; keep going.
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Adds a slot named `name` (scope-qualified).
    pub fn add_slot(&self, name: &str) -> SlotId {
        let mut g = self.lock();
        g.values.push(None);
        g.names.push(name.into());
        SlotId(g.values.len() as u32 - 1)
    }

    /// The number of slots.
    pub fn len(&self) -> usize {
        self.lock().values.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn get(&self, slot: SlotId) -> Option<Value> {
        self.lock().values.get(slot.0 as usize).cloned().flatten()
    }

    pub fn set(&self, slot: SlotId, value: Value) {
        self.set_by(slot, value, None);
    }

    /// Writes a value on behalf of a node (`None`: from outside the tree).
    pub(crate) fn set_by(&self, slot: SlotId, value: Value, node: Option<&Arc<str>>) {
        let mut g = self.lock();
        if let Some(log) = &mut g.log {
            log.push(LoggedWrite { slot, node: node.cloned(), value: value.clone() });
        }
        if let Some(v) = g.values.get_mut(slot.0 as usize) {
            *v = Some(value);
        }
    }

    /// Starts keeping writes for observers.
    pub(crate) fn log_writes(&self) {
        let mut g = self.lock();
        if g.log.is_none() {
            g.log = Some(Vec::new());
        }
    }

    /// The writes kept since the last call.
    pub(crate) fn take_writes(&self) -> Vec<LoggedWrite> {
        match &mut self.lock().log {
            Some(l) if !l.is_empty() => std::mem::take(l),
            _ => Vec::new(),
        }
    }

    pub fn key_name(&self, slot: SlotId) -> String {
        self.lock().names.get(slot.0 as usize).map(|s| s.to_string()).unwrap_or_default()
    }

    /// The slot of a key in the main tree's scope.
    pub fn find(&self, key: &str) -> Option<SlotId> {
        let g = self.lock();
        g.names.iter().position(|n| &**n == key).map(|i| SlotId(i as u32))
    }

    /// All set values with their names (for dumps at the end of a run).
    pub fn snapshot(&self) -> Vec<(String, Value)> {
        let g = self.lock();
        g.names.iter().zip(g.values.iter()).filter_map(|(n, v)| v.clone().map(|v| (n.to_string(), v))).collect()
    }
}
