//! Typed errors of the perception room: every error names the file, the field or the stage
//! it comes from. No equation of the paper; this is the failure vocabulary of docs/method.md §1–2
//! (e.g. "no thread found" is what a behaviour tree recovers from by re-imaging).

use std::path::PathBuf;

/// Errors reading a stereo calibration.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    #[error("cannot open calibration `{path}`: {reason}")]
    Open { path: PathBuf, reason: String },
    #[error("calibration `{path}`: field `{field}` is missing")]
    MissingField { path: PathBuf, field: &'static str },
    #[error("calibration `{path}`: field `{field}` is malformed: {reason}")]
    BadField { path: PathBuf, field: &'static str, reason: String },
    #[error("calibration `{path}`: {reason}")]
    Invalid { path: PathBuf, reason: String },
}

/// Errors of thread and tissue reconstruction.
#[derive(Debug, thiserror::Error)]
pub enum PerceptionError {
    #[error(transparent)]
    Calibration(#[from] CalibrationError),
    #[error("cannot read image `{path}`: {reason}")]
    ImageRead { path: PathBuf, reason: String },
    #[error("cannot write image `{path}`: {reason}")]
    ImageWrite { path: PathBuf, reason: String },
    #[error("image buffer `{what}`: {reason}")]
    BadBuffer { what: String, reason: String },
    #[error("left and right images differ in size: left {left_w}x{left_h}, right {right_w}x{right_h} ({what})")]
    SizeMismatch { what: String, left_w: i32, left_h: i32, right_w: i32, right_h: i32 },
    #[error("images are {w}x{h} but the calibration `{calib}` is for {cw}x{ch}")]
    CalibrationSize { calib: String, w: i32, h: i32, cw: i32, ch: i32 },
    #[error("no thread found: {reason}")]
    NoThread { reason: String },
    #[error("no thread found: the segmentation mask of the {side} image is empty")]
    EmptyMask { side: &'static str },
    #[error("stereo matching found too few thread correspondences ({found}, need {need})")]
    TooFewCorrespondences { found: usize, need: usize },
    #[error("manual ordering file `{path}`: {reason}")]
    ManualOrdering { path: PathBuf, reason: String },
    #[error("spline fit failed: {reason}")]
    SplineFit { reason: String },
    #[error("tissue reconstruction failed: {reason}")]
    Tissue { reason: String },
    #[error("invalid configuration: field `{field}`: {reason}")]
    Config { field: &'static str, reason: String },
    #[error("configuration file `{path}`: {reason}")]
    ConfigFile { path: PathBuf, reason: String },
    #[error("OpenCV error in {stage}: {source}")]
    OpenCv { stage: &'static str, #[source] source: opencv::Error },
}

/// Attach a stage name to OpenCV results.
pub trait CvContext<T> {
    fn stage(self, stage: &'static str) -> Result<T, PerceptionError>;
}

impl<T> CvContext<T> for opencv::Result<T> {
    fn stage(self, stage: &'static str) -> Result<T, PerceptionError> {
        self.map_err(|source| PerceptionError::OpenCv { stage, source })
    }
}
