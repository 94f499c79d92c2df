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
