//! Needle location on the simulated dVRK's renders against the simulator's ground truth
//! (docs/perception.md, Needle): each scene is rendered, its thread reconstructed with
//! config/reconstruct-sim.yaml, the needle located near the thread's needle end, and the swage,
//! tip and radius compared with the simulator's needle (`NeedleTruth`).

mod common;

use std::time::Instant;

use nalgebra::Vector3;
use reel_perception::{NeedleError, Reconstructor, ThreadHints};
use reel_sim::SimRobot;
use reel_sim::generate::{Setup, generate};
use reel_sim::render::{ID_NEEDLE, Renderer, View};
use reel_sim::scene::SceneConfig;

/// What one scene gave.
struct Outcome {
    name: String,
    /// Whether the needle's swage end shows in both views (a needle pixel within 2 px of it).
    swage_visible: bool,
    /// Needle pixels in the left view.
    needle_px: usize,
    /// Errors (mm, %), or why the needle was not located.
    result: Result<Errors, String>,
    /// The failure was a clean `needle_not_found` (not found, too few matches, no circle).
    not_found: bool,
}

struct Errors {
    swage_mm: f64,
    tip_mm: f64,
    centre_mm: f64,
    radius_pct: f64,
    thread_end_mm: f64,
    ms: f64,
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

/// Whether a needle pixel lies within 2 px of camera-frame point `p` in `view` (right view:
/// the eye `baseline` to the right).
fn needle_near(view: &View, fx: f64, cx: f64, cy: f64, p: Vector3<f64>) -> bool {
    let (u, v) = (fx * p.x / p.z + cx, fx * p.y / p.z + cy);
    (-2..=2).any(|dy: i32| {
        (-2..=2).any(|dx: i32| {
            let (x, y) = (u.round() as i32 + dx, v.round() as i32 + dy);
            x >= 0 && y >= 0 && (x as usize) < view.width && (y as usize) < view.height && view.id[y as usize * view.width + x as usize] == ID_NEEDLE
        })
    })
}

/// Renders `scene` (settled with `seed`), reconstructs the thread and locates the needle.
fn locate(name: &str, scene: SceneConfig, seed: u64, rec: &Reconstructor) -> Outcome {
    locate_robot(name, &SimRobot::from_scene(scene, seed), rec)
}

/// [`locate`] on a simulator as it is.
fn locate_robot(name: &str, robot: &SimRobot, rec: &Reconstructor) -> Outcome {
    let (frame, truth) = robot.render().expect("render");
    let (left, right) = robot.with_world(|w| Renderer::new(w).render_stereo(w, &[])).expect("views");
    let c = truth.calibration;
    let swage = v3(truth.needle.swage_camera_m);
    let swage_visible = needle_near(&left, c.fx_px, c.cx_px, c.cy_px, swage) && needle_near(&right, c.fx_px, c.cx_px, c.cy_px, swage - Vector3::new(c.baseline_m, 0.0, 0.0));
    let needle_px = left.id.iter().filter(|&&i| i == ID_NEEDLE).count();
    let calib = reel_skills::nodes::robot_adapters::calibration(&truth.calibration);
    let pair = reel_skills::nodes::robot_adapters::stereo_pair(&frame).expect("pair");
    if let Ok(dir) = std::env::var("REEL_NEEDLE_DUMP") {
        let _ = std::fs::write(format!("{dir}/{}.png", name.replace(' ', "_")), reel_sim::render::encode_png(&frame.left).unwrap());
    }
    let mut out = Outcome { name: name.to_string(), swage_visible, needle_px, result: Err(String::new()), not_found: false };
    let thread = match rec.reconstruct_thread(&pair, &calib, &ThreadHints::default()) {
        Ok(t) => t,
        Err(e) => {
            out.result = Err(format!("thread: {e}"));
            return out;
        }
    };
    let t0 = Instant::now();
    let est = rec.locate_needle(&pair, &calib, &thread);
    let ms = t0.elapsed().as_secs_f64() * 1e3;
    out.result = match est {
        Ok(n) => Ok(Errors {
            swage_mm: (n.swage_m - swage).norm() * 1e3,
            tip_mm: (n.tip_m - v3(truth.needle.tip_camera_m)).norm() * 1e3,
            centre_mm: (n.centre_m - v3(truth.needle.pose_camera.translation_m)).norm() * 1e3,
            radius_pct: (n.radius_m / truth.needle.radius_m - 1.0) * 100.0,
            thread_end_mm: n.thread_end_distance_m * 1e3,
            ms,
        }),
        Err(e) => {
            out.not_found = matches!(e, NeedleError::NotFound { .. } | NeedleError::TooFewPoints { .. } | NeedleError::DegenerateFit { .. });
            Err(e.to_string())
        }
    };
    out
}

fn print(o: &Outcome) {
    let vis = if o.swage_visible { "swage seen" } else { "swage hidden" };
    match &o.result {
        Ok(e) => eprintln!(
            "{:<14} {vis:<12} {:>5} px  swage {:>5.2} mm  tip {:>5.2} mm  centre {:>5.2} mm  radius {:>+6.1} %  thread end {:>5.2} mm  {:>5.1} ms",
            o.name, o.needle_px, e.swage_mm, e.tip_mm, e.centre_mm, e.radius_pct, e.thread_end_mm, e.ms
        ),
        Err(e) => eprintln!("{:<14} {vis:<12} {:>5} px  failed: {e}", o.name, o.needle_px),
    }
}

/// The four example scenes: where the swage shows in both views, the swage is located within
/// 2 mm and the radius within 15 %. Where it does not (under gauze or a jaw), either the needle
/// is not found, or the arc ends where the needle disappears, so only the circle is held to
/// the bar: the radius within 15 % and the centre within 3 mm.
#[test]
fn the_example_scenes_needle_is_located() {
    let rec = Reconstructor::new(common::sim_perception()).unwrap();
    let mut bad = Vec::new();
    for name in ["easy-7", "medium-7", "hard-7", "occlusion-7"] {
        let scene = SceneConfig::from_file(&common::scene(&format!("{name}.yaml"))).expect("scene");
        let o = locate(name, scene, 7, &rec);
        print(&o);
        match (&o.result, o.swage_visible) {
            (Ok(e), true) if e.swage_mm > 2.0 || e.radius_pct.abs() > 15.0 => bad.push(format!("{name}: swage {:.2} mm, radius {:+.1} %", e.swage_mm, e.radius_pct)),
            (Ok(e), false) if e.centre_mm > 3.0 || e.radius_pct.abs() > 15.0 => bad.push(format!("{name} (swage hidden): centre {:.2} mm, radius {:+.1} %", e.centre_mm, e.radius_pct)),
            (Err(e), true) => bad.push(format!("{name}: {e}")),
            (Err(e), false) if !o.not_found => bad.push(format!("{name} (swage hidden): not a clean `needle not found`: {e}")),
            _ => {}
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

/// Tools in view: psm1's open jaws held 8 mm above the tissue at places around easy-7's needle
/// (beside the swage, the middle of the arc, the tip, over the thread), its shaft's highlight
/// and its light-grey jaws in the images. The swage is located within 2 mm wherever it shows
/// and the tool hides less than half of the needle; where it hides more (beside the swage the
/// shaft, close to the camera, covers four fifths of it) the failure is a clean
/// `needle_not_found`. Where the jaws hide the tip, the arc ends at them (the tip error is
/// printed, not held to a bar).
#[test]
fn tools_beside_the_needle_are_not_taken_for_it() {
    let rec = Reconstructor::new(common::sim_perception()).unwrap();
    let base = SceneConfig::from_file(&common::scene("easy-7.yaml")).expect("scene");
    let world = SimRobot::settled_world(base, 7);
    let (swage, tip) = (world.needle.swage(), world.needle.tip());
    let unoccluded = locate_robot("easy-7", &SimRobot::from_world(world.clone(), 7), &rec).needle_px;
    let mut bad = Vec::new();
    for (what, at) in [("beside the swage", swage + Vector3::new(0.006, 0.0, 0.0)), ("over the arc", 0.5 * (swage + tip) + Vector3::new(0.008, 0.0, 0.0)), ("by the tip", tip + Vector3::new(0.0, 0.006, 0.0)), ("over the thread", swage + Vector3::new(-0.01, -0.004, 0.0))] {
        let mut w = world.clone();
        w.arms[0].tip = reel_sim::arm::downward_gripper(at + Vector3::new(0.0, 0.0, 0.008));
        w.arms[0].jaw_rad = 0.8;
        let robot = SimRobot::from_world(w, 7);
        let o = locate_robot(&format!("easy-7 {what}"), &robot, &rec);
        print(&o);
        let mostly_seen = o.needle_px * 2 > unoccluded;
        match &o.result {
            Ok(e) if o.swage_visible && e.swage_mm > 2.0 => bad.push(format!("{what}: swage {:.2} mm", e.swage_mm)),
            Err(e) if !o.not_found || (o.swage_visible && mostly_seen) => bad.push(format!("{what}: {e}")),
            _ => {}
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

/// The node in a tree on the simulator: `reconstruct` then `locate_needle` on one frame writes
/// the swage pose, the estimate and the radius, and with a recording the picture; where the
/// needle is hidden (occlusion-1 of the generator: under the gauze but for a stub), it fails
/// with `needle_not_found` and the picture says why.
#[tokio::test]
async fn the_node_writes_the_swage_and_fails_cleanly_on_a_hidden_needle() {
    use reel_engine::{PortValue, Status, Value, tree_from_str, value::Shared};
    use reel_robot::SafeRobot;
    use reel_skills::nodes::{SkillContext, register};
    let src = r#"
trees:
  t:
    sequence:
      - capture_stereo: {frame: "{frame}"}
      - reconstruct: {frame: "{frame}", thread: "{thread}", tissue: "{tissue}"}
      - failure_reason:
          code: "{why}"
          child: {locate_needle: {frame: "{frame}", thread: "{thread}", needle_end: "{needle_end}", needle: "{needle}", needle_radius: "{radius}"}}
"#;
    for (name, scene, seed, found) in [("easy-7", SceneConfig::from_file(&common::scene("easy-7.yaml")).unwrap(), 7, true), ("occlusion-1", generate(Setup::Occlusion, 1).unwrap(), 1, false)] {
        let sim = SimRobot::from_scene(scene, seed);
        let truth = sim.ground_truth().unwrap();
        let dir = tempfile::tempdir().unwrap();
        let mut reg = reel_engine::Registry::default();
        register(&mut reg, SkillContext::new(SafeRobot::new(std::sync::Arc::new(sim.clone()))).with_perception(common::sim_perception()).with_recording(dir.path()));
        let mut tree = tree_from_str(src, &reg).unwrap();
        let status = tree.run().await.unwrap().status;
        let bb = tree.blackboard();
        let get = |k: &str| bb.find(k).and_then(|id| bb.get(id));
        assert!(dir.path().join("locate_needle_001.png").is_file(), "{name}: no picture");
        if found {
            assert_eq!(status, Status::Success, "{name}: {:?}", get("why"));
            let Some(Value::Pose(p)) = get("needle_end") else { panic!("{name}: no needle_end") };
            let err = (Vector3::from(p.xyz_m) - v3(truth.needle.swage_camera_m)).norm();
            let est = <Shared<reel_perception::NeedleEstimate> as PortValue>::from_value(&get("needle").unwrap()).unwrap();
            let Some(Value::Float(r)) = get("radius") else { panic!("{name}: no needle_radius: {:?}", get("radius")) };
            eprintln!("{name}: needle_end {:.2} mm from the true swage, radius {:.2} mm (truth {:.2} mm)", err * 1e3, r * 1e3, truth.needle.radius_m * 1e3);
            assert!(err < 2e-3);
            assert!((r - est.radius_m).abs() < 1e-12 && (r / truth.needle.radius_m - 1.0).abs() < 0.15);
        } else {
            assert_eq!(status, Status::Failure, "{name}");
            assert_eq!(get("why").map(|v| v.display()), Some("needle_not_found".to_string()), "{name}");
        }
    }
}

/// Scenes the settings were not chosen on: `reel scene generate --setup S --seed K` for K in
/// 0..10 of every setup (seed 7 is the shipped scene). Prints a line per scene and a summary
/// per setup; run by hand (about a minute in release).
#[test]
#[ignore = "diagnostic: 40 generated scenes"]
fn generated_scenes() {
    let rec = Reconstructor::new(common::sim_perception()).unwrap();
    let seeds: u64 = std::env::var("REEL_SEEDS").ok().and_then(|s| s.parse().ok()).unwrap_or(10);
    let mut summary = Vec::new();
    for setup in Setup::ALL {
        let mut rows = Vec::new();
        for seed in 0..seeds {
            let Ok(scene) = generate(setup, seed) else { continue };
            let o = locate(&format!("{setup}-{seed}"), scene, seed, &rec);
            print(&o);
            rows.push(o);
        }
        let seen: Vec<&Errors> = rows.iter().filter(|o| o.swage_visible).filter_map(|o| o.result.as_ref().ok()).collect();
        let hidden: Vec<&Errors> = rows.iter().filter(|o| !o.swage_visible).filter_map(|o| o.result.as_ref().ok()).collect();
        let failed_seen = rows.iter().filter(|o| o.swage_visible && o.result.is_err()).count();
        let failed_hidden = rows.iter().filter(|o| !o.swage_visible && o.result.is_err()).count();
        let stat = |v: &[&Errors], f: fn(&Errors) -> f64| {
            let mut x: Vec<f64> = v.iter().map(|e| f(e)).collect();
            x.sort_by(f64::total_cmp);
            if x.is_empty() { "-".to_string() } else { format!("median {:.2} max {:.2}", x[x.len() / 2], x[x.len() - 1]) }
        };
        summary.push(format!(
            "{setup:<10} swage seen: {} located, {failed_seen} failed; swage {} mm; |radius| {} %; over 2 mm: {}; swage hidden: {} located, {failed_hidden} not found; time {} ms",
            seen.len(),
            stat(&seen, |e| e.swage_mm),
            stat(&seen, |e| e.radius_pct.abs()),
            seen.iter().filter(|e| e.swage_mm > 2.0).count(),
            hidden.len(),
            stat(&seen.iter().chain(&hidden).copied().collect::<Vec<_>>(), |e| e.ms),
        ));
    }
    eprintln!("\n{}", summary.join("\n"));
}
