//! PNG curves from progress CSVs (plotters, bitmap backend).

use std::path::Path;

use crate::error::{Context, Error};
use plotters::prelude::*;

use crate::trainer::read_csv;

/// Curves drawn for every run, with their axis labels.
pub const CURVES: [(&str, &str); 7] = [
    ("cumulative_reward", "cumulative reward (mean episode return)"),
    ("episode_length", "episode length (steps)"),
    ("policy_loss", "policy loss"),
    ("value_loss", "value loss"),
    ("entropy", "entropy"),
    ("learning_rate", "learning rate"),
    ("coverage_150", "coverage at 150 s (%)"),
];

/// One labelled series of (step, value).
pub type Series = (String, Vec<(f64, f64)>);

/// The (step, value) points of `column` in a progress CSV (rows without a value are skipped).
pub fn column(path: &Path, name: &str) -> crate::Result<Vec<(f64, f64)>> {
    let (header, rows) = read_csv(path)?;
    let c = header.iter().position(|h| h == name).ok_or_else(|| Error::Run(format!("{} has no column `{name}`", path.display())))?;
    Ok(rows.iter().filter_map(|r| Some((r.first().copied().flatten()?, r.get(c).copied().flatten()?))).collect())
}

/// Draws several series on one chart.
pub fn draw_lines(path: &Path, title: &str, y_label: &str, series: &[Series]) -> crate::Result<()> {
    draw_into(&BitMapBackend::new(path, (900, 560)).into_drawing_area(), title, y_label, series)
        .with_context(|| format!("cannot draw {}", path.display()))
}

fn draw_into<DB: DrawingBackend>(area: &DrawingArea<DB, plotters::coord::Shift>, title: &str, y_label: &str, series: &[Series]) -> crate::Result<()>
where
    DB::ErrorType: 'static,
{
    draw_into_with_x(area, title, "environment steps", y_label, series)
}

fn draw_into_with_x<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> crate::Result<()>
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE).map_err(|e| Error::Plot(format!("{e}")))?;
    let pts: Vec<&(f64, f64)> = series.iter().flat_map(|(_, s)| s.iter()).collect();
    if pts.is_empty() {
        area.titled(&format!("{title} (no data)"), ("sans-serif", 22)).map_err(|e| Error::Plot(format!("{e}")))?;
        area.present().map_err(|e| Error::Plot(format!("{e}")))?;
        return Ok(());
    }
    let (x0, x1) = pts.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (mut y0, mut y1) = pts.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
    if (y1 - y0).abs() < 1e-12 {
        y0 -= 1.0;
        y1 += 1.0;
    }
    let pad = 0.05 * (y1 - y0);
    let x1 = if x1 > x0 { x1 } else { x0 + 1.0 };
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
        .map_err(|e| Error::Plot(format!("{e}")))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .draw()
        .map_err(|e| Error::Plot(format!("{e}")))?;
    for (i, (label, s)) in series.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        chart
            .draw_series(LineSeries::new(s.iter().copied(), color.stroke_width(2)))
            .map_err(|e| Error::Plot(format!("{e}")))?
            .label(label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
    }
    if series.len() > 1 || !series[0].0.is_empty() {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| Error::Plot(format!("{e}")))?;
    }
    area.present().map_err(|e| Error::Plot(format!("{e}")))?;
    Ok(())
}

/// One PNG per curve of one run, into `dir`.
pub fn plot_run(csv: &Path, dir: &Path) -> crate::Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::file("cannot create", &dir, e))?;
    for (name, label) in CURVES {
        let s = column(csv, name)?;
        draw_lines(&dir.join(format!("{name}.png")), name, label, &[(String::new(), s)])?;
    }
    // Value diagnostics (runs older than these columns lack them): estimate against target shows
    // over-estimation or divergence; the entropy coefficient shows α's (or β's) course.
    if let (Ok(v), Ok(t)) = (column(csv, "value_mean"), column(csv, "value_target_mean")) {
        let series = [("value_mean (V or Q1)".to_string(), v), ("value_target_mean (returns or y)".to_string(), t)];
        draw_lines(&dir.join("value_estimates.png"), "value_estimates", "mean value estimate and target", &series)?;
    }
    if let Ok(c) = column(csv, "entropy_coef") {
        draw_lines(&dir.join("entropy_coef.png"), "entropy_coef", "entropy coefficient (SAC α, PPO β)", &[(String::new(), c)])?;
    }
    Ok(())
}

/// One PNG per curve overlaying several runs (e.g. learning rates), into `dir`.
pub fn plot_overlay(runs: &[(String, std::path::PathBuf)], dir: &Path, prefix: &str) -> crate::Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::file("cannot create", &dir, e))?;
    for (name, label) in CURVES {
        let series = runs.iter().map(|(l, p)| Ok((l.clone(), column(p, name)?))).collect::<crate::Result<Vec<_>>>()?;
        draw_lines(&dir.join(format!("{prefix}{name}.png")), &format!("{prefix}{name}"), label, &series)?;
    }
    Ok(())
}

/// The paper's Figures 4-6 style: reward, episode length, entropy, policy loss and value loss of
/// several runs (PPO vs SAC) in one PNG.
pub fn plot_comparison(runs: &[(String, std::path::PathBuf)], path: &Path) -> crate::Result<()> {
    let root = BitMapBackend::new(path, (1500, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| Error::Plot(format!("{e}")))?;
    let panels = root.split_evenly((2, 3));
    let names = ["cumulative_reward", "episode_length", "entropy", "policy_loss", "value_loss", "coverage_150"];
    for (panel, name) in panels.iter().zip(names) {
        let series = runs.iter().map(|(l, p)| Ok((l.clone(), column(p, name)?))).collect::<crate::Result<Vec<_>>>()?;
        draw_into(panel, name, name, &series)?;
    }
    root.present().map_err(|e| Error::Plot(format!("{e}")))?;
    Ok(())
}

/// Wall time (s) and environment steps of a run directory, from its `training.txt` (the sum over the
/// run's segments; each line reads "N steps (M this run) in S s, ...").
pub fn run_wall_time(dir: &Path) -> crate::Result<(f64, f64)> {
    let path = dir.join(crate::trainer::TRAINING_LOG_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| Error::file("cannot read", &path, e))?;
    let (mut wall, mut steps) = (0.0, 0.0);
    for line in text.lines() {
        let num_before = |marker: &str| -> Option<f64> {
            let head = &line[..line.find(marker)?];
            head.rsplit(|c: char| c == ' ' || c == '(').next()?.parse().ok()
        };
        if let (Some(this_run), Some(s)) = (num_before(" this run)"), num_before(" s, ")) {
            steps += this_run;
            wall += s;
        }
    }
    ensure!(wall > 0.0 && steps > 0.0, Run, "{} has no \"N steps (M this run) in S s\" line", path.display());
    Ok((wall, steps))
}

/// Curves of several runs (`(label, run directory)`) against environment steps and against wall time
/// (hours, each run's mean rate from its `training.txt`): `{column}_by_steps.png` and
/// `{column}_by_wall.png` in `out` for every column given (the paper's Figure 6, at equal steps and at
/// equal time).
pub fn plot_runs_by_steps_and_wall(runs: &[(String, std::path::PathBuf)], columns: &[&str], out: &Path) -> crate::Result<()> {
    std::fs::create_dir_all(out).map_err(|e| Error::file("cannot create", &out, e))?;
    for name in columns {
        let mut by_steps = Vec::new();
        let mut by_wall = Vec::new();
        for (label, dir) in runs {
            let s = column(&dir.join(crate::trainer::CSV_FILE), name).unwrap_or_default();
            let (wall, steps) = run_wall_time(dir)?;
            let hours_per_step = wall / steps / 3600.0;
            by_wall.push((label.clone(), s.iter().map(|&(x, y)| (x * hours_per_step, y)).collect()));
            by_steps.push((label.clone(), s));
        }
        draw_lines(&out.join(format!("{name}_by_steps.png")), &format!("{name} by environment steps"), name, &by_steps)?;
        draw_into_with_x(
            &BitMapBackend::new(&out.join(format!("{name}_by_wall.png")), (900, 560)).into_drawing_area(),
            &format!("{name} by wall time"),
            "wall time (h, each run's mean rate)",
            name,
            &by_wall,
        )
        .with_context(|| format!("cannot draw {name}_by_wall.png"))?;
    }
    Ok(())
}
