//! Renderer geometry (projection, disparity = f·B/z), occlusion by gauze, and determinism
//! (same seed → identical images and states).

use std::sync::Arc;

use nalgebra::{Point3, Vector3};
use reel_sim::render::{Capsule, Renderer};
use reel_sim::scene::{GauzeConfig, SceneConfig};
use reel_sim::world::World;
use reel_sim::{SimRobot, ground_truth::GroundTruth};
use reel_robot::{ArmId, Robot, SafeRobot};

fn flat(length_m: f64) -> SceneConfig {
    let mut s = SceneConfig::from_yaml("thread:\n  path_m: [[-0.03, 0.0, 0.0004], [0.07, 0.0, 0.0004]]\n", "flat.yaml").unwrap();
    s.thread.length_m = length_m;
    s.tissue.size_m = [0.3, 0.3];
    s.sim.settle_s = 0.2;
    s
}

#[test]
fn known_points_land_on_the_right_pixels_with_disparity_f_b_over_z() {
    let world = World::new(flat(0.05), 1);
    let renderer = Renderer::new(&world);
    let cal = world.calibration;
    let w_t_c = world.world_t_camera;
    // Points given in the left camera frame (x right, y down, z depth).
    let cases = [(0.0, 0.0, 0.06), (0.012, -0.008, 0.07), (-0.02, 0.015, 0.08), (0.005, 0.01, 0.05)];
    for (k, (x, y, z)) in cases.into_iter().enumerate() {
        let pc = Point3::new(x, y, z);
        let (ul, vl) = cal.project_left(&pc).unwrap();
        let (ur, vr) = cal.project_right(&pc).unwrap();
        assert!((ul - ur - cal.fx_px * cal.baseline_m / z).abs() < 1e-9);
        assert_eq!(vl, vr, "rectified: same row");
        // A tiny marker sphere at that point.
        let pw = (w_t_c * pc).coords;
        let id = 900_000 + k as u32;
        let marker = Capsule { a: pw, b: pw, radius_m: 0.0004, color: [1.0, 1.0, 0.0], specular: 0.0, id };
        let (l, r) = renderer.render_stereo(&world, &[marker]);
        for (view, u, v) in [(&l, ul, vl), (&r, ur, vr)] {
            let px = (u.round() as usize, v.round() as usize);
            assert_eq!(view.id[px.1 * view.width + px.0], id, "marker {k} at pixel {px:?}");
            // The marker's pixel centroid is the projection.
            let (mut su, mut sv, mut n) = (0.0, 0.0, 0.0);
            for (i, &o) in view.id.iter().enumerate() {
                if o == id {
                    su += (i % view.width) as f64;
                    sv += (i / view.width) as f64;
                    n += 1.0;
                }
            }
            assert!((su / n - u).abs() < 0.6 && (sv / n - v).abs() < 0.6, "centroid ({}, {}) vs ({u}, {v})", su / n, sv / n);
            // Depth buffer = z minus the sphere radius at the centre.
            let d = view.depth[px.1 * view.width + px.0] as f64;
            assert!((d - (z - 0.0004)).abs() < 2e-4, "depth {d} vs {z}");
        }
    }
}

#[test]
fn thread_is_drawn_with_its_real_width() {
    let world = World::new(flat(0.05), 1);
    let renderer = Renderer::new(&world);
    let (l, _) = renderer.render_stereo(&world, &[]);
    let gt = GroundTruth::of(&world, Some((&l, &l)));
    // Count thread pixels in the column through the middle of segment 10.
    let c = Point3::from(gt.centerline_camera_m[10]);
    let (u, v) = world.calibration.project_left(&c).unwrap();
    let col = u.round() as usize;
    let n = (0..l.height).filter(|&y| l.id[y * l.width + col] >= 16 && (y as f64 - v).abs() < 10.0).count() as f64;
    let expect = 2.0 * world.thread.radius_m * world.calibration.fy_px / c.z;
    assert!((n - expect).abs() <= 1.5, "{n} px vs {expect} px");
}

#[test]
fn gauze_hides_the_thread_below_it() {
    let mut scene = flat(0.08);
    scene.gauze.push(GauzeConfig { center_m: [0.01, 0.0], size_m: [0.02, 0.02], yaw_rad: 0.0, lift_m: 0.002 });
    let world = World::new(scene, 1);
    let renderer = Renderer::new(&world);
    let (l, r) = renderer.render_stereo(&world, &[]);
    let gt = GroundTruth::of(&world, Some((&l, &r)));
    let (mut hidden, mut seen) = (0, 0);
    for (k, p) in world.thread.centerline().windows(2).enumerate() {
        let mid = (p[0] + p[1]) / 2.0;
        let under = (mid.x - 0.01).abs() < 0.0085 && mid.y.abs() < 0.0085;
        let clear = (mid.x - 0.01).abs() > 0.0115;
        if under {
            assert!(!gt.visible_left[k], "segment {k} under the gauze must be hidden");
            hidden += 1;
        } else if clear && mid.x < 0.045 {
            // Only where the segment is in the left image (the endoscope's view is narrow).
            let c = world.world_t_camera.inverse() * nalgebra::Point3::from(mid);
            let Some((u, v)) = world.calibration.project_left(&c) else { continue };
            if u < 2.0 || v < 2.0 || u > l.width as f64 - 3.0 || v > l.height as f64 - 3.0 {
                continue;
            }
            assert!(gt.visible_left[k], "segment {k} at x = {} (left pixel {u:.0}, {v:.0}) must be visible", mid.x);
            seen += 1;
        }
    }
    assert!(hidden >= 5 && seen >= 5, "{hidden} segments checked hidden, {seen} visible");
}

async fn run_trial(seed: u64) -> (Vec<u8>, Vec<u8>, Vec<Vector3<f64>>, usize) {
    let mut scene = flat(0.1);
    scene.jaw.slip_probability = 0.5;
    scene.camera.noise_std = 3.0;
    scene.camera.blur_px = 1;
    let sim = SimRobot::from_scene(scene, seed);
    let safe = SafeRobot::new(Arc::new(sim.clone()));
    let c_t_w = sim.with_world(|w| w.world_t_camera.inverse()).unwrap();
    let arm = safe.arm(ArmId::Psm1);
    let p = sim.with_world(|w| w.thread.centerline()[30]).unwrap();
    arm.jaw_move(0.8).await.unwrap();
    arm.move_cp(c_t_w * reel_sim::arm::downward_gripper(p)).await.unwrap();
    arm.jaw_move(-0.3).await.unwrap();
    arm.move_cp(c_t_w * reel_sim::arm::downward_gripper(p + Vector3::new(0.0, 0.0, 0.02))).await.unwrap();
    safe.sleep(0.5).await;
    let frame = sim.camera().latest().await.unwrap();
    let state = sim.with_world(|w| w.thread.rod.x.clone()).unwrap();
    (frame.left.rgb, frame.right.rgb, state, sim.events().len())
}

#[tokio::test]
async fn same_seed_gives_identical_images_and_states() {
    let a = run_trial(5).await;
    let b = run_trial(5).await;
    assert!(a.0 == b.0 && a.1 == b.1, "images differ for the same seed");
    assert_eq!(a.2, b.2, "states differ for the same seed");
    assert_eq!(a.3, b.3);
    let c = run_trial(6).await;
    assert!(a.0 != c.0, "a different seed draws different noise");
}
