//! A manual ordering (docs/method.md §1, step 3, as the paper did it): a file of 2D pixel
//! waypoints from the needle to the tail ("u v" or "u,v" per line), and the path through them
//! snapped to the skeleton, which replaces the automatic walk.

use std::path::Path;

use super::path::OrderedPath;
use crate::error::PerceptionError;

/// Read a manual ordering: 2D pixel waypoints (left image), one per line as "u v" or "u,v";
/// blank lines and lines starting with '#' are ignored.
pub fn read_waypoints(path: &Path) -> Result<Vec<(f64, f64)>, PerceptionError> {
    let err = |reason: String| PerceptionError::ManualOrdering { path: path.to_path_buf(), reason };
    let text = std::fs::read_to_string(path).map_err(|e| err(e.to_string()))?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let nums: Vec<&str> = l.split(|c: char| c == ',' || c.is_whitespace()).filter(|s| !s.is_empty()).collect();
        if nums.len() != 2 {
            return Err(err(format!("line {}: expected two numbers, found `{l}`", i + 1)));
        }
        let u: f64 = nums[0].parse().map_err(|_| err(format!("line {}: `{}` is not a number", i + 1, nums[0])))?;
        let v: f64 = nums[1].parse().map_err(|_| err(format!("line {}: `{}` is not a number", i + 1, nums[1])))?;
        if !u.is_finite() || !v.is_finite() {
            return Err(err(format!("line {}: non-finite coordinate", i + 1)));
        }
        out.push((u, v));
    }
    if out.len() < 2 {
        return Err(err("needs at least two waypoints".into()));
    }
    Ok(out)
}

/// An ordered path from manual waypoints: the polyline through them at one-pixel steps, each
/// step snapped to the nearest skeleton pixel within `snap` pixels (steps with none are kept
/// where they are).
pub fn order_from_waypoints(skel: &[(i32, i32)], waypoints: &[(f64, f64)], snap: f64) -> Result<OrderedPath, PerceptionError> {
    if skel.is_empty() {
        return Err(PerceptionError::NoThread { reason: "the thread mask has no skeleton".into() });
    }
    let pts: Vec<[f64; 2]> = skel.iter().map(|p| [p.0 as f64, p.1 as f64]).collect();
    let tree: kiddo::ImmutableKdTree<f64, 2> = kiddo::ImmutableKdTree::new_from_slice(&pts)
        .map_err(|e| PerceptionError::NoThread { reason: format!("skeleton index: {e:?}") })?;
    let mut out = OrderedPath::default();
    for w in waypoints.windows(2) {
        let d = ((w[1].0 - w[0].0).powi(2) + (w[1].1 - w[0].1).powi(2)).sqrt();
        let steps = d.ceil().max(1.0) as usize;
        for k in 0..steps {
            let t = k as f64 / steps as f64;
            let q = [w[0].0 + t * (w[1].0 - w[0].0), w[0].1 + t * (w[1].1 - w[0].1)];
            let nn = tree.query(&q).nearest_one::<kiddo::SquaredEuclidean<f64>>().execute();
            let p = if nn.distance <= snap * snap { skel[nn.item as usize] } else { (q[0].round() as i32, q[1].round() as i32) };
            if out.pixels.last() != Some(&p) {
                out.pixels.push(p);
            }
        }
    }
    out.crossing_distance = vec![f64::INFINITY; out.pixels.len()];
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn waypoint_files() {
        let dir = tempfile::tempdir().unwrap();
        let good = dir.path().join("w.txt");
        std::fs::write(&good, "# u v\n10 20\n30,40\n").unwrap();
        assert_eq!(read_waypoints(&good).unwrap(), vec![(10.0, 20.0), (30.0, 40.0)]);
        let bad = dir.path().join("b.txt");
        std::fs::write(&bad, "10 20\n30 x\n").unwrap();
        let e = read_waypoints(&bad).unwrap_err();
        assert!(e.to_string().contains("line 2") && e.to_string().contains("b.txt"), "{e}");
        let skel: Vec<(i32, i32)> = (10..=30).map(|x| (x, 20)).collect();
        let p = order_from_waypoints(&skel, &[(10.0, 21.0), (30.0, 19.0)], 3.0).unwrap();
        assert_eq!(p.pixels.first(), Some(&(10, 20)));
        assert!(p.pixels.iter().all(|q| q.1 == 20));
    }
}
