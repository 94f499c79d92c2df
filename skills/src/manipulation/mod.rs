//! manipulation (under construction).
