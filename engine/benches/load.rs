//! Load time of large tree files: parsing, building and checking a 1 MB and a 10 MB file of
//! ordinary nodes (retries writing their attempt, waits with a name and a duration, checks
//! and sets of their own keys), which must grow linearly with the file (docs/limits.md).
//! After criterion's group a summary prints MB/s for both sizes and their ratio.

use std::hint::black_box;
use std::time::Instant;

use criterion::{Criterion, Throughput, criterion_group};
use reel_engine::{BuildOptions, Library, Registry, check};

/// A tree file of about `bytes` bytes: one sequence of retry blocks, each with its own keys.
fn tree_file(bytes: usize) -> String {
    let mut s = String::from("main: big\ntrees:\n  big:\n    sequence:\n");
    let mut i = 0;
    while s.len() < bytes {
        s += &format!(
            "      - retry:\n          max_attempts: 3\n          attempt: \"{{attempt_{i}}}\"\n          child:\n            sequence:\n              - wait: {{name: settle_{i}, duration: 10ms}}\n              - check: {{key: \"{{attempt_{i}}}\", op: \">=\", value: 1}}\n              - set: {{key: \"{{done_{i}}}\", value: true}}\n"
        );
        i += 1;
    }
    s
}

fn load_and_check(text: &str) -> usize {
    let lib = Library::load_str("big.yaml", text);
    check(&lib, &Registry::default(), &BuildOptions::default()).len()
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("load");
    g.sample_size(10);
    // `cargo test --benches` (no `--bench`) runs each benchmark once: the small file only.
    let sizes: &[usize] = if std::env::args().any(|a| a == "--bench") { &[1, 10] } else { &[1] };
    for &mb in sizes {
        let text = tree_file(mb << 20);
        g.throughput(Throughput::Bytes(text.len() as u64));
        g.bench_function(format!("{mb}MB"), |b| b.iter(|| black_box(load_and_check(black_box(&text)))));
    }
    g.finish();
}

/// MB/s of one load and check of each size, and how much slower per byte the larger is.
fn summary() {
    let rate = |mb: usize| {
        let text = tree_file(mb << 20);
        let t0 = Instant::now();
        let diags = load_and_check(&text);
        let s = t0.elapsed().as_secs_f64();
        println!("load: {mb:>2} MB tree file ({} bytes) parsed, built and checked in {s:.3} s ({:.1} MB/s, {diags} diagnostics)", text.len(), text.len() as f64 / s / 1e6);
        text.len() as f64 / s
    };
    let (small, large) = (rate(1), rate(10));
    println!("load: per byte, the 10 MB file is {:.2}× as slow as the 1 MB file (1.00 = linear)", small / large);
}

criterion_group!(benches, bench);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    if std::env::args().any(|a| a == "--bench") {
        summary();
    }
}
