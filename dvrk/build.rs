//! Generates the Rust types of the vendored ROS messages (msg/: std, geometry, sensor, crtk).

use std::path::PathBuf;

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR")).join("msg");
    let (source, dependencies) = roslibrust::codegen::find_and_generate_ros_messages_without_ros_package_path(vec![root.clone()])
        .unwrap_or_else(|e| panic!("cannot generate the ROS message types from {}: {e}", root.display()));
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("ros_msgs.rs");
    std::fs::write(&out, source.to_string()).unwrap_or_else(|e| panic!("cannot write {}: {e}", out.display()));
    println!("cargo:rerun-if-changed={}", root.display());
    for d in dependencies {
        println!("cargo:rerun-if-changed={}", d.display());
    }
}
