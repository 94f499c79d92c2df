//! nodes (under construction).
