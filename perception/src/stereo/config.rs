//! The parameters of stereo matching (docs/method.md §1, step 2), for the row matcher, the
//! height-profile fit, the tips and the vertical-offset field.

/// Parameters of the matcher (pixels).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StereoMatchConfig {
    /// Smallest and largest disparity searched (pixels).
    pub min_disparity: f64,
    pub max_disparity: f64,
    /// Rows are used for depth only where the thread makes at least this angle (degrees)
    /// with the image rows.
    pub min_row_angle_deg: f64,
    /// Standard deviation of a run centroid (pixels), for the disparity noise model.
    pub centroid_sigma: f64,
    /// Allowed disparity change per pixel of thread (pixels), the smoothness prior of the DP.
    pub disparity_step_sigma: f64,
    /// Cost of leaving a keypoint unmatched in the DP (in units of squared sigmas).
    pub skip_cost: f64,
    /// Keypoints closer than this (pixels along the path) to a crossing get no disparity.
    pub crossing_exclusion: f64,
    /// Steps used for the tangent of the path.
    pub tangent_half_window: usize,
    /// Half-window (pixels along the thread) over which the height profile must determine a
    /// shallow keypoint's disparity (`profiles.rs`).
    pub shallow_window_px: f64,
    /// Largest accepted disparity σ (pixels) from the height profile.
    pub shallow_max_sigma: f64,
    /// A row run whose centroid is farther than this from the path pixel gives no row keypoint.
    pub max_run_offset_px: f64,
    /// Runs with another run closer than this gap (pixels of background) give no disparity.
    pub min_run_gap: i32,
    /// σ (pixels) of the disparity from the tips at shallow ends ([`super::tip_disparity`]);
    /// ≤ 0: the tips are not matched.
    pub tip_sigma: f64,
    /// Path end keypoints whose right-image point is off the right mask are dropped, up to this
    /// many pixels of path from each end (`matching.rs`); ≤ 0: none.
    pub end_trim_px: f64,
    /// Measure the views' vertical offset as a field over the image at the thread's bends
    /// ([`super::OffsetField`]) and carry its σ into the disparities (false: neither; the
    /// tops-and-bottoms check [`super::vertical_offset`] is reported either way).
    pub offset_field: bool,
    /// Where the field reaches more than this (px) at the thread's keypoints, the right view's
    /// segmentation is moved onto the left's rows by it and the thread matched again
    /// ([`super::shift_onto_left_rows`]) — when the field is measurably non-zero
    /// ([`super::OffsetField::warrants_correction`]); otherwise it is taken as zero and nothing
    /// is carried. ≤ 0: never corrected.
    pub correct_vertical_offset_px: f64,
}

impl Default for StereoMatchConfig {
    fn default() -> Self {
        Self {
            min_disparity: 0.5,
            max_disparity: 200.0,
            min_row_angle_deg: 20.0,
            centroid_sigma: 0.1,
            disparity_step_sigma: 0.3,
            skip_cost: 4.0,
            crossing_exclusion: 6.0,
            tangent_half_window: 4,
            shallow_window_px: 12.0,
            shallow_max_sigma: 0.5,
            max_run_offset_px: 2.0,
            min_run_gap: 3,
            tip_sigma: 0.3,
            end_trim_px: 10.0,
            offset_field: true,
            correct_vertical_offset_px: 0.2,
        }
    }
}
