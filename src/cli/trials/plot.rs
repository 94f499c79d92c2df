//! Plots of a trial run, drawn with plotters as SVG and PNG: success per setup with its Wilson
//! interval (grasp and pickup, one bar group per tree), needle drag per trial, and failure
//! causes. The PNGs' text is drawn with the DejaVu Sans font that scripts/setup.sh installs.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

/// Where Debian's fonts-dejavu-core puts the font the PNGs are labelled with.
const FONT_FILE: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

/// Registers the PNG font once; an error names the missing file.
fn register_font() -> Result<(), String> {
    static DONE: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    DONE.get_or_init(|| {
        let bytes = std::fs::read(FONT_FILE).map_err(|e| format!("the PNG plots need the font {FONT_FILE} (Debian's fonts-dejavu-core, installed by scripts/setup.sh): {e}"))?;
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).map_err(|_| format!("{FONT_FILE}: not a font plotters can read"))
    })
    .clone()
}

/// One of the plots, drawn on any backend.
pub enum Plot<'a> {
    Success(&'a [Row]),
    Drag(&'a [TrialRecord]),
    Failures(&'a [(String, usize)]),
}

impl Plot<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        match self {
            Plot::Success(rows) => success(rows, root),
            Plot::Drag(records) => drag(records, root),
            Plot::Failures(codes) => failures(codes, root),
        }
    }
}

/// Draws one plot as `stem.svg` and `stem.png` in `dir`.
pub fn both(dir: &Path, stem: &str, size: (u32, u32), plot: &Plot<'_>) -> Result<(), String> {
    // Both backends lay text out with the registered font.
    register_font()?;
    let svg = dir.join(format!("{stem}.svg"));
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        plot.draw(&root)?;
        root.present().map_err(|e| format!("{}: {e}", svg.display()))?;
    }
    let png = dir.join(format!("{stem}.png"));
    let root = BitMapBackend::new(&png, size).into_drawing_area();
    plot.draw(&root)?;
    root.present().map_err(|e| format!("{}: {e}", png.display()))
}

use super::summary::Row;
use super::trial::TrialRecord;

const SETUPS: [&str; 4] = ["easy", "medium", "hard", "occlusion"];
const COLOURS: [RGBColor; 6] = [RGBColor(31, 119, 180), RGBColor(255, 127, 14), RGBColor(44, 160, 44), RGBColor(214, 39, 40), RGBColor(148, 103, 189), RGBColor(140, 86, 75)];

fn err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// A chart with the four setups along x (at 0..3) and `0..y_max` along y.
fn by_setup<'a, DB: DrawingBackend>(root: &'a DrawingArea<DB, Shift>, caption: &str, y_max: f64, y_desc: &str) -> Result<ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>>, String> {
    let mut chart = ChartBuilder::on(root)
        .caption(caption, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(48)
        .build_cartesian_2d(-0.5..3.5f64, 0.0..y_max)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(4)
        .x_label_formatter(&|x| if (x - x.round()).abs() < 1e-6 && *x >= 0.0 { SETUPS.get(x.round() as usize).copied().unwrap_or("").to_string() } else { String::new() })
        .y_desc(y_desc)
        .draw()
        .map_err(err)?;
    Ok(chart)
}

/// `success`: per setup, each tree's grasp and pickup rates as bars with interval whiskers.
pub fn success<DB: DrawingBackend>(rows: &[Row], root: &DrawingArea<DB, Shift>) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let trees: Vec<&str> = {
        let mut t: Vec<&str> = Vec::new();
        for r in rows {
            if !t.contains(&r.tree.as_str()) {
                t.push(&r.tree);
            }
        }
        t
    };
    let bars = (trees.len() * 2).max(1) as f64;
    let mut chart = by_setup(root, "grasp (light) and pickup (dark) success, Wilson 95 % intervals", 100.0f64, "% of trials")?;
    for r in rows {
        let Some(si) = SETUPS.iter().position(|s| *s == r.setup) else { continue };
        let ti = trees.iter().position(|t| *t == r.tree).unwrap_or(0);
        let colour = COLOURS[ti % COLOURS.len()];
        for (k, (hits, ci)) in [(r.grasp, r.grasp_ci), (r.pickup, r.pickup_ci)].into_iter().enumerate() {
            let slot = (ti * 2 + k) as f64;
            let x0 = si as f64 - 0.4 + 0.8 * slot / bars;
            let x1 = x0 + 0.8 / bars * 0.9;
            let rate = if r.trials == 0 { 0.0 } else { 100.0 * hits as f64 / r.trials as f64 };
            let style = if k == 0 { colour.mix(0.45).filled() } else { colour.filled() };
            chart.draw_series(std::iter::once(Rectangle::new([(x0, 0.0), (x1, rate)], style))).map_err(err)?;
            let xm = (x0 + x1) / 2.0;
            chart.draw_series(std::iter::once(PathElement::new(vec![(xm, 100.0 * ci.0), (xm, 100.0 * ci.1)], BLACK.stroke_width(2)))).map_err(err)?;
        }
    }
    for (ti, t) in trees.iter().enumerate() {
        let colour = COLOURS[ti % COLOURS.len()];
        chart
            .draw_series(std::iter::once(Rectangle::new([(0.0, -10.0), (0.0, -10.0)], colour.filled())))
            .map_err(err)?
            .label(*t)
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], colour.filled()));
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw().map_err(err)?;
    Ok(())
}

/// `drag`: every trial's needle drag (mm) by setup, one colour per tree.
pub fn drag<DB: DrawingBackend>(records: &[TrialRecord], root: &DrawingArea<DB, Shift>) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let max = records.iter().map(|r| r.needle_drag_mm).fold(1.0f64, f64::max) * 1.1;
    let mut chart = by_setup(root, "needle drag per trial (mm)", max, "mm")?;
    let mut trees: Vec<&str> = Vec::new();
    for r in records {
        if !trees.contains(&r.tree.as_str()) {
            trees.push(&r.tree);
        }
    }
    for r in records {
        let Some(si) = SETUPS.iter().position(|s| *s == r.setup) else { continue };
        let ti = trees.iter().position(|t| *t == r.tree).unwrap_or(0);
        // spread the points of one setup and tree over a narrow band, by seed
        let x = si as f64 - 0.3 + 0.6 * (ti as f64 + 0.5) / trees.len() as f64 + ((r.seed % 17) as f64 / 17.0 - 0.5) * 0.08;
        chart.draw_series(std::iter::once(Circle::new((x, r.needle_drag_mm), 3, COLOURS[ti % COLOURS.len()].filled()))).map_err(err)?;
    }
    Ok(())
}

/// The failure reason codes summed over setups, per tree: (tree · code, trials).
pub fn failure_counts(rows: &[Row]) -> Vec<(String, usize)> {
    let mut codes: Vec<(String, usize)> = Vec::new();
    for r in rows {
        for (code, n) in &r.failures {
            let key = format!("{} · {code}", r.tree);
            match codes.iter_mut().find(|(k, _)| *k == key) {
                Some(e) => e.1 += n,
                None => codes.push((key, *n)),
            }
        }
    }
    codes
}

/// `failures`: the failed trials by reason code.
pub fn failures<DB: DrawingBackend>(codes: &[(String, usize)], root: &DrawingArea<DB, Shift>) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let max = codes.iter().map(|c| c.1).max().unwrap_or(1).max(1) as f64;
    let n = codes.len().max(1);
    let labels: Vec<String> = codes.iter().map(|c| c.0.clone()).collect();
    let mut chart = ChartBuilder::on(root)
        .caption("failed trials by reason", ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(30)
        .y_label_area_size(260)
        .build_cartesian_2d(0.0..max * 1.1, 0.0..n as f64)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_y_mesh()
        .y_labels(n)
        .y_label_formatter(&|y| labels.get(y.floor() as usize).cloned().unwrap_or_default())
        .x_desc("trials")
        .draw()
        .map_err(err)?;
    for (i, (_, count)) in codes.iter().enumerate() {
        chart.draw_series(std::iter::once(Rectangle::new([(0.0, i as f64 + 0.15), (*count as f64, i as f64 + 0.85)], COLOURS[3].filled()))).map_err(err)?;
    }
    Ok(())
}
