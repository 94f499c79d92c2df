//! Evaluation harnesses: how well perception does against ground truth.
//!
//! - [`dataset`]: the published thread-reconstruction dataset, with its published figures.
//! - [`sim_eval`]: renders of the simulated dVRK, with the simulator's ground truth.
//! - [`npy`]: the NumPy files the dataset stores its ground truth in.
//! - [`curve_error`]: the curve error both harnesses report.

pub mod curve_error;
pub mod dataset;
pub mod npy;
pub mod sim_eval;
