//! Thread reconstruction on the simulated dVRK's renders (issue 4, item 7): the scenes in
//! scenes/, rendered with increasing image noise, reconstructed with the default
//! configuration and compared with the simulator's ground-truth centreline (curve error as in
//! the dataset README: mean of both directions, max of both directions, metres).

use nalgebra::Vector3;
use reel_skills::geometry::spline::point_polyline_distance;
use reel_skills::perception::segmentation::ThreadAppearance;
use reel_skills::perception::{Calibration, ReconstructConfig, Reconstructor, StereoPair, ThreadHints};
use reel_skills::robot::sim::SimRobot;

fn curve_error(fit: &[Vector3<f64>], truth: &[Vector3<f64>]) -> (f64, f64) {
    let a: Vec<f64> = fit.iter().map(|p| point_polyline_distance(p, truth)).collect();
    let b: Vec<f64> = truth.iter().map(|p| point_polyline_distance(p, fit)).collect();
    let mean = 0.5 * (a.iter().sum::<f64>() / a.len() as f64 + b.iter().sum::<f64>() / b.len() as f64);
    (mean, a.iter().chain(&b).copied().fold(0.0, f64::max))
}

/// The simulator's thread is blue on pink tissue: the coloured-thread segmenter (OpenCV hue
/// 0..180; blue ≈ 120) with a 3-px median on the mask, everything else default.
fn blue_thread_config() -> ReconstructConfig {
    let mut c = ReconstructConfig::default();
    c.segmentation.appearance = ThreadAppearance::Coloured { hue_min: 100.0, hue_max: 140.0, sat_min: 80.0, val_min: 30.0 };
    c.segmentation.median_px = 3;
    c
}

/// Zero-mean Gaussian noise of `std` grey levels on an RGB8 buffer (Box–Muller, seeded).
fn add_noise(rgb: &mut [u8], std: f64, seed: u64) {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    for v in rgb.iter_mut() {
        let (u1, u2): (f64, f64) = (rng.random::<f64>().max(1e-12), rng.random::<f64>());
        let n = (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos() * std;
        *v = (*v as f64 + n).round().clamp(0.0, 255.0) as u8;
    }
}

#[test]
fn simulated_renders_error_against_noise() {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let rec = Reconstructor::new(blue_thread_config()).unwrap();
    let mut rows = Vec::new();
    let mut easy_clean: Option<f64> = None;
    for scene in ["easy-7.yaml", "medium-7.yaml", "hard-7.yaml"] {
        let path = root.join(scene);
        let robot = match SimRobot::from_scene_file(&path, 7) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("skipping {scene}: {e}");
                continue;
            }
        };
        let (frame, truth) = robot.render().expect("render");
        let calib = Calibration::from_stereo_calibration(&truth.calibration);
        // the visible part of the ground-truth centreline (segments seen in both images)
        let c = &truth.centerline_camera_m;
        let gt: Vec<Vector3<f64>> = (0..c.len())
            .filter(|&i| {
                let seg = |k: usize| truth.visible_left.get(k).copied().unwrap_or(false) && truth.visible_right.get(k).copied().unwrap_or(false);
                (i > 0 && seg(i - 1)) || seg(i)
            })
            .map(|i| Vector3::new(c[i][0], c[i][1], c[i][2]))
            .collect();
        for noise in [0.0, 2.0, 5.0, 10.0] {
            let mut f = frame.clone();
            if noise > 0.0 {
                add_noise(&mut f.left.rgb, noise, 1);
                add_noise(&mut f.right.rgb, noise, 2);
            }
            let pair = StereoPair::from_frame(&f).expect("frame");
            match rec.reconstruct_thread(&pair, &calib, &ThreadHints::default()) {
                Ok(est) => {
                    let pts: Vec<Vector3<f64>> = est.samples.iter().map(|s| s.position).collect();
                    let (mean, max) = curve_error(&pts, &gt);
                    if scene == "easy-7.yaml" && noise == 0.0 {
                        easy_clean = Some(mean);
                    }
                    rows.push(format!("{scene:<14} noise σ={noise:>4.1}  mean {:6.2} mm  max {:6.2} mm  length {:6.1} mm (visible {:6.1} mm)", mean * 1e3, max * 1e3, est.length * 1e3, truth.visible_length_left_m * 1e3));
                }
                Err(e) => rows.push(format!("{scene:<14} noise σ={noise:>4.1}  failed: {e}")),
            }
        }
    }
    for r in &rows {
        eprintln!("{r}");
    }
    if let Some(m) = easy_clean {
        // the easy scene without noise must be reconstructed to within a few millimetres
        assert!(m < 0.005, "easy scene mean curve error {:.2} mm", m * 1e3);
    }
}

#[test]
#[ignore = "writes /tmp/sim_left.png for a look"]
fn dump_render() {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let scene = std::env::var("REEL_SCENE").unwrap_or_else(|_| "medium-7.yaml".into());
    let robot = SimRobot::from_scene_file(root.join(scene), 7).unwrap();
    let (frame, truth) = robot.render().unwrap();
    let png = reel_skills::robot::sim::render::encode_png(&frame.left).unwrap();
    std::fs::write("/tmp/sim_left.png", png).unwrap();
    eprintln!("visible {} m of {}; calib {:?}", truth.visible_length_left_m, truth.thread_length_m, truth.calibration);
}

#[test]
#[ignore = "diagnostics"]
fn diagnose_noisy_easy() {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let robot = SimRobot::from_scene_file(root.join("easy-7.yaml"), 7).unwrap();
    let (mut frame, truth) = robot.render().unwrap();
    add_noise(&mut frame.left.rgb, 5.0, 1);
    add_noise(&mut frame.right.rgb, 5.0, 2);
    let calib = Calibration::from_stereo_calibration(&truth.calibration);
    let rec = Reconstructor::new(blue_thread_config()).unwrap();
    let est = rec.reconstruct_thread(&StereoPair::from_frame(&frame).unwrap(), &calib, &ThreadHints::default()).unwrap();
    let meas: Vec<&reel_skills::perception::reliability::Region> = est.regions.iter().filter(|r| r.measured).collect();
    eprintln!("regions {} measured {} status {}", est.regions.len(), meas.len(), est.fit_status);
    for (i, r) in est.regions.iter().enumerate().step_by(5) {
        eprintln!("{i} ({:.1},{:.1}) z {:.4} [{:.4},{:.4}] meas {} pos {:.0}", r.u, r.v, r.z, r.z_lower, r.z_upper, r.measured, r.path_pos);
    }
}
