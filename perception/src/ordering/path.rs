//! What the ordering produces and how it is set (docs/method.md §1, step 3): the ordered path
//! of thread pixels from the needle end, where the needle is, and the walk's parameters.

/// Parameters of the skeleton walk (pixels).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OrderingConfig {
    /// Spurs (end point → junction) shorter than this are pruned.
    pub spur_length: usize,
    /// Junctions joined by a branch shorter than this are one crossing.
    pub crossing_merge_length: usize,
    /// Pixels along a branch used to measure its direction at a crossing.
    pub direction_length: usize,
    /// Largest gap bridged between skeleton pieces.
    pub max_gap: f64,
    /// Weight of the depth difference (in disparity pixels) against the direction cosine when
    /// choosing a branch at a crossing.
    pub depth_weight: f64,
    /// Gaps are bridged only to skeleton pieces at least this long (pixels): noise specks
    /// are not thread.
    pub min_piece_length: usize,
    /// Smallest cosine between the walking direction and the jump across a gap.
    pub min_gap_cosine: f64,
    /// Largest gap bridged where the thread passes under an occluder (an instrument, gauze):
    /// gaps longer than `max_gap` and up to this are bridged only when both ends point across
    /// the gap (`min_occluded_gap_cosine`); 0 = never.
    pub max_occluded_gap: f64,
    /// Smallest cosine between the jump across a long gap and, on both sides, the thread's
    /// direction at the gap (walking direction in, the far piece's direction out).
    pub min_occluded_gap_cosine: f64,
    /// A spur is the stem of a hairpin (kept and walked to the fold, not pruned) when the two
    /// other branches at its junction leave with at least this direction cosine and the spur
    /// points away from both (> 1 = never).
    pub hairpin_arm_cosine: f64,
    /// Longest extension (pixels) of a path end to the tip of the thread's silhouette, where
    /// thinning stopped short of it ([`super::extend_ends`]; 0 = off).
    pub end_extension: usize,
    /// Longest extension (pixels) of a sharp fold to its tip, where thinning cut the corner
    /// ([`super::extend_folds`]; 0 = off).
    pub fold_extension: usize,
    /// Pieces of the skeleton no gap rule reaches (the thread left the view and came back, or
    /// passed under a wide occluder) are joined to the walk, nearest first, when at least
    /// 2 × `min_piece_length` long (false: left out, and the estimate says so).
    pub join_left_pieces: bool,
    /// Junctions where an odd number of strands arrive, within this much skeleton (pixels) of
    /// each other, are where merged strands part (a shallow crossing, overlapping strands):
    /// the walk runs along the branches between them twice (0 = never).
    pub band_pair_length: f64,
}

impl Default for OrderingConfig {
    fn default() -> Self {
        Self { spur_length: 10, crossing_merge_length: 10, direction_length: 10, max_gap: 40.0, depth_weight: 0.1, min_piece_length: 15, min_gap_cosine: 0.0, max_occluded_gap: 160.0, min_occluded_gap_cosine: 0.5, hairpin_arm_cosine: -0.25, end_extension: 20, fold_extension: 20, join_left_pieces: true, band_pair_length: 40.0 }
    }
}

/// An ordered chain of skeleton pixels from the needle end, with crossing proximity.
#[derive(Debug, Clone, Default)]
pub struct OrderedPath {
    /// Pixel (x, y) of each step, needle end first.
    pub pixels: Vec<(i32, i32)>,
    /// Distance (pixels along the path) to the nearest crossing, per step (∞ when none).
    pub crossing_distance: Vec<f64>,
    /// Indices where a gap was bridged (the path jumps between pieces before this index).
    pub gaps: Vec<usize>,
    /// Index ranges routed through the tip of a fold where two strands touch
    /// ([`super::extend_folds`]): straight lines on the modelled centre line.
    pub folds: Vec<std::ops::Range<usize>>,
    /// Index ranges of the straight lines drawn across the joins of pieces no gap rule
    /// reached (the thread left the view and came back, or passed under a wide occluder):
    /// nobody saw the thread there, so they carry no depth; they keep the curve on the line
    /// between the pieces, where a fit with nothing to follow could swing anywhere.
    pub bridged: Vec<std::ops::Range<usize>>,
    /// Skeleton pixels (counted once per strand) the walk did not run along: thread left out.
    pub unwalked_px: usize,
}

/// Where the needle is, for choosing the start of the walk.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub enum NeedleEnd {
    /// The default rule: the end farther from the image border (see the [ordering](super)
    /// module's doc).
    #[default]
    Auto,
    /// The end nearest this left-image pixel (u, v).
    NearPixel(f64, f64),
}
