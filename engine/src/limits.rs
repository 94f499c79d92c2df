//! The limits on what reel reads, in one place (docs/limits.md lists them with their errors).
//!
//! Each is far above what a real tree, rule file or test file needs and far below what would
//! exhaust memory, the stack or time: a hostile or careless input gets an error that names the
//! limit, never a crash or a machine brought to its knees.

use std::ops::RangeInclusive;

/// Bytes read from one file (a tree, an include, substitution rules, a test file).
pub const MAX_FILE_BYTES: u64 = 32 * 1024 * 1024;

/// Aliases (`*name`) in one YAML document.
pub const MAX_YAML_ALIASES: usize = 10_000;

/// Values (scalars, lists, mappings, keys included) one YAML document may expand to, counting
/// every copy an alias makes.
pub const MAX_YAML_NODES: usize = 5_000_000;

/// Values that aliases may copy in one YAML document (the "billion laughs" limit).
pub const MAX_YAML_ALIAS_COPIES: usize = 10_000;

/// Lists and mappings nested in one another in a YAML document.
pub const MAX_YAML_DEPTH: usize = 200;

/// Subtree calls nested in one another (a tree calling a tree calling a tree …).
pub const MAX_SUBTREE_DEPTH: usize = 32;

/// YAML values (nodes, their ports and names) that the subtree calls of one tree may add to
/// it, every call counted with all of its tree's values (and theirs); checked before anything
/// is built. What a tree file writes itself is bounded by the limits above.
pub const MAX_SUBTREE_VALUES: usize = 10_000;

/// Nodes nested in one another in a built tree, subtree calls included (the builder, the
/// ticks and the halts walk this deep).
pub const MAX_TREE_DEPTH: usize = 128;

/// The longest duration a tree may write (`wait: 2s`, a `timeout`, a retry delay): a day,
/// longer than any procedure; a timer beyond it would overflow the clock or simulate forever.
pub const MAX_DURATION_S: f64 = 86_400.0;

/// The longest `wait_s` of a `reel sim step` script step, in simulated seconds.
pub const MAX_SIM_STEP_WAIT_S: f64 = 600.0;

/// Pixels of an image read from a file (a mock camera's PNG, a dataset's pictures), checked
/// from the file's header before anything is decoded: 40 megapixels (a 30,000 × 30,000 PNG
/// of under a megabyte would decode to gigabytes).
pub const MAX_IMAGE_PIXELS: u64 = 40_000_000;

/// Nodes times followed keys of a tree up to which `reel check` looks for keys read before
/// they are written (a warning-only walk whose cost grows with both); past it the walk is
/// skipped with a warning.
pub const MAX_DATA_FLOW: usize = 5_000_000;

/// `--time-scale` of `reel run` and the scene's `sim.time_scale`: times real time.
pub const TIME_SCALE: RangeInclusive<f64> = 1e-3..=1e6;

/// `--max-rate` of `reel run`: ticks per second.
pub const MAX_RATE_HZ: RangeInclusive<f64> = 1e-3..=1e6;

/// Characters of a source line shown in an error message; longer lines are cut around the
/// error.
pub const SNIPPET_CHARS: usize = 160;

/// Characters of a node path in the statistics table; longer paths are cut in the middle.
pub const STATS_PATH_CHARS: usize = 120;

/// A number given on the command line within a range, or an error message naming the flag.
pub fn check_range(flag: &str, value: f64, range: &RangeInclusive<f64>, unit: &str) -> Result<f64, String> {
    if value.is_finite() && range.contains(&value) {
        Ok(value)
    } else {
        Err(format!("{flag} must be between {} and {}{unit}, got {value:?}", range.start(), range.end()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_refuse_the_extremes_and_name_the_flag() {
        for (v, ok) in [(1.0, true), (1e-3, true), (1e6, true), (1e-300, false), (0.0, false), (-1.0, false), (f64::NAN, false), (f64::INFINITY, false), (1e300, false)] {
            let r = check_range("--time-scale", v, &TIME_SCALE, "");
            assert_eq!(r.is_ok(), ok, "{v}: {r:?}");
            if let Err(e) = r {
                assert!(e.contains("--time-scale") && e.contains(&format!("{v:?}")), "{e}");
            }
        }
    }
}
