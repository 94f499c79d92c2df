//! Errors of setting the backend up: reading the configuration and the registration files,
//! reaching the ROS master, checking topics and message types. Each names the file, the
//! field or the topic it is about. (Errors of commands are `reel_robot::RobotError`.)

use std::path::PathBuf;

/// Why the dVRK backend (or the simulator's CRTK server) could not start.
#[derive(Debug, thiserror::Error)]
pub enum DvrkError {
    /// The configuration file cannot be read.
    #[error("cannot read the dVRK configuration `{path}`")]
    ReadConfig { path: PathBuf, #[source] source: std::io::Error },
    /// The configuration is not valid YAML for the schema (serde names the field and position).
    #[error("{path}: {message}")]
    ParseConfig { path: PathBuf, message: String },
    /// A field of the configuration has a value that cannot work.
    #[error("{path}: field `{field}`: {reason}")]
    Field { path: PathBuf, field: String, reason: String },
    /// A registration file cannot be read or parsed.
    #[error("{path} (field `{field}`): {reason}")]
    Registration { path: PathBuf, field: String, reason: String },
    /// A camera calibration file cannot be used.
    #[error("camera calibration (field `{field}`): {reason}")]
    Calibration { field: String, reason: String },
    /// The ROS master does not answer.
    #[error("cannot reach the ROS master at {uri} (field `master_uri`{origin}): {reason}")]
    Master { uri: String, origin: String, reason: String },
    /// A topic the backend needs is not published by anyone.
    #[error("topic `{topic}` (field `{field}`) has no publisher on the ROS master {uri}: {hint}")]
    MissingTopic { topic: String, field: String, uri: String, hint: String },
    /// Nobody subscribes to a command topic (the dVRK would never see the commands).
    #[error("topic `{topic}` (field `{field}`): nobody subscribes to it on the ROS master {uri}: {hint}")]
    NoSubscriber { topic: String, field: String, uri: String, hint: String },
    /// A topic carries another message type than the backend expects.
    #[error("topic `{topic}` (field `{field}`) is `{found}`, expected `{expected}`")]
    WrongType { topic: String, field: String, found: String, expected: String },
    /// A topic's type name matches but its definition does not (MD5 sums differ).
    #[error("topic `{topic}` (field `{field}`): message type `{type_name}` has MD5 {found}, expected {expected} (another version of the message definition)")]
    Md5Mismatch { topic: String, field: String, type_name: String, found: String, expected: String },
    /// Subscribing, advertising or another transport operation failed.
    #[error("topic `{topic}`: {reason}")]
    Transport { topic: String, reason: String },
    /// An arm never sent a valid sample in time after connecting.
    #[error("{arm}: no valid `{topic}` within {timeout_s:.1} s after connecting (is the arm powered and publishing?)")]
    NoData { arm: String, topic: String, timeout_s: f64 },
}
