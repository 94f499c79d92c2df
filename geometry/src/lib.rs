//! reel-geometry: the geometry every room shares.
//!
//! - [`frames`]: the frame conventions (camera, arm base, gripper, simulator world), poses and
//!   registrations.
//! - [`spline`]: clamped cubic B-splines (evaluation, derivatives, arc length, sampling, closest
//!   point) for the thread.
//! - [`tissue_surface`]: the tissue as perception saw it, in metres, with its neighbour search.

pub mod frames;
pub mod spline;
pub mod tissue_surface;

pub use frames::{Pose, Registration};
pub use tissue_surface::{NearestTissue, TissueSurface, TissueSurfaceError};
