//! Keys that may be read before anything wrote them: a walk over the built tree that follows
//! each node's outcomes (success, failure, and a halt where the node can be running) with the
//! keys certainly written on each, and warns, naming the path, where a port reads a key that is
//! not certainly written there — typically a cleanup branch reading what its task writes only
//! once a step that can fail has succeeded. (At run time such a read fails that node, not the
//! run: see the `missing_input` reason.)
//!
//! The walk is conservative and path-insensitive within a node: a key is "written" on an
//! outcome only if every way to that outcome writes it. Loops (`retry`, `repeat`, reactive
//! re-ticks) only ever see more keys written on later rounds, so the first round decides.

use std::collections::HashMap;
use std::rc::Rc;

use super::Builder;
use crate::blackboard::SlotId;
use crate::diagnostic::Diagnostic;
use crate::kind::Kind;
use crate::ports::Binding;
use crate::status::Status;
use crate::value::Value;

/// The keys certainly written at a point, and for those that are not, why (the path that
/// skips their writer; `None`: nothing before this point writes it on any path).
#[derive(Clone)]
struct State {
    written: Vec<bool>,
    why: Vec<Option<Rc<str>>>,
}

impl State {
    fn new(n: usize) -> Self {
        State { written: vec![false; n], why: vec![None; n] }
    }

    /// An outcome that cannot happen (`force_success` never fails): neutral for `join`.
    fn unreachable(n: usize) -> Self {
        State { written: vec![true; n], why: vec![None; n] }
    }

    /// Written on both ways to a point.
    fn join(&self, other: &State) -> State {
        let mut out = self.clone();
        for i in 0..out.written.len() {
            if !other.written[i] {
                if out.written[i] {
                    out.why[i] = other.why[i].clone();
                }
                out.written[i] = false;
            }
        }
        out
    }

    fn join_all(states: Vec<State>, n: usize) -> State {
        states.into_iter().reduce(|a, b| a.join(&b)).unwrap_or_else(|| State::unreachable(n))
    }

    fn write(&mut self, slot: SlotId) {
        if let Some(w) = self.written.get_mut(slot.0 as usize) {
            *w = true;
        }
    }
}

struct Walk<'a> {
    /// Per node: (use index, slot) of the ports it reads and must find written.
    reads: HashMap<usize, Vec<(usize, SlotId)>>,
    /// Per node: the slots its output ports write.
    writes: HashMap<usize, Vec<SlotId>>,
    /// Slots some port writes (a key nothing writes has its own warning).
    has_writer: Vec<bool>,
    /// The first writer of each slot in the tree (for "before `X` writes it").
    first_writer: Vec<Option<usize>>,
    nodes: &'a [crate::tree_core::Node],
    /// Read uses found unwritten, with why.
    found: Vec<(usize, Option<Rc<str>>)>,
    n: usize,
}

impl Builder<'_> {
    /// Warns about reads that may come before any write (see the module doc).
    pub(super) fn data_flow(&mut self) {
        let nodes = &self.core.nodes;
        if nodes.is_empty() || self.diags.iter().any(|d| d.severity == crate::diagnostic::Severity::Error) {
            return;
        }
        let n = self.core.bb.len();
        let by_path: HashMap<&str, usize> = nodes.iter().enumerate().map(|(i, nd)| (&*nd.info.path, i)).collect();
        let mut w = Walk { reads: HashMap::new(), writes: HashMap::new(), has_writer: vec![false; n], first_writer: vec![None; n], nodes, found: Vec::new(), n };
        for (i, u) in self.uses.iter().enumerate() {
            let Some(&id) = by_path.get(u.node.as_str()) else { continue };
            if u.dir.writes() {
                w.writes.entry(id).or_default().push(u.slot);
                w.has_writer[u.slot.0 as usize] = true;
            } else if u.dir.reads() && !u.unset_ok {
                w.reads.entry(id).or_default().push((i, u.slot));
            }
        }
        // First writers in tree order (the arena is in post-order; walk from the root).
        let root = nodes.len() - 1;
        let mut stack = vec![root];
        while let Some(id) = stack.pop() {
            for s in w.writes.get(&id).into_iter().flatten() {
                w.first_writer[s.0 as usize].get_or_insert(id);
            }
            stack.extend(nodes[id].children.iter().rev());
        }
        let mut start = State::new(n);
        for s in &self.initialised {
            start.write(*s);
        }
        w.node(root, start);
        let mut seen = std::collections::HashSet::new();
        for (use_idx, why) in std::mem::take(&mut w.found) {
            if !seen.insert(use_idx) {
                continue;
            }
            let u = &self.uses[use_idx];
            let key = self.core.bb.key_name(u.slot);
            let writer = w.first_writer[u.slot.0 as usize].map(|id| nodes[id].info.path.to_string()).unwrap_or_default();
            let path = match why {
                Some(why) => format!("reads it {why}"),
                None => format!("reads it before `{writer}` writes it"),
            };
            let d = Diagnostic::warning(u.file, u.span, format!("key `{key}` may be read before it is written: `{}` (port `{}`) {path}", u.node, u.port))
                .with_help("write the key on every path to this node (or give it a value in `blackboard:`); at run time the read fails the node (reason `missing_input`)");
            self.diags.push(d);
        }
    }
}

impl Walk<'_> {
    fn path(&self, id: usize) -> &str {
        &self.nodes[id].info.path
    }

    fn children(&self, id: usize) -> Vec<usize> {
        self.nodes[id].children.to_vec()
    }

    /// The slots written anywhere under the nodes `ids`, each with its first writer there.
    fn written_under(&self, ids: &[usize]) -> Vec<(SlotId, usize)> {
        let mut out = Vec::new();
        let mut stack: Vec<usize> = ids.iter().rev().copied().collect();
        while let Some(id) = stack.pop() {
            for s in self.writes.get(&id).into_iter().flatten() {
                if !out.iter().any(|(o, _)| o == s) {
                    out.push((*s, id));
                }
            }
            stack.extend(self.nodes[id].children.iter().rev());
        }
        out
    }

    /// `st` on a path that skips the nodes `skipped` because of `event`: keys only they would
    /// write are explained by it.
    fn skip(&self, mut st: State, skipped: &[usize], event: &str) -> State {
        for (slot, writer) in self.written_under(skipped) {
            let i = slot.0 as usize;
            if !st.written[i] && st.why[i].is_none() {
                // "when `x` fails, before `x` writes it" says it twice.
                let w = self.path(writer);
                let why = if event.contains(&format!("`{w}` fails")) {
                    format!("{event}; `{w}` writes it only when it succeeds")
                } else if event.contains(&format!("during `{w}`")) {
                    format!("{event}; `{w}` writes it only when it finishes")
                } else {
                    format!("{event}, before `{w}` writes it")
                };
                st.why[i] = Some(why.into());
            }
        }
        st
    }

    /// Can the node report `running` (and so be halted midway)?
    fn can_run(&self, id: usize) -> bool {
        match &self.nodes[id].kind {
            Kind::Action(_) => true,
            Kind::Condition(_) | Kind::Constant(_) => false,
            Kind::Delay(_) | Kind::Repeat(_) | Kind::KeepRunningUntilFailure | Kind::Retry(_) => true,
            _ => self.nodes[id].children.iter().any(|&c| self.can_run(c)),
        }
    }

    /// The states after node `id` succeeds and after it fails, entered with `st`.
    fn node(&mut self, id: usize, st: State) -> (State, State) {
        let n = self.n;
        let ch = self.children(id);
        let me = self.path(id).to_string();
        let leaf = matches!(self.nodes[id].kind, Kind::Action(_) | Kind::Condition(_) | Kind::Constant(_));
        if !leaf && ch.is_empty() {
            return (st.clone(), st); // a malformed node, reported already
        }
        match &self.nodes[id].kind {
            Kind::Action(_) | Kind::Condition(_) | Kind::Constant(_) => {
                for &(u, slot) in self.reads.get(&id).into_iter().flatten() {
                    let i = slot.0 as usize;
                    if !st.written[i] && self.has_writer[i] {
                        self.found.push((u, st.why[i].clone()));
                    }
                }
                let mut ok = st.clone();
                for s in self.writes.get(&id).into_iter().flatten() {
                    ok.write(*s);
                }
                // `set` and `log` only ever succeed (or stop the run); the constants are constant.
                match (&self.nodes[id].kind, &*self.nodes[id].info.type_name) {
                    (Kind::Constant(Status::Success), _) | (Kind::Condition(_), "set" | "log") => (ok, State::unreachable(n)),
                    (Kind::Constant(_), _) => (State::unreachable(n), st),
                    _ => (ok, st),
                }
            }
            Kind::Sequence(_) | Kind::SequenceWithMemory(_) | Kind::ReactiveSequence => {
                let mut d = st;
                let mut fails = Vec::new();
                for (k, &c) in ch.iter().enumerate() {
                    let (s, f) = self.node(c, d);
                    fails.push(self.skip(f, &ch[k..], &format!("when `{}` fails", self.path(c))));
                    d = s;
                }
                (d, State::join_all(fails, n))
            }
            Kind::Fallback(_) | Kind::ReactiveFallback => {
                let mut d = st;
                let mut oks = Vec::new();
                for (k, &c) in ch.iter().enumerate() {
                    let (s, f) = self.node(c, d);
                    oks.push(self.skip(s, &ch[k + 1..], &format!("when `{}` succeeds", self.path(c))));
                    d = self.skip(f, &[c], &format!("when `{}` fails", self.path(c)));
                }
                (State::join_all(oks, n), d)
            }
            Kind::Parallel(_) => {
                let len = ch.len() as i64;
                let all = matches!(self.literal(id, "success_count"), Some(Value::Int(k)) if (if k < 0 { len + k + 1 } else { k }) >= len);
                let mut oks = Vec::new();
                for &c in &ch {
                    let others: Vec<usize> = ch.iter().copied().filter(|&o| o != c).collect();
                    let entry = self.skip(st.clone(), &others, &format!("as `{me}` runs it alongside its siblings"));
                    oks.push(self.node(c, entry).0);
                }
                let ok = if all {
                    let mut u = st.clone();
                    for s in &oks {
                        for i in 0..n {
                            if s.written[i] {
                                u.written[i] = true;
                            }
                        }
                    }
                    u
                } else {
                    self.skip(st.clone(), &ch, &format!("when `{me}` succeeds before all its children did"))
                };
                (ok, self.skip(st, &ch, &format!("when `{me}` fails")))
            }
            Kind::IfThenElse(_) | Kind::WhileDoElse => {
                let (cs, cf) = self.node(ch[0], st);
                let cond = self.path(ch[0]).to_string();
                let (ts, tf) = self.node(ch[1], cs);
                match ch.get(2) {
                    Some(&e) => {
                        let entry = self.skip(cf, &[ch[1]], &format!("when `{cond}` fails"));
                        let (es, ef) = self.node(e, entry);
                        (ts.join(&es), tf.join(&ef))
                    }
                    None => (ts, tf.join(&self.skip(cf, &[ch[1]], &format!("when `{cond}` fails")))),
                }
            }
            Kind::Recovery(_) => {
                let (ts, tf) = self.node(ch[0], st);
                let entry = self.skip(tf, &[ch[0]], &format!("when `{}` fails", self.path(ch[0])));
                let (_, rf) = self.node(ch[1], entry.clone());
                (ts, entry.join(&rf))
            }
            Kind::TryCatch(_) => {
                let (tries, catch) = ch.split_at(ch.len() - 1);
                let on_halt = !matches!(self.literal(id, "catch_on_halt"), Some(Value::Bool(false)));
                let mut d = st;
                // The ways into the catch: a try child failing, and (reported second) a halt while
                // one runs.
                let (mut fails, mut halts) = (Vec::new(), Vec::new());
                for (k, &c) in tries.iter().enumerate() {
                    if on_halt && self.can_run(c) {
                        halts.push(self.skip(d.clone(), &tries[k..], &format!("when `{me}` is halted during `{}` and runs its catch", self.path(c))));
                    }
                    let (s, f) = self.node(c, d);
                    fails.push(self.skip(f, &tries[k..], &format!("when `{}` fails and `{me}` runs its catch", self.path(c))));
                    d = s;
                }
                fails.append(&mut halts);
                let entry = State::join_all(fails, n);
                let (cs, cf) = self.node(catch[0], entry);
                (d, cs.join(&cf))
            }
            Kind::Inverter => {
                let (s, f) = self.node(ch[0], st);
                (f, s)
            }
            Kind::ForceSuccess => {
                let (s, f) = self.node(ch[0], st);
                (s.join(&f), State::unreachable(n))
            }
            Kind::ForceFailure => {
                let (s, f) = self.node(ch[0], st);
                (State::unreachable(n), s.join(&f))
            }
            Kind::Retry(_) => {
                let mut entry = st;
                for s in self.writes.get(&id).into_iter().flatten() {
                    entry.write(*s);
                }
                self.node(ch[0], entry)
            }
            Kind::Timeout(_) => {
                let before = st.clone();
                let (s, f) = self.node(ch[0], st);
                (s, f.join(&self.skip(before, &ch, &format!("when `{me}` times out"))))
            }
            Kind::FailureReason(_) => {
                // `code` and `message` are written when the child fails.
                let (s, mut f) = self.node(ch[0], st);
                for w in self.writes.get(&id).into_iter().flatten() {
                    f.write(*w);
                }
                (s, f)
            }
            Kind::KeepRunningUntilFailure => {
                let (_, f) = self.node(ch[0], st);
                (State::unreachable(n), f)
            }
            Kind::Repeat(_) | Kind::Delay(_) | Kind::RunOnce(_) | Kind::Subtree => {
                let c = ch[0];
                self.node(c, st)
            }
        }
    }

    /// The literal a port of a node was bound to.
    fn literal(&self, id: usize, port: &str) -> Option<Value> {
        self.nodes[id].ports.ports.iter().find(|p| p.name == port).and_then(|p| match &p.binding {
            Binding::Literal(v) => Some(v.clone()),
            _ => None,
        })
    }
}
