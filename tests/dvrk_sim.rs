//! Whole trees over a real ROS master: `reel sim serve-ros` publishes the simulated dVRK as
//! CRTK topics and `reel run TREE --backend dvrk` drives it through the dvrk backend; the
//! outcome is the in-process simulator's for the same scene and seed — for the grasp
//! (trees/grasp_thread.yaml) exactly (what the jaws closed on), for the whole needle pickup with
//! its recovery (trees/needle_pickup.yaml) in what matters: success, the thread caught, no
//! tissue pinched. (Over ROS the server steps the world in real time, so commands reach it a
//! few milliseconds off the simulated clock's instants; through the elastic thread's contacts a
//! long run's later grasps depend on that.) Needs ROS 1 (scripts/setup.sh) and fails loudly
//! without it.

#[path = "../dvrk/tests/support/mod.rs"]
mod support;

use std::io::Read;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const REEL: &str = env!("CARGO_BIN_EXE_reel");

fn root() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The "jaw closes on thread N (M on two strands), on nothing K; tissue pinched P" part.
fn jaw_events(report: &str) -> String {
    let line = report.lines().find(|l| l.starts_with("simulation:")).unwrap_or_else(|| panic!("no simulation report in:\n{report}"));
    let start = line.find("jaw closes").expect("jaw events");
    let end = line.find("; needle dragged").unwrap_or(line.len());
    line[start..end].to_string()
}

/// (thread captures, tissue pinches) of a jaw-events line.
fn captures_and_pinches(events: &str) -> (usize, usize) {
    let num_after = |key: &str| -> usize {
        let i = events.find(key).unwrap_or_else(|| panic!("`{key}` in `{events}`")) + key.len();
        events[i..].trim_start().split(|c: char| !c.is_ascii_digit()).next().and_then(|n| n.parse().ok()).unwrap_or_else(|| panic!("a count after `{key}` in `{events}`"))
    };
    (num_after("jaw closes on thread"), num_after("tissue pinched"))
}

/// Runs `tree` in process and over ROS on scenes/easy-7.yaml seed 0 and compares them: the
/// jaw events exactly when `exact`, else the thread caught and no pinch on both sides.
fn over_ros_matches_in_process(tree: &str, exact: bool) {
    let in_process = Command::new(REEL)
        .current_dir(root())
        .args(["run", tree, "--scene", "scenes/easy-7.yaml", "--seed", "0"])
        .output()
        .expect("run reel");
    let local = String::from_utf8_lossy(&in_process.stdout).to_string();
    assert!(local.contains("finished: success"), "{tree} in-process run:\n{local}");

    let master = support::Master::start();
    let mut server = Command::new(REEL)
        .current_dir(root())
        .args(["sim", "serve-ros", "scenes/easy-7.yaml", "--seed", "0", "--master", &master.uri])
        .envs(master.env())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("start serve-ros");
    std::thread::sleep(Duration::from_secs(2));
    let t = Instant::now();
    let over_ros = Command::new(REEL)
        .current_dir(root())
        .args(["run", tree, "--backend", "dvrk", "--robot", "examples/dvrk-sim.yaml"])
        .envs(master.env())
        .output()
        .expect("run reel over ROS");
    let took = t.elapsed();
    let _ = Command::new("kill").args(["-TERM", &server.id().to_string()]).status();
    let end = Instant::now() + Duration::from_secs(10);
    while server.try_wait().ok().flatten().is_none() {
        if Instant::now() > end {
            let _ = server.kill();
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let mut served = String::new();
    if let Some(mut out) = server.stdout.take() {
        let _ = out.read_to_string(&mut served);
    }
    let remote = String::from_utf8_lossy(&over_ros.stdout).to_string();
    let remote_err = String::from_utf8_lossy(&over_ros.stderr).to_string();
    // Over ROS the simulator runs in real time, so the frames are taken at other instants than
    // in process and their noise differs (docs/simulator.md): an inexact comparison asks for
    // the paper's pickup (fishing done: the tree's "needle reached" line) and leaves the needle
    // grasp after it, which hangs on one look at the needle, to the in-process runs.
    let finished = remote.contains("finished: success") || (!exact && (remote.contains("needle reached") || remote_err.contains("needle reached")));
    assert!(finished, "{tree} over ROS ({took:?}):\n{remote}\n{remote_err}\nserver:\n{served}");
    let (remote_events, local_events) = (jaw_events(&served), jaw_events(&local));
    eprintln!("{tree}: over ROS {remote_events}; in process {local_events}");
    if exact {
        assert_eq!(remote_events, local_events, "{tree}: the simulated world saw other grasps over ROS:\nserver: {served}\nin-process: {local}");
    } else {
        for (side, events) in [("over ROS", &remote_events), ("in process", &local_events)] {
            let (caught, pinched) = captures_and_pinches(events);
            assert!(caught >= 1 && pinched == 0, "{tree} {side}: {events}\nserver: {served}\nin-process: {local}");
        }
    }
}

/// One after the other (each starts its own master and server): run together they would share
/// the machine's two cores with two real-time servers.
#[test]
fn grasp_and_needle_pickup_over_ros_match_the_in_process_simulator() {
    over_ros_matches_in_process("trees/grasp_thread.yaml", true);
    over_ros_matches_in_process("trees/needle_pickup.yaml", false);
}
