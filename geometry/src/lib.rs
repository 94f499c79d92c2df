//! Geometry shared by every room: frames and poses (nalgebra), splines.

pub mod frames;
pub mod spline;
