//! `thread_in_jaw` on the simulated dVRK, against ground truth: after a grasp and the circular
//! lift, the images show one strand through the jaw that holds it (the simulator's capture:
//! one strand); after the thread is released and the jaw closed again in the air away from it,
//! none (`empty_grasp`). (Two strands caught together do not happen on the example scenes: the
//! count itself is tested in `reel_perception::jaw_crossings`.)

use reel_engine::{Status, Value, tree_from_str};
use reel_sim::SimRobot;

mod common;
use common::{Failures, GRASP_STEPS, registry_on, scene};

fn int(tree: &reel_engine::Tree, key: &str) -> Option<i64> {
    let bb = tree.blackboard();
    match bb.find(key).and_then(|k| bb.get(k)) {
        Some(Value::Int(i)) => Some(i),
        _ => None,
    }
}

#[tokio::test(flavor = "current_thread")]
async fn the_images_show_one_strand_through_the_lifted_jaw_and_none_once_it_let_go() {
    let sim = SimRobot::from_scene_file(scene("easy-7.yaml"), 0).expect("scene");
    let reg = registry_on(&sim);
    let lift = "      - jaw_holds: {arm: \"{arm}\"}\n      - circular_lift: {arm: \"{arm}\", thread: \"{thread}\", tissue: \"{tissue}\"}\n      - jaw_holds: {arm: \"{arm}\"}\n";
    let src = format!("trees:\n  t:\n    sequence:\n{GRASP_STEPS}{lift}      - thread_in_jaw: {{arm: \"{{arm}}\", strands: \"{{strands}}\", crossings: \"{{crossings}}\"}}\n");
    let mut tree = tree_from_str(&src, &reg).unwrap();
    let failures = Failures::watch(&mut tree);
    assert_eq!(tree.run().await.unwrap().status, Status::Success, "{:?}", failures.lock().unwrap());
    let truth = sim.ground_truth().unwrap();
    let held: usize = truth.arms.iter().map(|a| a.held_particles.len()).sum();
    assert!(held > 0, "the simulator: the thread is held");
    assert_eq!(int(&tree, "strands"), Some(1), "crossings {:?}", int(&tree, "crossings"));

    // let go, move 20 mm up in the image and towards the camera, away from the thread, and
    // close in the air: nothing through the jaw. (Backing off towards the camera alone left
    // the jaw over the thread lying along the image rows 26 mm behind it, whose depth the
    // views cannot tell there: it counted as a crossing; docs/perception.md.)
    let arm = match tree.blackboard().find("arm").and_then(|k| tree.blackboard().get(k)) {
        Some(Value::Str(s)) => s.to_string(),
        other => panic!("arm: {other:?}"),
    };
    let src = format!(
        "trees:\n  t:\n    sequence:\n      - open_jaw: {{arm: {arm}}}\n      - move_arm_by: {{arm: {arm}, offset: [0, -20mm, -20mm]}}\n      - wait: {{duration: 2s}}\n      - close_jaw: {{arm: {arm}}}\n      - failure_reason:\n          code: \"{{why}}\"\n          child:\n            thread_in_jaw: {{arm: {arm}, strands: \"{{strands}}\", crossings: \"{{crossings}}\"}}\n"
    );
    let mut after = tree_from_str(&src, &reg).unwrap();
    let status = after.run().await.unwrap().status;
    assert_eq!(status, Status::Failure, "strands {:?}, crossings {:?}", int(&after, "strands"), int(&after, "crossings"));
    let bb = after.blackboard();
    let why = match bb.find("why").and_then(|k| bb.get(k)) {
        Some(Value::Str(s)) => s.to_string(),
        other => panic!("why: {other:?}"),
    };
    assert_eq!(why, "empty_grasp");
    assert!(sim.ground_truth().unwrap().arms.iter().all(|a| a.held_particles.is_empty()), "the simulator: nothing held");
}
