//! Test support for the ROS tests: a real ROS 1 master (`roscore -p PORT` on a free port,
//! with a temporary ROS_HOME, stopped on drop), the crtk_msgs Python package generated from
//! the vendored `.msg` files, the rospy fake PSM, and configuration files. A test that needs
//! ROS and does not find it fails loudly (scripts/setup.sh installs it).
#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Debian's python, which sees rospy (a pyenv one may not).
pub const PYTHON: &str = "/usr/bin/python3";

/// The dvrk crate's folder (these helpers are also used by the workspace's end-to-end tests).
fn manifest() -> PathBuf {
    let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    if here.join("msg").is_dir() { here } else { here.join("dvrk") }
}

/// Panics with a clear message when ROS 1 is missing: these tests must not pass silently.
pub fn require_ros() {
    let roscore = Path::new("/usr/bin/roscore").exists();
    let rospy = Command::new(PYTHON).args(["-c", "import rospy, genpy, std_msgs.msg, geometry_msgs.msg, sensor_msgs.msg"]).output().map(|o| o.status.success()).unwrap_or(false);
    let genpy = Path::new("/usr/lib/genpy/genmsg_py.py").exists();
    assert!(
        roscore && rospy && genpy,
        "ROS 1 is missing (roscore: {roscore}, rospy and the message packages in {PYTHON}: {rospy}, genmsg_py: {genpy}): run `bash scripts/setup.sh` (installs ros-core, python3-rospy, the message packages)"
    );
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).map(|a| a.port()).expect("a free port")
}

/// A running ROS master with its own ROS_HOME and the generated crtk_msgs Python package.
pub struct Master {
    pub uri: String,
    pub dir: tempfile::TempDir,
    child: Child,
}

impl Master {
    /// Starts `roscore -p PORT` and waits until it answers.
    pub fn start() -> Master {
        require_ros();
        let dir = tempfile::tempdir().expect("temp dir");
        gen_crtk_python(&dir.path().join("py"));
        let port = free_port();
        let uri = format!("http://127.0.0.1:{port}");
        // roscore under a shell that stops it when this test process is gone (even killed).
        let script = format!(
            "/usr/bin/roscore -p {port} & r=$!; trap 'kill -INT $r 2>/dev/null; wait $r; exit 0' TERM; while kill -0 {parent} 2>/dev/null && kill -0 $r 2>/dev/null; do sleep 0.3; done; kill -INT $r 2>/dev/null; wait $r",
            parent = std::process::id()
        );
        let mut cmd = Command::new("/bin/bash");
        cmd.args(["-c", &script]).envs(ros_env(&uri, dir.path())).stdout(Stdio::null()).stderr(Stdio::null());
        let child = cmd.spawn().expect("start roscore");
        let m = Master { uri, dir, child };
        let end = Instant::now() + Duration::from_secs(30);
        while !m.answers() {
            assert!(Instant::now() < end, "roscore on port {port} did not answer within 30 s");
            std::thread::sleep(Duration::from_millis(100));
        }
        m
    }

    fn answers(&self) -> bool {
        let out = Command::new(PYTHON)
            .args(["-c", &format!("import xmlrpc.client as x; x.ServerProxy('{}').getUri('/probe')", self.uri)])
            .output();
        out.map(|o| o.status.success()).unwrap_or(false)
    }

    /// The environment for a ROS process on this master.
    pub fn env(&self) -> Vec<(String, String)> {
        ros_env(&self.uri, self.dir.path())
    }
}

impl Drop for Master {
    fn drop(&mut self) {
        // The wrapper's trap stops roscore (and it stops by itself once this process is gone).
        let _ = Command::new("kill").args(["-TERM", &self.child.id().to_string()]).status();
        let end = Instant::now() + Duration::from_secs(5);
        while Instant::now() < end {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn ros_env(uri: &str, dir: &Path) -> Vec<(String, String)> {
    let py = dir.join("py");
    let pythonpath = match std::env::var("PYTHONPATH") {
        Ok(p) if !p.is_empty() => format!("{}:{p}", py.display()),
        _ => py.display().to_string(),
    };
    vec![
        ("ROS_MASTER_URI".into(), uri.into()),
        ("ROS_IP".into(), "127.0.0.1".into()),
        ("ROS_HOME".into(), dir.join("ros_home").display().to_string()),
        ("ROS_LOG_DIR".into(), dir.join("ros_home/log").display().to_string()),
        ("PYTHONPATH".into(), pythonpath),
    ]
}

/// crtk_msgs for rospy, generated with genpy from the vendored definitions.
fn gen_crtk_python(out: &Path) {
    let msg = manifest().join("msg/crtk_msgs/msg");
    let pkg = out.join("crtk_msgs/msg");
    for m in ["OperatingState", "StringStamped"] {
        let st = Command::new(PYTHON)
            .arg("/usr/lib/genpy/genmsg_py.py")
            .args(["-p", "crtk_msgs", "-Istd_msgs:/usr/share/std_msgs/msg"])
            .arg(format!("-Icrtk_msgs:{}", msg.display()))
            .arg("-o")
            .arg(&pkg)
            .arg(msg.join(format!("{m}.msg")))
            .status()
            .expect("run genmsg_py");
        assert!(st.success(), "genmsg_py failed for {m}");
    }
    let st = Command::new(PYTHON).arg("/usr/lib/genpy/genmsg_py.py").args(["--initpy", "-p", "crtk_msgs", "-o"]).arg(&pkg).status().expect("genmsg_py --initpy");
    assert!(st.success());
    std::fs::write(out.join("crtk_msgs/__init__.py"), "").expect("write __init__.py");
}

/// A running fake PSM; its stdout lines (JSON, one per command) are collected.
pub struct FakePsm {
    pub name: String,
    child: Child,
    lines: Arc<Mutex<Vec<String>>>,
}

impl FakePsm {
    /// Starts `fake_psm.py --name NAME --mode MODE [extra…]` and waits until it is ready.
    pub fn start(master: &Master, name: &str, mode: &str, extra: &[&str]) -> FakePsm {
        let mut child = Command::new(PYTHON)
            .arg(manifest().join("tests/fake_psm.py"))
            .args(["--name", name, "--mode", mode])
            .args(extra)
            .envs(master.env())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("start fake_psm.py");
        let lines = Arc::new(Mutex::new(Vec::new()));
        let out = child.stdout.take().expect("piped stdout");
        let l2 = lines.clone();
        std::thread::spawn(move || {
            for line in BufReader::new(out).lines().map_while(Result::ok) {
                l2.lock().unwrap().push(line);
            }
        });
        let f = FakePsm { name: name.into(), child, lines };
        f.wait_line("\"ready\"", Duration::from_secs(20));
        f
    }

    /// Every line so far.
    pub fn lines(&self) -> Vec<String> {
        self.lines.lock().unwrap().clone()
    }

    /// The commands received (the `cmd` of each line).
    pub fn commands(&self) -> Vec<String> {
        self.lines()
            .iter()
            .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
            .filter_map(|v| v.get("cmd").and_then(|c| c.as_str()).map(String::from))
            .collect()
    }

    /// Waits for a line containing `needle`.
    pub fn wait_line(&self, needle: &str, timeout: Duration) {
        let end = Instant::now() + timeout;
        while !self.lines().iter().any(|l| l.contains(needle)) {
            assert!(Instant::now() < end, "{}: no line with {needle} within {timeout:?}; got {:?}", self.name, self.lines());
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// True once the process has exited.
    pub fn exited(&mut self) -> bool {
        matches!(self.child.try_wait(), Ok(Some(_)))
    }
}

impl Drop for FakePsm {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Writes identity registrations and a configuration for arms `ns1`, `ns2` on `master`;
/// `extra` is appended (YAML). Returns the configuration file.
pub fn write_config(master: &Master, ns1: &str, ns2: &str, extra: &str) -> PathBuf {
    let dir = master.dir.path();
    let reg = serde_json::json!({"base-frame": {"reference-frame": "camera", "transform": [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.3], [0.0, 0.0, 0.0, 1.0]]}});
    std::fs::write(dir.join("identity-open-cv.json"), reg.to_string()).unwrap();
    let text = format!(
        "master_uri: {uri}\nconnect_timeout_s: 10\narms:\n  psm1: {{namespace: {ns1}, registration: {{file: identity-open-cv.json}}, tool_type: LARGE_NEEDLE_DRIVER:400006, max_speed_m_s: 0.05}}\n  psm2: {{namespace: {ns2}, registration: {{file: identity-open-cv.json}}, max_speed_m_s: 0.05}}\n{extra}",
        uri = master.uri
    );
    let p = dir.join(format!("dvrk-{}-{}.yaml", ns1.trim_start_matches('/'), ns2.trim_start_matches('/')));
    std::fs::write(&p, text).unwrap();
    p
}

/// Sets the process's ROS environment for the backend (roslibrust reads ROS_IP).
pub fn set_env(master: &Master) {
    // SAFETY: set before any thread of this test reads the environment; every test sets the
    // same value (ROS_IP=127.0.0.1).
    unsafe { std::env::set_var("ROS_IP", "127.0.0.1") };
    let _ = master;
}
