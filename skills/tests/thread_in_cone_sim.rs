//! `thread_in_cone` on the simulated dVRK, against ground truth: after the grasp, the circular
//! lift and the lengthening on medium-7, the thread point it reports 30 mm below the holder
//! lies on the true hanging thread, and its verdict agrees with the cone's radius it reports.
//! (On easy-7 the hanging thread is not reconstructed reliably at those depths: the node then
//! fails with `perception`, as fishing's look there falls back on the plan.)

use reel_engine::{Status, Value, tree_from_str};
use reel_sim::SimRobot;

mod common;
use common::{Failures, GRASP_STEPS, registry_on, scene};

fn float(tree: &reel_engine::Tree, key: &str) -> f64 {
    let bb = tree.blackboard();
    match bb.find(key).and_then(|k| bb.get(k)) {
        Some(Value::Float(x)) => x,
        other => panic!("{key}: {other:?}"),
    }
}

#[tokio::test(flavor = "current_thread")]
async fn the_hanging_thread_is_found_where_it_hangs_and_judged_against_the_cone() {
    let sim = SimRobot::from_scene_file(scene("medium-7.yaml"), 0).expect("scene");
    let reg = registry_on(&sim);
    let steps = "      - jaw_holds: {arm: \"{arm}\"}\n      - circular_lift: {arm: \"{arm}\", thread: \"{thread}\", tissue: \"{tissue}\"}\n      - lengthen: {arm: \"{arm}\", tissue: \"{tissue}\", distance: 40mm, h_workspace: 60mm}\n      - jaw_holds: {arm: \"{arm}\"}\n";
    let check = "      - failure_reason:\n          code: \"{why}\"\n          child:\n            thread_in_cone: {arm: \"{arm}\", tissue: \"{tissue}\", depth: 30mm, point: \"{point}\", radial: \"{radial}\", allowed: \"{allowed}\"}\n";
    let src = format!("trees:\n  t:\n    sequence:\n{GRASP_STEPS}{steps}{check}");
    let mut tree = tree_from_str(&src, &reg).unwrap();
    let failures = Failures::watch(&mut tree);
    let status = tree.run().await.unwrap().status;
    let bb = tree.blackboard();
    let why = match bb.find("why").and_then(|k| bb.get(k)) {
        Some(Value::Str(s)) => s.to_string(),
        _ => String::new(),
    };
    assert!(status == Status::Success || why == "cone_escape", "{status:?} {why:?}: {:?}", failures.lock().unwrap());
    let (radial, allowed) = (float(&tree, "radial"), float(&tree, "allowed"));
    assert_eq!(status == Status::Success, radial <= allowed, "radial {radial}, allowed {allowed}");
    assert!((allowed - 0.030 * 15f64.to_radians().tan()).abs() < 0.5e-3, "the cone's radius about 30 mm down: {allowed}");
    let point = match bb.find("point").and_then(|k| bb.get(k)) {
        Some(Value::Pose(p)) => nalgebra::Vector3::from(p.xyz_m),
        other => panic!("point: {other:?}"),
    };
    let truth = sim.ground_truth().unwrap();
    let off = truth.centerline_camera_m.iter().map(|c| (nalgebra::Vector3::from(*c) - point).norm()).fold(f64::INFINITY, f64::min);
    eprintln!("medium-7: the thread 30 mm below the holder {:.1} mm from the cone's axis (radius {:.1} mm), {:.2} mm from the true thread", radial * 1e3, allowed * 1e3, off * 1e3);
    assert!(off < 2e-3, "the reported point is {:.2} mm from the true thread", off * 1e3);
}
