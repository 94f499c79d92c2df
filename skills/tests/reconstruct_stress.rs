//! The synthetic stress suite (docs/perception.md, Stress suite; `reel_skills::eval::stress`).

use reel_skills::eval::stress::{StressScene, render};

/// Writes the pair of seed $REEL_SEED to $REEL_OUT (default /tmp) as stress_SEED_{left,right}.png.
#[test]
#[ignore = "diagnostics, run by hand"]
fn dump_pair() {
    let seed: u64 = std::env::var("REEL_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(1);
    let out = std::env::var("REEL_OUT").unwrap_or_else(|_| "/tmp".into());
    let scene = StressScene::generate(seed);
    let pair = render(&scene).unwrap();
    for (side, img) in [("left", &pair.left), ("right", &pair.right)] {
        let p = format!("{out}/stress_{seed}_{side}.png");
        opencv::imgcodecs::imwrite(&p, img, &opencv::core::Vector::new()).unwrap();
    }
    println!("seed {seed}: {:?}, width {:.2} px, contrast {:.0}, noise {:.2}, misalignment {:?}", scene.features, scene.width_px, scene.contrast, scene.noise_std, scene.misalignment);
}

/// The stages of the reconstruction on the pair of seed $REEL_SEED: mask sizes, the walk, the
/// keypoints and their depths.
#[test]
#[ignore = "diagnostics, run by hand"]
fn diagnose_pair() {
    use reel_perception::ordering::{self, NeedleEnd, OrderingConfig};
    use reel_perception::segmentation::{Segmenter, ThresholdSegmenter};
    use reel_perception::{ReconstructConfig, Reconstructor, ThreadHints};
    let seed: u64 = std::env::var("REEL_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(1);
    let scene = StressScene::generate(seed);
    let pair = render(&scene).unwrap();
    let cfg = std::env::var("REEL_CONFIG").map(|p| ReconstructConfig::from_file(p).unwrap()).unwrap_or_default();
    let sg = ThresholdSegmenter::new(cfg.segmentation.clone());
    let (l, r) = (sg.segment(&pair.left).unwrap(), sg.segment(&pair.right).unwrap());
    println!("seed {seed}: {:?}; mask left {} right {}", scene.features, l.count().unwrap(), r.count().unwrap());
    let (skel, _) = ordering::skeletonize(&l.mask).unwrap();
    let path = ordering::order_skeleton(&skel, 640, 480, NeedleEnd::Auto, &OrderingConfig::default(), None, None).unwrap();
    println!("skeleton {} px, path {} px from {:?} to {:?}, gaps {:?}", skel.len(), path.pixels.len(), path.pixels.first(), path.pixels.last(), path.gaps);
    let rec = Reconstructor::new(cfg).unwrap();
    match rec.reconstruct_thread(&pair, &scene.calibration, &ThreadHints::default()) {
        Ok(est) => {
            println!("length {:.1} mm, {} keypoints, {} measured, offset {:?}, skipped {:?}, {}", est.length, est.regions.len(), est.regions.iter().filter(|r| r.measured).count(), est.vertical_offset_px, est.skipped, est.fit_status);
            if std::env::var("REEL_REGIONS").is_ok() {
                for (r, s) in est.regions.iter().zip(&est.region_params) {
                    let p = est.spline.eval(*s);
                    let (u, v) = est.camera.project_left(&p);
                    let _ = &est.spline;
                    println!("  ({:.1},{:.1}) pos {:.0} z {:.1} [{:.1},{:.1}] measured {} σz {:.2} | fit ({u:.1},{v:.1}) z {:.1}", r.u, r.v, r.path_pos, r.z, r.z_lower, r.z_upper, r.measured, r.sigma_z, p.z);
                }
            }
        }
        Err(e) => println!("failed: {e}"),
    }
    if std::env::var("REEL_CTRL").is_ok() {
        if let Ok(est) = rec.reconstruct_thread(&pair, &scene.calibration, &ThreadHints::default()) {
            for c in est.spline.control_points() {
                println!("  ctrl {:.1} {:.1} {:.1}", c.x, c.y, c.z);
            }
        }
    }
}

/// The same stress pairs with and without their residual vertical misalignment (a field of
/// up to ±1.5 px over the image, `eval/misalignment.rs`; the pairs of seeds 0–59 misaligned
/// by ≥ 0.5 px somewhere): the reconstruction measures the views' offset field at the thread's
/// bends and corrects for it, and the acceptance is a mean depth error over the pairs both
/// runs reconstruct within 1.5× of the aligned pairs'. Not met yet (docs/perception.md, The
/// real pairs are not quite rectified: 0.55 mm aligned, 4.68 mm misaligned); run with
/// `-- --ignored --nocapture` ($REEL_CONFIG: another configuration).
#[test]
#[ignore = "not met yet: see docs/perception.md, The real pairs are not quite rectified"]
fn a_misalignment_field_costs_little_depth() {
    use reel_perception::{ReconstructConfig, Reconstructor};
    use reel_skills::eval::misalignment::Misalignment;
    use reel_skills::eval::stress::evaluate_scene;
    let cfg = std::env::var("REEL_CONFIG").map(|p| ReconstructConfig::from_file(p).expect("config")).unwrap_or_default();
    let rec = Reconstructor::new(cfg).unwrap();
    let (mut aligned, mut injected, mut n) = (0.0, 0.0, 0);
    let (mut corrected_aligned, mut corrected_injected) = (0, 0);
    for seed in 0..60 {
        let scene = StressScene::generate(seed);
        if scene.misalignment.max_abs(640, 480) < 0.5 {
            continue;
        }
        let flat = StressScene { misalignment: Misalignment::default(), ..scene.clone() };
        let (a, b) = (evaluate_scene(&rec, &flat, None), evaluate_scene(&rec, &scene, None));
        corrected_aligned += a.offset_corrected_px.is_some() as usize;
        corrected_injected += b.offset_corrected_px.is_some() as usize;
        if let (Some(da), Some(db)) = (a.mean_depth_error_mm, b.mean_depth_error_mm) {
            aligned += da;
            injected += db;
            n += 1;
        }
    }
    assert!(n >= 20, "only {n} pairs compared");
    let (aligned, injected) = (aligned / n as f64, injected / n as f64);
    eprintln!("{n} pairs: mean depth error aligned {aligned:.3} mm, misaligned {injected:.3} mm; corrected: {corrected_aligned} aligned, {corrected_injected} misaligned");
    assert!(injected <= 1.5 * aligned, "misaligned {injected:.3} mm against aligned {aligned:.3} mm over {n} pairs");
}
