//! Evaluation harnesses: how well perception does against ground truth.
//!
//! - [`dataset`]: the published thread-reconstruction dataset, with its published figures.
//! - [`sim_eval`]: renders of the simulated dVRK, with the simulator's ground truth.
//! - [`stress`]: the synthetic stress suite, pairs with ground truth drawn from seeds.
//! - [`npy`]: the NumPy files the dataset stores its ground truth in.
//! - [`curve_error`]: the curve error the harnesses report; [`truth_match`]: coverage and depth
//!   error against a truth; [`misalignment`]: a residual vertical misalignment injected into
//!   rectified renders; [`cpu_time`]: the one-core time of a reconstruction.

pub mod cpu_time;
pub mod curve_error;
pub mod dataset;
pub mod misalignment;
pub mod npy;
pub mod sim_eval;
pub mod stress;
pub mod truth_match;
