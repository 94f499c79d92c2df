//! Physics of the simulated dVRK against what a real suture does: length and contact at rest,
//! the needle at rest, loops resting on themselves, a lifted thread that keeps a stiff shape,
//! clamps that squeeze the thread into the jaw and hold it by friction (and lose it to a hard
//! pull), double-strand captures, pinches, needle grasps, tools pressing into the tissue, and
//! gauze the thread catches under.

use nalgebra::{Vector2, Vector3};
use reel_sim::arm::downward_gripper;
use reel_sim::contact::SelfContact;
use reel_sim::generate::lift_crossings;
use reel_sim::scene::{GauzeConfig, SceneConfig};
use reel_sim::world::{EventKind, SlipCause, World};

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
    let base = vec![0.00012; xy.len()];
    let z = lift_crossings(&xy, &base, 0.00011);
    xy.iter().zip(z).map(|(p, z)| [p.x, p.y, z]).collect()
}

/// Particle pair (i, j), far apart along the thread, that is closest horizontally.
fn crossing(w: &World) -> (usize, usize) {
    let c = w.thread.centerline();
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

/// A thread stretched in the air 1 cm above the tissue between its two pinned ends (pairs of
/// particles, so the ends are clamped), settled.
fn suspended(seed: u64) -> World {
    let mut w = World::new(scene(0.1, straight(0.1, 0.01)), seed);
    let n = w.thread.centerline().len();
    for i in [0, 1, n - 2, n - 1] {
        w.thread.rod.pinned[i] = true;
    }
    w.run_for(0.5);
    w
}

fn run_until_idle(w: &mut World, arm: usize) {
    while w.arms[arm].state.is_busy {
        w.step();
    }
}

/// Puts arm `arm`'s open jaw with its tips at `at` (gripper pointing down, jaws across world y)
/// and closes it. A thread exactly at the tips is squeezed out of them by the closing wedge: put
/// the tips a little past what the jaw should catch.
fn close_at(w: &mut World, arm: usize, at: Vector3<f64>) -> Vec<EventKind> {
    let a = &mut w.arms[arm];
    a.config.reach_m = 10.0;
    a.setpoint = downward_gripper(at);
    a.tip = a.setpoint;
    a.jaw_rad = 0.8;
    a.jaw_target_rad = 0.8;
    let before = w.events.len();
    w.arms[arm].start_jaw(-0.3);
    run_until_idle(w, arm);
    w.events[before..].iter().map(|e| e.kind.clone()).collect()
}

fn move_to(w: &mut World, arm: usize, at: Vector3<f64>) {
    w.arms[arm].start_move(downward_gripper(at));
    run_until_idle(w, arm);
}

#[test]
fn resting_thread_keeps_its_length_and_stays_out_of_the_tissue() {
    let mut w = World::new(scene(0.12, straight(0.12, 0.004)), 1);
    w.run_for(1.0);
    let rest = w.thread.rest_length();
    let len = w.thread.length();
    assert!(((len - rest) / rest).abs() < 0.01, "length {len} vs rest {rest}");
    let r = w.thread.radius_m;
    // Away from the needle (whose wire holds the swage end up at the wire's radius, which a stiff
    // suture leaves over a few centimetres), the thread lies on the tissue.
    let swage = w.needle.swage();
    for p in w.thread.centerline().iter().filter(|p| (*p - swage).norm() > 0.04) {
        let h = w.env.tissue.height(p.x, p.y);
        assert!(p.z - h > 0.8 * r, "particle {p:?} below the surface (h = {h})");
        assert!(p.z - h < 3.0 * r, "particle {p:?} did not fall onto the tissue");
    }
    assert!(w.thread.max_speed() < 0.01, "not at rest: {}", w.thread.max_speed());
}

#[test]
fn needle_stays_on_the_tissue_at_rest() {
    let mut w = World::new(scene(0.1, straight(0.1, 0.0006)), 2);
    w.run_for(0.6);
    let start = w.needle_com();
    w.run_for(0.6);
    let moved = (w.needle_com() - start).norm();
    assert!(moved < 2e-4, "needle crept {moved} m at rest");
    let wire = w.needle.wire_radius_m;
    for (k, p) in w.needle.points().iter().enumerate() {
        let gap = p.z - w.env.tissue.height(p.x, p.y) - wire;
        assert!(gap > -0.2 * wire && gap < 0.0015, "needle point {k} gap {gap}");
    }
    // The needle lies flat: its plane normal is vertical.
    let n = w.needle.pose.rotation * Vector3::z();
    assert!(n.z.abs() > 0.98, "needle normal {n:?}");
    assert!(w.needle.in_contact);
}

#[test]
fn loop_rests_on_itself_without_passing_through() {
    let mut w = World::new(scene(0.2, looped(0.012)), 3);
    let r = w.thread.radius_m;
    assert!(SelfContact::min_clearance(w.thread.centerline(), r) > -1e-4);
    w.run_for(1.0);
    let c = SelfContact::min_clearance(w.thread.centerline(), r);
    assert!(c > -0.25 * r * 2.0, "strands interpenetrate by {c} m");
    // Some point lies on the other strand (higher than a single thread on tissue).
    let top = w.thread.centerline().iter().map(|p| p.z - w.env.tissue.height(p.x, p.y)).fold(0.0, f64::max);
    assert!(top > 2.5 * r, "the crossing must rest on the lower strand, top {top}");
}

#[test]
fn a_lifted_thread_keeps_its_length_and_a_stiff_shape_not_a_plumb_line() {
    // Grasp 8 cm of 3-0 nylon near its tail and lift it 12 cm: the thread leaves the jaw
    // sideways (along the jaw's z) and bends down under the needle's weight over a couple of
    // centimetres (its elastic length sqrt(EI / P)) instead of hanging straight below the jaw.
    let mut w = World::new(scene(0.08, straight(0.08, 0.0003)), 4);
    w.run_for(0.2);
    let tail = *w.thread.centerline().last().unwrap();
    let grasp = tail - Vector3::new(0.004, 0.0, 0.0005);
    let ev = close_at(&mut w, 0, grasp);
    assert!(ev.iter().any(|e| matches!(e, EventKind::Capture { .. })), "events: {ev:?}");
    w.arms[0].config.max_speed_m_s = 0.05;
    move_to(&mut w, 0, grasp + Vector3::new(0.0, 0.0, 0.12));
    w.run_for(1.5);
    assert!(w.holds(0), "still held: {:?}", w.events);
    let held = w.arms[0].tip.translation.vector;
    let rest = w.thread.rest_length();
    assert!(((w.thread.length() - rest) / rest).abs() < 0.01, "hanging length {} vs {rest}", w.thread.length());
    let first_held = w.held_particles(0).into_iter().min().unwrap();
    let hanging = &w.thread.centerline()[..first_held];
    let reach = hanging.iter().map(|p| (p - held).xy().norm()).fold(0.0, f64::max);
    assert!(reach > 0.005, "hangs plumb: reaches only {reach} m sideways");
    assert!(hanging.iter().all(|p| p.z < held.z + 0.003), "above the jaw");
    let lowest = hanging.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
    assert!(held.z - lowest > 0.03, "the needle end hangs down: {}", held.z - lowest);
    assert!(w.thread.max_speed() < 0.05, "settling: {}", w.thread.max_speed());
}

#[test]
fn a_closing_jaw_squeezes_the_thread_to_its_midplane_and_holds_it() {
    // The jaw closes with the thread 2 mm inside it and 1.2 mm off its mid-plane: the blade
    // pushes the thread to the mid-plane while closing — small moves every step, no jump — and
    // clamps it there.
    let mut w = suspended(5);
    let i = 25;
    let p = w.thread.centerline()[i];
    let at = p + Vector3::new(0.0, 0.0012, -0.002);
    let a = &mut w.arms[0];
    a.config.reach_m = 10.0;
    a.setpoint = downward_gripper(at);
    a.tip = a.setpoint;
    a.jaw_rad = 0.8;
    a.jaw_target_rad = 0.8;
    w.arms[0].start_jaw(-0.3);
    let mut largest_step: f64 = 0.0;
    while w.arms[0].state.is_busy {
        let before = w.thread.centerline()[i];
        w.step();
        largest_step = largest_step.max((w.thread.centerline()[i] - before).norm());
    }
    assert!(w.events.iter().any(|e| matches!(e.kind, EventKind::Capture { strands: 1, .. })), "{:?}", w.events);
    assert!(!w.events.iter().any(|e| matches!(e.kind, EventKind::Pinch { .. } | EventKind::ToolTissue { .. })), "{:?}", w.events);
    assert!(largest_step < 0.001, "the thread jumped {largest_step} m in one step");
    let held = w.held_particles(0);
    let local = w.arms[0].tip.inverse() * nalgebra::Point3::from(w.thread.centerline()[held[0]]);
    assert!(local.x.abs() < 0.0003, "clamped on the mid-plane: {local:?}");
    // A thread in the jaw stops it before the commanded angle.
    assert!(w.arms[0].jaw_rad > 0.0);
    // It moves with the jaw (the thread between the pins bends).
    let target = w.arms[0].tip.translation.vector + Vector3::new(0.0, 0.0, 0.005);
    move_to(&mut w, 0, target);
    let held = w.held_particles(0)[0];
    let local = w.arms[0].tip.inverse() * nalgebra::Point3::from(w.thread.centerline()[held]);
    assert!(local.x.abs() < 0.0005 && local.y < 0.0 && local.y > -0.009 && local.z.abs() < 0.002, "still in the jaw: {local:?}");
    // Opening releases.
    w.arms[0].start_jaw(0.8);
    w.step();
    assert!(!w.holds(0));
    assert!(w.events.iter().any(|e| matches!(e.kind, EventKind::Release { .. })));
}

#[test]
fn a_pull_across_the_jaw_slides_the_thread_out_of_the_tips() {
    // The thread is clamped 1 mm inside the tips between two pins 1 cm away on either side;
    // raising the jaw pulls the thread out through the tips (across the jaw) harder than the
    // jaw's friction holds: it slips out, and the thread is not stretched past 1 %.
    let mut w = suspended(9);
    let p = w.thread.centerline()[25];
    let ev = close_at(&mut w, 0, p - Vector3::new(0.0, 0.0, 0.001));
    assert!(ev.iter().any(|e| matches!(e, EventKind::Capture { .. })), "{ev:?}");
    let n = w.thread.centerline().len();
    for i in [20, 30] {
        w.thread.rod.pinned[i] = true;
    }
    let _ = n;
    w.arms[0].config.max_speed_m_s = 0.02;
    move_to(&mut w, 0, p + Vector3::new(0.0, 0.0, 0.02));
    assert!(w.events.iter().any(|e| matches!(e.kind, EventKind::Slip { cause: SlipCause::Pulled, .. })), "{:?}", w.events);
    assert!(!w.holds(0));
    assert!(w.thread.rod.max_strain() < 0.01, "the thread did not stretch past 1 %: {}", w.thread.rod.max_strain());
}

#[test]
fn a_pull_along_the_thread_slides_it_through_the_jaw() {
    // Clamped near a pinned end, pulled away along the thread's axis: the thread slides
    // through the jaw (the held point moves along the thread) instead of stretching.
    let mut w = suspended(13);
    let n = w.thread.centerline().len();
    let p = w.thread.centerline()[n - 8];
    close_at(&mut w, 0, p - Vector3::new(0.0, 0.0, 0.002));
    let first = w.held_particles(0);
    assert!(!first.is_empty(), "{:?}", w.events);
    w.arms[0].config.max_speed_m_s = 0.02;
    move_to(&mut w, 0, p + Vector3::new(-0.01, 0.0, 0.0));
    let now = w.held_particles(0);
    assert!(w.thread.rod.max_strain() < 0.02, "strain {}", w.thread.rod.max_strain());
    assert!(now.is_empty() || now[0] + 3 <= first[0] || now[0] >= first[0] + 3, "the thread slid through the jaw: {first:?} -> {now:?}");
}

#[test]
fn overlapping_strands_are_caught_together() {
    let mut w = World::new(scene(0.2, looped(0.012)), 6);
    w.run_for(0.4);
    let (i, j) = crossing(&w);
    let c = w.thread.centerline();
    let (lo, hi) = if c[i].z < c[j].z { (c[i], c[j]) } else { (c[j], c[i]) };
    assert!(hi.z - lo.z > 1.5 * w.thread.radius_m, "upper strand rests on the lower one");
    let at = Vector3::new((lo.x + hi.x) / 2.0, (lo.y + hi.y) / 2.0, lo.z - 0.0003);
    let ev = close_at(&mut w, 1, at);
    assert!(ev.iter().any(|e| matches!(e, EventKind::Capture { strands: 2, .. })), "{ev:?}");
}

#[test]
fn closing_into_the_tissue_is_a_pinch() {
    let mut w = World::new(scene(0.1, straight(0.1, 0.0003)), 7);
    w.run_for(0.1);
    let p = w.thread.centerline()[30];
    let ev = close_at(&mut w, 0, p - Vector3::new(0.0, 0.0, 0.002));
    let pinch = ev.iter().find_map(|e| if let EventKind::Pinch { depth_m, .. } = e { Some(*depth_m) } else { None });
    assert!(pinch.is_some_and(|d| d > 0.0015), "{ev:?}");
    // The blades pressed 2 mm into the tissue: a tool–tissue contact with its depth.
    assert!(w.events.iter().any(|e| matches!(e.kind, EventKind::ToolTissue { depth_m, .. } if depth_m > 0.0015)), "{:?}", w.events);
}

#[test]
fn a_jaw_closed_on_the_thread_stops_at_a_few_degrees() {
    let mut w = suspended(9);
    let p = w.thread.centerline()[25];
    let ev = close_at(&mut w, 0, p - Vector3::new(0.0, 0.0, 0.001));
    assert!(ev.iter().any(|e| matches!(e, EventKind::Capture { .. })), "{ev:?}");
    assert!(!ev.iter().any(|e| matches!(e, EventKind::Pinch { .. })), "{ev:?}");
    let held = w.arms[0].jaw_rad;
    // 2·asin(r_thread / r) for the thread r from the pivot: below 6° beyond 3 mm (the robot's
    // jaw_holds takes a jaw stopped wider for tissue)
    assert!(held > 0.0 && held < 6f64.to_radians(), "the jaw holds the thread at {:.1}°", held.to_degrees());
}

#[test]
fn a_tool_driven_into_the_tissue_is_an_event_with_its_depth() {
    let mut w = World::new(scene(0.1, straight(0.1, 0.0003)), 10);
    let a = &mut w.arms[1];
    a.config.reach_m = 10.0;
    a.setpoint = downward_gripper(Vector3::new(0.05, 0.05, 0.01));
    a.tip = a.setpoint;
    move_to(&mut w, 1, Vector3::new(0.05, 0.05, -0.003));
    let ev: Vec<_> = w.events.iter().filter(|e| matches!(e.kind, EventKind::ToolTissue { .. })).collect();
    assert_eq!(ev.len(), 1, "one contact, one event: {ev:?}");
    let EventKind::ToolTissue { depth_m, .. } = ev[0].kind else { unreachable!() };
    assert!((depth_m - 0.003).abs() < 0.0006, "depth {depth_m}");
}

#[test]
fn thread_pulled_over_the_tissue_keeps_its_length_and_does_not_fly() {
    // Grasp 3 cm from the needle and lift 4 cm: the tail slides over the tissue (friction),
    // the needle is dragged; the thread stays within 1 % of its length and below the jaw.
    let mut w = World::new(scene(0.2, straight(0.2, 0.0003)), 8);
    w.run_for(0.2);
    let p = w.thread.centerline()[15];
    let ev = close_at(&mut w, 0, p - Vector3::new(0.0, 0.0, 0.0005));
    assert!(ev.iter().any(|e| matches!(e, EventKind::Capture { .. })), "{ev:?}");
    let drag0 = w.needle_drag_m;
    move_to(&mut w, 0, p + Vector3::new(0.0, 0.0, 0.04));
    w.run_for(1.0);
    let rest = w.thread.rest_length();
    assert!(((w.thread.length() - rest) / rest).abs() < 0.01, "length {} vs {rest}", w.thread.length());
    let jaw_z = w.arms[0].tip.translation.z;
    let top = w.thread.centerline().iter().map(|p| p.z).fold(f64::NEG_INFINITY, f64::max);
    // A stiff suture lifted at one point while friction holds its tail bends up into an arch
    // beside the jaw (an elastica), but not far.
    assert!(top < jaw_z + 0.02, "thread at {top} above the jaw at {jaw_z}");
    assert!(w.thread.max_speed() < 0.05, "still whipping at {} m/s", w.thread.max_speed());
    assert!(w.needle_drag_m - drag0 > 0.002, "the needle was dragged {} m", w.needle_drag_m - drag0);
}

#[test]
fn a_jaw_closed_on_the_needle_holds_it() {
    let mut w = World::new(scene(0.1, straight(0.1, 0.0005)), 11);
    w.run_for(0.4);
    // The middle of the arc, the jaw across the wire.
    let k = w.needle.samples.len() / 2;
    let p = w.needle.point(k);
    // the wire 1.5 mm inside the jaw: the tips 1.1 mm into the tissue, as when picking a needle
    // up from tissue
    let ev = close_at(&mut w, 0, p - Vector3::new(0.0, 0.0, 0.0015));
    assert!(ev.iter().any(|e| matches!(e, EventKind::NeedleGrasp { .. })), "{ev:?}");
    assert!(w.needle.held.is_some());
    let held_at = w.arms[0].tip.inverse() * nalgebra::Point3::from(w.needle.point(k));
    move_to(&mut w, 0, p + Vector3::new(0.0, 0.0, 0.03));
    let now = w.arms[0].tip.inverse() * nalgebra::Point3::from(w.needle.point(k));
    assert!((now - held_at).norm() < 1e-9, "the needle moves with the jaw");
    assert!(w.needle.point(k).z > 0.02);
    assert!(!w.needle.in_contact);
}

#[test]
fn a_jaw_closing_on_a_needle_the_other_jaw_holds_takes_it_over() {
    // jaw 0 lifts the needle by the middle of its arc; jaw 1 closes on it near the tip: the
    // later grip holds it (a regrasp), and jaw 0 opening afterwards lets nothing fall
    let mut w = World::new(scene(0.1, straight(0.1, 0.0005)), 11);
    w.run_for(0.4);
    let n = w.needle.samples.len();
    let p = w.needle.point(n / 2);
    close_at(&mut w, 0, p - Vector3::new(0.0, 0.0, 0.0015));
    move_to(&mut w, 0, p + Vector3::new(0.0, 0.0, 0.03));
    w.run_for(0.5);
    assert_eq!(w.needle.held.map(|(a, _)| a), Some(0));
    let k = 7 * n / 8;
    let q = w.needle.point(k);
    let ev = close_at(&mut w, 1, q - Vector3::new(0.0, 0.0, 0.0015));
    assert!(ev.iter().any(|e| matches!(e, EventKind::NeedleGrasp { .. })), "{ev:?}");
    assert_eq!(w.needle.held.map(|(a, _)| a), Some(1), "the later grip holds the needle");
    // jaw 0 opens: no release of the needle, and its jaw is no longer stopped
    let before = w.events.len();
    w.arms[0].start_jaw(0.8);
    run_until_idle(&mut w, 0);
    assert!(!w.events[before..].iter().any(|e| matches!(e.kind, EventKind::Release { needle: true, .. })));
    assert!(w.arms[0].stop_rad.is_none());
    assert_eq!(w.needle.held.map(|(a, _)| a), Some(1));
    let held_at = w.arms[1].tip.inverse() * nalgebra::Point3::from(w.needle.point(k));
    move_to(&mut w, 1, q + Vector3::new(0.0, 0.01, 0.01));
    let now = w.arms[1].tip.inverse() * nalgebra::Point3::from(w.needle.point(k));
    assert!((now - held_at).norm() < 1e-9, "the needle moves with jaw 1");
}

#[test]
fn narrowing_an_open_jaw_is_no_close_on_nothing() {
    let mut w = World::new(scene(0.1, straight(0.1, 0.0005)), 11);
    w.run_for(0.2);
    let a = &mut w.arms[0];
    a.config.reach_m = 10.0;
    a.setpoint = downward_gripper(Vector3::new(0.05, 0.05, 0.03));
    a.tip = a.setpoint;
    a.jaw_rad = 1.0;
    a.jaw_target_rad = 1.0;
    let before = w.events.len();
    w.arms[0].start_jaw(0.7);
    run_until_idle(&mut w, 0);
    assert!(!w.events[before..].iter().any(|e| matches!(e.kind, EventKind::EmptyClose { .. })), "60° → 40°: still open");
    w.arms[0].start_jaw(-0.3);
    run_until_idle(&mut w, 0);
    // the event says where the thread was left: the jaw at (0.05, 0.05, 0.03), the thread
    // along the x axis on the tissue, some 58 mm away
    let missed = w.events[before..].iter().find_map(|e| match e.kind {
        EventKind::EmptyClose { thread_distance_m, thread_jaw_local_m, .. } => Some((thread_distance_m, thread_jaw_local_m)),
        _ => None,
    });
    // and the needle's wire: no farther than its nearest sample, as far as its local point
    let wire = w.events[before..].iter().find_map(|e| match e.kind {
        EventKind::EmptyClose { needle_distance_m, needle_jaw_local_m, .. } => Some((needle_distance_m, needle_jaw_local_m)),
        _ => None,
    });
    let (Some(dn), Some(ln)) = wire.expect("closed on nothing") else { panic!("no needle position in the event: {wire:?}") };
    let tip_now = w.arms[0].tip.translation.vector;
    let nearest_sample = w.needle.points().iter().map(|p| (p - tip_now).norm()).fold(f64::INFINITY, f64::min);
    assert!(dn <= nearest_sample + 1e-9 && dn > 0.0, "{dn} against the nearest sample's {nearest_sample}");
    assert!((Vector3::from(ln).norm() - dn).abs() < 1e-9, "the needle's local point is as far from the tips: {ln:?}");
    let (Some(d), Some(local)) = missed.expect("closed on nothing") else { panic!("no thread position in the event: {missed:?}") };
    let tip = w.arms[0].tip.translation.vector;
    let nearest = w.thread.rod.x.iter().map(|p| (p - tip).norm()).fold(f64::INFINITY, f64::min);
    assert!((d - nearest).abs() < 1e-9 && d > 0.01, "{d} against {nearest}");
    assert!((Vector3::from(local).norm() - d).abs() < 1e-9, "the local point is as far from the tips: {local:?}");
}

#[test]
fn a_thread_under_gauze_catches_when_lifted() {
    // A gauze sheet 2 mm above the tissue lies over the middle of the thread; lifting the
    // thread's far end pulls the covered part up against the gauze, which holds it down.
    let mut s = scene(0.12, straight(0.12, 0.0003));
    s.gauze.push(GauzeConfig { center_m: [0.02, 0.0], size_m: [0.03, 0.03], yaw_rad: 0.0, lift_m: 0.002 });
    let mut w = World::new(s, 12);
    w.run_for(0.3);
    let n = w.thread.centerline().len();
    let p = w.thread.centerline()[n - 3];
    let ev = close_at(&mut w, 0, p - Vector3::new(0.0, 0.0, 0.0005));
    assert!(ev.iter().any(|e| matches!(e, EventKind::Capture { .. })), "{ev:?}");
    move_to(&mut w, 0, p + Vector3::new(0.0, 0.0, 0.03));
    let under: Vec<_> = w.thread.centerline().iter().filter(|q| q.x > 0.01 && q.x < 0.03 && q.y.abs() < 0.01).collect();
    assert!(!under.is_empty());
    for q in under {
        assert!(q.z < 0.002, "the thread under the gauze stays under it: {q:?}");
    }
}

/// Every shipped scene comes to rest after loading: no particle or needle speeds up, the
/// thread keeps its length, and the needle stays on its swage (the generated setups' arches,
/// props and bumps, with friction, were where an implicit step could gain energy).
#[test]
fn the_shipped_scenes_settle_without_gaining_energy() {
    for name in ["easy-7", "medium-7", "hard-7", "occlusion-7", "default"] {
        let path = format!("{}/../scenes/{name}.yaml", env!("CARGO_MANIFEST_DIR"));
        let s = SceneConfig::from_file(std::path::Path::new(&path)).unwrap();
        let steps = (1.2 / s.sim.dt_s) as usize;
        let mut w = World::new(s, 7);
        let (mut fastest, mut strain, mut gap) = (0.0f64, 0.0f64, 0.0f64);
        for _ in 0..steps {
            w.step();
            fastest = fastest.max(w.thread.max_speed());
            strain = strain.max(w.thread.rod.max_strain());
            gap = gap.max((w.thread.rod.x[0] - w.needle.swage()).norm());
        }
        eprintln!("{name}: fastest {fastest:.4} m/s, strain {strain:.5}, swage gap {:.3} mm", gap * 1e3);
        assert!(strain < 0.02, "{name}: strain {strain:.4}");
        assert!(gap < 1e-3, "{name}: the swage parted by {:.2} mm", gap * 1e3);
        assert!(fastest < 0.5, "{name}: a thread point reached {fastest:.3} m/s while settling");
        assert!(w.thread.max_speed() < 0.01, "{name}: still moving at {:.4} m/s after {:.1} s", w.thread.max_speed(), w.time_s);
        assert!(w.needle.v.norm() < 0.01 && w.needle.w.norm() < 0.5, "{name}: the needle still moves: v {:.4} m/s, w {:.3} rad/s", w.needle.v.norm(), w.needle.w.norm());
    }
}

/// Grasps a 30 cm thread lying on the tissue 2 cm from the needle and pulls it 6 cm along itself
/// away from the tail, then lifts it 3 cm: the thread comes along as a whole. Returns the world.
fn pull_along(sleep: bool) -> World {
    let mut s = scene(0.3, straight(0.3, 0.0003));
    s.sim.sleep = sleep;
    let mut w = World::new(s, 4);
    w.run_for(0.6);
    let p = w.thread.centerline()[10];
    let ev = close_at(&mut w, 0, p - Vector3::new(0.0, 0.0, 0.0005));
    assert!(ev.iter().any(|e| matches!(e, EventKind::Capture { .. })), "{ev:?}");
    move_to(&mut w, 0, p + Vector3::new(-0.06, 0.0, 0.002));
    move_to(&mut w, 0, p + Vector3::new(-0.06, 0.0, 0.03));
    w.run_for(0.5);
    w
}

#[test]
fn particles_asleep_on_the_tissue_are_dragged_along_as_if_awake() {
    // Sleeping particles are fixed in the solve; they must wake when static friction could no
    // longer hold them, so a pulled thread drags its resting tail instead of being anchored
    // by it: the tail ends where it ends with sleeping off, within a millimetre.
    let mut quiet = World::new({ let mut s = scene(0.3, straight(0.3, 0.0003)); s.sim.sleep = true; s }, 4);
    quiet.run_for(0.6);
    let n = quiet.thread.centerline().len();
    assert!(quiet.particle_sleep.sleeping() > n * 9 / 10 || quiet.asleep, "{} of {n} particles asleep at rest", quiet.particle_sleep.sleeping());
    let awake = pull_along(false);
    let asleep = pull_along(true);
    let (a, b) = (awake.thread.centerline(), asleep.thread.centerline());
    let tail = (a[n - 1] - b[n - 1]).norm();
    let worst = a.iter().zip(b).map(|(p, q)| (p - q).norm()).fold(0.0, f64::max);
    eprintln!("tail moved {:.1} mm awake, {:.1} mm with sleeping; largest difference {:.2} mm; {} asleep at the end",
        (a[n - 1] - Vector3::new(0.26, 0.0, 0.0)).norm() * 1e3, (b[n - 1] - Vector3::new(0.26, 0.0, 0.0)).norm() * 1e3, worst * 1e3, asleep.particle_sleep.sleeping());
    assert!(a[n - 1].x < 0.26 - 0.03, "the tail was not dragged with sleeping off: {:?}", a[n - 1]);
    assert!(tail < 0.001, "the tail ends {:.2} mm apart with and without sleeping", tail * 1e3);
    assert!(worst < 0.002, "the thread differs by up to {:.2} mm with sleeping", worst * 1e3);
}
