//! `reel eval …`: evaluations against datasets (owned by the perception work).
//!
//! `reel eval reconstruct --dataset DIR [--json OUT] [--config FILE] [--pictures DIR]` runs the thread
//! reconstruction on every image of the thread-reconstruction dataset layout and prints a
//! table beside the published figures, then a summary line (metrics: dataset README).
//!
//! `reel eval reconstruct-sim --scene FILE… [--noise 0,2,5,10] [--blur PX] [--seed N]
//! [--config FILE] [--json OUT] [--pictures DIR]` reconstructs the thread from the simulated dVRK's renders at
//! each noise level and prints the curve error against the simulator's visible ground truth (`reel_skills::eval::sim_eval`).
//!
//! `reel eval reconstruct-stress --n N --seed S [--config FILE] [--json OUT] [--pictures DIR]`
//! draws N synthetic stress pairs (seeds S, S+1, …; `reel_skills::eval::stress`), reconstructs
//! them on one core and prints the failures (no curve, or one covering < 90 % of the visible
//! thread) and the errors by feature.
//!
//! `--pictures DIR` writes a picture of every attempt (`perception::overlay`); for the stress
//! suite, of the failed pairs and of the 20 with the largest max error.

use std::path::PathBuf;
use std::process::ExitCode;

use reel_perception::ReconstructConfig;
use reel_skills::eval::dataset::{COVERAGE_PX, COVERAGE_WARN, DatasetReport, ImageResult, TRUTH_OFFSET_WARN_PX, VERTICAL_OFFSET_WARN_PX, evaluate_dataset};
use reel_skills::eval::sim_eval::SimEvalResult;

use super::{CliError, CmdResult};

#[derive(Debug, clap::Subcommand)]
pub enum EvalCommand {
    /// Thread reconstruction against the published dataset.
    Reconstruct {
        /// Dataset directory (the published thread-reconstruction dataset's layout: simulated/, real/, README.md).
        #[arg(long)]
        dataset: PathBuf,
        /// Write one JSON object per image plus a summary to this file.
        #[arg(long)]
        json: Option<PathBuf>,
        /// A YAML or JSON reconstruction configuration (defaults otherwise).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Write a picture of every reconstruction (fit by reliability, keypoints, ground
        /// truth, the fit reprojected into the right view) to this directory, as NAME.png.
        #[arg(long, value_name = "DIR")]
        pictures: Option<PathBuf>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Thread reconstruction on the simulated dVRK's renders against its ground truth, by image noise.
    ReconstructSim {
        /// Scene file (YAML); repeat the flag for more scenes.
        #[arg(long, required = true)]
        scene: Vec<PathBuf>,
        /// Image noise σ in grey levels (0–255), comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "0,2,5,10")]
        noise: Vec<f64>,
        /// Box-blur radius of the renders (pixels).
        #[arg(long, default_value_t = 0)]
        blur: u32,
        /// Seed of the scenes (same seed, same thread).
        #[arg(long, default_value_t = 7)]
        seed: u64,
        /// Perception settings (YAML); default: config/reconstruct-sim.yaml.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Write one JSON object per case to this file.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Write a picture of every reconstruction to this directory, as SCENE_noiseσ_blurPX.png.
        #[arg(long, value_name = "DIR")]
        pictures: Option<PathBuf>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Thread reconstruction on synthetic stress pairs (folds, borders, thin and faint threads, crossings, occluders, misaligned views), by feature.
    ReconstructStress {
        /// Number of pairs.
        #[arg(long, default_value_t = 1000)]
        n: usize,
        /// Seed of the first pair (pair k has seed S + k; a record's seed draws it again with --n 1).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// A YAML or JSON reconstruction configuration (defaults otherwise).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Write one JSON record per pair plus the summary to this file.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Write pictures of the failed pairs and of the 20 with the largest max error to this directory, as stress_SEED.png.
        #[arg(long, value_name = "DIR")]
        pictures: Option<PathBuf>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
}

fn print_stress(r: &reel_skills::eval::stress::StressReport) {
    use reel_skills::eval::stress::MIN_COVERAGE;
    let s = &r.summary;
    println!("stress pairs {}..{} (mm; errors over the pairs that did not fail)", r.seed, r.seed + r.n as u64 - 1);
    println!("{:<18} {:>6} {:>7} {:>10} {:>9} {:>11} {:>10} {:>9} {:>8}", "feature", "pairs", "failed", "mean err", "max err", "depth mean", "depth max", "min cover", "unseen r");
    for g in std::iter::once(&s.overall).chain(&s.by_feature) {
        println!(
            "{:<18} {:>6} {:>7} {} {} {} {} {} {:>8}",
            g.feature,
            g.pairs,
            g.failures,
            f(g.mean_curve_error_mm, 10, 3),
            f(g.max_curve_error_mm, 9, 2),
            f(g.mean_depth_error_mm, 11, 3),
            f(g.max_depth_error_mm, 10, 2),
            f(g.min_coverage, 9, 3),
            g.unseen_reliable_pairs
        );
    }
    let failed: Vec<&reel_skills::eval::stress::StressResult> = r.pairs.iter().filter(|p| !p.ok).collect();
    for p in failed.iter().take(30) {
        println!("  failed: seed {} [{}]: {}", p.seed, p.features.join(" "), p.failure.as_deref().unwrap_or("?"));
    }
    if failed.len() > 30 {
        println!("  … and {} more (the JSON has them all)", failed.len() - 30);
    }
    let t = &s.stage_means;
    println!(
        "stage times (ms, mean): rectify {:.2}, segmentation {:.2}, ordering {:.2}, matching {:.2}, regions {:.2}, fit {:.2}, sampling {:.2}",
        t.rectify_ms, t.segmentation_ms, t.ordering_ms, t.matching_ms, t.regions_ms, t.fit_ms, t.sampling_ms
    );
    println!(
        "summary: {} pairs, {} failed (no curve, or covering < {:.0} % of the visible thread); mean curve error {} mm, max {} mm; mean depth error {} mm; thread {:.1} ms mean, {:.1} ms max wall; {} ms mean, {} ms max on one core (CPU)",
        s.overall.pairs,
        s.overall.failures,
        MIN_COVERAGE * 100.0,
        f(s.overall.mean_curve_error_mm, 0, 3),
        f(s.overall.max_curve_error_mm, 0, 2),
        f(s.overall.mean_depth_error_mm, 0, 3),
        s.mean_thread_ms,
        s.max_thread_ms,
        f(s.mean_cpu_ms, 0, 1),
        f(s.max_cpu_ms, 0, 1)
    );
}

fn reconstruct_stress(n: usize, seed: u64, config: Option<&PathBuf>, json: Option<&PathBuf>, pictures: Option<&PathBuf>, quiet: bool) -> CmdResult {
    if n == 0 {
        return Err(CliError::msg("--n: the number of pairs must be at least 1, got 0"));
    }
    if seed.checked_add(n as u64).is_none() {
        return Err(CliError::msg(format!("--seed {seed} with --n {n}: the seeds would run past {}", u64::MAX)));
    }
    let cfg = match config {
        Some(p) => load_config(p)?,
        None => ReconstructConfig::default(),
    };
    let rec = reel_perception::Reconstructor::new(cfg).map_err(|e| CliError::Other(Box::new(e)))?;
    pictures_dir(pictures)?;
    // one core: the reconstruction's times are then its own
    reel_skills::eval::cpu_time::one_core();
    let bar = super::progress::bar_or_hidden(n as u64, "pairs", quiet);
    let mut failed = 0;
    let report = reel_skills::eval::stress::run(&rec, n, seed, pictures.map(|p| p.as_path()), |i, r| {
        failed += usize::from(!r.ok);
        bar.set_position(i as u64);
        bar.set_message(format!("{failed} failed"));
    });
    bar.finish_and_clear();
    print_stress(&report);
    if let Some(dir) = pictures {
        println!("pictures: {} in {}", report.pairs.iter().filter(|p| p.picture.is_some()).count(), dir.display());
    }
    if let Some(out) = json {
        let text = serde_json::to_string_pretty(&report).map_err(|e| CliError::msg(format!("JSON: {e}")))?;
        std::fs::write(out, text).map_err(|source| CliError::Write { path: out.display().to_string(), source })?;
    }
    Ok(if report.summary.overall.failures == 0 { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

fn print_sim_table(rows: &[SimEvalResult]) {
    println!("simulated dVRK renders: curve error to the visible true centreline (mm)");
    println!("{:<16} {:>8} {:>5} {:>9} {:>9} {:>10} {:>10} {:>8} {:>9} {:>8} {:>17} {:>13}  status", "scene", "noise σ", "blur", "mean", "max", "length", "visible", "min r", "needle", "ms", "k̄ covers / half", "|dz| p50/p95");
    for r in rows {
        let status = r.failure.as_deref().map(|e| format!("failed: {e}")).unwrap_or_else(|| "ok".into());
        let (cover, err) = match &r.depth_bounds {
            Some(b) => (format!("{:>5.1} % {:>4.2}/{:<4.2}", b.upper_coverage * 100.0, b.half_width_median_mm, b.half_width_p95_mm), format!("{:.2}/{:.2}", b.error_median_mm, b.error_p95_mm)),
            None => ("-".into(), "-".into()),
        };
        println!(
            "{:<16} {:>8.1} {:>5} {} {} {} {:>10.1} {} {:>9} {:>8.1} {cover:>17} {err:>13}  {status}",
            r.scene,
            r.noise_std,
            r.blur_px,
            f(r.mean_curve_error_mm, 9, 2),
            f(r.max_curve_error_mm, 9, 2),
            f(r.length_mm, 10, 1),
            r.visible_length_mm,
            f(r.min_reliability, 8, 2),
            needle_cell(r),
            r.thread_ms
        );
    }
    let ok: Vec<&SimEvalResult> = rows.iter().filter(|r| r.ok).collect();
    let mean = ok.iter().filter_map(|r| r.mean_curve_error_mm).sum::<f64>() / ok.len().max(1) as f64;
    let max = ok.iter().filter_map(|r| r.max_curve_error_mm).fold(0.0, f64::max);
    let wrong: Vec<String> = ok.iter().filter(|r| r.needle_end_ok == Some(false)).map(|r| format!("{} σ={}", r.scene, r.noise_std)).collect();
    println!(
        "summary: {} cases, {} failed; mean curve error {:.2} mm, largest max {:.2} mm over the reconstructed ones; needle end wrong on {}: {:?}",
        rows.len(),
        rows.len() - ok.len(),
        mean,
        max,
        wrong.len(),
        wrong
    );
}

/// The needle column: the first sample's distance (mm) to the true needle end of the visible
/// thread, marked `wrong` when the curve starts at the other end.
fn needle_cell(r: &SimEvalResult) -> String {
    match (r.needle_end_error_mm, r.needle_end_ok) {
        (Some(e), Some(true)) => format!("{e:.1}"),
        (Some(_), Some(false)) => "wrong".into(),
        _ => "-".into(),
    }
}

/// Make the pictures directory (and its parents) before any work, so a bad path costs nothing.
fn pictures_dir(dir: Option<&PathBuf>) -> Result<(), CliError> {
    match dir {
        Some(d) => std::fs::create_dir_all(d).map_err(|source| CliError::Write { path: d.display().to_string(), source }),
        None => Ok(()),
    }
}

#[allow(clippy::too_many_arguments)]
fn reconstruct_sim(scenes: &[PathBuf], noise: &[f64], blur: u32, seed: u64, config: Option<&PathBuf>, json: Option<&PathBuf>, pictures: Option<&PathBuf>, quiet: bool) -> CmdResult {
    use reel_sim::scene::SceneConfig;
    if let Some(bad) = noise.iter().find(|n| !(n.is_finite() && **n >= 0.0)) {
        return Err(CliError::msg(format!("--noise: each level must be a non-negative number of grey levels, got {bad}")));
    }
    let cfg = load_config(config.unwrap_or(&PathBuf::from(super::backends::SIM_PERCEPTION)))?;
    let rec = reel_perception::Reconstructor::new(cfg).map_err(|e| CliError::Other(Box::new(e)))?;
    // every scene is read (and rejected with its file:line:col) before any work starts
    let mut loaded = Vec::new();
    for p in scenes {
        let sc = SceneConfig::from_file(p).map_err(|e| CliError::Rendered(format!("error: {e}")))?;
        let name = p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| p.display().to_string());
        loaded.push((name, sc));
    }
    pictures_dir(pictures)?;
    let total = (loaded.len() * noise.len()) as u64;
    let bar = super::progress::bar_or_hidden(total, "cases", quiet);
    let mut rows = Vec::new();
    for (name, sc) in loaded {
        let world = reel_sim::SimRobot::settled_world(sc, seed);
        for &n in noise {
            bar.set_message(format!("{name} σ={n}"));
            rows.push(reel_skills::eval::sim_eval::evaluate_case(&rec, &world, &name, seed, n, blur, pictures.map(|p| p.as_path())));
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    print_sim_table(&rows);
    if let Some(dir) = pictures {
        println!("pictures: {} in {}", rows.iter().filter(|r| r.picture.is_some()).count(), dir.display());
    }
    if let Some(out) = json {
        let text = serde_json::to_string_pretty(&rows).map_err(|e| CliError::msg(format!("JSON: {e}")))?;
        std::fs::write(out, text).map_err(|source| CliError::Write { path: out.display().to_string(), source })?;
    }
    Ok(if rows.iter().all(|r| r.ok) { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

fn f(v: Option<f64>, w: usize, p: usize) -> String {
    match v {
        Some(x) => format!("{x:>w$.p$}"),
        None => format!("{:>w$}", "-"),
    }
}

fn fs(v: Option<f64>, w: usize, p: usize) -> String {
    match v {
        Some(x) => format!("{x:>+w$.p$}"),
        None => format!("{:>w$}", "-"),
    }
}

fn print_report(r: &DatasetReport) {
    let sim: Vec<&ImageResult> = r.images.iter().filter(|i| i.kind == "simulated").collect();
    let real: Vec<&ImageResult> = r.images.iter().filter(|i| i.kind == "real").collect();
    if !sim.is_empty() {
        println!("simulated (units of the calibration; published in brackets)");
        println!("{:<10} {:>8} {:>8} {:>17} {:>17} {:>17} {:>8} {:>6} {:>9}  status", "image", "length", "true", "length err", "mean err", "max err", "truth px", "cover", "ms");
        for i in &sim {
            let p = i.published;
            let pl = p.and_then(|p| p.length_error);
            let pm = p.and_then(|p| p.mean_curve_error);
            let px = p.and_then(|p| p.max_curve_error);
            let pub_failed = p.is_some_and(|p| p.failed);
            let status = match (&i.failure, pub_failed) {
                (Some(e), _) => format!("FAILED: {e}"),
                (None, true) => "ok (published: failed)".to_string(),
                (None, false) => "ok".to_string(),
            };
            println!(
                "{:<10} {} {} {} [{}] {} [{}] {} [{}] {} {} {}  {}",
                i.name,
                f(i.length, 8, 3),
                f(i.true_length, 8, 3),
                fs(i.length_error, 7, 3),
                fs(pl, 7, 3),
                f(i.mean_curve_error, 7, 4),
                f(pm, 7, 3),
                f(i.max_curve_error, 7, 4),
                f(px, 7, 3),
                f(i.truth_offset_px, 8, 1),
                f(i.thread_coverage, 6, 2),
                f(Some(i.times.thread_total_ms()), 9, 1),
                status
            );
        }
    }
    if !real.is_empty() {
        println!("\nreal (reprojection error, px; published in brackets)");
        println!("{:<10} {:>17} {:>17} {:>17} {:>17} {:>6} {:>6} {:>9}  status", "pair", "left mean", "left max", "right mean", "right max", "cover", "dv px", "ms");
        for i in &real {
            let p = i.published;
            let status = i.failure.as_ref().map(|e| format!("FAILED: {e}")).unwrap_or_else(|| "ok".into());
            println!(
                "{:<10} {} [{}] {} [{}] {} [{}] {} [{}] {} {} {}  {}",
                i.name,
                f(i.reproj_left_mean, 7, 3),
                f(p.and_then(|p| p.reproj_left_mean), 7, 3),
                f(i.reproj_left_max, 7, 3),
                f(p.and_then(|p| p.reproj_left_max), 7, 3),
                f(i.reproj_right_mean, 7, 3),
                f(p.and_then(|p| p.reproj_right_mean), 7, 3),
                f(i.reproj_right_max, 7, 3),
                f(p.and_then(|p| p.reproj_right_max), 7, 3),
                f(i.thread_coverage, 6, 2),
                fs(i.vertical_offset_px, 6, 2),
                f(Some(i.times.thread_total_ms()), 9, 1),
                status
            );
        }
    }
    println!("\nstage times (ms, mean over images): {}", stage_line(r));
    let s = &r.summary;
    if !s.misaligned.is_empty() {
        println!("views more than {VERTICAL_OFFSET_WARN_PX} px apart vertically (\"dv px\": how far the right image's thread sits above the left one's rows where it runs along them; the pairs are not quite rectified): {:?}", s.misaligned);
    }
    if !s.incomplete.is_empty() {
        println!("estimate covers less than {:.0} % of the thread (\"cover\": share of the left mask's skeleton within {COVERAGE_PX} px of the curve): {:?}", COVERAGE_WARN * 100.0, s.incomplete);
    }
    if !s.truth_off_thread.is_empty() {
        println!(
            "ground truth more than {TRUTH_OFFSET_WARN_PX} px off the imaged thread (\"truth px\": farthest point of the projected true curve from our left thread mask; there the errors partly measure the ground truth): {:?}",
            s.truth_off_thread
        );
    }
    println!(
        "summary: {} simulated, {} real, {} failed; mean curve error {} (published {}, target ≤ {}), median {}, mean max {}, median |length err| {}; worse than published: max {:?}, length {:?}, reprojection {:?}; thread {:.1} ms mean, {:.1} ms max; targets {}",
        s.simulated_images,
        s.real_pairs,
        s.failures,
        f(s.mean_curve_error, 0, 4),
        f(s.published_mean_curve_error, 0, 4),
        f(s.target_mean_curve_error, 0, 4),
        f(s.median_curve_error, 0, 4),
        f(s.mean_max_curve_error, 0, 4),
        f(s.median_abs_length_error, 0, 4),
        s.worse_max_error_than_published,
        s.worse_length_error_than_published,
        s.worse_reprojection_than_published,
        s.mean_thread_ms,
        s.max_thread_ms,
        if s.targets_met { "MET" } else { "NOT MET" }
    );
}

fn stage_line(r: &DatasetReport) -> String {
    let ok: Vec<&ImageResult> = r.images.iter().filter(|i| i.ok).collect();
    let n = ok.len().max(1) as f64;
    let m = |g: fn(&ImageResult) -> f64| ok.iter().map(|i| g(i)).sum::<f64>() / n;
    format!(
        "rectify {:.2}, segmentation {:.2}, ordering {:.2}, matching {:.2}, regions {:.2}, fit {:.2}, sampling {:.2}",
        m(|i| i.times.rectify_ms),
        m(|i| i.times.segmentation_ms),
        m(|i| i.times.ordering_ms),
        m(|i| i.times.matching_ms),
        m(|i| i.times.regions_ms),
        m(|i| i.times.fit_ms),
        m(|i| i.times.sampling_ms)
    )
}

fn load_config(path: &PathBuf) -> Result<ReconstructConfig, CliError> {
    ReconstructConfig::from_file(path).map_err(|e| CliError::Other(Box::new(e)))
}

pub fn run(cmd: EvalCommand) -> CmdResult {
    match cmd {
        EvalCommand::Reconstruct { dataset, json, config, pictures, quiet } => {
            let cfg = match &config {
                Some(p) => load_config(p)?,
                None => ReconstructConfig::default(),
            };
            pictures_dir(pictures.as_ref())?;
            let bar = super::progress::bar_or_hidden(0, "images", quiet);
            let report = evaluate_dataset(&dataset, &cfg, pictures.as_deref(), |i, n, r| {
                bar.set_length(n as u64);
                bar.set_position(i as u64);
                bar.set_message(r.name.clone());
            })
            .map_err(|e| CliError::Other(Box::new(e)))?;
            bar.finish_and_clear();
            print_report(&report);
            if let Some(dir) = &pictures {
                println!("pictures: {} in {}", report.images.iter().filter(|i| i.picture.is_some()).count(), dir.display());
            }
            if let Some(out) = json {
                let text = serde_json::to_string_pretty(&report).map_err(|e| CliError::msg(format!("JSON: {e}")))?;
                std::fs::write(&out, text).map_err(|source| CliError::Write { path: out.display().to_string(), source })?;
            }
            Ok(if report.summary.failures == 0 { ExitCode::SUCCESS } else { ExitCode::from(1) })
        }
        EvalCommand::ReconstructSim { scene, noise, blur, seed, config, json, pictures, quiet } => reconstruct_sim(&scene, &noise, blur, seed, config.as_ref(), json.as_ref(), pictures.as_ref(), quiet),
        EvalCommand::ReconstructStress { n, seed, config, json, pictures, quiet } => reconstruct_stress(n, seed, config.as_ref(), json.as_ref(), pictures.as_ref(), quiet),
    }
}
