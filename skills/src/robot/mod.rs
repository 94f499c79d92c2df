//! robot (under construction).
