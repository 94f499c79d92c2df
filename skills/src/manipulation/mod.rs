//! Manipulation: from the scene estimate to arm goals.
//!
//! - [`grasp_selection`]: the grasp point on the thread (docs/method.md §3, eqs. 9–12).
//! - [`grasp_pose`]: the gripper orientation and pre-grasp point (docs/method.md §4, eq. 13).
//! - [`camera_view`]: whether a point is in the camera's view, and the shift parallel to the
//!   tissue that brings a handoff point into it (§7, "Into the view").
//! - [`fishing`]: bimanual needle fishing (§7, Algorithm 2): step, goals, R_bi-grasp.
//! - [`hanging_thread`]: where the hanging thread is under the holder, from a fresh
//!   reconstruction, and the cone check (§7).
//! - [`jaw_footprint`]: the open jaw's points at a grasp pose and their clearance above the
//!   tissue (§3, "The open jaw").
//! - [`needle_grasp`]: the grasp that takes the needle itself on its body (§10).
//! - [`lift`]: the circular lift (§5, eqs. 14–16), the direct lift, and lengthening (§6).

pub mod camera_view;
pub mod fishing;
pub mod grasp_pose;
pub mod grasp_selection;
pub mod hanging_thread;
pub mod jaw_footprint;
pub mod lift;
pub mod needle_grasp;

pub use grasp_pose::{GraspPose, grasp_pose, grasp_pose_normal};
pub use grasp_selection::{GraspCandidate, GraspExclusions, GraspParams, GraspSelection, GraspSelectionError, Rejections, Verdict, classify, select_grasp};
