//! reel-skills: everything about suturing.
//!
//! - [`geometry`]: frames, poses, splines (nalgebra).
//! - [`perception`]: segmentation, stereo, thread and tissue reconstruction (OpenCV, clarabel, kiddo).
//! - [`manipulation`]: grasp selection, grasp, circular lift, lengthen, fishing and handoff.
//! - [`robot`]: the CRTK-shaped robot interface, the safety filter and the backends.
//! - [`nodes`]: the skills as behaviour-tree nodes.

pub mod geometry;
pub mod manipulation;
pub mod nodes;
pub mod perception;
pub mod robot;
