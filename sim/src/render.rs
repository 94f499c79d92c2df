//! Software stereo renderer with a z-buffer: textured, shaded tissue mesh (perspective-correct
//! texture), gauze sheets, and capsules (thread segments as a tube of the thread's real
//! radius, needle, props, jaws) shaded analytically with anti-aliased silhouettes.
//!
//! Each view also yields a depth buffer and an id buffer (which primitive owns each pixel),
//! from which the ground truth's visible thread segments are derived. Optional Gaussian noise
//! and box blur are applied after shading, seeded for determinism.
//!
//! The parts: `raster` fills textured triangles, `grid` turns the tissue and the gauze sheets
//! into triangles, `capsule` draws the tubes, `post` blurs and adds noise, `encode` writes
//! PNG; `reference` keeps the former renderer, for the benchmark and the tests that compare
//! the two. A render runs on one core: trials run several simulations side by side, so threads
//! inside one render would not add throughput. A view dropped on a thread leaves its buffers
//! to the next views drawn there.

mod capsule;
mod encode;
mod grid;
mod post;
mod raster;
#[doc(hidden)]
pub mod reference;

use std::cell::RefCell;

use nalgebra::{Isometry3, Point3, Vector3};

use reel_robot::interface::{Image, StereoCalibration};
use crate::tissue::Texture;
use crate::world::World;

pub use encode::encode_png;
pub use post::degrade;

/// Pixel owner ids.
pub const ID_NONE: u32 = 0;
pub const ID_TISSUE: u32 = 1;
pub const ID_GAUZE: u32 = 2;
pub const ID_PROP: u32 = 3;
pub const ID_NEEDLE: u32 = 4;
pub const ID_TOOL: u32 = 5;
/// Thread segment k has id `ID_THREAD + k`.
pub const ID_THREAD: u32 = 16;

type V3 = Vector3<f64>;

/// A capsule to draw (world coordinates).
#[derive(Debug, Clone, Copy)]
pub struct Capsule {
    pub a: V3,
    pub b: V3,
    pub radius_m: f64,
    pub color: [f32; 3],
    pub specular: f32,
    pub id: u32,
}

/// One rendered view.
#[derive(Debug, Clone)]
pub struct View {
    pub width: usize,
    pub height: usize,
    pub color: Vec<[f32; 3]>,
    /// Camera-frame z of the nearest surface (f32::INFINITY where empty).
    pub depth: Vec<f32>,
    pub id: Vec<u32>,
}

/// A view's buffers: colour, depth, id.
type Buffers = (Vec<[f32; 3]>, Vec<f32>, Vec<u32>);

/// How many dropped views' buffers a thread keeps for its next views (a stereo pair's).
const SPARE_VIEWS: usize = 2;

thread_local! {
    /// Buffers of views dropped on this thread, for the next views. A fresh 640 × 480 view is
    /// 6 MB of new pages; in the benchmark the kernel's work to provide them was about a fifth
    /// of the time of a stereo pair. At most `SPARE_VIEWS` are kept (12 MB at 640 × 480).
    static SPARE: RefCell<Vec<Buffers>> = const { RefCell::new(Vec::new()) };
}

impl View {
    /// A view with nothing drawn, on the buffers of a view dropped before where there is one.
    fn new(width: usize, height: usize) -> Self {
        let n = width * height;
        let (mut color, mut depth, mut id) = SPARE.try_with(|s| s.borrow_mut().pop()).ok().flatten().unwrap_or_default();
        color.clear();
        color.resize(n, [0.02, 0.02, 0.03]);
        depth.clear();
        depth.resize(n, f32::INFINITY);
        id.clear();
        id.resize(n, ID_NONE);
        View { width, height, color, depth, id }
    }

    /// Converts to 8-bit RGB.
    pub fn to_image(&self) -> Image {
        // The cast saturates (NaN gives 0), as clamping to [0, 1] first did.
        let rgb = self.color.as_flattened().iter().map(|ch| (ch * 255.0 + 0.5) as u8).collect();
        Image { width: self.width as u32, height: self.height as u32, rgb }
    }
}

impl Drop for View {
    fn drop(&mut self) {
        let bufs = (std::mem::take(&mut self.color), std::mem::take(&mut self.depth), std::mem::take(&mut self.id));
        let _ = SPARE.try_with(|s| {
            let mut s = s.borrow_mut();
            if s.len() < SPARE_VIEWS && bufs.0.capacity() > 0 {
                s.push(bufs);
            }
        });
    }
}

/// The renderer's fixed resources (textures).
#[derive(Debug, Clone)]
pub struct Renderer {
    pub tissue_texture: Texture,
    pub gauze_texture: Texture,
    /// The textures' texels as the rasteriser reads them.
    tissue_texels: raster::Texels,
    gauze_texels: raster::Texels,
}

/// A pinhole camera: calibration and pose.
struct Cam<'a> {
    cal: &'a StereoCalibration,
    /// eye_T_world.
    t: Isometry3<f64>,
}

impl Cam<'_> {
    fn to_cam(&self, p: &V3) -> V3 {
        (self.t * Point3::from(*p)).coords
    }
    fn project(&self, p: &V3) -> (f64, f64) {
        (self.cal.fx_px * p.x / p.z + self.cal.cx_px, self.cal.fy_px * p.y / p.z + self.cal.cy_px)
    }
    fn ray(&self, u: f64, v: f64) -> V3 {
        V3::new((u - self.cal.cx_px) / self.cal.fx_px, (v - self.cal.cy_px) / self.cal.fy_px, 1.0).normalize()
    }
    /// The eye's position in the world.
    fn eye_world(&self) -> V3 {
        self.t.inverse().translation.vector
    }
}

/// Nearest camera-frame z drawn (m).
const NEAR: f64 = 0.005;

fn srgb(c: [u8; 3]) -> [f32; 3] {
    [c[0] as f32 / 255.0, c[1] as f32 / 255.0, c[2] as f32 / 255.0]
}

/// Every capsule of the world: thread, needle, props, tools.
pub fn capsules(world: &World) -> Vec<Capsule> {
    let mut out = Vec::new();
    let x = world.thread.centerline();
    let tc = srgb(world.scene.thread.color_rgb);
    let radius = world.thread.radius_m;
    for k in 0..world.thread.segment_count() {
        out.push(Capsule { a: x[k], b: x[k + 1], radius_m: radius, color: tc, specular: 0.25, id: ID_THREAD + k as u32 });
    }
    let n = &world.needle;
    let pts = n.points();
    for k in 0..pts.len() - 1 {
        out.push(Capsule { a: pts[k], b: pts[k + 1], radius_m: n.wire_radius_m, color: [0.55, 0.57, 0.6], specular: 0.35, id: ID_NEEDLE });
    }
    for p in &world.scene.props {
        out.push(Capsule { a: V3::from(p.from_m), b: V3::from(p.to_m), radius_m: p.radius_m, color: srgb(p.color_rgb), specular: 0.15, id: ID_PROP });
    }
    for arm in &world.arms {
        let shape = arm.shape();
        for b in &shape.blades {
            // A blade plate as three rods across its width.
            for t in [-1.0, 0.0, 1.0] {
                let off = b.w * (t * (b.half_width - b.radius));
                out.push(Capsule { a: b.origin + off, b: b.origin + b.u * b.length + off, radius_m: b.radius, color: [0.22, 0.22, 0.24], specular: 0.6, id: ID_TOOL });
            }
        }
        out.push(Capsule { a: shape.wrist.a, b: shape.wrist.b, radius_m: shape.wrist.radius, color: [0.3, 0.3, 0.32], specular: 0.5, id: ID_TOOL });
        out.push(Capsule { a: shape.shaft.a, b: shape.shaft.b, radius_m: shape.shaft.radius, color: [0.12, 0.12, 0.13], specular: 0.3, id: ID_TOOL });
    }
    out
}

impl Renderer {
    /// Textures for a world (tissue texture seeded by the scene).
    pub fn new(world: &World) -> Self {
        let seed = world.scene.tissue.texture_seed.unwrap_or(world.scene.sim.seed);
        let tissue_texture = Texture::tissue(seed, 512, 0.08);
        let gauze_texture = Texture::gauze(seed ^ 0xA5A5, 256, 0.02);
        Renderer { tissue_texels: raster::Texels::of(&tissue_texture), gauze_texels: raster::Texels::of(&gauze_texture), tissue_texture, gauze_texture }
    }

    /// Renders the view of a camera at `eye_t_world`, calibration `cal`.
    pub fn render_view(&self, world: &World, cal: &StereoCalibration, eye_t_world: Isometry3<f64>, extra: &[Capsule]) -> View {
        self.draw(world, cal, eye_t_world, &capsules(world), extra)
    }

    /// Renders the rectified pair: the right eye sits `baseline_m` along the left camera's +x.
    pub fn render_stereo(&self, world: &World, extra: &[Capsule]) -> (View, View) {
        let cal = world.calibration;
        let left_t_world = world.world_t_camera.inverse();
        let right_t_world = Isometry3::translation(-cal.baseline_m, 0.0, 0.0) * left_t_world;
        let caps = capsules(world);
        // the two views are independent: the right one drawn on a second thread (the pair in
        // about half the time on two cores; each view is the same pixels either way)
        std::thread::scope(|s| {
            let right = s.spawn(|| self.draw(world, &cal, right_t_world, &caps, extra));
            let left = self.draw(world, &cal, left_t_world, &caps, extra);
            (left, right.join().expect("drawing a view does not panic"))
        })
    }

    /// One view: the tissue, then the capsules, then the gauze sheets draped above the tissue.
    fn draw(&self, world: &World, cal: &StereoCalibration, eye_t_world: Isometry3<f64>, caps: &[Capsule], extra: &[Capsule]) -> View {
        let mut view = View::new(cal.width_px as usize, cal.height_px as usize);
        let cam = Cam { cal, t: eye_t_world };
        let mut verts = Vec::new();
        grid::tissue(&mut view, &cam, world, &self.tissue_texels, &mut verts);
        for c in caps.iter().chain(extra) {
            capsule::draw(&mut view, &cam, c);
        }
        for g in &world.scene.gauze {
            grid::gauze(&mut view, &cam, &world.env.tissue, g, &self.gauze_texels, &mut verts);
        }
        view
    }
}
