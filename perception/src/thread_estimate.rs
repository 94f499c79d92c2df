//! What the thread reconstruction (docs/method.md §1) returns: the estimate, its N samples
//! (step 6) and the time each stage took. Its own file so that the pipeline
//! (`reconstructor.rs`) and the stages that take a thread estimate (`tissue.rs`, `overlay.rs`)
//! share it without importing each other.

use nalgebra::Vector3;
use opencv::core::Mat;

use reel_geometry::spline::BSpline;

use crate::calibration::RectifiedCamera;
use crate::reliability::Region;

/// One of the N samples of the thread (left rectified camera frame, calibration units).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ThreadSample {
    pub position: Vector3<f64>,
    /// Spline parameter (= arc-length fraction, constant speed).
    pub s: f64,
    /// Arc length from the needle end.
    pub arc_length: f64,
    /// Reliability r_i ∈ (0, 1].
    pub reliability: f64,
    /// Depth bounds k̲ ≤ z ≤ k̄: the fitted depth ± half the mean width of the nearby regions.
    pub depth_lower: f64,
    pub depth_upper: f64,
}

/// Wall-clock time of each stage, milliseconds.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct StageTimes {
    pub rectify_ms: f64,
    pub segmentation_ms: f64,
    pub ordering_ms: f64,
    pub matching_ms: f64,
    pub regions_ms: f64,
    pub fit_ms: f64,
    pub sampling_ms: f64,
}

impl StageTimes {
    /// Segmentation → spline with reliability (the thread budget).
    pub fn thread_total_ms(&self) -> f64 {
        self.rectify_ms + self.segmentation_ms + self.ordering_ms + self.matching_ms + self.regions_ms + self.fit_ms + self.sampling_ms
    }
}

/// What the thread reconstruction returns: what grasp selection (docs/method.md §3) needs.
#[derive(Debug)]
pub struct ThreadEstimate {
    /// B(s), s ∈ [0, 1], s = 0 at the needle end.
    pub spline: BSpline,
    /// N samples equally spaced in arc length, needle end first.
    pub samples: Vec<ThreadSample>,
    /// Arc length of B.
    pub length: f64,
    /// The keypoints with their reliability regions, in order.
    pub regions: Vec<Region>,
    /// Keypoint parameters on B.
    pub region_params: Vec<f64>,
    /// The rectified camera all positions refer to.
    pub camera: RectifiedCamera,
    /// Calibration unit → metres, when known.
    pub unit_to_m: Option<f64>,
    /// Left rectified thread mask (CV_8U), used to drop thread pixels from the tissue cloud.
    pub left_mask: Mat,
    /// Right rectified thread mask (CV_8U), for pictures of the estimate.
    pub right_mask: Mat,
    /// How far the right image's thread sits above the left one's rows where it runs along
    /// them, at its tops and bottoms (px, positive: higher), a check of the rectification
    /// ([`crate::stereo::vertical_offset`]); `None` when the thread has no top or bottom.
    pub vertical_offset_px: Option<f64>,
    /// Where the right view was moved onto the left's rows by the offset field before
    /// matching (`stereo.correct_vertical_offset_px`): the field's δ at the thread's middle
    /// keypoint (px); `None` when it was not.
    pub vertical_offset_corrected_px: Option<f64>,
    /// The views' vertical offset over the image, measured at the thread's bends
    /// ([`crate::stereo::OffsetField`]; `stereo.offset_field`); `None` where nothing measured it.
    pub offset_field: Option<crate::stereo::OffsetField>,
    pub fit_status: String,
    /// What the reconstruction could not do in full on this pair, and what it did instead
    /// (empty when every stage did its whole job).
    pub skipped: Vec<Skipped>,
    pub times: StageTimes,
}

/// The estimate's point nearest a left-image pixel ([`ThreadEstimate::nearest_to_left_pixel`]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct NearestPoint {
    /// The point (left rectified camera frame, calibration units); its depth is `position.z`.
    pub position: Vector3<f64>,
    /// Its left-image pixel and the distance (px) from the pixel asked about.
    pub u_px: f64,
    pub v_px: f64,
    pub distance_px: f64,
}

/// Points of the curve searched for the nearest one: about a third of a pixel apart on a
/// thread a few hundred pixels long.
const NEAREST_SEARCH_POINTS: usize = 2000;

impl ThreadEstimate {
    /// The curve's point whose left projection is nearest left pixel (u, v) (the curve sampled
    /// densely at constant speed), e.g. to read the estimate's depth where a thread point was
    /// measured by hand. `None` only for a curve with no point in front of the camera.
    pub fn nearest_to_left_pixel(&self, u: f64, v: f64) -> Option<NearestPoint> {
        self.spline
            .sample_constant_speed(NEAREST_SEARCH_POINTS)
            .into_iter()
            .filter(|(_, p)| p.z > 0.0)
            .map(|(_, p)| {
                let (pu, pv) = self.camera.project_left(&p);
                NearestPoint { position: p, u_px: pu, v_px: pv, distance_px: (pu - u).hypot(pv - v) }
            })
            .min_by(|a, b| a.distance_px.total_cmp(&b.distance_px))
    }
}

/// Something a stage could not do in full, and what the estimate is instead: the thread the
/// images support, weaker where this says (docs/perception.md, Graceful degradation). A
/// reconstruction fails only when there is no thread in the images.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Skipped {
    /// Skeleton the walk could not run along (counted once per strand), left out of the curve.
    ThreadLeftOut { px: usize },
    /// Gaps longer than `ordering.max_gap` bridged where nobody saw the thread (under an
    /// occluder, outside the view): the curve runs straight across them, unreliable.
    UnseenBridged { gaps: usize, px: usize },
}

impl std::fmt::Display for Skipped {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Skipped::ThreadLeftOut { px } => write!(f, "{px} px of the thread's skeleton left out of the walk"),
            Skipped::UnseenBridged { gaps, px } => write!(f, "{gaps} gap(s) nobody saw bridged ({px} px, unreliable)"),
        }
    }
}
