//! `sensor_msgs/Image` data to the robot interface's RGB image: rgb8, bgr8, rgba8, bgra8 and
//! mono8 (what gscam, stereo_image_proc and the simulator's server send). Sizes are checked,
//! so a malformed message is an error, never a panic.

use reel_robot::Image;

use crate::camera_feed::RawImage;

/// Converts an image, or says why it cannot.
pub fn to_rgb(m: &RawImage) -> Result<Image, String> {
    let (channels, order): (usize, [usize; 3]) = match m.encoding.as_str() {
        "rgb8" => (3, [0, 1, 2]),
        "bgr8" => (3, [2, 1, 0]),
        "rgba8" => (4, [0, 1, 2]),
        "bgra8" => (4, [2, 1, 0]),
        "mono8" | "8UC1" => (1, [0, 0, 0]),
        other => return Err(format!("unsupported image encoding `{other}` (rgb8, bgr8, rgba8, bgra8 or mono8)")),
    };
    let (w, h) = (m.width as usize, m.height as usize);
    if w == 0 || h == 0 {
        return Err(format!("empty image {w}×{h}"));
    }
    let row = w.checked_mul(channels).ok_or("image too large")?;
    let step = m.step as usize;
    if step < row {
        return Err(format!("row step {step} B is shorter than a row of {w} pixels ({row} B)"));
    }
    let need = step.checked_mul(h - 1).and_then(|x| x.checked_add(row)).ok_or("image too large")?;
    if m.data.len() < need {
        return Err(format!("{} B of data for a {w}×{h} {} image (needs {need} B)", m.data.len(), m.encoding));
    }
    let mut rgb = Vec::with_capacity(w * h * 3);
    for y in 0..h {
        let r = &m.data[y * step..y * step + row];
        for px in r.chunks_exact(channels) {
            rgb.extend_from_slice(&[px[order[0]], px[order[1]], px[order[2]]]);
        }
    }
    Ok(Image { width: m.width, height: m.height, rgb })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn converts_and_refuses_malformed() {
        let m = RawImage { width: 2, height: 1, encoding: "bgr8".into(), step: 7, data: vec![1, 2, 3, 4, 5, 6, 0] };
        assert_eq!(to_rgb(&m).unwrap().rgb, vec![3, 2, 1, 6, 5, 4]);
        let short = RawImage { data: vec![1, 2, 3], ..m.clone() };
        assert!(to_rgb(&short).is_err());
        let bad_step = RawImage { step: 2, ..m.clone() };
        assert!(to_rgb(&bad_step).is_err());
        let odd = RawImage { encoding: "16UC1".into(), ..m };
        assert!(to_rgb(&odd).is_err());
    }
}
