//! Stereo image pairs: from two files, from one side-by-side file (the simulated dataset),
//! from in-memory RGB8 buffers (the simulated dVRK renderer) or from OpenCV matrices.
//! Input of docs/method.md §1 (step 1) and §2; images are stored as 8-bit BGR (OpenCV's order).

use std::path::Path;

use opencv::core::{self, Mat, Rect};
use opencv::prelude::*;

use super::error::{CvContext, PerceptionError};

/// A left/right image pair of equal size (8-bit, 3 channels, BGR).
#[derive(Debug)]
pub struct StereoPair {
    pub left: Mat,
    pub right: Mat,
    /// Where the images came from, for messages.
    pub name: String,
}

/// Pixels of an image file read (the limit of docs/limits.md), checked from a PNG's header
/// before OpenCV decodes it.
pub const MAX_IMAGE_PIXELS: u64 = 40_000_000;

/// Width and height from a PNG's header (its IHDR chunk), if the file is a PNG.
fn png_size(path: &Path) -> std::io::Result<Option<(u32, u32)>> {
    use std::io::Read as _;
    let mut head = [0u8; 24];
    let mut f = std::fs::File::open(path)?;
    let mut got = 0;
    while got < head.len() {
        match f.read(&mut head[got..])? {
            0 => break,
            n => got += n,
        }
    }
    if got < 24 || &head[..8] != b"\x89PNG\r\n\x1a\n" || &head[12..16] != b"IHDR" {
        return Ok(None);
    }
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    Ok(Some((be(&head[16..20]), be(&head[20..24]))))
}

fn read_color(path: &Path) -> Result<Mat, PerceptionError> {
    let err = |reason: String| PerceptionError::ImageRead { path: path.to_path_buf(), reason };
    if !path.is_file() {
        return Err(err("no such file".into()));
    }
    if let Some((w, h)) = png_size(path).map_err(|e| err(e.to_string()))?
        && u64::from(w) * u64::from(h) > MAX_IMAGE_PIXELS
    {
        return Err(err(format!("it is {w} × {h} pixels, more than the limit of {MAX_IMAGE_PIXELS} (see docs/limits.md)")));
    }
    let m = opencv::imgcodecs::imread(path, opencv::imgcodecs::IMREAD_COLOR).map_err(|e| err(e.message))?;
    if m.empty() || m.cols() == 0 || m.rows() == 0 {
        return Err(err("not a decodable image".into()));
    }
    Ok(m)
}

impl StereoPair {
    /// A pair from OpenCV matrices (8-bit, 1 or 3 channels; grey is expanded to BGR).
    pub fn from_mats(left: Mat, right: Mat, name: impl Into<String>) -> Result<Self, PerceptionError> {
        let name = name.into();
        let to_bgr = |m: Mat, side: &str| -> Result<Mat, PerceptionError> {
            match (m.depth(), m.channels()) {
                (core::CV_8U, 3) => Ok(m),
                (core::CV_8U, 1) => {
                    let mut o = Mat::default();
                    opencv::imgproc::cvt_color_def(&m, &mut o, opencv::imgproc::COLOR_GRAY2BGR).stage("grey to BGR")?;
                    Ok(o)
                }
                (d, c) => Err(PerceptionError::BadBuffer { what: format!("{name} {side}"), reason: format!("expected 8-bit 1 or 3 channels, got depth {d} with {c} channels") }),
            }
        };
        let left = to_bgr(left, "left")?;
        let right = to_bgr(right, "right")?;
        if left.size().stage("size")? != right.size().stage("size")? {
            return Err(PerceptionError::SizeMismatch { what: name, left_w: left.cols(), left_h: left.rows(), right_w: right.cols(), right_h: right.rows() });
        }
        if left.empty() {
            return Err(PerceptionError::BadBuffer { what: name, reason: "empty image".into() });
        }
        Ok(Self { left, right, name })
    }

    /// A pair from two image files.
    pub fn from_files(left: impl AsRef<Path>, right: impl AsRef<Path>) -> Result<Self, PerceptionError> {
        let (l, r) = (left.as_ref(), right.as_ref());
        let lm = read_color(l)?;
        let rm = read_color(r)?;
        Self::from_mats(lm, rm, format!("{} | {}", l.display(), r.display()))
    }

    /// A pair from one image holding left and right side by side (left half, right half).
    pub fn from_side_by_side_file(path: impl AsRef<Path>) -> Result<Self, PerceptionError> {
        let p = path.as_ref();
        let m = read_color(p)?;
        Self::from_side_by_side(&m, p.display().to_string())
    }

    /// Split a side-by-side image into a pair (the width must be even).
    pub fn from_side_by_side(m: &Mat, name: impl Into<String>) -> Result<Self, PerceptionError> {
        let name = name.into();
        if m.cols() % 2 != 0 || m.cols() < 2 {
            return Err(PerceptionError::BadBuffer { what: name, reason: format!("side-by-side image width {} is not even", m.cols()) });
        }
        let w = m.cols() / 2;
        let l = Mat::roi(m, Rect::new(0, 0, w, m.rows())).stage("split")?.try_clone().stage("split")?;
        let r = Mat::roi(m, Rect::new(w, 0, w, m.rows())).stage("split")?.try_clone().stage("split")?;
        Self::from_mats(l, r, name)
    }

    /// A pair from raw RGB8 buffers (row-major, `width * height * 3` bytes each), as the
    /// simulated dVRK renders them.
    pub fn from_rgb8(width: usize, height: usize, left: &[u8], right: &[u8]) -> Result<Self, PerceptionError> {
        let conv = |buf: &[u8], side: &str| -> Result<Mat, PerceptionError> {
            if width == 0 || height == 0 || buf.len() != width * height * 3 {
                return Err(PerceptionError::BadBuffer {
                    what: format!("rgb8 {side}"),
                    reason: format!("expected {}x{}x3 = {} bytes, got {}", width, height, width * height * 3, buf.len()),
                });
            }
            let flat = Mat::from_slice(buf).stage("rgb8 buffer")?;
            let m = flat.reshape(3, height as i32).stage("rgb8 buffer")?;
            let mut bgr = Mat::default();
            opencv::imgproc::cvt_color_def(&m, &mut bgr, opencv::imgproc::COLOR_RGB2BGR).stage("rgb8 to BGR")?;
            Ok(bgr)
        };
        Self::from_mats(conv(left, "left")?, conv(right, "right")?, "rgb8 buffers")
    }

    pub fn width(&self) -> i32 {
        self.left.cols()
    }
    pub fn height(&self) -> i32 {
        self.left.rows()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A PNG of `w` × `h` pixels that is only its header (and an empty image chunk): what
    /// an image bomb looks like before it is decoded.
    fn png_header_only(w: u32, h: u32) -> Vec<u8> {
        fn crc32(data: &[u8]) -> u32 {
            let mut c = 0xffff_ffffu32;
            for &b in data {
                c ^= u32::from(b);
                for _ in 0..8 {
                    c = if c & 1 != 0 { 0xedb8_8320 ^ (c >> 1) } else { c >> 1 };
                }
            }
            !c
        }
        let chunk = |kind: &[u8], data: &[u8]| {
            let mut v = (data.len() as u32).to_be_bytes().to_vec();
            let body: Vec<u8> = kind.iter().chain(data).copied().collect();
            v.extend(&body);
            v.extend(crc32(&body).to_be_bytes());
            v
        };
        let mut ihdr = w.to_be_bytes().to_vec();
        ihdr.extend(h.to_be_bytes());
        ihdr.extend([8, 2, 0, 0, 0]); // 8-bit RGB
        let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
        png.extend(chunk(b"IHDR", &ihdr));
        png.extend(chunk(b"IDAT", &[]));
        png.extend(chunk(b"IEND", &[]));
        png
    }

    #[test]
    fn an_image_too_large_is_refused_from_its_header() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bomb.png");
        std::fs::write(&p, png_header_only(30_000, 30_000)).unwrap();
        assert_eq!(png_size(&p).unwrap(), Some((30_000, 30_000)));
        let e = read_color(&p).map(|_| ()).unwrap_err().to_string();
        assert!(e.contains("30000 × 30000 pixels, more than the limit"), "{e}");
    }

    #[test]
    fn rgb8_buffers_and_bad_sizes() {
        let (w, h) = (8, 4);
        let mut l = vec![0u8; w * h * 3];
        l[0] = 255; // red in pixel (0,0)
        let r = vec![10u8; w * h * 3];
        let p = StereoPair::from_rgb8(w, h, &l, &r).unwrap();
        assert_eq!((p.width(), p.height()), (8, 4));
        let px = p.left.at_2d::<core::Vec3b>(0, 0).unwrap();
        assert_eq!(px[2], 255, "stored as BGR");
        assert!(matches!(StereoPair::from_rgb8(w, h, &l, &r[..10]), Err(PerceptionError::BadBuffer { .. })));
        let a = Mat::new_rows_cols_with_default(4, 8, core::CV_8UC3, core::Scalar::all(0.0)).unwrap();
        let b = Mat::new_rows_cols_with_default(4, 6, core::CV_8UC3, core::Scalar::all(0.0)).unwrap();
        assert!(matches!(StereoPair::from_mats(a, b, "t"), Err(PerceptionError::SizeMismatch { .. })));
    }

    #[test]
    fn unreadable_file_is_a_typed_error() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.png");
        std::fs::write(&p, b"not a png").unwrap();
        let e = StereoPair::from_side_by_side_file(&p).unwrap_err();
        assert!(matches!(e, PerceptionError::ImageRead { .. }), "{e}");
        assert!(e.to_string().contains("x.png"));
    }
}
