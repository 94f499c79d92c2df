//! Physics of the simulated dVRK: rope length, contact with tissue and itself, the needle at
//! rest, a lifted thread hanging along gravity, grasp capture, double-strand capture, pinch.

use nalgebra::{Point3, Vector2, Vector3};
use reel_sim::generate::lift_crossings;
use reel_sim::arm::downward_gripper;
use reel_sim::scene::SceneConfig;
use reel_sim::world::{EventKind, World};

/// A flat-tissue scene with a thread along `path` (needle end first).
fn scene(length_m: f64, path: Vec<[f64; 3]>) -> SceneConfig {
    let mut s = SceneConfig::from_yaml("thread:\n  path_m: [[0, 0, 0.001], [0.1, 0, 0.001]]\n", "t.yaml").unwrap();
    s.thread.length_m = length_m;
    s.thread.path_m = path;
    s.tissue.size_m = [0.3, 0.3];
    // Integrate every step: these tests are about the dynamics, not about sleeping.
    s.sim.sleep = false;
    s
}

fn straight(length_m: f64, z: f64) -> Vec<[f64; 3]> {
    vec![[-0.04, 0.0, z], [-0.04 + length_m, 0.0, z]]
}

/// A loop (prolate cycloid, crossing itself at about 90°), the second pass lifted over the
/// first with the generator's `lift_crossings`.
fn looped(r: f64) -> Vec<[f64; 3]> {
    let (a, b) = (0.4 * r, r);
    let mut xy = Vec::new();
    let n = 600;
    for k in 0..=n {
        let t = -std::f64::consts::PI + std::f64::consts::TAU * k as f64 / n as f64;
        xy.push(Vector2::new(a * t - b * t.sin(), b * (1.0 - t.cos())));
    }
    let base = vec![0.00035; xy.len()];
    let z = lift_crossings(&xy, &base, 0.00025);
    xy.iter().zip(z).map(|(p, z)| [p.x, p.y, z]).collect()
}

/// Particle pair (i, j), far apart along the thread, that is closest horizontally.
fn crossing(w: &World) -> (usize, usize) {
    let c = w.rope.centerline();
    let mut best = (0, 0, f64::INFINITY);
    for i in 0..c.len() {
        for j in i + 20..c.len() {
            let d = (c[i] - c[j]).xy().norm();
            if d < best.2 {
                best = (i, j, d);
            }
        }
    }
    (best.0, best.1)
}

#[test]
fn resting_thread_keeps_its_length_and_stays_out_of_the_tissue() {
    let mut w = World::new(scene(0.12, straight(0.12, 0.004)), 1);
    w.run_for(1.0);
    let rest = w.rope.rest_length();
    let len = w.rope.thread_length();
    assert!(((len - rest) / rest).abs() < 0.01, "length {len} vs rest {rest}");
    for p in w.rope.centerline() {
        let h = w.env.tissue.height(p.x, p.y);
        assert!(p.z - h > 0.8 * w.rope.thread_radius, "particle {p:?} below the surface (h = {h})");
        assert!(p.z - h < 3.0 * w.rope.thread_radius, "particle {p:?} did not fall onto the tissue");
    }
    assert!(w.rope.max_speed() < 0.01, "not at rest: {}", w.rope.max_speed());
}

#[test]
fn needle_stays_on_the_tissue_at_rest() {
    let mut w = World::new(scene(0.1, straight(0.1, 0.0006)), 2);
    w.run_for(0.6);
    let start = w.needle_com();
    w.run_for(0.6);
    let moved = (w.needle_com() - start).norm();
    assert!(moved < 2e-4, "needle crept {moved} m at rest");
    let wire = w.rope.needle.wire_radius_m;
    for &i in &w.rope.needle.idx {
        let p = w.rope.x[i];
        let gap = p.z - w.env.tissue.height(p.x, p.y) - wire;
        assert!(gap > -0.2 * wire && gap < 0.0015, "needle particle {i} gap {gap}");
    }
    // The needle lies flat: its plane normal is vertical.
    let n = w.rope.needle.pose.rotation * Vector3::z();
    assert!(n.z.abs() > 0.98, "needle normal {n:?}");
}

#[test]
fn loop_rests_on_itself_without_passing_through() {
    let mut w = World::new(scene(0.2, looped(0.012)), 3);
    assert!(w.rope.min_self_clearance() > -1e-4, "initial clearance {}", w.rope.min_self_clearance());
    w.run_for(1.0);
    let c = w.rope.min_self_clearance();
    assert!(c > -0.25 * w.rope.thread_radius * 2.0, "strands interpenetrate by {c} m");
    // Some point lies on the other strand (higher than a single thread on tissue).
    let top = w.rope.centerline().iter().map(|p| p.z - w.env.tissue.height(p.x, p.y)).fold(0.0, f64::max);
    assert!(top > 2.5 * w.rope.thread_radius, "the crossing must rest on the lower strand, top {top}");
}

#[test]
fn lifted_thread_hangs_along_gravity_and_keeps_length() {
    let mut w = World::new(scene(0.08, straight(0.08, 0.0003)), 4);
    w.run_for(0.2);
    // Grasp the tail end with PSM1 (arm pointing down, jaws across the thread).
    let tail = *w.rope.centerline().last().unwrap();
    let grasp = tail - Vector3::new(0.002, 0.0, 0.0);
    let arm = &mut w.arms[0];
    arm.config.reach_m = 10.0;
    arm.setpoint = downward_gripper(grasp + Vector3::new(0.0, 0.0, 0.01));
    arm.tip = arm.setpoint;
    arm.jaw_rad = 0.8;
    arm.jaw_target_rad = 0.8;
    arm.start_move(downward_gripper(grasp));
    while w.arms[0].state.is_busy {
        w.step();
    }
    w.arms[0].start_jaw(-0.3);
    while w.arms[0].state.is_busy {
        w.step();
    }
    assert!(!w.arms[0].captured.is_empty(), "events: {:?}", w.events);
    // Lift straight up 12 cm (more than the thread length).
    w.arms[0].config.max_speed_m_s = 0.05;
    w.arms[0].start_move(downward_gripper(grasp + Vector3::new(0.0, 0.0, 0.12)));
    while w.arms[0].state.is_busy {
        w.step();
    }
    w.run_for(1.5);
    let held = w.arms[0].tip.translation.vector;
    let c = w.rope.centerline();
    let rest = w.rope.rest_length();
    assert!(((w.rope.thread_length() - rest) / rest).abs() < 0.01, "hanging length {} vs {rest}", w.rope.thread_length());
    // The free part hangs straight below the grasp.
    let first_held = w.arms[0].captured.iter().map(|c| c.0).min().unwrap();
    for p in &c[..first_held] {
        let horiz = ((p - held).xy()).norm();
        assert!(horiz < 0.006, "hanging point {p:?} is {horiz} m off the vertical");
        assert!(p.z < held.z + 1e-3);
    }
    let lowest = c[..first_held].iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
    assert!(held.z - lowest > 0.9 * (first_held as f64 * w.rope.seg_len).min(0.12), "hangs {}", held.z - lowest);
    let _ = Point3::<f64>::origin();
}

fn close_at(w: &mut World, arm: usize, at: Vector3<f64>) -> Vec<EventKind> {
    let a = &mut w.arms[arm];
    a.config.reach_m = 10.0;
    a.setpoint = downward_gripper(at);
    a.tip = a.setpoint;
    a.jaw_rad = 0.8;
    a.jaw_target_rad = 0.8;
    let before = w.events.len();
    w.arms[arm].start_jaw(-0.3);
    while w.arms[arm].state.is_busy {
        w.step();
    }
    w.events[before..].iter().map(|e| e.kind.clone()).collect()
}

#[test]
fn grasp_captures_one_strand_and_it_moves_with_the_jaw() {
    let mut w = World::new(scene(0.1, straight(0.1, 0.0003)), 5);
    w.run_for(0.3);
    let p = w.rope.centerline()[40];
    let ev = close_at(&mut w, 0, p);
    assert!(ev.iter().any(|e| matches!(e, EventKind::Capture { strands: 1, .. })), "{ev:?}");
    assert!(!ev.iter().any(|e| matches!(e, EventKind::Pinch { .. })), "{ev:?}");
    // A thread in the jaw stops it before the commanded angle.
    assert!(w.arms[0].jaw_rad > 0.0);
    let target = w.arms[0].tip.translation.vector + Vector3::new(0.0, 0.0, 0.02);
    w.arms[0].start_move(downward_gripper(target));
    while w.arms[0].state.is_busy {
        w.step();
    }
    let held = w.arms[0].captured[0].0;
    assert!((w.rope.x[held] - target).norm() < 0.002);
    // Opening releases.
    w.arms[0].start_jaw(0.8);
    w.step();
    assert!(w.arms[0].captured.is_empty());
    assert!(w.events.iter().any(|e| matches!(e.kind, EventKind::Release { .. })));
}

#[test]
fn overlapping_strands_are_caught_together() {
    let mut w = World::new(scene(0.2, looped(0.012)), 6);
    w.run_for(0.4);
    let (i, j) = crossing(&w);
    let c = w.rope.centerline();
    let (lo, hi) = if c[i].z < c[j].z { (c[i], c[j]) } else { (c[j], c[i]) };
    assert!(hi.z - lo.z > 1.5 * w.rope.thread_radius, "upper strand rests on the lower one");
    let at = Vector3::new((lo.x + hi.x) / 2.0, (lo.y + hi.y) / 2.0, lo.z);
    let ev = close_at(&mut w, 1, at);
    assert!(ev.iter().any(|e| matches!(e, EventKind::Capture { strands: 2, .. })), "{ev:?}");
}

#[test]
fn closing_into_the_tissue_is_a_pinch() {
    let mut w = World::new(scene(0.1, straight(0.1, 0.0003)), 7);
    w.run_for(0.1);
    let p = w.rope.centerline()[30];
    let ev = close_at(&mut w, 0, p - Vector3::new(0.0, 0.0, 0.002));
    let pinch = ev.iter().find_map(|e| if let EventKind::Pinch { depth_m, .. } = e { Some(*depth_m) } else { None });
    assert!(pinch.is_some_and(|d| d > 0.0015), "{ev:?}");
}

#[test]
fn thread_pulled_over_the_tissue_keeps_its_length_and_does_not_fly() {
    // Grasp 3 cm from the needle and lift 4 cm: the tail slides over the tissue (friction),
    // the needle is dragged; the thread stays within 1 % of its length and below the jaw.
    let mut w = World::new(scene(0.2, straight(0.2, 0.0003)), 8);
    w.run_for(0.2);
    let p = w.rope.centerline()[20];
    let ev = close_at(&mut w, 0, p);
    assert!(ev.iter().any(|e| matches!(e, EventKind::Capture { .. })), "{ev:?}");
    let drag0 = w.needle_drag_m;
    w.arms[0].start_move(downward_gripper(p + Vector3::new(0.0, 0.0, 0.04)));
    while w.arms[0].state.is_busy {
        w.step();
    }
    w.run_for(1.0);
    let rest = w.rope.rest_length();
    assert!(((w.rope.thread_length() - rest) / rest).abs() < 0.01, "length {} vs {rest}", w.rope.thread_length());
    let jaw_z = w.arms[0].tip.translation.z;
    let top = w.rope.centerline().iter().map(|p| p.z).fold(f64::NEG_INFINITY, f64::max);
    assert!(top < jaw_z + 0.002, "thread at {top} above the jaw at {jaw_z}");
    assert!(w.rope.max_speed() < 0.05, "still whipping at {} m/s", w.rope.max_speed());
    assert!(w.needle_drag_m - drag0 > 0.005, "the needle was dragged {} m", w.needle_drag_m - drag0);
}
