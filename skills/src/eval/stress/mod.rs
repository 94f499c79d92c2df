//! The synthetic stress suite of the thread reconstruction (docs/perception.md, Stress suite):
//! stereo pairs with ground truth drawn by the hundred from seeds, each with the features that
//! break reconstructions (acute folds and hairpins, tips and folds a few pixels from every
//! border, 1–4 px widths, low contrast, crossings and strands side by side, strands leaving
//! and re-entering the view, occluders), image noise and a residual vertical misalignment of
//! the views of up to ±1.5 px, so that failures are found by the hundred.
//!
//! A dedicated generator: the pair is drawn with OpenCV from its 3D centreline and calibration,
//! independent of the simulator's renderer. Files: `rng.rs` (the seeded random numbers),
//! `scene.rs` (a pair's ground truth from its seed), `render.rs` (the two views),
//! `evaluate.rs` (reconstruction, failures, errors, the summary by feature).

mod evaluate;
mod render;
mod rng;
mod scene;

pub use evaluate::{COVER_PX, GroupSummary, MIN_COVERAGE, StressResult, StressSummary, evaluate_scene, summarise, visible_truth};
pub use render::render;
pub use scene::{Feature, StressScene};

use reel_perception::Reconstructor;

/// A stress run: the pairs of seeds `seed`, `seed + 1`, … and the summary.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct StressReport {
    pub n: usize,
    pub seed: u64,
    pub pairs: Vec<StressResult>,
    pub summary: StressSummary,
}

/// Pictures drawn besides those of failed pairs: the pairs with the largest max curve error.
pub const WORST_PICTURES: usize = 20;

/// Evaluate `n` pairs from `seed` on. With `pictures`, the pictures of every failed pair and of
/// the [`WORST_PICTURES`] pairs with the largest max curve error (drawn again from their seeds
/// after the run). `progress` is called after each pair.
pub fn run(rec: &Reconstructor, n: usize, seed: u64, pictures: Option<&std::path::Path>, mut progress: impl FnMut(usize, &StressResult)) -> StressReport {
    let mut pairs = Vec::with_capacity(n);
    for i in 0..n {
        let scene = StressScene::generate(seed.wrapping_add(i as u64));
        let r = evaluate_scene(rec, &scene, None);
        progress(i + 1, &r);
        pairs.push(r);
    }
    if let Some(dir) = pictures {
        let mut worst: Vec<usize> = (0..n).filter(|&i| pairs[i].ok).collect();
        worst.sort_by(|&a, &b| pairs[b].max_curve_error_mm.unwrap_or(0.0).total_cmp(&pairs[a].max_curve_error_mm.unwrap_or(0.0)));
        let chosen: Vec<usize> = (0..n).filter(|&i| !pairs[i].ok).chain(worst.into_iter().take(WORST_PICTURES)).collect();
        for i in chosen {
            let again = evaluate_scene(rec, &StressScene::generate(pairs[i].seed), Some(dir));
            pairs[i].picture = again.picture;
        }
    }
    let summary = summarise(&pairs);
    StressReport { n, seed, pairs, summary }
}
