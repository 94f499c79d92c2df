//! Perception: thread and tissue reconstruction from a stereo pair (METHOD §1–2).
//!
//! Pipeline (thread): [`segmentation`] → [`ordering`] (skeleton graph, needle end first) →
//! [`stereo`] (sub-pixel row correspondences) → [`reliability`] (regions) →
//! [`spline_fit`] (iterated QP) → [`ThreadEstimate`] with N samples, reliabilities and depth
//! bounds. Tissue: [`tissue`] (SGBM cloud without the thread, normals, mean normal).
//! The entry point for the behaviour-tree node is [`Reconstructor`].

pub mod calibration;
pub mod error;
pub mod ordering;
pub mod overlay;
pub mod pair;
pub mod reliability;
pub mod segmentation;
pub mod spline_fit;
pub mod stereo;

pub use calibration::{Calibration, RectifiedCamera};
pub use error::{CalibrationError, PerceptionError};
pub use ordering::NeedleEnd;
pub use pair::StereoPair;
pub mod reconstructor;
pub mod samples;
pub mod thread_estimate;
pub mod tissue;

pub use reconstructor::{ReconstructConfig, Reconstructor, ThreadHints};
pub use thread_estimate::{StageTimes, ThreadEstimate, ThreadSample};
pub use tissue::{TissueConfig, TissueEstimate};
