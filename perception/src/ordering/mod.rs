//! Ordering of the thread's pixels from the needle end to the tail (docs/method.md §1, step 3).
//!
//! The paper orders keypoints by hand; here the left mask is thinned into a one-pixel skeleton
//! and turned into a graph (`skeleton.rs`), which is walked from the needle end (`walk.rs`):
//! crossings passed straight, gaps bridged, loops that touch the thread spliced in, and the
//! walk that covers the thread preferred. The path's ends are then extended to the tips of the
//! thread's silhouette (`ends.rs`), and sharp folds whose tips thinning cut off are routed
//! through them (`folds.rs`). A manual ordering (a file of 2D pixel waypoints, as the paper
//! did it) replaces the walk (`manual.rs`). What comes out is an [`OrderedPath`] (`path.rs`).
//!
//! Which end is the needle: the end point nearest a pixel hint when one is given
//! ([`NeedleEnd::NearPixel`]); otherwise the default rule: the end point farthest from the
//! image border (the tail usually runs out of view or lies loose at the edge; the needle is in
//! view), ties broken by the smaller x.

mod ends;
mod folds;
mod manual;
mod path;
mod skeleton;
mod strands;
#[cfg(test)]
pub(crate) mod test_masks;
mod walk;

pub use ends::extend_ends;
pub use folds::{extend_folds, Fold, FOLD_MIN_TURN_DEG};
pub use manual::{order_from_waypoints, read_waypoints};
pub use path::{NeedleEnd, OrderedPath, OrderingConfig};
pub use skeleton::skeletonize;
pub use strands::StrandInk;
pub use walk::order_skeleton;

#[cfg(test)]
mod tests {
    use super::skeleton::Graph;
    use super::*;
    use crate::pair::StereoPair;
    use opencv::prelude::*;
    use crate::segmentation::{SegmentationConfig, Segmenter, ThresholdSegmenter};

    /// The sections of a reconstruction configuration file this diagnostic reads.
    #[derive(Default, serde::Deserialize)]
    #[serde(default)]
    struct Sections {
        segmentation: SegmentationConfig,
        ordering: OrderingConfig,
    }

    /// Diagnostics: the skeleton graph (nodes, alive branches) and the walk, on a side-by-side
    /// pair (`REEL_SBS=file`) or a left image (`REEL_LEFT=file`, e.g. the `left.png` of
    /// `reel sim render SCENE --out DIR`, with `REEL_CONFIG=../config/reconstruct-sim.yaml`;
    /// relative paths are from `perception/`, where cargo runs the crate's tests):
    /// `cargo test --release -p reel-perception --lib -- dump_skeleton_graph --ignored --nocapture`.
    #[test]
    #[ignore = "diagnostics, run by hand"]
    fn dump_skeleton_graph() {
        let cfg: Sections = match std::env::var("REEL_CONFIG") {
            Ok(c) => serde_yaml_ng::from_str(&std::fs::read_to_string(&c).unwrap()).unwrap(),
            Err(_) => Sections::default(),
        };
        let pair = if let Ok(f) = std::env::var("REEL_SBS") {
            StereoPair::from_side_by_side_file(&f).unwrap()
        } else {
            let f = std::env::var("REEL_LEFT").expect("set REEL_SBS=pair.png or REEL_LEFT=left.png");
            StereoPair::from_files(&f, &f).unwrap()
        };
        let seg = ThresholdSegmenter::new(cfg.segmentation.clone()).segment(&pair.left).unwrap();
        let (skel, _) = skeletonize(&seg.mask).unwrap();
        let ink = StrandInk::of(&seg.weight, &skel).unwrap();
        let mut g = Graph::build(&skel);
        g.simplify(&cfg.ordering);
        g.count_strands(&ink);
        for (i, n) in g.nodes.iter().enumerate() {
            if g.degree(i) > 0 {
                println!("node {i}: junction {} degree {} at {:?}", n.junction, g.degree(i), g.centroid(i));
            }
        }
        for (i, e) in g.edges.iter().enumerate().filter(|(_, e)| e.alive) {
            let mean_ink = e.pixels.iter().map(|p| ink.at(p.0, p.1)).sum::<f64>() / e.pixels.len() as f64;
            println!("edge {i}: {} -> {} len {} tip {} strands {} ink {mean_ink:.0} from {:?} to {:?}", e.a, e.b, e.pixels.len(), e.tip, e.strands, e.pixels.first(), e.pixels.last());
        }
        let mut path = order_skeleton(&skel, seg.mask.cols(), seg.mask.rows(), NeedleEnd::Auto, &cfg.ordering, None, Some(&ink)).unwrap();
        let half_width = 0.5 * seg.count().unwrap() as f64 / skel.len().max(1) as f64;
        extend_ends(&mut path, &seg.mask, cfg.ordering.end_extension, cfg.ordering.direction_length, half_width).unwrap();
        let folds = extend_folds(&mut path, &seg.mask, cfg.ordering.direction_length, cfg.ordering.fold_extension, half_width).unwrap();
        println!("half width {half_width:.2}; folds {folds:?}");
        println!("path {} px from {:?} to {:?}, gaps {:?}, unwalked {} px", path.pixels.len(), path.pixels.first(), path.pixels.last(), path.gaps, path.unwalked_px);
        // REEL_WINDOW=u0,u1,v0,v1: the skeleton and the path inside that pixel window
        if let Ok(w) = std::env::var("REEL_WINDOW") {
            let w: Vec<i32> = w.split(',').map(|x| x.parse().expect("REEL_WINDOW=u0,u1,v0,v1")).collect();
            for y in w[2]..=w[3] {
                let row: String = (w[0]..=w[1])
                    .map(|x| {
                        let on_path = path.pixels.contains(&(x, y));
                        let sk = skel.contains(&(x, y));
                        let m = *seg.mask.at_2d::<u8>(y, x).unwrap() != 0;
                        match (on_path, sk, m) { (true, _, _) => '#', (_, true, _) => 's', (_, _, true) => '.', _ => ' ' }
                    })
                    .collect();
                println!("{y:4} {row}");
            }
            let inside: Vec<&(i32, i32)> = path.pixels.iter().filter(|p| p.0 >= w[0] && p.0 <= w[1] && p.1 >= w[2] && p.1 <= w[3]).collect();
            println!("path order in the window: {inside:?}");
        }
    }
}
