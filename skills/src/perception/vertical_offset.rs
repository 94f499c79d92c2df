//! The rectification residual seen on the thread: how far the right image's thread sits above
//! or below the left one's rows (a check of METHOD §1.2's premise that matching points share a
//! row).
//!
//! Row matching assumes that a point of the thread is on the same row in both rectified
//! images. A calibration that is slightly off breaks that: a vertical offset δ shifts what row
//! v of the right image shows, and a strand at angle θ to the rows then gets a disparity error
//! of about δ·cot θ. Where the thread runs along the rows, the offset can be read off directly:
//! there the thread's height hardly changes along it, so the left column centroid at u and the
//! right one at u − d differ by δ whatever the exact disparity d. The estimate is the median of
//! that difference over such keypoints (|sin| of the angle to the rows ≤ `FLAT_SINE`), when
//! there are at least `MIN_POINTS` of them.
//!
//! It is a lower bound: where the height-profile fit (`profile_disparity`) measured the
//! disparity of a flat stretch, it chose d so that the heights agree, which takes part of δ
//! into d. On the simulator's renders with the right image moved down by 1 px it reads −0.17 to
//! −0.99 px, on the exact renders ≤ 0.05 px (test `a_vertical_offset_between_the_views_is_seen`).
//! Better estimates were tried and not kept: the disparity of flat keypoints interpolated from
//! the row matches only (scattered on the real pairs, −0.67 to +1.01 px, and false alarms on
//! the renders), and δ as the one number that leaves the row matches smooth where strands turn
//! from leaning one way to the other, d_row = d − δ·du/dv (the row matcher's own smoothness
//! prior already takes most of δ out: −0.37 to −0.85 px for −1). Correcting the offset by
//! shifting the right image (then matching again) works where δ is measured well (hard-7: 6.3
//! mm back to 0.32 mm), but with these estimates it is not offered.

use super::calibration::RectifiedCamera;
use super::reliability::Region;
use super::stereo_match::{ColumnProfiles, Keypoint2};

/// Keypoints this close to the rows' direction count as flat.
const FLAT_SINE: f64 = 0.15;
/// Fewest flat keypoints for an estimate.
const MIN_POINTS: usize = 10;
/// A right column centroid is searched within this many pixels of the left height.
const SEARCH_PX: f64 = 2.5;

/// δ = v_left − v_right (pixels; positive: the right image's thread is higher), or `None`
/// when too little of the thread runs along the rows. `kps` and `regions` are in the same order
/// (the regions' depth gives each keypoint's disparity, measured or interpolated).
pub fn vertical_offset(kps: &[Keypoint2], regions: &[Region], right: &ColumnProfiles, cam: &RectifiedCamera) -> Option<f64> {
    let mut deltas: Vec<f64> = kps
        .iter()
        .zip(regions)
        .filter(|(k, r)| k.row_sine <= FLAT_SINE && r.z.is_finite() && r.z > 0.0)
        .filter_map(|(k, r)| {
            let x = k.u - cam.disparity_from_depth(r.z);
            let x0 = x.floor();
            let f = x - x0;
            let a = right.near(x0 as i32, k.v, SEARCH_PX)?;
            let b = right.near(x0 as i32 + 1, k.v, SEARCH_PX)?;
            Some(k.v - (a * (1.0 - f) + b * f))
        })
        .collect();
    if deltas.len() < MIN_POINTS {
        return None;
    }
    deltas.sort_by(f64::total_cmp);
    Some(deltas[deltas.len() / 2])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam() -> RectifiedCamera {
        RectifiedCamera::test_camera()
    }

    /// A flat strand at height `v` from u = 100 to 200 at depth 10, seen in the right image
    /// `delta` px higher.
    fn flat(delta: f64) -> (Vec<Keypoint2>, Vec<Region>, ColumnProfiles) {
        let c = cam();
        let d = c.disparity_from_depth(10.0);
        let v = |u: f64| 50.0 + 0.02 * u;
        let kps: Vec<Keypoint2> = (100..=200).map(|u| Keypoint2 { u: u as f64, v: v(u as f64), disparity: None, disparity_sigma: f64::INFINITY, path_pos: u as f64, row_sine: 0.02 }).collect();
        let regions: Vec<Region> = kps.iter().map(|k| Region { u: k.u, v: k.v, eps_px: 1.5, z: 10.0, z_lower: 9.0, z_upper: 11.0, measured: false, sigma_z: f64::INFINITY, path_pos: k.path_pos }).collect();
        let cols = (0..640).map(|x| { let u = x as f64 + d; if (100.0..=200.0).contains(&u) { vec![v(u) - delta] } else { Vec::new() } }).collect();
        (kps, regions, ColumnProfiles::from_columns(cols))
    }

    #[test]
    fn the_offset_between_the_views_is_read_off_a_flat_strand() {
        for delta in [0.0, 0.4, -1.0] {
            let (kps, regions, right) = flat(delta);
            let got = vertical_offset(&kps, &regions, &right, &cam()).expect("an estimate");
            assert!((got - delta).abs() < 0.02, "δ {delta}: got {got}");
        }
    }

    #[test]
    fn a_steep_thread_gives_no_estimate() {
        let (mut kps, regions, right) = flat(0.5);
        kps.iter_mut().for_each(|k| k.row_sine = 0.9);
        assert_eq!(vertical_offset(&kps, &regions, &right, &cam()), None);
    }
}
