//! Benchmarks of the simulated dVRK: physics of a 45 cm thread with contacts (resting and
//! dragged), one rendered stereo pair, and a camera's blur and noise on one view.
//!
//! `cargo bench -p reel-sim --bench sim`. Each physics sample advances 0.1 s of simulated
//! time, so the real-time factor is 0.1 s divided by the reported time. The render lines
//! ending in `_before` time the former renderer, kept as `render::reference`, in the same run.

use std::hint::black_box;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use reel_sim::reference_scenarios::{Drag, hard_world};
use reel_sim::render::{Renderer, degrade, reference};

fn physics(c: &mut Criterion) {
    let mut g = c.benchmark_group("sim_physics_45cm");
    g.sample_size(20);
    // Thread at rest on the tissue with a loop (tissue and self contacts active), integrated
    // every step (sleeping disabled) …
    let mut w = hard_world();
    w.scene.sim.sleep = false;
    w.wake();
    g.bench_function("resting_awake_0.1s", |b| b.iter(|| black_box(&mut w).run_for(0.1)));
    // … and with sleeping (the default): a thread at rest costs nothing until grasped.
    let mut w = hard_world();
    g.bench_function("resting_sleeping_0.1s", |b| b.iter(|| black_box(&mut w).run_for(0.1)));
    // Thread grasped and dragged back and forth over the tissue.
    let mut w = hard_world();
    let mut drag = Drag::grasp(&mut w);
    g.bench_function("dragging_0.1s", |b| {
        b.iter(|| {
            drag.drive(&mut w);
            black_box(&mut w).run_for(0.1)
        })
    });
    g.finish();
}

fn render(c: &mut Criterion) {
    let w = hard_world();
    let r = Renderer::new(&w);
    let mut g = c.benchmark_group("sim_render");
    g.sample_size(30);
    g.bench_function("stereo_pair_640x480", |b| b.iter(|| black_box(r.render_stereo(&w, &[]))));
    g.bench_function("stereo_pair_640x480_before", |b| b.iter(|| black_box(reference::render_stereo(&r, &w, &[]))));
    // A 4 px box blur and noise of std 3 (0–255 units) on one 640 × 480 view.
    let (view, _) = r.render_stereo(&w, &[]);
    g.bench_function("degrade_blur4_noise3", |b| b.iter_batched_ref(|| view.clone(), |v| degrade(v, 4, 3.0, 1), BatchSize::LargeInput));
    g.bench_function("degrade_blur4_noise3_before", |b| b.iter_batched_ref(|| view.clone(), |v| reference::degrade(v, 4, 3.0, 1), BatchSize::LargeInput));
    g.finish();
}

criterion_group!(benches, physics, render);
criterion_main!(benches);
