//! The result of a tick.

use std::fmt;

/// What a node reports when ticked (and `Idle` for a node not started or reset).
///
/// A tick never returns `Idle`; it is the state of a node between executions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    Idle,
    Running,
    Success,
    Failure,
}

impl Status {
    /// Success or Failure.
    pub fn is_done(self) -> bool {
        matches!(self, Status::Success | Status::Failure)
    }

    pub fn as_str(self) -> &'static str {
        match self {
            Status::Idle => "idle",
            Status::Running => "running",
            Status::Success => "success",
            Status::Failure => "failure",
        }
    }

    /// Parses `success`, `failure`, `running` (as written in substitution rules).
    pub fn parse(s: &str) -> Option<Status> {
        match s.to_ascii_lowercase().as_str() {
            "success" => Some(Status::Success),
            "failure" => Some(Status::Failure),
            "running" => Some(Status::Running),
            "idle" => Some(Status::Idle),
            _ => None,
        }
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}
