//! What happens in the simulated world, as a log of events: what the jaws caught, pinched,
//! released or lost, and every time a tool pressed into the tissue, hit a prop or the other
//! tool. Trials score runs from this log and the world's state, never from what a tree believes.

use serde::Serialize;

use reel_robot::ArmId;

use crate::tool::ToolPart;

/// Something that happened in the simulation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimEvent {
    pub t_s: f64,
    pub arm: ArmId,
    pub kind: EventKind,
}

/// Why a grasp was lost.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SlipCause {
    /// The pull on the thread exceeded what the jaw's friction holds, and it slid out.
    Pulled,
    /// The scene's `jaw.slip_probability` (fault injection).
    Injected,
}

/// The kinds of [`SimEvent`].
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum EventKind {
    /// The jaw clamped thread: which particles (nearest the clamped points), in how many
    /// separate strands, and the arc length from the needle of each strand's middle (m).
    Capture { particles: Vec<usize>, strands: usize, arc_m: Vec<f64> },
    /// The jaw clamped the needle's wire.
    NeedleGrasp { arc_from_swage_m: f64 },
    /// The jaw closed with tissue between its blades.
    /// `jaw_local_m`: where in the jaw, gripper frame (x across the gap, y along the blades
    /// with 0 at the tips, z across the blades' width).
    Pinch { depth_m: f64, point_m: [f64; 3], jaw_local_m: [f64; 3] },
    /// The jaw opened and let go of the thread (and the needle, if it held it).
    Release { particles: usize, needle: bool },
    /// The grasp was lost while the jaw stayed closed.
    Slip { particles: usize, cause: SlipCause },
    /// The jaw closed on nothing. Where the thread was left: the distance from the jaw's tips
    /// to the nearest thread particle and that particle in the gripper frame (as for `pinch`),
    /// which says how a grasp missed (beside the blades, beyond the tips, above them); the
    /// same for the needle's wire (its nearest point), for a needle grasp that missed.
    EmptyClose { thread_distance_m: Option<f64>, thread_jaw_local_m: Option<[f64; 3]>, needle_distance_m: Option<f64>, needle_jaw_local_m: Option<[f64; 3]> },
    /// A tool pressed more than 1 mm into the tissue (the deepest point of the contact).
    ToolTissue { part: ToolPart, depth_m: f64, point_m: [f64; 3] },
    /// A tool pressed into a prop.
    ToolProp { part: ToolPart, prop: usize, depth_m: f64 },
    /// The two tools touched.
    ToolCollision { depth_m: f64 },
}

impl EventKind {
    /// The serde tag of the kind (`capture`, `pinch`, …).
    pub fn name(&self) -> &'static str {
        match self {
            EventKind::Capture { .. } => "capture",
            EventKind::NeedleGrasp { .. } => "needle_grasp",
            EventKind::Pinch { .. } => "pinch",
            EventKind::Release { .. } => "release",
            EventKind::Slip { .. } => "slip",
            EventKind::EmptyClose { .. } => "empty_close",
            EventKind::ToolTissue { .. } => "tool_tissue",
            EventKind::ToolProp { .. } => "tool_prop",
            EventKind::ToolCollision { .. } => "tool_collision",
        }
    }
}

/// Groups sorted particle indices into strands (runs with gaps ≤ `max_gap`).
pub fn count_strands(sorted: &[usize], max_gap: usize) -> usize {
    if sorted.is_empty() {
        return 0;
    }
    1 + sorted.windows(2).filter(|w| w[1] - w[0] > max_gap).count()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strands_table() {
        for (idx, expect) in [(vec![], 0), (vec![4, 5, 6], 1), (vec![4, 5, 7], 1), (vec![4, 5, 40, 41], 2), (vec![1, 50, 90], 3)] {
            assert_eq!(count_strands(&idx, 3), expect, "{idx:?}");
        }
    }

    #[test]
    fn names_are_the_serde_tags() {
        let kinds = [
            EventKind::Capture { particles: vec![], strands: 0, arc_m: vec![] },
            EventKind::NeedleGrasp { arc_from_swage_m: 0.0 },
            EventKind::Pinch { depth_m: 0.0, point_m: [0.0; 3], jaw_local_m: [0.0; 3] },
            EventKind::Release { particles: 0, needle: false },
            EventKind::Slip { particles: 0, cause: SlipCause::Pulled },
            EventKind::EmptyClose { thread_distance_m: None, thread_jaw_local_m: None, needle_distance_m: None, needle_jaw_local_m: None },
            EventKind::ToolTissue { part: ToolPart::Blade, depth_m: 0.0, point_m: [0.0; 3] },
            EventKind::ToolProp { part: ToolPart::Shaft, prop: 0, depth_m: 0.0 },
            EventKind::ToolCollision { depth_m: 0.0 },
        ];
        for k in kinds {
            let v = serde_json::to_value(&k).unwrap();
            assert_eq!(v["type"], k.name());
        }
    }
}
