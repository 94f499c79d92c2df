//! Stereo matching of the thread (docs/method.md §1, step 2): sub-pixel correspondences of
//! thread pixels along rectified rows, keypoint by keypoint along the ordered path.
//!
//! Walking the ordered left skeleton, every image row the thread crosses gives one keypoint:
//! the intensity-weighted centroid of the thread run on that row in the left image, and the
//! centroids of the runs on the same row of the right image as candidate matches (disparity
//! d = x_L − x_R within the allowed range, similar run width). The candidate sequence is
//! chosen by dynamic programming along the thread so that disparity varies smoothly (a thread
//! is continuous in depth), which resolves rows where the right image shows several strands.
//! Where the thread runs nearly along the rows, rows carry no depth (epipolar ambiguity): those
//! keypoints keep their 2D position (column centroid), and their disparity comes from the
//! thread's height profile instead: the right image's column centroids v_R(x) must satisfy
//! v_R(u_k − d_k) = v_k, fitted for all of them at once with the row matches and a smoothness
//! prior along the path (`profiles.rs`); keypoints where the profile is flat, so the
//! disparity is unobservable, stay without depth (the reliability regions bound it later). At
//! the path's ends, where a shallow strand ends, the tips' positions give the disparity
//! (`tips.rs`), and end keypoints the right view does not see are dropped. Depth: z = f·b / d
//! (calibration module).
//!
//! Files: `matching.rs`, the row matcher with its DP, the tips and the end trim; `profiles.rs`,
//! the height-profile fit; `tips.rs`, the tips; `offset.rs`, the check of the views' vertical
//! offset on the thread (row matching assumes there is none); `offset_field.rs`, that offset
//! as a field over the image, measured at the thread's bends; `offset_correction.rs`, the
//! right view moved onto the left's rows by it and its σ carried into the disparities;
//! `keypoints.rs` and `config.rs`,
//! the keypoints, column profiles and parameters they share.

mod config;
mod keypoints;
mod matching;
mod offset;
mod offset_correction;
mod offset_field;
mod profiles;
mod tips;

pub use config::StereoMatchConfig;
pub use keypoints::{ColumnProfiles, Keypoint2};
pub use matching::match_along_path;
pub use offset::vertical_offset;
pub use offset_correction::{carry_offset_sigma, shift_onto_left_rows};
pub use offset_field::{fit_field, measure_offsets, FieldTerms, OffsetField, OffsetMeasurement, RightProfiles};
pub use tips::tip_disparity;
