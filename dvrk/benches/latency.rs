//! Loopback latency of the dVRK backend through a real ROS master (`cargo bench -p reel-dvrk
//! --bench latency`): the command-to-busy round trip (move_cp published by the backend →
//! the arm's busy operating_state received) and the age of measured_cp samples when the
//! backend sees them (receive time − header stamp), median and p99, against the rospy fake
//! PSM (a C++ dVRK answers at least as fast). Figures, not assertions. Under `cargo test`
//! it only says how to run it.

#[path = "../tests/support/mod.rs"]
mod support;

use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use reel_dvrk::{DvrkConfig, DvrkRobot};
use reel_robot::{Arm, ArmId};

fn percentile(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[((v.len() as f64 - 1.0) * p).round() as usize]
}

fn report(name: &str, v: &mut [f64]) {
    let (m, p99) = (percentile(v, 0.5), percentile(v, 0.99));
    println!("{name}: median {:.3} ms, p99 {:.3} ms ({} samples)", m * 1e3, p99 * 1e3, v.len());
}

fn main() {
    if !std::env::args().any(|a| a == "--bench") {
        println!("latency: a benchmark; run it with `cargo bench -p reel-dvrk --bench latency`");
        return;
    }
    let master = support::Master::start();
    let _psm1 = support::FakePsm::start(&master, "L1", "normal", &[]);
    let _psm2 = support::FakePsm::start(&master, "L2", "normal", &[]);
    support::set_env(&master);
    let cfg = DvrkConfig::from_file(support::write_config(&master, "/L1", "/L2", "")).expect("config");
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().expect("runtime");
    rt.block_on(async {
        let robot = DvrkRobot::connect(&cfg).await.expect("connect");
        let arm = robot.dvrk_arm(ArmId::Psm1).clone();
        arm.enable().await.expect("enable");
        arm.home().await.expect("home");
        let mut busy = Vec::new();
        for i in 0..200 {
            let mut goal = arm.measured_cp().expect("measured_cp");
            goal.translation.vector.x += if i % 2 == 0 { 0.001 } else { -0.001 };
            let feed = arm.feed().clone();
            let t0 = Instant::now();
            arm.move_cp(goal).await.expect("move_cp");
            if let Some(b) = feed.read(|f| f.last_busy) {
                // The first busy after the command.
                busy.push(b.saturating_duration_since(t0).as_secs_f64());
            }
        }
        let mut ages = Vec::new();
        let mut rx = arm.feed().subscribe();
        let mut last = 0.0;
        let end = Instant::now() + Duration::from_secs(5);
        while ages.len() < 400 && Instant::now() < end {
            let _ = rx.changed().await;
            let stamp = arm.feed().read(|f| f.measured_cp.map(|s| s.stamp_s)).unwrap_or(0.0);
            if stamp > last {
                last = stamp;
                let now = SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_secs_f64()).unwrap_or(0.0);
                ages.push(now - stamp);
            }
        }
        report("command-to-busy round trip (move_cp → busy)", &mut busy);
        report("measured_cp age when seen", &mut ages);
    });
}
