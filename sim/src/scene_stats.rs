//! What a generated scene looks like against the paper's setup definitions (docs/method.md §8,
//! docs/simulator.md, The paper's setups): the thread's visible length, its highest visible
//! point above the tissue, the crossings of its visible part and the share of it the gauze
//! hides, each measured on the settled scene from what the camera sees, so anyone can check
//! the generator's distributions against the definitions (`reel scene stats`).

use nalgebra::Vector2;

use crate::generate::count_crossings;
use crate::ground_truth::visible_segments;
use crate::render::Renderer;
use crate::world::World;

/// One settled scene's measures.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SceneStats {
    /// Length of the thread visible in the left image (m).
    pub visible_length_m: f64,
    /// Height above the tissue below it of the thread's highest visible point (m).
    pub highest_visible_m: f64,
    /// Horizontal self-crossings of the thread where the camera sees it (or would without the
    /// gauze).
    pub crossings: usize,
    /// Share of the thread in view that gauze hides from the left camera (0–1).
    pub occluded_fraction: f64,
}

/// Measures a (settled) world: renders it, and once more without its gauze for what the gauze
/// hides.
pub fn measure(world: &World) -> SceneStats {
    let x = world.thread.centerline();
    let nseg = world.thread.segment_count();
    let seen = |w: &World| {
        let (l, _) = Renderer::new(w).render_stereo(w, &[]);
        visible_segments(&l, nseg)
    };
    let visible = seen(world);
    let in_view = if world.env.gauze.is_empty() {
        visible.clone()
    } else {
        let mut bare = world.clone();
        bare.env.gauze.clear();
        bare.scene.gauze.clear();
        seen(&bare)
    };
    let seg_len = |k: usize| (x[k + 1] - x[k]).norm();
    let visible_length_m = (0..nseg).filter(|&k| visible[k]).map(seg_len).sum();
    let in_view_length: f64 = (0..nseg).filter(|&k| in_view[k]).map(seg_len).sum();
    let hidden: f64 = (0..nseg).filter(|&k| in_view[k] && !visible[k]).map(seg_len).sum();
    let highest_visible_m = (0..nseg)
        .filter(|&k| visible[k])
        .flat_map(|k| [x[k], x[k + 1]])
        .map(|p| world.env.height_above_tissue(&p))
        .fold(0.0, f64::max);
    // the stretch from the first to the last segment in view, as the generator counts them
    let first = in_view.iter().position(|&v| v);
    let last = in_view.iter().rposition(|&v| v);
    let crossings = match (first, last) {
        (Some(a), Some(b)) => {
            let xy: Vec<Vector2<f64>> = x[a..=b + 1].iter().map(|p| p.xy()).collect();
            count_crossings(&xy, 2.0 * world.thread.radius_m + 0.0003)
        }
        _ => 0,
    };
    let occluded_fraction = if in_view_length > 0.0 { hidden / in_view_length } else { 0.0 };
    SceneStats { visible_length_m, highest_visible_m, crossings, occluded_fraction }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::{Setup, generate};

    fn settled(setup: Setup, seed: u64) -> World {
        let scene = generate(setup, seed).expect("scene");
        let mut w = World::new(scene, seed);
        let settle = w.scene.sim.settle_s;
        w.run_for(settle);
        w
    }

    #[test]
    fn the_setups_measure_as_they_are_defined() {
        // one scene of each: Easy high and short, Hard crossing itself, Occlusion partly hidden
        let easy = measure(&settled(Setup::Easy, 3));
        assert!(easy.highest_visible_m >= 0.009 && (0.02..0.06).contains(&easy.visible_length_m), "{easy:?}");
        assert_eq!(easy.occluded_fraction, 0.0);
        let hard = measure(&settled(Setup::Hard, 3));
        assert!(hard.crossings >= 1 && hard.highest_visible_m < 0.01, "{hard:?}");
        let occ = measure(&settled(Setup::Occlusion, 3));
        assert!(occ.occluded_fraction > 0.0 && occ.occluded_fraction < 1.0, "{occ:?}");
    }
}
