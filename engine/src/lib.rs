//! reel-engine: the behaviour-tree runtime of reel. Knows nothing about robots.

pub mod yaml;
