//! Errors of a running tree. Every variant names the node path it happened at.

use std::time::Duration;

/// A node could not read or write its ports.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum NodeError {
    #[error("{node}: no port `{port}`")]
    UnknownPort { node: String, port: String },
    #[error("{node}: input `{port}` is not set{}", key.as_ref().map(|k| format!(" (key `{k}` has no value)")).unwrap_or_default())]
    MissingInput { node: String, port: String, key: Option<String> },
    #[error("{node}: port `{port}`{}: expected {expected}, found {actual}", key.as_ref().map(|k| format!(" (key `{k}`)")).unwrap_or_default())]
    TypeMismatch { node: String, port: String, key: Option<String>, expected: String, actual: String },
    #[error("{node}: port `{port}` (key `{key}`): {message}")]
    Conversion { node: String, port: String, key: String, message: String },
    #[error("{node}: port `{port}` is not an output")]
    NotAnOutput { node: String, port: String },
    #[error("{node}: {message}")]
    Invalid { node: String, message: String },
}

/// Why a tree run stopped with an error rather than a status.
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    #[error(transparent)]
    Node(#[from] NodeError),
    #[error("{node}: {message}")]
    ActionFatal { node: String, message: String },
    #[error("{node}: halt did not finish within {timeout:?} (cleanup overran its deadline)")]
    HaltOverrun { node: String, timeout: Duration },
    #[error("{node}: action future returned `{status}`; actions must finish with success or failure")]
    BadActionStatus { node: String, status: crate::Status },
    #[error("tree was interrupted")]
    Interrupted,
    #[error("tree still running after {ticks} ticks (tick budget)")]
    TickBudget { ticks: u64 },
    #[error("tree still running after {limit:?} of {clock} time (time budget)")]
    TimeBudget { limit: Duration, clock: String },
}

/// What an action's future or a condition returns instead of a status when things go wrong.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct ActionError {
    /// A fatal error stops the whole tree; otherwise the node fails (and a tree may recover).
    pub fatal: bool,
    pub message: String,
    /// A stable reason code (`missing_input`, `timeout`, …) beside the human message, for
    /// trees, tests and traces to match on; see [`crate::reason`].
    pub code: Option<std::borrow::Cow<'static, str>>,
}

impl ActionError {
    /// The node fails with this reason (recorded in the trace).
    pub fn failure(message: impl std::fmt::Display) -> Self {
        ActionError { fatal: false, message: message.to_string(), code: None }
    }
    /// The tree stops with this error.
    pub fn fatal(message: impl std::fmt::Display) -> Self {
        ActionError { fatal: true, message: message.to_string(), code: None }
    }
    /// With a stable reason code.
    pub fn with_code(mut self, code: impl Into<std::borrow::Cow<'static, str>>) -> Self {
        self.code = Some(code.into());
        self
    }
}

/// A port error inside an action or condition: an input whose key has no value yet fails the
/// node (reason code `missing_input`), so a cleanup branch reading a key its task never wrote
/// fails there and the tree goes on; any other port error (a wrong type, an unknown port) is a
/// bug of the tree or the node and stops the run.
impl From<NodeError> for ActionError {
    fn from(e: NodeError) -> Self {
        match e {
            NodeError::MissingInput { .. } => ActionError::failure(e).with_code(crate::reason::MISSING_INPUT),
            e => ActionError::fatal(e),
        }
    }
}
