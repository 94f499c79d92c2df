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
//!
//! Its cost is bounded by the nodes times the keys it follows: only keys that some port writes
//! and another reads (the only ones that can be read before they are written), the keys written
//! under each node listed once (bottom-up), and the keys written under the rest of a list of
//! siblings merged once per list, not once per sibling. Past
//! [`MAX_DATA_FLOW`](crate::limits::MAX_DATA_FLOW) the walk is skipped with a warning
//! (docs/limits.md), so checking a large file stays linear.

use std::collections::HashMap;
use std::rc::Rc;

use super::Builder;
use crate::diagnostic::Diagnostic;
use crate::limits::MAX_DATA_FLOW;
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


    fn write(&mut self, slot: usize) {
        if let Some(w) = self.written.get_mut(slot) {
            *w = true;
        }
    }
}

/// States joined one by one as they come (in order: the first state a key is unwritten in
/// explains it), none held for long.
#[derive(Default)]
struct Joined(Option<State>);

impl Joined {
    fn add(&mut self, st: State) {
        self.0 = Some(match self.0.take() {
            None => st,
            Some(acc) => acc.join(&st),
        });
    }
    /// The join, or an outcome that cannot happen if nothing was added.
    fn state(self, n: usize) -> State {
        self.0.unwrap_or_else(|| State::unreachable(n))
    }
}

/// Keys (dense indices) written under some nodes, each with its first writer in tree order.
type Written = Rc<[(usize, usize)]>;

/// Keys are followed by dense index: the keys some port writes and another reads.
struct Walk<'a> {
    /// Per node: (use index, key) of the ports it reads and must find written.
    reads: HashMap<usize, Vec<(usize, usize)>>,
    /// Per node: the keys its output ports write.
    writes: HashMap<usize, Vec<usize>>,
    /// The first writer of each key in the tree (for "before `X` writes it").
    first_writer: Vec<Option<usize>>,
    nodes: &'a [crate::tree_core::Node],
    /// Per node: the keys written under it (itself included), in tree order.
    under: Vec<Written>,
    /// Read uses found unwritten, with why.
    found: Vec<(usize, Option<Rc<str>>)>,
    /// Scratch marks for merging lists of keys (a key is marked when it equals `stamp`).
    marks: Vec<u64>,
    stamp: u64,
    n: usize,
}

impl Builder<'_> {
    /// Warns about reads that may come before any write (see the module doc).
    pub(super) fn data_flow(&mut self) {
        let nodes = &self.core.nodes;
        if nodes.is_empty() || self.diags.iter().any(|d| d.severity == crate::diagnostic::Severity::Error) {
            return;
        }
        // Only a key that some port writes and another reads can be read before it is written.
        let slots = self.core.bb.len();
        let (mut written, mut read) = (vec![false; slots], vec![false; slots]);
        for u in &self.uses {
            if u.dir.writes() {
                written[u.slot.0 as usize] = true;
            } else if u.dir.reads() && !u.unset_ok {
                read[u.slot.0 as usize] = true;
            }
        }
        let mut dense = vec![usize::MAX; slots];
        let mut n = 0;
        for s in 0..slots {
            if written[s] && read[s] {
                dense[s] = n;
                n += 1;
            }
        }
        if n == 0 {
            return;
        }
        if nodes.len().saturating_mul(n) > MAX_DATA_FLOW {
            let root = &nodes[nodes.len() - 1].info;
            self.diags.push(Diagnostic::global(format!(
                "tree `{}`: the check for keys read before they are written was skipped: {} nodes × {n} keys is more than its limit of {MAX_DATA_FLOW} (see docs/limits.md)",
                root.path,
                nodes.len()
            )).with_help("split the tree into subtrees with their own keys (private to each call)"));
            if let Some(d) = self.diags.last_mut() {
                d.severity = crate::diagnostic::Severity::Warning;
            }
            return;
        }
        let by_path: HashMap<&str, usize> = nodes.iter().enumerate().map(|(i, nd)| (&*nd.info.path, i)).collect();
        let mut w = Walk {
            reads: HashMap::new(),
            writes: HashMap::new(),
            first_writer: vec![None; n],
            nodes,
            under: Vec::with_capacity(nodes.len()),
            found: Vec::new(),
            marks: vec![0; n],
            stamp: 0,
            n,
        };
        for (i, u) in self.uses.iter().enumerate() {
            let Some(&id) = by_path.get(u.node.as_str()) else { continue };
            let k = dense[u.slot.0 as usize];
            if k == usize::MAX {
                continue;
            }
            if u.dir.writes() {
                w.writes.entry(id).or_default().push(k);
            } else if u.dir.reads() && !u.unset_ok {
                w.reads.entry(id).or_default().push((i, k));
            }
        }
        // The keys written under each node: the arena is in post-order, children first.
        for id in 0..nodes.len() {
            let own: Vec<(usize, usize)> = w.writes.get(&id).into_iter().flatten().map(|&k| (k, id)).collect();
            let lists: Vec<Written> = std::iter::once(own.into()).chain(nodes[id].children.iter().map(|&c| w.under[c].clone())).collect();
            let merged = w.merge(&lists);
            w.under.push(merged);
        }
        // First writers in tree order (the arena is in post-order; walk from the root).
        let root = nodes.len() - 1;
        let mut stack = vec![root];
        while let Some(id) = stack.pop() {
            for &s in w.writes.get(&id).into_iter().flatten() {
                w.first_writer[s].get_or_insert(id);
            }
            stack.extend(nodes[id].children.iter().rev());
        }
        let mut start = State::new(n);
        for s in &self.initialised {
            if dense[s.0 as usize] != usize::MAX {
                start.write(dense[s.0 as usize]);
            }
        }
        w.node(root, start);
        let mut seen = std::collections::HashSet::new();
        for (use_idx, why) in std::mem::take(&mut w.found) {
            if !seen.insert(use_idx) {
                continue;
            }
            let u = &self.uses[use_idx];
            let key = self.core.bb.key_name(u.slot);
            let writer = w.first_writer[dense[u.slot.0 as usize]].map(|id| nodes[id].info.path.to_string()).unwrap_or_default();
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

    /// Lists of keys merged in order, each key once with its first writer.
    fn merge(&mut self, lists: &[Written]) -> Written {
        if let [one] = lists {
            return one.clone();
        }
        self.stamp += 1;
        let mut out = Vec::new();
        for l in lists {
            for &(k, w) in l.iter() {
                if self.marks[k] != self.stamp {
                    self.marks[k] = self.stamp;
                    out.push((k, w));
                }
            }
        }
        out.into()
    }

    /// The keys written anywhere under the nodes `ids`, each with its first writer there.
    fn written_under(&mut self, ids: &[usize]) -> Written {
        let lists: Vec<Written> = ids.iter().map(|&i| self.under[i].clone()).collect();
        self.merge(&lists)
    }

    /// For siblings `ids`: the keys written under `ids[k..]`, for every k (and k = len).
    fn suffixes(&mut self, ids: &[usize]) -> Vec<Written> {
        let mut out: Vec<Written> = vec![Rc::from(Vec::new()); ids.len() + 1];
        for k in (0..ids.len()).rev() {
            out[k] = self.merge(&[self.under[ids[k]].clone(), out[k + 1].clone()]);
        }
        out
    }

    /// For siblings `ids`: the keys written under `ids[..k]`, for every k (and k = len).
    fn prefixes(&mut self, ids: &[usize]) -> Vec<Written> {
        let mut out: Vec<Written> = vec![Rc::from(Vec::new()); ids.len() + 1];
        for k in 0..ids.len() {
            out[k + 1] = self.merge(&[out[k].clone(), self.under[ids[k]].clone()]);
        }
        out
    }

    /// `st` on a path that skips nodes that would write the keys `skipped` because of
    /// `event`: keys only they would write are explained by it.
    fn skip(&self, mut st: State, skipped: &[(usize, usize)], event: &str) -> State {
        for &(i, writer) in skipped {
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
                    // Every followed key has a writer (see `data_flow`).
                    let i = slot;
                    if !st.written[i] {
                        self.found.push((u, st.why[i].clone()));
                    }
                }
                let mut ok = st.clone();
                for &s in self.writes.get(&id).into_iter().flatten() {
                    ok.write(s);
                }
                // `set` and `log` only ever succeed (or stop the run); the constants are constant.
                match (&self.nodes[id].kind, &*self.nodes[id].info.type_name) {
                    (Kind::Constant(Status::Success), _) | (Kind::Condition(_), "set" | "log") => (ok, State::unreachable(n)),
                    (Kind::Constant(_), _) => (State::unreachable(n), st),
                    _ => (ok, st),
                }
            }
            Kind::Sequence(_) | Kind::SequenceWithMemory(_) | Kind::ReactiveSequence => {
                let suffix = self.suffixes(&ch);
                let mut d = st;
                let mut fails = Joined::default();
                for (k, &c) in ch.iter().enumerate() {
                    let (s, f) = self.node(c, d);
                    fails.add(self.skip(f, &suffix[k], &format!("when `{}` fails", self.path(c))));
                    d = s;
                }
                (d, fails.state(n))
            }
            Kind::Fallback(_) | Kind::ReactiveFallback => {
                let suffix = self.suffixes(&ch);
                let mut d = st;
                let mut oks = Joined::default();
                for (k, &c) in ch.iter().enumerate() {
                    let (s, f) = self.node(c, d);
                    oks.add(self.skip(s, &suffix[k + 1], &format!("when `{}` succeeds", self.path(c))));
                    let own = self.under[c].clone();
                    d = self.skip(f, &own, &format!("when `{}` fails", self.path(c)));
                }
                (oks.state(n), d)
            }
            Kind::Parallel(_) => {
                let len = ch.len() as i64;
                let all = matches!(self.literal(id, "success_count"), Some(Value::Int(k)) if (if k < 0 { len + k + 1 } else { k }) >= len);
                let (prefix, suffix) = (self.prefixes(&ch), self.suffixes(&ch));
                let mut oks = Vec::new();
                for (k, &c) in ch.iter().enumerate() {
                    let others = self.merge(&[prefix[k].clone(), suffix[k + 1].clone()]);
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
                    self.skip(st.clone(), &suffix[0], &format!("when `{me}` succeeds before all its children did"))
                };
                (ok, self.skip(st, &suffix[0], &format!("when `{me}` fails")))
            }
            Kind::IfThenElse(_) | Kind::WhileDoElse => {
                let (cs, cf) = self.node(ch[0], st);
                let cond = self.path(ch[0]).to_string();
                let (ts, tf) = self.node(ch[1], cs);
                match ch.get(2) {
                    Some(&e) => {
                        let then = self.under[ch[1]].clone();
                        let entry = self.skip(cf, &then, &format!("when `{cond}` fails"));
                        let (es, ef) = self.node(e, entry);
                        (ts.join(&es), tf.join(&ef))
                    }
                    None => {
                        let then = self.under[ch[1]].clone();
                        (ts, tf.join(&self.skip(cf, &then, &format!("when `{cond}` fails"))))
                    }
                }
            }
            Kind::Recovery(_) => {
                let (ts, tf) = self.node(ch[0], st);
                let task = self.under[ch[0]].clone();
                let entry = self.skip(tf, &task, &format!("when `{}` fails", self.path(ch[0])));
                let (_, rf) = self.node(ch[1], entry.clone());
                (ts, entry.join(&rf))
            }
            Kind::TryCatch(_) => {
                let (tries, catch) = ch.split_at(ch.len() - 1);
                let on_halt = !matches!(self.literal(id, "catch_on_halt"), Some(Value::Bool(false)));
                let suffix = self.suffixes(tries);
                let mut d = st;
                // The ways into the catch: a try child failing, and (reported second) a halt while
                // one runs.
                let (mut fails, mut halts) = (Joined::default(), Joined::default());
                for (k, &c) in tries.iter().enumerate() {
                    if on_halt && self.can_run(c) {
                        halts.add(self.skip(d.clone(), &suffix[k], &format!("when `{me}` is halted during `{}` and runs its catch", self.path(c))));
                    }
                    let (s, f) = self.node(c, d);
                    fails.add(self.skip(f, &suffix[k], &format!("when `{}` fails and `{me}` runs its catch", self.path(c))));
                    d = s;
                }
                if let Some(h) = halts.0 {
                    fails.add(h);
                }
                let entry = fails.state(n);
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
                for &s in self.writes.get(&id).into_iter().flatten() {
                    entry.write(s);
                }
                self.node(ch[0], entry)
            }
            Kind::Timeout(_) => {
                let before = st.clone();
                let (s, f) = self.node(ch[0], st);
                let child = self.written_under(&ch);
                (s, f.join(&self.skip(before, &child, &format!("when `{me}` times out"))))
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
