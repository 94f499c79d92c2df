//! The tissue estimate on the simulated dVRK's renders (docs/perception.md, "Tissue: the
//! height above it"): how well the height of a point above the tissue
//! (`TissueSurface::clearance`, which grasp selection's eq. 10, the safety filter and lengthen
//! rely on) matches the truth. On generated scenes of every setup, the stereo pair is
//! reconstructed as the `reconstruct` node does it (config/reconstruct-sim.yaml) and, at each
//! visible point of the true thread within 8 mm of a surface, the estimated height is compared
//! with its true distance to the tissue or prop under it. The figures are printed (`cargo test
//! --release -p reel-skills --test tissue_sim -- --nocapture`).

mod common;

use nalgebra::Vector3;
use reel_engine::{PortValue, tree_from_str};
use reel_sim::SimRobot;
use reel_sim::generate::{Setup, generate};
use reel_skills::eval::sim_eval::quantile;

/// Estimated minus true height above the surface (m) at the visible true thread points of one
/// generated scene.
async fn clearance_errors(setup: Setup, seed: u64) -> Vec<f64> {
    let sim = SimRobot::from_scene(generate(setup, seed).expect("generated scene"), seed);
    sim.set_time_scale(None);
    let reg = common::registry_on(&sim);
    let mut tree = tree_from_str("trees:\n  t:\n    reconstruct: {thread: \"{thread}\", tissue: \"{tissue}\"}\n", &reg).expect("tree");
    let status = tree.run().await.expect("run").status;
    assert_eq!(status, reel_engine::Status::Success, "{setup:?} seed {seed}: the reconstruction failed");
    let bb = tree.blackboard();
    let tissue = bb.get(bb.find("tissue").expect("tissue key")).expect("tissue written");
    let surface = <reel_engine::value::Shared<reel_perception::TissueEstimate> as PortValue>::from_value(&tissue).expect("a tissue estimate").surface.clone();
    let truth = sim.ground_truth().expect("ground truth");
    let (world_t_camera, env) = sim.with_world(|w| (w.world_t_camera, w.env.clone())).expect("world");
    let mut errors = Vec::new();
    for (i, c) in truth.centerline_camera_m.iter().enumerate() {
        if !truth.visible_left.get(i).copied().unwrap_or(false) {
            continue;
        }
        let p = Vector3::from(*c);
        let (true_m, _, _) = env.distance(&(world_t_camera * nalgebra::Point3::from(p)).coords);
        if true_m < 0.008 {
            errors.push(surface.clearance(&p) - true_m);
        }
    }
    errors
}

/// Reached (seeds 0–2 of each setup, full-resolution 3-way SGBM): the 5th–95th percentile of
/// the error within about ±1 mm; at half resolution, the former default, it was about ±2 mm
/// (docs/perception.md, "Tissue: the height above it"). The worst points are where the thread
/// lies on the Easy phantom, whose untextured top the matcher leaves without points: there the
/// height is read from the tissue beside it, 3–5 mm too high — why the bounds are on the
/// percentiles.
#[tokio::test(flavor = "current_thread")]
async fn the_height_above_the_tissue_is_measured_within_a_millimetre() {
    let mut all = Vec::new();
    for setup in Setup::ALL {
        let mut errors = Vec::new();
        for seed in 0..3 {
            errors.extend(clearance_errors(setup, seed).await);
        }
        errors.sort_by(f64::total_cmp);
        assert!(errors.len() > 50, "{setup:?}: only {} thread points to measure at", errors.len());
        eprintln!(
            "{:<10} {} points: estimated − true height above the surface, mm: p5 {:+.2}  median {:+.2}  p95 {:+.2}  max {:+.2}",
            setup.name(),
            errors.len(),
            quantile(&mut errors, 0.05) * 1e3,
            quantile(&mut errors, 0.5) * 1e3,
            quantile(&mut errors, 0.95) * 1e3,
            errors[errors.len() - 1] * 1e3
        );
        all.extend(errors);
    }
    all.sort_by(f64::total_cmp);
    let (p5, p50, p95) = (quantile(&mut all, 0.05), quantile(&mut all, 0.5), quantile(&mut all, 0.95));
    eprintln!("all        {} points: p5 {:+.2}  median {:+.2}  p95 {:+.2} mm", all.len(), p5 * 1e3, p50 * 1e3, p95 * 1e3);
    assert!(p50.abs() < 0.4e-3, "median error {:.2} mm", p50 * 1e3);
    assert!(p5 > -1.4e-3 && p95 < 1.4e-3, "5th–95th percentile {:+.2} … {:+.2} mm", p5 * 1e3, p95 * 1e3);
}
