//! Perception: thread and tissue reconstruction from a stereo pair (docs/method.md §1–2; how
//! each step is done and where it departs from the paper: docs/perception.md).
//!
//! The entry point for the behaviour-tree node is [`Reconstructor`]:
//! [`Reconstructor::reconstruct_thread`] gives a [`ThreadEstimate`] (a B-spline from the needle
//! end, N samples with reliabilities and depth bounds), [`Reconstructor::reconstruct_tissue`] a
//! [`TissueEstimate`]. One file per stage, in the order the thread pipeline runs them (steps
//! of docs/method.md §1):
//!
//! | stage | file | what it does |
//! |---|---|---|
//! | input | `pair.rs`, `calibration.rs` | Loads the stereo pair and its calibration, and rectifies the pair when it is not rectified yet. |
//! | 1 segmentation | `segmentation.rs` | Finds the thread's mask and contrast in each image (behind the [`segmentation::Segmenter`] trait). |
//! | 3 ordering | `ordering/` | Orders the left mask's pixels from the needle end to the tail: skeleton graph (`skeleton.rs`), walk (`walk.rs`), ends (`ends.rs`), folds (`folds.rs`), or manual waypoints (`manual.rs`). |
//! | 2 stereo | `stereo/` | Gives the keypoints along the ordered path their disparities: row matches and their DP (`matching.rs`), the height-profile fit (`profiles.rs`), the tips (`tips.rs`), and a check of the views' vertical offset (`offset.rs`). |
//! | 4 regions | `reliability.rs` | Bounds each keypoint's position and depth (its reliability region), interpolating the depth where none was measured. |
//! | 5 spline | `spline_fit.rs` | Fits the cubic B-spline through the regions by iterated QP (clarabel). |
//! | 6 samples | `samples.rs` | Samples the spline at N points with reliability r_i and depth bounds. |
//! | estimate | `thread_estimate.rs` | The thread estimate, its samples and the stage times, shared by the pipeline and the stages that use an estimate. |
//! | pipeline | `reconstructor.rs` | Runs the stages in order with one [`ReconstructConfig`] and times them. |
//! | §2 tissue | `tissue.rs` | Makes the tissue point cloud without the thread (SGBM), its normals and mean normal. |
//! | needle | `needle.rs` | Finds the suture needle near the thread's needle end in both views, matches it along the rows and gives its circle, swage and tip ([`Reconstructor::locate_needle`]). |
//! | thread in the jaw | `jaw_crossings.rs` | Counts the thread strands through a closed jaw: the thread crossing a ring around the jaw's projection at its depth. |
//! | needle picture | `needle_overlay.rs` | Draws a needle location (or why it failed) over the pair. |
//! | circle | `circle_fit.rs` | Fits a circle in 3D (plane by PCA, least-squares circle in it, outliers dropped), for the needle. |
//! | pictures | `overlay.rs` | Draws a reconstruction over the pair for people to look at. |
//! | errors | `error.rs` | The typed errors every stage returns. |
//!
//! Stereo runs after ordering in the code (the matcher walks the ordered path) although the
//! method lists matching as step 2. A module imports the stages before it and the types they
//! share, never a stage after it, so no two modules import each other.

pub mod calibration;
pub mod circle_fit;
pub mod error;
pub mod jaw_crossings;
pub mod needle;
pub mod needle_overlay;
pub mod ordering;
pub mod overlay;
pub mod pair;
pub mod reconstructor;
pub mod reliability;
pub mod samples;
pub mod segmentation;
pub mod spline_fit;
pub mod stereo;
pub mod thread_estimate;
pub mod tissue;

pub use calibration::{Calibration, RectifiedCamera};
pub use error::{CalibrationError, PerceptionError};
pub use needle::{IgnoreMasks, NeedleConfig, NeedleError, NeedleEstimate};
pub use ordering::NeedleEnd;
pub use pair::StereoPair;
pub use reconstructor::{ReconstructConfig, Reconstructor, ThreadHints};
pub use thread_estimate::{NearestPoint, Skipped, StageTimes, ThreadEstimate, ThreadSample};
pub use tissue::{SgbmMode, TissueConfig, TissueEstimate};
