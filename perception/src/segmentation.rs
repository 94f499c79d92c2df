//! Thread segmentation behind a trait (docs/method.md §1, step 1: masks M_L, M_R).
//!
//! The default [`ThresholdSegmenter`] is classical: a contrast map (black-hat = morphological
//! closing − image, for a dark thread on a light background; or a hue/saturation distance for
//! a coloured thread on tissue), a hysteresis threshold set from the image's own noise level
//! (high = max(min_contrast, median + k·1.4826·MAD of the contrast map, which is dominated by
//! background), low = high·hysteresis_ratio, low pixels kept only when connected to high ones),
//! a small morphological closing, and removal of small connected components. Besides the binary mask it returns the contrast map, which
//! the sub-pixel stereo matcher uses as a weight (intensity-weighted centroids).

use opencv::core::{self, Mat, Point, Scalar, Size};
use opencv::imgproc;
use opencv::prelude::*;

use super::error::{CvContext, PerceptionError};

/// A thread mask (CV_8U, 0 or 255) and a contrast/weight map (CV_32F, ≥ 0, 0 off the thread).
#[derive(Debug)]
pub struct Segmentation {
    pub mask: Mat,
    pub weight: Mat,
}

impl Segmentation {
    /// Number of thread pixels.
    pub fn count(&self) -> Result<i32, PerceptionError> {
        core::count_non_zero(&self.mask).stage("count mask")
    }
}

/// Anything that turns a BGR image into a thread segmentation.
pub trait Segmenter: Send + Sync {
    fn segment(&self, bgr: &Mat) -> Result<Segmentation, PerceptionError>;
}

/// What the thread looks like.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum ThreadAppearance {
    /// Dark thread on a lighter background (grey-level black-hat).
    DarkOnLight,
    /// Coloured thread: hue within [hue_min, hue_max] (OpenCV hue 0..180, wrap-around allowed
    /// when hue_min > hue_max), saturation ≥ sat_min, value ≥ val_min (0..255).
    Coloured { hue_min: f64, hue_max: f64, sat_min: f64, val_min: f64 },
}

/// Parameters of the classical segmenter (pixels and grey levels).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SegmentationConfig {
    pub appearance: ThreadAppearance,
    /// Side of the black-hat structuring element: larger than the thread is wide.
    pub blackhat_kernel: i32,
    /// Lowest high threshold (grey levels of contrast) of a thread pixel.
    pub min_contrast: f64,
    /// The high threshold is at least this many robust noise σ above the median contrast.
    pub noise_sigmas: f64,
    /// Low threshold of the hysteresis as a fraction of the high one.
    pub hysteresis_ratio: f64,
    /// Side of the closing that bridges one-pixel gaps (0 or 1 = none).
    pub close_kernel: i32,
    /// Connected components smaller than this (pixels) are noise.
    pub min_component_area: i32,
    /// Median filter of the binary mask (odd side; 0 or 1 = none). Only for coloured threads by
    /// default: a dark thread can be one pixel wide.
    pub median_px: i32,
}

impl Default for SegmentationConfig {
    fn default() -> Self {
        Self { appearance: ThreadAppearance::DarkOnLight, blackhat_kernel: 15, min_contrast: 10.0, noise_sigmas: 6.0, hysteresis_ratio: 1.0, close_kernel: 3, min_component_area: 5, median_px: 0 }
    }
}

/// Thresholding + morphology (see the module doc).
#[derive(Debug, Clone, Default)]
pub struct ThresholdSegmenter {
    pub config: SegmentationConfig,
}

impl ThresholdSegmenter {
    pub fn new(config: SegmentationConfig) -> Self {
        Self { config }
    }

    /// The contrast map (CV_32F) and, for a dark thread, the same values as CV_8U.
    fn contrast(&self, bgr: &Mat) -> Result<(Mat, Option<Mat>), PerceptionError> {
        let c = &self.config;
        match &c.appearance {
            ThreadAppearance::DarkOnLight => {
                let mut grey = Mat::default();
                imgproc::cvt_color_def(bgr, &mut grey, imgproc::COLOR_BGR2GRAY).stage("segmentation grey")?;
                let k = c.blackhat_kernel.max(3) | 1;
                let kernel = imgproc::get_structuring_element(imgproc::MORPH_ELLIPSE, Size::new(k, k), Point::new(-1, -1)).stage("kernel")?;
                let mut bh = Mat::default();
                imgproc::morphology_ex(&grey, &mut bh, imgproc::MORPH_BLACKHAT, &kernel, Point::new(-1, -1), 1,
                    core::BORDER_REPLICATE, Scalar::all(0.0)).stage("black-hat")?;
                let mut f = Mat::default();
                bh.convert_to(&mut f, core::CV_32F, 1.0, 0.0).stage("contrast")?;
                Ok((f, Some(bh)))
            }
            ThreadAppearance::Coloured { hue_min, hue_max, sat_min, val_min } => {
                let mut hsv = Mat::default();
                imgproc::cvt_color_def(bgr, &mut hsv, imgproc::COLOR_BGR2HSV).stage("segmentation hsv")?;
                let mut m = Mat::default();
                if hue_min <= hue_max {
                    core::in_range(&hsv, &Scalar::new(*hue_min, *sat_min, *val_min, 0.0), &Scalar::new(*hue_max, 255.0, 255.0, 0.0), &mut m).stage("hue range")?;
                } else {
                    let (mut a, mut b) = (Mat::default(), Mat::default());
                    core::in_range(&hsv, &Scalar::new(*hue_min, *sat_min, *val_min, 0.0), &Scalar::new(180.0, 255.0, 255.0, 0.0), &mut a).stage("hue range")?;
                    core::in_range(&hsv, &Scalar::new(0.0, *sat_min, *val_min, 0.0), &Scalar::new(*hue_max, 255.0, 255.0, 0.0), &mut b).stage("hue range")?;
                    core::bitwise_or_def(&a, &b, &mut m).stage("hue range")?;
                }
                // weight = saturation inside the hue band
                let mut ch = core::Vector::<Mat>::new();
                core::split(&hsv, &mut ch).stage("hsv split")?;
                let sat = ch.get(1).stage("hsv split")?;
                let mut w = Mat::default();
                sat.copy_to_masked(&mut w, &m).stage("weight")?;
                let mut f = Mat::default();
                w.convert_to(&mut f, core::CV_32F, 1.0, 0.0).stage("contrast")?;
                Ok((f, None))
            }
        }
    }
}

impl Segmenter for ThresholdSegmenter {
    fn segment(&self, bgr: &Mat) -> Result<Segmentation, PerceptionError> {
        let c = &self.config;
        if c.min_contrast < 0.0 || !c.min_contrast.is_finite() {
            return Err(PerceptionError::Config { field: "segmentation.min_contrast", reason: "must be ≥ 0".into() });
        }
        let (contrast, contrast8) = self.contrast(bgr)?;
        let (high, low) = if matches!(c.appearance, ThreadAppearance::DarkOnLight) {
            let (med, mad) = match &contrast8 {
                Some(c8) => median_mad_u8(c8)?,
                None => median_mad(&contrast)?,
            };
            let high = c.min_contrast.max(med + c.noise_sigmas * 1.4826 * mad);
            tracing::debug!(median = med, mad, high, "segmentation threshold");
            (high, high * c.hysteresis_ratio.clamp(0.0, 1.0))
        } else {
            (0.5, 0.5)
        };
        let mut mask = hysteresis(&contrast, high, low)?;
        if c.median_px > 1 {
            // salt-and-pepper removal on the binary mask (image noise makes colour bands speckle)
            let mut m = Mat::default();
            imgproc::median_blur(&mask, &mut m, c.median_px | 1).stage("median")?;
            mask = m;
        }
        if c.close_kernel > 1 {
            let kernel = imgproc::get_structuring_element(imgproc::MORPH_ELLIPSE, Size::new(c.close_kernel, c.close_kernel), Point::new(-1, -1)).stage("kernel")?;
            let mut closed = Mat::default();
            imgproc::morphology_ex(&mask, &mut closed, imgproc::MORPH_CLOSE, &kernel, Point::new(-1, -1), 1,
                core::BORDER_CONSTANT, Scalar::all(0.0)).stage("closing")?;
            mask = closed;
        }
        // drop small components (labelled inside the bounding box of the mask only: the same
        // components, without labelling the empty rest of the image)
        let mut nz = core::Vector::<Point>::new();
        core::find_non_zero(&mask, &mut nz).stage("components")?;
        if !nz.is_empty() {
            let bb = imgproc::bounding_rect(&nz).stage("components")?;
            let sub = Mat::roi(&mask, bb).stage("components")?.try_clone().stage("components")?;
            let mut labels = Mat::default();
            let mut stats = Mat::default();
            let mut cents = Mat::default();
            let n = imgproc::connected_components_with_stats(&sub, &mut labels, &mut stats, &mut cents, 8, core::CV_32S).stage("components")?;
            let mut keep = vec![false; n as usize];
            for i in 1..n {
                let area = *stats.at_2d::<i32>(i, imgproc::CC_STAT_AREA).stage("components")?;
                keep[i as usize] = area >= c.min_component_area;
            }
            if keep.iter().skip(1).any(|k| !k) {
                for y in 0..bb.height {
                    let lab = labels.at_row::<i32>(y).stage("components")?;
                    let mrow = mask.at_row_mut::<u8>(y + bb.y).stage("components")?;
                    for (x, &l) in lab.iter().enumerate() {
                        if l > 0 && !keep[l as usize] {
                            mrow[x + bb.x as usize] = 0;
                        }
                    }
                }
            }
        }
        // weight: contrast on and next to the mask (anti-aliased edges count), 0 elsewhere
        let kernel = imgproc::get_structuring_element(imgproc::MORPH_RECT, Size::new(3, 3), Point::new(-1, -1)).stage("kernel")?;
        let mut near = Mat::default();
        imgproc::dilate(&mask, &mut near, &kernel, Point::new(-1, -1), 1, core::BORDER_CONSTANT, Scalar::all(0.0)).stage("dilate")?;
        let mut weight = Mat::new_rows_cols_with_default(contrast.rows(), contrast.cols(), core::CV_32F, Scalar::all(0.0)).stage("weight")?;
        contrast.copy_to_masked(&mut weight, &near).stage("weight")?;
        Ok(Segmentation { mask, weight })
    }
}

/// [`median_mad`] of a CV_8U map (the same histogram, without converting each value).
fn median_mad_u8(m: &Mat) -> Result<(f64, f64), PerceptionError> {
    let mut hists = [[0usize; 257]; 4];
    let mut n = 0usize;
    for y in 0..m.rows() {
        let row = m.at_row::<u8>(y).stage("contrast statistics")?;
        let mut chunks = row.chunks_exact(4);
        for c in &mut chunks {
            hists[0][c[0] as usize] += 1;
            hists[1][c[1] as usize] += 1;
            hists[2][c[2] as usize] += 1;
            hists[3][c[3] as usize] += 1;
        }
        for &v in chunks.remainder() {
            hists[0][v as usize] += 1;
        }
        n += row.len();
    }
    let mut hist = [0usize; 257];
    for (i, h) in hist.iter_mut().enumerate() {
        *h = hists.iter().map(|x| x[i]).sum();
    }
    Ok(median_mad_of_hist(&hist, n))
}

/// Median and median absolute deviation of a CV_32F map (contrast values are small
/// integers: a 256-bin histogram of the rounded values is exact enough).
fn median_mad(m: &Mat) -> Result<(f64, f64), PerceptionError> {
    // four interleaved histograms: runs of equal background values would otherwise make
    // every increment wait for the previous one
    let mut hists = [[0usize; 257]; 4];
    let mut n = 0usize;
    // round half up of a non-negative value (the black-hat values are integers);
    // `f32::round` is a libm call and was the cost of the whole statistic
    let bin = |v: f32| ((v.max(0.0) + 0.5) as usize).min(256);
    for y in 0..m.rows() {
        let row = m.at_row::<f32>(y).stage("contrast statistics")?;
        let mut chunks = row.chunks_exact(4);
        for c in &mut chunks {
            hists[0][bin(c[0])] += 1;
            hists[1][bin(c[1])] += 1;
            hists[2][bin(c[2])] += 1;
            hists[3][bin(c[3])] += 1;
        }
        for &v in chunks.remainder() {
            hists[0][bin(v)] += 1;
        }
        n += row.len();
    }
    let mut hist = [0usize; 257];
    for (i, h) in hist.iter_mut().enumerate() {
        *h = hists.iter().map(|x| x[i]).sum();
    }
    Ok(median_mad_of_hist(&hist, n))
}

/// Median and MAD from a histogram of integer values (bin i = value i) of n samples.
fn median_mad_of_hist(hist: &[usize; 257], n: usize) -> (f64, f64) {
    let quantile = |h: &[usize], q: f64| -> f64 {
        let target = (q * n as f64).ceil() as usize;
        let mut acc = 0;
        for (i, &c) in h.iter().enumerate() {
            acc += c;
            if acc >= target.max(1) {
                return i as f64;
            }
        }
        (h.len() - 1) as f64
    };
    let med = quantile(hist, 0.5);
    let mut dev = [0usize; 257];
    for (i, &c) in hist.iter().enumerate() {
        dev[((i as f64 - med).abs() as usize).min(256)] += c;
    }
    (med, quantile(&dev, 0.5))
}

/// Pixels ≥ low that are 8-connected to a pixel ≥ high, as a 0/255 CV_8U mask.
fn hysteresis(contrast: &Mat, high: f64, low: f64) -> Result<Mat, PerceptionError> {
    let mut lo = Mat::default();
    imgproc::threshold(contrast, &mut lo, low, 255.0, imgproc::THRESH_BINARY).stage("threshold")?;
    let mut lo8 = Mat::default();
    lo.convert_to(&mut lo8, core::CV_8U, 1.0, 0.0).stage("threshold")?;
    if low >= high {
        // every pixel above `low` is also ≥ `high`: each component is strong
        return Ok(lo8);
    }
    let mut labels = Mat::default();
    let n = imgproc::connected_components(&lo8, &mut labels, 8, core::CV_32S).stage("hysteresis")?;
    let mut strong = vec![false; n.max(1) as usize];
    for y in 0..contrast.rows() {
        let c = contrast.at_row::<f32>(y).stage("hysteresis")?;
        let l = labels.at_row::<i32>(y).stage("hysteresis")?;
        for (cv, &lv) in c.iter().zip(l) {
            if lv > 0 && (*cv as f64) >= high {
                strong[lv as usize] = true;
            }
        }
    }
    for y in 0..lo8.rows() {
        let l = labels.at_row::<i32>(y).stage("hysteresis")?.to_vec();
        let m = lo8.at_row_mut::<u8>(y).stage("hysteresis")?;
        for (mv, lv) in m.iter_mut().zip(l) {
            if lv > 0 && !strong[lv as usize] {
                *mv = 0;
            }
        }
    }
    Ok(lo8)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn canvas(bg: f64) -> Mat {
        Mat::new_rows_cols_with_default(60, 80, core::CV_8UC3, Scalar::all(bg)).unwrap()
    }

    #[test]
    fn dark_line_on_light_background() {
        let mut img = canvas(200.0);
        imgproc::line(&mut img, Point::new(5, 10), Point::new(70, 50), Scalar::all(60.0), 2, imgproc::LINE_AA, 0).unwrap();
        // an isolated two-pixel speck is removed (smaller than min_component_area)
        *img.at_2d_mut::<core::Vec3b>(5, 70).unwrap() = core::Vec3b::from([60, 60, 60]);
        *img.at_2d_mut::<core::Vec3b>(5, 71).unwrap() = core::Vec3b::from([60, 60, 60]);
        let s = ThresholdSegmenter::default().segment(&img).unwrap();
        let n = s.count().unwrap();
        assert!(n > 100 && n < 400, "{n}");
        assert_eq!(*s.mask.at_2d::<u8>(5, 70).unwrap(), 0);
        assert_eq!(*s.mask.at_2d::<u8>(30, 38).unwrap(), 255);
    }

    #[test]
    fn coloured_thread_on_tissue_and_empty_image() {
        let mut img = canvas(0.0);
        imgproc::rectangle(&mut img, core::Rect::new(0, 0, 80, 60), Scalar::new(120.0, 130.0, 200.0, 0.0), -1, imgproc::LINE_8, 0).unwrap(); // pinkish tissue (BGR)
        imgproc::line(&mut img, Point::new(5, 30), Point::new(75, 30), Scalar::new(200.0, 60.0, 20.0, 0.0), 2, imgproc::LINE_8, 0).unwrap(); // blue thread
        let cfg = SegmentationConfig { appearance: ThreadAppearance::Coloured { hue_min: 95.0, hue_max: 130.0, sat_min: 80.0, val_min: 40.0 }, ..Default::default() };
        let s = ThresholdSegmenter::new(cfg).segment(&img).unwrap();
        assert_eq!(*s.mask.at_2d::<u8>(30, 40).unwrap(), 255);
        assert_eq!(*s.mask.at_2d::<u8>(10, 40).unwrap(), 0);
        let blank = canvas(200.0);
        assert_eq!(ThresholdSegmenter::default().segment(&blank).unwrap().count().unwrap(), 0);
    }
}
