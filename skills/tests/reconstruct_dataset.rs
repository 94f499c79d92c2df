//! The thread reconstruction on the shared dataset subset, with the acceptance targets of
//! issue 4: no failures; mean curve error ≤ 0.5 × the published mean; on no image a max curve
//! error or |length error| worse than published; reprojection error ≤ published on the real
//! pairs. The dataset is found at $REEL_DATASET or CARGO_MANIFEST_DIR/../../shared/datasets/
//! thread-reconstruction; the test skips (saying why) only when that is absent.

use std::path::PathBuf;

use reel_skills::perception::ReconstructConfig;
use reel_skills::perception::dataset::evaluate_dataset;

fn dataset() -> Result<PathBuf, String> {
    if let Ok(p) = std::env::var("REEL_DATASET") {
        let p = PathBuf::from(p);
        return if p.is_dir() { Ok(p) } else { Err(format!("REEL_DATASET={} is not a directory", p.display())) };
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared");
    let p = root.join("datasets/thread-reconstruction");
    if p.is_dir() {
        Ok(p)
    } else {
        Err(format!("{} is absent", p.display()))
    }
}

#[test]
fn dataset_targets_are_met() {
    let dir = match dataset() {
        Ok(d) => d,
        Err(why) => {
            eprintln!("skipping the dataset evaluation: {why}");
            return;
        }
    };
    let report = evaluate_dataset(&dir, &ReconstructConfig::default(), |_, _, _| {}).expect("dataset evaluates");
    for r in &report.images {
        eprintln!(
            "{:<10} ok={} mean={:?} max={:?} len_err={:?} reproj L {:?}/{:?} R {:?}/{:?} {}",
            r.name, r.ok, r.mean_curve_error, r.max_curve_error, r.length_error, r.reproj_left_mean, r.reproj_left_max, r.reproj_right_mean, r.reproj_right_max,
            r.failure.clone().unwrap_or_default()
        );
    }
    let s = &report.summary;
    eprintln!("{s:?}");
    assert!(s.simulated_images >= 1 && s.real_pairs >= 1, "the dataset layout was not found in full");
    assert_eq!(s.failures, 0, "failures: {:?}", report.images.iter().filter(|r| !r.ok).map(|r| (&r.name, &r.failure)).collect::<Vec<_>>());
    let (mean, target) = (s.mean_curve_error.expect("simulated mean"), s.target_mean_curve_error.expect("published mean"));
    assert!(mean <= target, "mean curve error {mean:.4} > target {target:.4}");
    assert!(s.worse_max_error_than_published.is_empty(), "max curve error worse than published on {:?}", s.worse_max_error_than_published);
    assert!(s.worse_length_error_than_published.is_empty(), "length error worse than published on {:?}", s.worse_length_error_than_published);
    assert!(s.worse_reprojection_than_published.is_empty(), "reprojection worse than published on {:?}", s.worse_reprojection_than_published);
    assert!(s.targets_met);
}
