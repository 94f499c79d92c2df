//! `reconstruct` with the paper's manual ordering (the `waypoints` and `waypoints_file`
//! ports, docs/method.md §1 step 3) on the simulated dVRK: waypoints taken along the automatic
//! estimate of scenes/easy-7.yaml give the same thread, and the same waypoints reversed turn
//! it round — its needle end is then at the other end — so the waypoints, not the automatic
//! walk, decide the ordering. Bad waypoints are refused with the port named.

use nalgebra::Vector3;
use reel_engine::value::Shared;
use reel_engine::{PortValue, Status, tree_from_str};
use reel_perception::ThreadEstimate;
use reel_sim::SimRobot;

mod common;
use common::{registry_on, scene};

/// Runs `reconstruct` with `extra` ports on a fresh easy-7 and returns the thread, or the
/// failure message.
async fn reconstruct(extra: &str) -> Result<Shared<ThreadEstimate>, String> {
    let sim = SimRobot::from_scene_file(scene("easy-7.yaml"), 0).expect("scene");
    let reg = registry_on(&sim);
    let src = format!("trees:\n  t:\n    sequence:\n      children:\n        - reconstruct: {{thread: \"{{thread}}\", tissue: \"{{tissue}}\"{extra}}}\n");
    let mut tree = tree_from_str(&src, &reg).map_err(|e| e.to_string())?;
    let out = tree.run().await.map_err(|e| e.to_string())?;
    if out.status != Status::Success {
        return Err(format!("{:?}", out.status));
    }
    let bb = tree.blackboard();
    let v = bb.get(bb.find("thread").ok_or("no thread")?).ok_or("no thread")?;
    Shared::<ThreadEstimate>::from_value(&v).ok_or_else(|| "not a thread".to_string())
}

fn positions_m(t: &ThreadEstimate) -> Vec<Vector3<f64>> {
    t.samples.iter().map(|s| s.position * t.unit_to_m.unwrap_or(1.0)).collect()
}

/// Mean distance from each sample of `a` to the nearest of `b` (m).
fn mean_distance(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> f64 {
    a.iter().map(|p| b.iter().map(|q| (p - q).norm()).fold(f64::INFINITY, f64::min)).sum::<f64>() / a.len() as f64
}

#[tokio::test(flavor = "current_thread")]
async fn waypoints_decide_the_ordering_of_the_thread() {
    let auto = reconstruct("").await.expect("the automatic reconstruction");
    // every tenth sample of the automatic estimate, in the left image
    let px: Vec<(f64, f64)> = auto.samples.iter().step_by(10).chain(auto.samples.last()).map(|s| auto.camera.project_left(&s.position)).collect();
    let flat = |pts: &[(f64, f64)]| pts.iter().map(|(u, v)| format!("{u:.1}, {v:.1}")).collect::<Vec<_>>().join(", ");
    let manual = reconstruct(&format!(", waypoints: [{}]", flat(&px))).await.expect("with waypoints");
    let (a, m) = (positions_m(&auto), positions_m(&manual));
    let d = mean_distance(&m, &a);
    eprintln!("easy-7: the thread through the waypoints {:.2} mm from the automatic one, length {:.1} against {:.1} mm", d * 1e3, manual.length * manual.unit_to_m.unwrap_or(1.0) * 1e3, auto.length * auto.unit_to_m.unwrap_or(1.0) * 1e3);
    assert!(d < 1e-3, "{:.2} mm apart", d * 1e3);
    assert!((m[0] - a[0]).norm() < 3e-3, "the same needle end");
    // reversed: the needle end is the automatic estimate's tail end
    let mut back = px.clone();
    back.reverse();
    let reversed = reconstruct(&format!(", waypoints: [{}]", flat(&back))).await.expect("with reversed waypoints");
    let r = positions_m(&reversed);
    assert!((r[0] - a[a.len() - 1]).norm() < 3e-3 && (r[r.len() - 1] - a[0]).norm() < 3e-3, "turned round: {:?} {:?}", r[0], a[a.len() - 1]);
    // the same from a file
    let dir = std::env::temp_dir().join(format!("reel-waypoints-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("easy-7.txt");
    std::fs::write(&file, format!("# easy-7, needle end first\n{}\n", px.iter().map(|(u, v)| format!("{u:.1} {v:.1}")).collect::<Vec<_>>().join("\n"))).unwrap();
    let from_file = reconstruct(&format!(", waypoints_file: \"{}\"", file.display())).await.expect("with a waypoints file");
    assert!(mean_distance(&positions_m(&from_file), &m) < 1e-6, "the file gives the same thread as the list");
    // bad input: the port named, the value said
    let e = reconstruct(", waypoints: [10, 20, 30]").await.unwrap_err();
    assert!(e.contains("`waypoints`") && e.contains("3 values"), "{e}");
    let missing = dir.join("none.txt");
    let e = reconstruct(&format!(", waypoints_file: \"{}\"", missing.display())).await.unwrap_err();
    assert!(e.contains("`waypoints_file`") && e.contains("none.txt"), "{e}");
    let e = reconstruct(&format!(", waypoints: [1, 2, 3, 4], waypoints_file: \"{}\"", file.display())).await.unwrap_err();
    assert!(e.contains("not both"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}
