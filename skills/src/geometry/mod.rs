//! geometry (under construction).
