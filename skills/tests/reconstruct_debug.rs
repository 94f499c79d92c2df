//! Diagnostics of the thread reconstruction on one dataset image (ignored; run by hand:
//! `REEL_IMAGE=blend1_1 cargo test -p reel-skills --test reconstruct_debug -- --ignored --nocapture`;
//! `REEL_DUMP=file.csv` writes the fitted curve's pixels and the keypoints for an overlay,
//! `REEL_ROWS=v0,v1,u0,u1` prints the keypoints in a window, and `skeleton_window` with
//! `REEL_WIN=x0,y0,x1,y1` draws mask, skeleton and keypoints as text; `REEL_CONFIG` a config).

use std::path::PathBuf;

use nalgebra::Vector3;
use reel_geometry::spline::BSpline;
use reel_skills::eval::dataset::{DatasetItem, discover};
use reel_skills::eval::npy::read_npy;
use reel_perception::{Calibration, ReconstructConfig, Reconstructor, StereoPair, ThreadHints};

/// `REEL_CONFIG=file.yaml` overrides the default configuration.
fn config() -> ReconstructConfig {
    std::env::var("REEL_CONFIG").map(|p| ReconstructConfig::from_file(p).unwrap()).unwrap_or_default()
}

fn dataset() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("REEL_DATASET") {
        return Some(PathBuf::from(p));
    }
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/datasets/thread-reconstruction");
    p.is_dir().then_some(p)
}

#[test]
#[ignore = "diagnostics, run by hand"]
fn diagnose_one_image() {
    let Some(dir) = dataset() else { return };
    let want = std::env::var("REEL_IMAGE").unwrap_or_else(|_| "blend1_1".into());
    let items = discover(&dir).unwrap();
    let item = items.iter().find(|i| i.name() == want).expect("image");
    let DatasetItem::Simulated { image, truth, calibration, .. } = item else { panic!("simulated only") };
    let calib = Calibration::from_opencv_yaml(calibration).unwrap();
    let gt = read_npy(truth).unwrap().rows(3).unwrap();
    let gt = BSpline::clamped_cubic(gt.iter().map(|r| Vector3::new(r[0], r[1], r[2])).collect()).unwrap();
    let pair = StereoPair::from_side_by_side_file(image).unwrap();
    let (cam0, _) = calib.rectification().unwrap();
    let (gt0, gt1) = (gt.eval(0.0), gt.eval(1.0));
    use opencv::prelude::*;
    let rec = Reconstructor::new(config()).unwrap();
    {
        use reel_perception::segmentation::{Segmenter, ThresholdSegmenter};
        let sg = ThresholdSegmenter::default();
        let (l, r) = (sg.segment(&pair.left).unwrap(), sg.segment(&pair.right).unwrap());
        println!("mask pixels left {} right {}", l.count().unwrap(), r.count().unwrap());
        let mut mx = 0.0f64;
        opencv::core::min_max_loc(&l.weight, None, Some(&mut mx), None, None, &opencv::core::no_array()).unwrap();
        println!("max contrast left {mx}");
        let (g0, g1) = (cam0.project_left(&gt0), cam0.project_left(&gt1));
        for g in [g0, g1] {
            let mut line = String::new();
            for dy in -3..=3 {
                for dx in -3..=3 {
                    let (x, y) = (g.0.round() as i32 + dx, g.1.round() as i32 + dy);
                    let c = *l.weight.at_2d::<f32>(y, x).unwrap();
                    let gr = *pair.left.at_2d::<opencv::core::Vec3b>(y, x).unwrap();
                    line.push_str(&format!("{:3}/{:3} ", c as i32, gr[0]));
                }
                line.push('\n');
            }
            println!("around gt end {g:?} (weight/grey):\n{line}");
        }
    }
    let est = rec.reconstruct_thread(&pair, &calib, &ThreadHints::default()).unwrap();
    let cam = est.camera;
    let dense: Vec<(f64, f64, f64)> = gt.sample_constant_speed(3000).iter().map(|(_, p)| { let (u, v) = cam.project_left(p); (u, v, p.z) }).collect();
    let (p0, p1) = (cam.project_left(&gt.eval(0.0)), cam.project_left(&gt.eval(1.0)));
    println!("gt ends px {p0:?} {p1:?}; fit ends {:?} {:?}", cam.project_left(&est.spline.eval(0.0)), cam.project_left(&est.spline.eval(1.0)));
    println!("regions {} measured {} status {}", est.regions.len(), est.regions.iter().filter(|r| r.measured).count(), est.fit_status);
    for w in est.regions.windows(2).enumerate() {
        let (i, w) = w;
        let d = ((w[1].u - w[0].u).powi(2) + (w[1].v - w[0].v).powi(2)).sqrt();
        if d > 4.0 {
            println!("jump at {i}: ({:.1},{:.1}) -> ({:.1},{:.1}) = {d:.1} px", w[0].u, w[0].v, w[1].u, w[1].v);
        }
    }
    for (i, (r, s)) in est.regions.iter().zip(&est.region_params).enumerate() {
        let p = est.spline.eval(*s);
        let (u, v) = cam.project_left(&p);
        let e = ((u - r.u).powi(2) + (v - r.v).powi(2)).sqrt();
        if e > 3.0 && i % 5 == 0 {
            println!("fit miss {i}: kp ({:.1},{:.1}) z {:.2} fit ({u:.1},{v:.1}) z {:.2} s {s:.4}", r.u, r.v, r.z, p.z);
        }
    }
    // REEL_ROWS=v0,v1,u0,u1: also print every keypoint in that pixel window
    let window: Option<Vec<f64>> = std::env::var("REEL_ROWS").ok().map(|w| w.split(',').map(|x| x.parse().expect("REEL_ROWS=v0,v1,u0,u1")).collect());
    let in_window = |u: f64, v: f64| window.as_ref().is_some_and(|w| v >= w[0] && v <= w[1] && u >= w[2] && u <= w[3]);
    let mut derr = Vec::new();
    for (i, r) in est.regions.iter().enumerate() {
        let (j, d2) = dense.iter().enumerate().map(|(j, g)| (j, (g.0 - r.u).powi(2) + (g.1 - r.v).powi(2))).min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
        let zt = dense[j].2;
        let dt = cam.disparity_from_depth(zt);
        let dm = cam.disparity_from_depth(r.z);
        if i % 25 == 0 || (r.measured && (dm - dt).abs() > 0.5) || in_window(r.u, r.v) {
            println!("{i:4} u {:7.2} v {:7.2} px-off {:5.2} meas {} z {:7.3} zt {:7.3} d {:7.3} dt {:7.3} [{:.3},{:.3}] pos {:.0}", r.u, r.v, d2.sqrt(), r.measured, r.z, zt, dm, dt, r.z_lower, r.z_upper, r.path_pos);
        }
        if r.measured {
            derr.push(dm - dt);
        }
    }
    let n = derr.len() as f64;
    let mean = derr.iter().sum::<f64>() / n;
    let rms = (derr.iter().map(|e| e * e).sum::<f64>() / n).sqrt();
    println!("disparity error: mean {mean:.3} rms {rms:.3} n {n}");
    println!("length fit {:.3} gt {:.3}", est.length, gt.length());
    let fitd: Vec<Vector3<f64>> = est.spline.sample_constant_speed(3000).into_iter().map(|x| x.1).collect();
    if let Ok(path) = std::env::var("REEL_DUMP") {
        let mut out = String::new();
        for p in &fitd {
            let (u, v) = cam.project_left(p);
            out.push_str(&format!("fit,{u},{v},{}\n", p.z));
        }
        for r in &est.regions {
            out.push_str(&format!("kp,{},{},{},{},{},{}\n", r.u, r.v, r.z, r.measured as u8, r.z_lower, r.z_upper));
        }
        std::fs::write(path, out).unwrap();
    }
    for (s, p) in gt.sample_constant_speed(40) {
        let q = fitd.iter().min_by(|a, b| (*a - p).norm().total_cmp(&(*b - p).norm())).unwrap();
        let (u, v) = cam.project_left(&p);
        let (qu, qv) = cam.project_left(q);
        let d2 = fitd.iter().map(|f| { let (a, b) = cam.project_left(f); (a - u).hypot(b - v) }).fold(f64::INFINITY, f64::min);
        println!("gt s {s:.3} px ({u:.0},{v:.0}) dist {:.3} dz {:+.3} dpx {:.2} 2d {d2:.2}", (q - p).norm(), q.z - p.z, (qu - u).hypot(qv - v));
    }
    let gtd: Vec<Vector3<f64>> = gt.sample_constant_speed(3000).into_iter().map(|x| x.1).collect();
    let worst = |from: &BSpline, to: &[Vector3<f64>]| {
        from.sample_constant_speed(400).into_iter().map(|(s, p)| (s, p, reel_geometry::spline::point_polyline_distance(&p, to))).max_by(|a, b| a.2.total_cmp(&b.2)).unwrap()
    };
    let (s1, p1, d1) = worst(&gt, &fitd);
    let (s2, p2, d2) = worst(&est.spline, &gtd);
    println!("worst gt->fit at s {s1:.3} px {:?} z {:.2} d {d1:.3}; fit->gt at s {s2:.3} px {:?} z {:.2} d {d2:.3}", cam.project_left(&p1), p1.z, cam.project_left(&p2), p2.z);
    let (mean, max) = reel_skills::eval::curve_error::spline_curve_error(&est.spline, &gt);
    println!("curve error mean {mean:.4} max {max:.4}; times {:?}", est.times);
}

/// On-CPU time of this thread in ns (Linux schedstat), immune to waiting on a busy machine.
fn thread_cpu_ns() -> Option<u64> {
    std::fs::read_to_string("/proc/thread-self/schedstat").ok()?.split_whitespace().next()?.parse().ok()
}

/// CPU time per thread reconstruction on one core (OpenCV limited to one thread), measured as
/// the thread's on-CPU time, so that a shared machine's load does not inflate it (the
/// criterion bench measures wall time):
/// `cargo test --release -p reel-skills --test reconstruct_debug cpu_time -- --ignored --nocapture`.
#[test]
#[ignore = "timing, run by hand"]
fn cpu_time_per_pair() {
    let Some(dir) = dataset() else { return };
    let _ = opencv::core::set_num_threads(1);
    let rec = Reconstructor::new(config()).unwrap();
    let sim = dir.join("simulated");
    let real = dir.join("real");
    let cases = [
        ("blend1_1", Calibration::from_opencv_yaml(sim.join("blend_calibration.yaml")).unwrap(), StereoPair::from_side_by_side_file(sim.join("blend1/blend1_1.jpg")).unwrap()),
        (
            "real 1_99",
            Calibration::from_opencv_yaml(real.join("camera_calibration.yaml")).unwrap(),
            StereoPair::from_files(real.join("thread_1_seg/thread1_left_99_final.png"), real.join("thread_1_seg/thread1_right_99_final.png")).unwrap(),
        ),
    ];
    for (name, calib, pair) in &cases {
        let _ = rec.reconstruct_thread(pair, calib, &ThreadHints::default()).unwrap();
        let n = 40;
        let t0 = thread_cpu_ns();
        let mut st = [0.0f64; 6];
        for _ in 0..n {
            let e = rec.reconstruct_thread(pair, calib, &ThreadHints::default()).unwrap();
            let t = e.times;
            for (a, b) in st.iter_mut().zip([t.segmentation_ms, t.ordering_ms, t.matching_ms, t.regions_ms, t.fit_ms, t.sampling_ms]) {
                *a += b / n as f64;
            }
        }
        let cpu = match (t0, thread_cpu_ns()) {
            (Some(a), Some(b)) => format!("{:.2} ms CPU", (b - a) as f64 / 1e6 / n as f64),
            _ => "CPU time unavailable".into(),
        };
        println!("{name}: {cpu} per pair; wall stages segmentation {:.2} ordering {:.2} matching {:.2} regions {:.2} fit {:.2} sampling {:.2} ms", st[0], st[1], st[2], st[3], st[4], st[5]);
    }
}

/// ASCII view of the mask, skeleton and keypoints in a window (`REEL_WIN=x0,y0,x1,y1`).
#[test]
#[ignore = "diagnostics, run by hand"]
fn skeleton_window() {
    let Some(dir) = dataset() else { return };
    let want = std::env::var("REEL_IMAGE").unwrap_or_else(|_| "blend3_2".into());
    let win: Vec<i32> = std::env::var("REEL_WIN").unwrap_or_else(|_| "200,55,245,95".into()).split(',').map(|x| x.parse().unwrap()).collect();
    let items = discover(&dir).unwrap();
    let item = items.iter().find(|i| i.name() == want).expect("image");
    let DatasetItem::Simulated { image, calibration, .. } = item else { panic!("simulated only") };
    let calib = Calibration::from_opencv_yaml(calibration).unwrap();
    let pair = StereoPair::from_side_by_side_file(image).unwrap();
    let rec = Reconstructor::new(config()).unwrap();
    let est = rec.reconstruct_thread(&pair, &calib, &ThreadHints::default()).unwrap();
    use opencv::prelude::*;
    let (skel, _) = reel_perception::ordering::skeletonize(&est.left_mask).unwrap();
    let skel: std::collections::HashSet<(i32, i32)> = skel.into_iter().collect();
    let kp: std::collections::HashMap<(i32, i32), usize> = est.regions.iter().enumerate().map(|(i, r)| ((r.u.round() as i32, r.v.round() as i32), i)).collect();
    for y in win[1]..=win[3] {
        let mut line = format!("{y:4} ");
        for x in win[0]..=win[2] {
            let m = *est.left_mask.at_2d::<u8>(y, x).unwrap() != 0;
            let c = if kp.contains_key(&(x, y)) { 'K' } else if skel.contains(&(x, y)) { '#' } else if m { '.' } else { ' ' };
            line.push(c);
        }
        println!("{line}");
    }
}

/// Real pair: the 200 reprojected curve points of the published metric, left and right, with
/// the keypoints (`REEL_IMAGE=2_59 REEL_DUMP=file.csv`), and how much the metric's means move
/// when the whole curve is translated by a random sub-pixel offset (uniform in ±0.5 px, 400
/// seeded draws): the metric's sensitivity to where inside the pixels the curve falls.
#[test]
#[ignore = "diagnostics, run by hand"]
fn dump_real_pair() {
    let Some(dir) = dataset() else { return };
    let want = std::env::var("REEL_IMAGE").unwrap_or_else(|_| "2_59".into());
    let items = discover(&dir).unwrap();
    let item = items.iter().find(|i| i.name() == want).expect("image");
    let DatasetItem::Real { left, right, calibration, .. } = item else { panic!("real only") };
    let calib = Calibration::from_opencv_yaml(calibration).unwrap();
    let pair = StereoPair::from_files(left, right).unwrap();
    let rec = Reconstructor::new(config()).unwrap();
    let est = rec.reconstruct_thread(&pair, &calib, &ThreadHints::default()).unwrap();
    let pts: Vec<nalgebra::Vector3<f64>> = est.spline.sample_uniform_param(200).into_iter().map(|x| x.1).collect();
    let mut out = String::new();
    for p in &pts {
        let (lu, lv) = est.camera.project_left(p);
        let (ru, rv) = est.camera.project_right(p);
        out.push_str(&format!("pt,{lu},{lv},{ru},{rv},{}\n", p.z));
    }
    for r in &est.regions {
        out.push_str(&format!("kp,{},{},{},{}\n", r.u, r.v, r.z, r.measured as u8));
    }
    let path = std::env::var("REEL_DUMP").unwrap_or_else(|_| format!("/tmp/real_{want}.csv"));
    std::fs::write(&path, out).unwrap();
    println!("wrote {path}; length {:.3}", est.length);
    use rand::{Rng, SeedableRng};
    use reel_skills::eval::dataset::{reprojection, thread_pixels};
    for (side, img, proj) in [("left", &pair.left, 0), ("right", &pair.right, 1)] {
        let tree = thread_pixels(img).unwrap();
        let uv: Vec<(f64, f64)> = pts.iter().map(|p| if proj == 0 { est.camera.project_left(p) } else { est.camera.project_right(p) }).collect();
        let (ours, _) = reprojection(&tree, &uv);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        let mut means: Vec<f64> = (0..400)
            .map(|_| {
                let (du, dv) = (rng.random_range(-0.5..0.5), rng.random_range(-0.5..0.5));
                reprojection(&tree, &uv.iter().map(|&(u, v)| (u + du, v + dv)).collect::<Vec<_>>()).0
            })
            .collect();
        means.sort_by(f64::total_cmp);
        println!("{side}: mean {ours:.3}; translated by U(±0.5 px): min {:.3}, 5th–95th percentile {:.3}–{:.3}, median {:.3}", means[0], means[20], means[379], means[200]);
        // the same curve, its 200 samples moved along it by a fraction of their spacing:
        // what the metric's mean does when nothing but the sampling phase changes
        let mut phased: Vec<f64> = (0..100)
            .map(|k| {
                let phase = k as f64 / 100.0;
                let uv: Vec<(f64, f64)> = (0..200)
                    .map(|i| {
                        let p = est.spline.eval(((i as f64 + phase) / 200.0).min(1.0));
                        if proj == 0 { est.camera.project_left(&p) } else { est.camera.project_right(&p) }
                    })
                    .collect();
                reprojection(&tree, &uv).0
            })
            .collect();
        phased.sort_by(f64::total_cmp);
        println!("{side}: samples shifted along the curve by 0–1 spacing: min {:.3}, 5th–95th percentile {:.3}–{:.3}, median {:.3}, max {:.3}", phased[0], phased[5], phased[94], phased[50], phased[99]);
    }
}
