//! `reel scene …`: simulated scene generation (the paper's Easy/Medium/Hard/Occlusion setups).

use std::process::ExitCode;

use reel_sim::generate::{Setup, generate};

use super::{CliError, CmdResult};

/// Prints to stdout, ignoring a closed pipe (`reel … | head`).
macro_rules! outp {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($t)*);
    }};
}


/// The paper's setups (docs/method.md §8).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SetupArg {
    Easy,
    Medium,
    Hard,
    Occlusion,
}

impl From<SetupArg> for Setup {
    fn from(s: SetupArg) -> Setup {
        match s {
            SetupArg::Easy => Setup::Easy,
            SetupArg::Medium => Setup::Medium,
            SetupArg::Hard => Setup::Hard,
            SetupArg::Occlusion => Setup::Occlusion,
        }
    }
}

#[derive(Debug, clap::Subcommand)]
pub enum SceneCommand {
    /// Generate a scene of one of the paper's setups (YAML on stdout or to --out).
    Generate {
        /// Which setup.
        #[arg(long, value_enum)]
        setup: SetupArg,
        /// Seed of the generator (same seed, same scene).
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Write the scene to this file instead of stdout.
        #[arg(long)]
        out: Option<String>,
        /// Give each arm a registration and a kinematic error drawn with the seed (about 1 mm
        /// and 0.3° per axis of registration, 0.5 mm and 0.3° of kinematics; docs/simulator.md).
        #[arg(long)]
        arm_errors: bool,
    },
    /// The distributions of generated scenes against the paper's setup definitions: visible
    /// length, highest visible point above the tissue, crossings and the share hidden by gauze,
    /// over seeds SEED..SEED+N of each setup, measured on the settled scenes.
    Stats {
        /// Which setup, or `all`.
        #[arg(long, value_parser = ["easy", "medium", "hard", "occlusion", "all"])]
        setup: String,
        /// How many scenes per setup.
        #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u64).range(1..=100_000))]
        n: u64,
        /// The first seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Also write one JSON line per scene (setup, seed, the measures) to this file.
        #[arg(long)]
        json: Option<String>,
    },
}

/// The paper's definition of a setup, as checks of one scene's measures (docs/method.md §8).
fn meets(setup: Setup, s: &reel_sim::scene_stats::SceneStats) -> bool {
    let mm = |m: f64| m * 1e3;
    let (len, high) = (mm(s.visible_length_m), mm(s.highest_visible_m));
    match setup {
        Setup::Easy => (30.0..=50.0).contains(&len) && high >= 10.0 && s.crossings == 0 && s.occluded_fraction == 0.0,
        Setup::Medium => (50.0..=90.0).contains(&len) && high < 10.0 && s.crossings == 0 && s.occluded_fraction == 0.0,
        Setup::Hard => (50.0..=180.0).contains(&len) && high < 10.0 && s.crossings >= 1 && s.occluded_fraction == 0.0,
        Setup::Occlusion => (50.0..=180.0).contains(&len) && high < 10.0 && s.occluded_fraction > 0.0,
    }
}

/// min, 10th percentile, median, 90th percentile, max.
fn spread(mut v: Vec<f64>) -> [f64; 5] {
    v.sort_by(f64::total_cmp);
    let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
    [q(0.0), q(0.1), q(0.5), q(0.9), q(1.0)]
}

fn stats(setup: &str, n: u64, seed0: u64, json: Option<String>) -> CmdResult {
    let setups: Vec<Setup> = match setup {
        "all" => vec![Setup::Easy, Setup::Medium, Setup::Hard, Setup::Occlusion],
        s => vec![s.parse().map_err(|e: reel_sim::generate::UnknownSetup| CliError::Other(Box::new(e)))?],
    };
    let mut lines = String::new();
    let mut out = String::new();
    let total = n * setups.len() as u64;
    let bar = super::progress::terminal_bar(total, "scenes", false);
    let mut done = 0u64;
    for setup in setups {
        let mut all = Vec::new();
        for seed in seed0..seed0 + n {
            let scene = generate(setup, seed).map_err(|e| CliError::Other(Box::new(e)))?;
            let world = reel_sim::SimRobot::settled_world(scene, seed);
            let st = reel_sim::scene_stats::measure(&world);
            lines.push_str(&format!("{}\n", serde_json::json!({"setup": setup.to_string(), "seed": seed, "stats": st, "meets_definition": meets(setup, &st)})));
            all.push(st);
            done += 1;
            match &bar {
                Some(b) => b.set_position(done),
                None if done % (total / 10).max(1) == 0 || done == total => eprintln!("scene stats: {done}/{total}"),
                None => {}
            }
        }
        let met = all.iter().filter(|s| meets(setup, s)).count();
        out.push_str(&format!("{setup}: {} scenes (seeds {seed0}–{}), {met} meet the setup's definition ({:.0} %)\n", all.len(), seed0 + n - 1, 100.0 * met as f64 / all.len() as f64));
        out.push_str("  measure                            min      p10   median      p90      max\n");
        let rows: [(&str, Vec<f64>); 4] = [
            ("visible length (mm)", all.iter().map(|s| s.visible_length_m * 1e3).collect()),
            ("highest visible point (mm)", all.iter().map(|s| s.highest_visible_m * 1e3).collect()),
            ("crossings", all.iter().map(|s| s.crossings as f64).collect()),
            ("hidden by gauze (%)", all.iter().map(|s| s.occluded_fraction * 100.0).collect()),
        ];
        for (name, v) in rows {
            let q = spread(v);
            // (+ 0.0: no "-0.0" for a measure that is zero)
            out.push_str(&format!("  {name:<30} {:>8.1} {:>8.1} {:>8.1} {:>8.1} {:>8.1}\n", q[0] + 0.0, q[1] + 0.0, q[2] + 0.0, q[3] + 0.0, q[4] + 0.0));
        }
    }
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    outp!("{out}");
    if let Some(path) = json {
        std::fs::write(&path, lines).map_err(|source| CliError::Write { path: path.clone(), source })?;
        eprintln!("wrote {path}");
    }
    Ok(ExitCode::SUCCESS)
}

pub fn run(cmd: SceneCommand) -> CmdResult {
    match cmd {
        SceneCommand::Stats { setup, n, seed, json } => stats(&setup, n, seed, json),
        SceneCommand::Generate { setup, seed, out, arm_errors } => {
            let setup: Setup = setup.into();
            let mut scene = generate(setup, seed).map_err(|e| CliError::Other(Box::new(e)))?;
            let flag = if arm_errors {
                reel_sim::arm_errors::apply_arm_errors(&mut scene.arms, &reel_sim::arm_errors::ArmErrorSpread::TYPICAL, seed);
                " --arm-errors"
            } else {
                ""
            };
            let yaml = format!("# Generated by `reel scene generate --setup {setup} --seed {seed}{flag}` (docs/method.md §8, {setup} setup).\n{}", scene.to_yaml());
            match out {
                Some(path) => {
                    if let Some(dir) = std::path::Path::new(&path).parent().filter(|d| !d.as_os_str().is_empty()) {
                        std::fs::create_dir_all(dir).map_err(|source| CliError::Write { path: dir.display().to_string(), source })?;
                    }
                    std::fs::write(&path, yaml).map_err(|source| CliError::Write { path: path.clone(), source })?;
                    eprintln!("wrote {path}");
                }
                None => outp!("{yaml}"),
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}
