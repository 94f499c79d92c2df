//! Tick cost per node, reel against bonsai-bt in the same run:
//! (a) a sequence of 100 always-success conditions ticked to completion (and reset);
//! (b) a reactive sequence of 100 success conditions plus one running action, ticked again.
//! After criterion's groups a summary prints ns/node for both engines and the ratio.

use std::hint::black_box;
use std::time::{Duration, Instant};

use bonsai_bt::{Action, BT, Event, Sequence, UpdateArgs};
use criterion::{Criterion, Throughput, criterion_group};
use reel_engine::{FnAction, NodeSpec, Registry, Status, Tree, tree_from_str};

const N: usize = 100;

fn registry() -> Registry {
    let mut r = Registry::default();
    r.add_action(NodeSpec::action("forever", "never finishes"), |_| {
        Ok(Box::new(FnAction::new(|_| std::future::pending::<Result<Status, reel_engine::ActionError>>())))
    });
    r.add_condition(NodeSpec::condition("user_ok", "a registered condition (closure call)"), |_| Ok(Box::new(|_: &reel_engine::Ports| Ok(true))));
    r
}

fn reel_tree(reactive: bool) -> Tree {
    reel_tree_of(reactive, "always_success")
}

/// `leaf`: `always_success` (built in) or `user_ok` (a registered closure condition).
fn reel_tree_of(reactive: bool, leaf: &str) -> Tree {
    let mut yaml = format!("trees:\n  t:\n    {}:\n", if reactive { "reactive_sequence" } else { "sequence" });
    for _ in 0..N {
        yaml.push_str(&format!("      - {leaf}\n"));
    }
    if reactive {
        yaml.push_str("      - forever\n");
    }
    tree_from_str(&yaml, &registry()).expect("bench tree")
}

#[derive(Clone, Copy, Debug)]
enum Leaf {
    Ok,
    Run,
}

fn bonsai_tree(reactive: bool) -> BT<Leaf, ()> {
    let mut children: Vec<_> = (0..N).map(|_| Action(Leaf::Ok)).collect();
    if reactive {
        children.push(Action(Leaf::Run));
        BT::new(Sequence(children).memory(false), ())
    } else {
        BT::new(Sequence(children), ())
    }
}

fn bonsai_tick(bt: &mut BT<Leaf, ()>) -> bonsai_bt::Status {
    let e: Event = UpdateArgs { dt: 0.0 }.into();
    let (s, _) = bt
        .tick(&e, &mut |args, _| match *args.action {
            Leaf::Ok => (bonsai_bt::Success, args.dt),
            Leaf::Run => (bonsai_bt::Running, 0.0),
        })
        .expect("bonsai tick");
    s
}

fn reel_a(t: &mut Tree) {
    let s = t.tick_once().unwrap();
    debug_assert_eq!(s, Status::Success);
    t.reset();
}

fn reel_b(t: &mut Tree) {
    let s = t.tick_once().unwrap();
    debug_assert_eq!(s, Status::Running);
}

fn bonsai_a(bt: &mut BT<Leaf, ()>) {
    black_box(bonsai_tick(bt));
    bt.reset_bt();
}

fn benches(c: &mut Criterion) {
    let rt = tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap();
    let _guard = rt.enter();
    let mut g = c.benchmark_group("a_sequence_100_success");
    g.throughput(Throughput::Elements(N as u64));
    let mut t = reel_tree(false);
    g.bench_function("reel", |b| b.iter(|| reel_a(&mut t)));
    let mut bt = bonsai_tree(false);
    g.bench_function("bonsai", |b| b.iter(|| bonsai_a(&mut bt)));
    g.finish();

    let mut g = c.benchmark_group("b_reactive_100_success_1_running");
    g.throughput(Throughput::Elements(N as u64 + 1));
    let mut t = reel_tree(true);
    g.bench_function("reel", |b| b.iter(|| reel_b(&mut t)));
    let mut bt = bonsai_tree(true);
    g.bench_function("bonsai", |b| b.iter(|| black_box(bonsai_tick(&mut bt))));
    g.finish();
}

/// Best of several timed batches, ns per node.
fn ns_per_node(nodes: usize, mut f: impl FnMut()) -> f64 {
    let iters = 20_000;
    for _ in 0..2_000 {
        f();
    }
    let mut best = f64::INFINITY;
    for _ in 0..15 {
        let t0 = Instant::now();
        for _ in 0..iters {
            f();
        }
        let dt = t0.elapsed().as_secs_f64() * 1e9 / (iters as f64 * nodes as f64);
        best = best.min(dt);
    }
    best
}

fn summary() {
    let rt = tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap();
    let _guard = rt.enter();
    let mut t = reel_tree(false);
    let mut bt = bonsai_tree(false);
    let ra = ns_per_node(N, || reel_a(&mut t));
    let ba = ns_per_node(N, || bonsai_a(&mut bt));
    let mut t = reel_tree(true);
    let mut bt = bonsai_tree(true);
    let rb = ns_per_node(N + 1, || reel_b(&mut t));
    let bb = ns_per_node(N + 1, || {
        black_box(bonsai_tick(&mut bt));
    });
    let mut t = reel_tree_of(false, "user_ok");
    let ua = ns_per_node(N, || reel_a(&mut t));
    let mut t = reel_tree_of(true, "user_ok");
    let ub = ns_per_node(N + 1, || reel_b(&mut t));
    println!("\nsummary (best of 15 batches, ns per node, same run):");
    println!("  (a) sequence of {N} success, ticked to completion + reset: reel {ra:6.2}  bonsai {ba:6.2}  ratio {:.2}  (goal <= 20 ns, <= 0.7x)", ra / ba);
    println!("  (b) reactive_sequence of {N} success + 1 running:          reel {rb:6.2}  bonsai {bb:6.2}  ratio {:.2}  (goal <= 15 ns, <= 0.7x)", rb / bb);
    println!("  same trees with a registered closure condition instead of always_success: (a) {ua:6.2}  (b) {ub:6.2}  ratios {:.2} / {:.2}", ua / ba, ub / bb);
}

criterion_group! {
    name = group;
    config = Criterion::default().measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    targets = benches
}

fn main() {
    group();
    Criterion::default().configure_from_args().final_summary();
    // `cargo bench` passes `--bench`; `cargo test --benches` does not: no timed summary there.
    if std::env::args().any(|a| a == "--bench") {
        summary();
    }
}
