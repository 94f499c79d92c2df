//! Cubic B-splines: evaluation, derivatives, arc length, sampling (owned by the perception work).
