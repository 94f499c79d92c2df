//! Drawing a stress pair with OpenCV from its ground truth ([`StressScene`]): each view is the
//! background (a grey level, a gradient, a smooth texture), the thread drawn as a polyline of
//! its projected centreline at 4× resolution and averaged down (so a 1.3-px thread covers
//! pixels by the fraction it does), bright occluders in front of it, then, in the right view,
//! the residual vertical misalignment (`eval/misalignment.rs`), and last the image noise of
//! both sensors. The views are rectified apart from the misalignment: a point at depth z is
//! f·b/z px further left in the right view, on the same row up to δ.

use nalgebra::Vector3;
use opencv::core::{self, Mat, Point, Rect, Scalar, Size, Vector};
use opencv::imgproc;
use opencv::prelude::*;

use reel_perception::StereoPair;
use reel_perception::error::{CvContext, PerceptionError};

use super::scene::{HEIGHT, StressScene, WIDTH};

/// Supersampling of the thread's drawing.
const SUPER: i32 = 4;
/// Fractional bits of the drawing coordinates.
const SHIFT: i32 = 4;

/// The pair of a scene (left, right; BGR, 8 bit).
pub fn render(scene: &StressScene) -> Result<StereoPair, PerceptionError> {
    let cam = scene.camera;
    let left_px: Vec<(f64, f64)> = scene.curve.iter().map(|p| cam.project_left(p)).collect();
    let right_px: Vec<(f64, f64)> = scene.curve.iter().map(|p| cam.project_right(p)).collect();
    let occ = |proj: &dyn Fn(&Vector3<f64>) -> (f64, f64)| -> Vec<([(f64, f64); 4], f64)> { scene.occluders.iter().map(|o| (o.corners.map(|c| proj(&c)), o.level)).collect() };
    let left_occ = occ(&|p| cam.project_left(p));
    let right_occ = occ(&|p| cam.project_right(p));
    let bg = background(scene)?;
    // the right view sees the background a little further left (it lies behind the thread)
    let bg_shift = (cam.fx * cam.baseline / (scene.curve[scene.apex].z + 20.0)).round() as i32;
    let left = view(scene, &bg, 0, &left_px, &left_occ, scene.noise_seeds.0, None)?;
    let right = view(scene, &bg, bg_shift, &right_px, &right_occ, scene.noise_seeds.1, Some(&scene.misalignment))?;
    StereoPair::from_mats(left, right, format!("stress {}", scene.seed))
}

/// The background, wider than the image by a margin on the right (the right view's shift).
fn background(scene: &StressScene) -> Result<Mat, PerceptionError> {
    const MARGIN: i32 = 80;
    let b = &scene.background;
    let (w, h) = (WIDTH + MARGIN, HEIGHT);
    let mut low = Mat::new_rows_cols_with_default(h / 16 + 2, w / 16 + 2, core::CV_32F, Scalar::all(0.0)).stage("stress background")?;
    let mut rng = core::RNG::new(b.texture_seed).stage("stress background")?;
    rng.fill(&mut low, core::RNG_NORMAL, &Scalar::all(0.0), &Scalar::all(b.texture), false).stage("stress background")?;
    let mut tex = Mat::default();
    imgproc::resize(&low, &mut tex, Size::new(w, h), 0.0, 0.0, imgproc::INTER_CUBIC).stage("stress background")?;
    let mut out = Mat::new_rows_cols_with_default(h, w, core::CV_32F, Scalar::all(0.0)).stage("stress background")?;
    for y in 0..h {
        let t = tex.at_row::<f32>(y).stage("stress background")?.to_vec();
        let row = out.at_row_mut::<f32>(y).stage("stress background")?;
        for (x, o) in row.iter_mut().enumerate() {
            *o = (b.level + b.gradient.0 * (x as f64 / w as f64 - 0.5) + b.gradient.1 * (y as f64 / h as f64 - 0.5)) as f32 + t[x];
        }
    }
    Ok(out)
}

/// Coverage (0..1, CV_32F, image size) of a polyline `width` px wide.
fn thread_coverage(px: &[(f64, f64)], width: f64) -> Result<Mat, PerceptionError> {
    let mut cov = Mat::new_rows_cols_with_default(HEIGHT, WIDTH, core::CV_32F, Scalar::all(0.0)).stage("stress thread")?;
    // draw only around the thread's part inside the image (plus a margin), at SUPER× resolution
    let margin = width + 4.0;
    let inside: Vec<&(f64, f64)> = px.iter().filter(|p| p.0 > -margin && p.1 > -margin && p.0 < WIDTH as f64 + margin && p.1 < HEIGHT as f64 + margin).collect();
    if inside.is_empty() {
        return Ok(cov);
    }
    let (x0, y0) = inside.iter().fold((f64::INFINITY, f64::INFINITY), |a, p| (a.0.min(p.0), a.1.min(p.1)));
    let (x1, y1) = inside.iter().fold((f64::NEG_INFINITY, f64::NEG_INFINITY), |a, p| (a.0.max(p.0), a.1.max(p.1)));
    let roi = Rect::new(((x0 - margin).floor() as i32).max(0), ((y0 - margin).floor() as i32).max(0), 0, 0);
    let roi = Rect::new(roi.x, roi.y, (((x1 + margin).ceil() as i32).min(WIDTH) - roi.x).max(1), (((y1 + margin).ceil() as i32).min(HEIGHT) - roi.y).max(1));
    let mut hi = Mat::new_rows_cols_with_default(roi.height * SUPER, roi.width * SUPER, core::CV_8U, Scalar::all(0.0)).stage("stress thread")?;
    // a low-resolution pixel x covers the high-resolution pixels SUPER·x .. SUPER·x + SUPER − 1,
    // so its centre is at SUPER·x + (SUPER − 1)/2
    let scale = (SUPER << SHIFT) as f64;
    let off = 0.5 * (SUPER - 1) as f64 * (1 << SHIFT) as f64;
    let pts: Vector<Point> = px
        .iter()
        .map(|&(u, v)| Point::new(((u - roi.x as f64) * scale + off).round() as i32, ((v - roi.y as f64) * scale + off).round() as i32))
        .collect();
    let mut polys = Vector::<Vector<Point>>::new();
    polys.push(pts);
    let thickness = ((width * SUPER as f64).round() as i32).max(1);
    imgproc::polylines(&mut hi, &polys, false, Scalar::all(255.0), thickness, imgproc::LINE_AA, SHIFT).stage("stress thread")?;
    let mut low = Mat::default();
    imgproc::resize(&hi, &mut low, Size::new(roi.width, roi.height), 0.0, 0.0, imgproc::INTER_AREA).stage("stress thread")?;
    let mut lowf = Mat::default();
    low.convert_to(&mut lowf, core::CV_32F, 1.0 / 255.0, 0.0).stage("stress thread")?;
    let mut dst = Mat::roi_mut(&mut cov, roi).stage("stress thread")?;
    lowf.copy_to(&mut dst).stage("stress thread")?;
    Ok(cov)
}

/// Coverage (0..1, CV_32F) of the occluders' quads, with their levels.
fn occluder_coverage(quads: &[([(f64, f64); 4], f64)]) -> Result<Vec<(Mat, f64)>, PerceptionError> {
    let mut out = Vec::new();
    for (q, level) in quads {
        let mut m = Mat::new_rows_cols_with_default(HEIGHT, WIDTH, core::CV_8U, Scalar::all(0.0)).stage("stress occluder")?;
        let s = (1 << SHIFT) as f64;
        let pts: Vector<Point> = q.iter().map(|&(u, v)| Point::new((u.clamp(-4000.0, 4000.0) * s).round() as i32, (v.clamp(-4000.0, 4000.0) * s).round() as i32)).collect();
        imgproc::fill_convex_poly(&mut m, &pts, Scalar::all(255.0), imgproc::LINE_AA, SHIFT).stage("stress occluder")?;
        let mut f = Mat::default();
        m.convert_to(&mut f, core::CV_32F, 1.0 / 255.0, 0.0).stage("stress occluder")?;
        out.push((f, *level));
    }
    Ok(out)
}

/// One view: background from column `bg_shift`, the thread, the occluders, the misalignment
/// (right view), the noise.
fn view(scene: &StressScene, bg: &Mat, bg_shift: i32, px: &[(f64, f64)], occ: &[([(f64, f64); 4], f64)], noise_seed: u64, misalignment: Option<&crate::eval::misalignment::Misalignment>) -> Result<Mat, PerceptionError> {
    let cov = thread_coverage(px, scene.width_px)?;
    let occs = occluder_coverage(occ)?;
    let mut img = Mat::new_rows_cols_with_default(HEIGHT, WIDTH, core::CV_32F, Scalar::all(0.0)).stage("stress view")?;
    let shift = bg_shift.clamp(0, bg.cols() - WIDTH) as usize;
    for y in 0..HEIGHT {
        let b = bg.at_row::<f32>(y).stage("stress view")?;
        let c = cov.at_row::<f32>(y).stage("stress view")?;
        let o: Vec<(&[f32], f32)> = occs.iter().map(|(m, l)| Ok((m.at_row::<f32>(y).stage("stress view")?, *l as f32))).collect::<Result<_, PerceptionError>>()?;
        let row = img.at_row_mut::<f32>(y).stage("stress view")?;
        for x in 0..WIDTH as usize {
            let mut g = b[x + shift] - scene.contrast as f32 * c[x];
            for (m, l) in &o {
                g = g * (1.0 - m[x]) + l * m[x];
            }
            row[x] = g;
        }
    }
    let mut img = match misalignment {
        Some(m) => m.apply(&img)?,
        None => img,
    };
    if scene.noise_std > 0.0 {
        let mut noise = Mat::new_rows_cols_with_default(HEIGHT, WIDTH, core::CV_32F, Scalar::all(0.0)).stage("stress noise")?;
        let mut rng = core::RNG::new(noise_seed).stage("stress noise")?;
        rng.fill(&mut noise, core::RNG_NORMAL, &Scalar::all(0.0), &Scalar::all(scene.noise_std), false).stage("stress noise")?;
        let mut sum = Mat::default();
        core::add(&img, &noise, &mut sum, &core::no_array(), -1).stage("stress noise")?;
        img = sum;
    }
    let mut g8 = Mat::default();
    img.convert_to(&mut g8, core::CV_8U, 1.0, 0.0).stage("stress view")?;
    let mut bgr = Mat::default();
    imgproc::cvt_color_def(&g8, &mut bgr, imgproc::COLOR_GRAY2BGR).stage("stress view")?;
    Ok(bgr)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_thread_is_drawn_where_the_truth_projects() {
        for seed in [5, 11, 23] {
            let s = StressScene::generate(seed);
            let pair = render(&s).unwrap();
            let grey = |m: &Mat, u: f64, v: f64| -> f64 {
                let (x, y) = ((u.round() as i32).clamp(0, WIDTH - 1), (v.round() as i32).clamp(0, HEIGHT - 1));
                m.at_2d::<core::Vec3b>(y, x).unwrap()[0] as f64
            };
            // the background around a point: the median of 8 pixels 9 px away
            let around = |m: &Mat, u: f64, v: f64| {
                let mut g: Vec<f64> = (0..8).map(|k| { let a = k as f64 * std::f64::consts::FRAC_PI_4; grey(m, u + 9.0 * a.cos(), v + 9.0 * a.sin()) }).collect();
                g.sort_by(f64::total_cmp);
                0.5 * (g[3] + g[4])
            };
            let dark = 0.3 * s.contrast * s.width_px.min(1.0);
            let vis = s.visible();
            let (mut darker, mut n) = (0, 0);
            for (p, _) in s.curve.iter().zip(&vis).filter(|(_, v)| **v).step_by(40) {
                let ((u, v), (ur, vr)) = (s.camera.project_left(p), s.project_right(p));
                n += 1;
                if grey(&pair.left, u, v) < around(&pair.left, u, v) - dark && grey(&pair.right, ur, vr) < around(&pair.right, ur, vr) - dark {
                    darker += 1;
                }
            }
            assert!(darker * 10 >= n * 8, "seed {seed}: {darker} of {n} thread points darker than around them in both views");
        }
    }

    #[test]
    fn the_same_seed_draws_the_same_pair() {
        let (a, b) = (render(&StressScene::generate(9)).unwrap(), render(&StressScene::generate(9)).unwrap());
        let mut diff = Mat::default();
        core::absdiff(&a.right, &b.right, &mut diff).unwrap();
        assert_eq!(core::count_non_zero(&diff.reshape(1, 0).unwrap()).unwrap(), 0);
    }
}
