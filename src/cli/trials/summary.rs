//! The tables of a trial run: per tree and setup, grasp and pickup success with Wilson 95 %
//! intervals (the paper's Table I layout), pinch-free trials and needle drag (Table II's
//! quantities), the failure causes, and, for two trees on the same seeds, the paired
//! comparison (per-seed differences and McNemar's exact test).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::Serialize;

use super::trial::TrialRecord;
use super::wilson::{mcnemar_exact, wilson_95};

/// One row of the table: a tree on a setup.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    pub tree: String,
    pub setup: String,
    pub trials: usize,
    pub grasp: usize,
    pub grasp_ci: (f64, f64),
    pub pickup: usize,
    pub pickup_ci: (f64, f64),
    pub pinch_free: usize,
    /// Trials ending with the needle in a jaw, and of those held on its body.
    pub needle_in_jaw: usize,
    pub needle_on_body: usize,
    pub median_drag_mm: f64,
    pub mean_attempts: Option<f64>,
    /// Failure reason codes (`none` for a failure without a code) and how often.
    pub failures: BTreeMap<String, usize>,
}

/// Two trees compared on the seeds both ran.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Paired {
    pub setup: String,
    pub first: String,
    pub second: String,
    pub seeds: usize,
    /// Seeds where only the first / only the second picked up.
    pub only_first: usize,
    pub only_second: usize,
    pub mcnemar_p: f64,
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 { v[m] } else { (v[m - 1] + v[m]) / 2.0 }
}

/// The needle held on its body: the jaw closed on it between these fractions of its arc from
/// the swage (a needle driver's grip for a throw is a third to a half of the way; a jaw at the
/// swage holds the needle by the thread's end, one near the tip cannot drive it).
pub const BODY_FRACTION: (f64, f64) = (0.2, 0.7);

fn on_body(r: &TrialRecord) -> bool {
    match (r.needle_grasp_arc_mm, r.needle_arc_mm) {
        (Some(at), Some(len)) if len > 0.0 => (BODY_FRACTION.0..=BODY_FRACTION.1).contains(&(at / len)),
        _ => false,
    }
}

/// The rows, ordered by tree (as first seen) and setup (easy, medium, hard, occlusion).
pub fn rows(records: &[TrialRecord]) -> Vec<Row> {
    let order = |s: &str| ["easy", "medium", "hard", "occlusion"].iter().position(|x| *x == s).unwrap_or(9);
    let mut trees: Vec<String> = Vec::new();
    for r in records {
        if !trees.contains(&r.tree) {
            trees.push(r.tree.clone());
        }
    }
    let mut out = Vec::new();
    for tree in &trees {
        let mut setups: Vec<&str> = records.iter().filter(|r| &r.tree == tree).map(|r| r.setup.as_str()).collect();
        setups.sort_by_key(|s| order(s));
        setups.dedup();
        for setup in setups {
            let rs: Vec<&TrialRecord> = records.iter().filter(|r| &r.tree == tree && r.setup == setup).collect();
            let n = rs.len();
            let grasp = rs.iter().filter(|r| r.grasp_success).count();
            let pickup = rs.iter().filter(|r| r.pickup_success).count();
            let attempts: Vec<i64> = rs.iter().filter_map(|r| r.attempts).collect();
            let mut failures = BTreeMap::new();
            for r in rs.iter().filter(|r| r.status != "success") {
                *failures.entry(r.reason_code.clone().unwrap_or_else(|| "none".into())).or_insert(0) += 1;
            }
            out.push(Row {
                tree: tree.clone(),
                setup: setup.to_string(),
                trials: n,
                grasp,
                grasp_ci: wilson_95(grasp, n),
                pickup,
                pickup_ci: wilson_95(pickup, n),
                pinch_free: rs.iter().filter(|r| r.tissue_pinches == 0).count(),
                needle_in_jaw: rs.iter().filter(|r| r.needle_in_jaw).count(),
                needle_on_body: rs.iter().filter(|r| r.needle_in_jaw && on_body(r)).count(),
                median_drag_mm: median(rs.iter().map(|r| r.needle_drag_mm).collect()),
                mean_attempts: (!attempts.is_empty()).then(|| attempts.iter().sum::<i64>() as f64 / attempts.len() as f64),
                failures,
            });
        }
    }
    out
}

/// Paired comparisons of the first tree against each other tree, per setup.
pub fn paired(records: &[TrialRecord]) -> Vec<Paired> {
    let rows = rows(records);
    let Some(first) = rows.first().map(|r| r.tree.clone()) else { return Vec::new() };
    let mut out = Vec::new();
    for second in rows.iter().map(|r| r.tree.clone()).filter(|t| *t != first).collect::<std::collections::BTreeSet<_>>() {
        for setup in ["easy", "medium", "hard", "occlusion"] {
            let a: BTreeMap<u64, bool> = records.iter().filter(|r| r.tree == first && r.setup == setup).map(|r| (r.seed, r.pickup_success)).collect();
            let b: BTreeMap<u64, bool> = records.iter().filter(|r| r.tree == second && r.setup == setup).map(|r| (r.seed, r.pickup_success)).collect();
            let both: Vec<u64> = a.keys().filter(|s| b.contains_key(s)).copied().collect();
            if both.is_empty() {
                continue;
            }
            let only_first = both.iter().filter(|s| a[s] && !b[s]).count();
            let only_second = both.iter().filter(|s| !a[s] && b[s]).count();
            out.push(Paired { setup: setup.into(), first: first.clone(), second: second.clone(), seeds: both.len(), only_first, only_second, mcnemar_p: mcnemar_exact(only_first, only_second) });
        }
    }
    out
}

fn pct(k: usize, n: usize) -> String {
    if n == 0 { "–".into() } else { format!("{:.0} %", 100.0 * k as f64 / n as f64) }
}

fn ci(c: (f64, f64)) -> String {
    format!("[{:.0}–{:.0}]", 100.0 * c.0, 100.0 * c.1)
}

/// The summary as text: Table I (grasp / pickup per setup with intervals), then Table II's
/// quantities and the failure causes, then the paired comparisons.
pub fn render(records: &[TrialRecord]) -> String {
    let rows = rows(records);
    let mut s = String::new();
    let _ = writeln!(s, "Table I — grasp / pickup success (Wilson 95 % intervals); beyond the paper, the needle in a jaw at the end (on its body: {:.0}–{:.0} % of the arc from the swage)", BODY_FRACTION.0 * 100.0, BODY_FRACTION.1 * 100.0);
    let _ = writeln!(s, "{:<28} {:<10} {:>6} {:>18} {:>18} {:>16}", "tree", "setup", "trials", "grasp", "pickup", "needle (body)");
    for r in &rows {
        let _ = writeln!(s, "{:<28} {:<10} {:>6} {:>7} {:>10} {:>7} {:>10} {:>16}", r.tree, r.setup, r.trials, pct(r.grasp, r.trials), ci(r.grasp_ci), pct(r.pickup, r.trials), ci(r.pickup_ci), format!("{} ({})", pct(r.needle_in_jaw, r.trials), pct(r.needle_on_body, r.trials)));
    }
    let _ = writeln!(s, "\nTable II quantities — pinch-free trials, needle drag, attempts, failure causes");
    let _ = writeln!(s, "{:<28} {:<10} {:>10} {:>16} {:>9}  failures", "tree", "setup", "pinch-free", "median drag mm", "attempts");
    for r in &rows {
        let failures = if r.failures.is_empty() { "–".to_string() } else { r.failures.iter().map(|(k, v)| format!("{k} {v}")).collect::<Vec<_>>().join(", ") };
        let attempts = r.mean_attempts.map(|a| format!("{a:.2}")).unwrap_or_else(|| "–".into());
        let _ = writeln!(s, "{:<28} {:<10} {:>10} {:>16.2} {:>9}  {failures}", r.tree, r.setup, format!("{}/{}", r.pinch_free, r.trials), r.median_drag_mm, attempts);
    }
    let pairs = paired(records);
    if !pairs.is_empty() {
        let _ = writeln!(s, "\nPaired (same seeds) — pickup: seeds where only one tree succeeded, McNemar exact p");
        for p in &pairs {
            let _ = writeln!(s, "{:<10} {} vs {}: {} seeds, only the first {}, only the second {}, p = {:.3}", p.setup, p.first, p.second, p.seeds, p.only_first, p.only_second, p.mcnemar_p);
        }
    }
    s
}

/// The records as CSV (one row per trial).
pub fn csv(records: &[TrialRecord]) -> String {
    let mut s = String::from("tree,setup,seed,status,grasp_success,pickup_success,tissue_pinches,two_strand_captures,empty_closes,slips,tool_tissue_contacts,needle_in_jaw,needle_grasp_arc_mm,needle_drag_mm,needle_distance_mm,attempts,reason_code,sim_time_s,wall_time_s\n");
    for r in records {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{:.3},{:.3},{},{},{:.3},{:.3}",
            r.tree,
            r.setup,
            r.seed,
            r.status,
            r.grasp_success,
            r.pickup_success,
            r.tissue_pinches,
            r.two_strand_captures,
            r.empty_closes,
            r.slips,
            r.tool_tissue_contacts,
            r.needle_in_jaw,
            r.needle_grasp_arc_mm.map(|a| format!("{a:.1}")).unwrap_or_default(),
            r.needle_drag_mm,
            r.needle_distance_mm,
            r.attempts.map(|a| a.to_string()).unwrap_or_default(),
            r.reason_code.clone().unwrap_or_default(),
            r.sim_time_s,
            r.wall_time_s
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(tree: &str, setup: &str, seed: u64, pickup: bool) -> TrialRecord {
        TrialRecord {
            tree: tree.into(),
            setup: setup.into(),
            seed,
            status: if pickup { "success".into() } else { "failure".into() },
            grasp_success: true,
            pickup_success: pickup,
            tissue_pinches: 0,
            two_strand_captures: 0,
            empty_closes: 0,
            slips: 0,
            tool_tissue_contacts: 0,
            needle_in_jaw: false,
            needle_grasp_arc_mm: None,
            needle_arc_mm: None,
            needle_drag_mm: seed as f64,
            needle_distance_mm: 5.0,
            attempts: Some(1),
            reason_code: (!pickup).then(|| "cone_escape".into()),
            reason: None,
            first_reason: None,
            sim_time_s: 1.0,
            wall_time_s: 0.1,
        }
    }

    #[test]
    fn rows_count_per_tree_and_setup_and_pairs_compare_the_same_seeds() {
        let mut r = Vec::new();
        for seed in 0..10 {
            r.push(rec("a", "hard", seed, true));
            r.push(rec("b", "hard", seed, seed < 3));
            r.push(rec("a", "easy", seed, seed != 0));
        }
        let rows = rows(&r);
        assert_eq!(rows.iter().map(|x| (x.tree.as_str(), x.setup.as_str(), x.pickup)).collect::<Vec<_>>(), [("a", "easy", 9), ("a", "hard", 10), ("b", "hard", 3)]);
        assert_eq!(rows[2].failures.get("cone_escape"), Some(&7));
        assert_eq!(rows[0].median_drag_mm, 4.5);
        let p = paired(&r);
        assert_eq!(p.len(), 1);
        assert_eq!((p[0].seeds, p[0].only_first, p[0].only_second), (10, 7, 0));
        assert!((p[0].mcnemar_p - 2.0 * 0.5f64.powi(7)).abs() < 1e-12);
        let text = render(&r);
        assert!(text.contains("Table I") && text.contains("hard") && text.contains("p = 0.016"), "{text}");
        assert_eq!(csv(&r).lines().count(), 31);
    }
}
