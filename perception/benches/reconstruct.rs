//! Criterion bench of the reconstruction (docs/perception.md, Bench): thread reconstruction
//! (segmentation → spline with reliability) per 640×480 pair and tissue reconstruction, on
//! one core (OpenCV limited to one thread). Uses the shared dataset when present
//! ($REEL_DATASET or ../shared/datasets/thread-reconstruction), otherwise synthetic pairs.

use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use opencv::core::{self, Mat, Scalar};
use opencv::prelude::*;
use reel_perception::{Calibration, ReconstructConfig, Reconstructor, StereoPair, ThreadHints};

fn dataset() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("REEL_DATASET") {
        return Some(PathBuf::from(p));
    }
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/datasets/thread-reconstruction");
    p.is_dir().then_some(p)
}

fn synthetic_calib() -> Calibration {
    Calibration {
        source: "synthetic".into(),
        k1: nalgebra::Matrix3::new(800.0, 0.0, 320.0, 0.0, 800.0, 240.0, 0.0, 0.0, 1.0),
        k2: nalgebra::Matrix3::new(800.0, 0.0, 320.0, 0.0, 800.0, 240.0, 0.0, 0.0, 1.0),
        d1: vec![0.0; 5],
        d2: vec![0.0; 5],
        r: nalgebra::Matrix3::identity(),
        t: Vector3::new(-0.005, 0.0, 0.0),
        width: 640,
        height: 480,
        unit_to_m: Some(1.0),
    }
}

/// A textured plane 10 cm away, tilted 30°, seen by both cameras (value noise texture).
fn textured_plane(cam_shift: f64) -> Mat {
    let tilt = 30f64.to_radians();
    let n = Vector3::new(0.0, -tilt.sin(), -tilt.cos());
    let p0 = Vector3::new(0.0, 0.0, 0.1);
    let e1 = n.cross(&Vector3::x()).normalize();
    let e2 = n.cross(&e1);
    let c = Vector3::new(cam_shift, 0.0, 0.0);
    let mut img = Mat::new_rows_cols_with_default(480, 640, core::CV_8UC3, Scalar::all(0.0)).unwrap();
    for v in 0..480 {
        for u in 0..640 {
            let dir = Vector3::new((u as f64 - 320.0) / 800.0, (v as f64 - 240.0) / 800.0, 1.0);
            let x = c + dir * (n.dot(&(p0 - c)) / n.dot(&dir));
            let (a, b) = (e1.dot(&x) / 0.0008, e2.dot(&x) / 0.0008);
            let h = |i: f64, j: f64| (((i as i64).wrapping_mul(73_856_093) ^ (j as i64).wrapping_mul(19_349_663)).wrapping_mul(0x5DEECE66D) >> 16 & 0xff) as f64;
            let (fa, fb) = (a - a.floor(), b - b.floor());
            let g = (h(a.floor(), b.floor()) * (1.0 - fa) + h(a.floor() + 1.0, b.floor()) * fa) * (1.0 - fb)
                + (h(a.floor(), b.floor() + 1.0) * (1.0 - fa) + h(a.floor() + 1.0, b.floor() + 1.0) * fa) * fb;
            *img.at_2d_mut::<core::Vec3b>(v, u).unwrap() = core::Vec3b::from([g as u8, g as u8, g as u8]);
        }
    }
    img
}

fn bench(c: &mut Criterion) {
    let _ = opencv::core::set_num_threads(1);
    let rec = Reconstructor::new(ReconstructConfig::default()).expect("config");
    if let Some(dir) = dataset() {
        let sim = dir.join("simulated");
        let calib = Calibration::from_opencv_yaml(sim.join("blend_calibration.yaml")).expect("calibration");
        let pair = StereoPair::from_side_by_side_file(sim.join("blend1/blend1_1.jpg")).expect("image");
        c.bench_function("thread/blend1_1 (640x480, segmentation to spline with reliability)", |b| {
            b.iter(|| rec.reconstruct_thread(&pair, &calib, &ThreadHints::default()).expect("thread"))
        });
        let real = dir.join("real");
        let rcal = Calibration::from_opencv_yaml(real.join("camera_calibration.yaml")).expect("calibration");
        let rpair = StereoPair::from_files(real.join("thread_1_seg/thread1_left_99_final.png"), real.join("thread_1_seg/thread1_right_99_final.png")).expect("image");
        c.bench_function("thread/real 1_99 (640x480)", |b| b.iter(|| rec.reconstruct_thread(&rpair, &rcal, &ThreadHints::default()).expect("thread")));
    } else {
        eprintln!("dataset absent: thread benches skipped");
    }
    let cfg = ReconstructConfig { tissue: reel_perception::TissueConfig { min_disparity: 16, num_disparities: 48, ..Default::default() }, ..Default::default() };
    let trec = Reconstructor::new(cfg).expect("config");
    let pair = StereoPair::from_mats(textured_plane(0.0), textured_plane(0.005), "plane").expect("pair");
    let calib = synthetic_calib();
    c.bench_function("tissue/tilted plane (640x480)", |b| b.iter(|| trec.reconstruct_tissue(&pair, &calib, None).expect("tissue")));
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
