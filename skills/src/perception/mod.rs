//! perception (under construction).
