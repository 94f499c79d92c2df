//! Bad input gets an error naming the file, the field or the topic before any arm moves: a
//! missing topic, a wrong message type, an MD5 mismatch, an unreachable master, a
//! registration that is not a rigid transform.

mod support;

use reel_dvrk::{DvrkConfig, DvrkError, DvrkRobot};
use support::{FakePsm, Master, set_env, write_config};

fn rt() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().unwrap()
}

fn connect_err(cfg: &std::path::Path) -> DvrkError {
    let cfg = DvrkConfig::from_file(cfg).unwrap();
    rt().block_on(DvrkRobot::connect(&cfg)).expect_err("connect must fail")
}

#[test]
fn missing_topic_wrong_type_and_md5_mismatch_name_the_topic_and_field() {
    let master = Master::start();
    set_env(&master);
    let _a = FakePsm::start(&master, "B1", "normal", &[]);
    let _b = FakePsm::start(&master, "B2", "wrong_type", &[]);
    let _c = FakePsm::start(&master, "B3", "wrong_md5", &[]);
    let e = connect_err(&write_config(&master, "/B1", "/NOPE", ""));
    assert!(matches!(e, DvrkError::MissingTopic { .. }), "{e}");
    let s = e.to_string();
    assert!(s.contains("/NOPE/operating_state") && s.contains("arms.psm2.namespace"), "{s}");
    let e = connect_err(&write_config(&master, "/B1", "/B2", ""));
    assert!(matches!(e, DvrkError::WrongType { .. }), "{e}");
    assert!(e.to_string().contains("/B2/measured_cp") && e.to_string().contains("geometry_msgs/PoseStamped"), "{e}");
    let e = connect_err(&write_config(&master, "/B3", "/B1", ""));
    assert!(matches!(e, DvrkError::Md5Mismatch { .. }), "{e}");
    let s = e.to_string();
    assert!(s.contains("/B3/measured_cp") && s.contains("arms.psm1.namespace") && s.contains("0123456789abcdef"), "{s}");
}

#[test]
fn unreachable_master_and_non_rigid_registration_fail_before_anything_moves() {
    let dir = tempfile::tempdir().unwrap();
    let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    let reg = |name: &str, m: [[f64; 4]; 4]| std::fs::write(dir.path().join(name), serde_json::json!({"base-frame": {"transform": m}}).to_string()).unwrap();
    let id = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];
    reg("ok-open-cv.json", id);
    reg("scaled-open-cv.json", [[2.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]);
    let cfg = |r2: &str| {
        let p = dir.path().join("dvrk.yaml");
        std::fs::write(&p, format!("master_uri: http://127.0.0.1:{port}\nconnect_timeout_s: 2\narms:\n  psm1: {{namespace: /PSM1, registration: {{file: ok-open-cv.json}}}}\n  psm2: {{namespace: /PSM2, registration: {{file: {r2}}}}}\n")).unwrap();
        p
    };
    let e = connect_err(&cfg("ok-open-cv.json"));
    assert!(matches!(e, DvrkError::Master { .. }), "{e}");
    assert!(e.to_string().contains(&format!("127.0.0.1:{port}")) && e.to_string().contains("master_uri"), "{e}");
    let e = connect_err(&cfg("scaled-open-cv.json"));
    let s = e.to_string();
    assert!(s.contains("scaled-open-cv.json") && s.contains("arms.psm2.registration") && s.contains("rigid"), "{s}");
}
