//! The figures of a tuning run (plotters, svg + png, text in the shipped font of
//! `rollnash_viz::font`, the workspace's one loader): every pair of objectives with both controllers' fronts on the same
//! axes (all feasible designs faint, fronts solid), a parallel-coordinates plot of both fronts
//! (each objective divided by the common reference point), and the Bayesian optimization's
//! convergence (every evaluation's scalarized objective and the best so far, with NSGA-II's best
//! over as many designs; a second panel near the best).

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// A plot that could not be drawn.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// The shipped font could not be registered.
    #[error("plot: {0}")]
    Font(rollnash_viz::font::FontError),
    /// plotters failed to draw or to write a file (its message).
    #[error("plot: {0}")]
    Draw(String),
}

fn e<E: std::fmt::Display>(x: E) -> PlotError {
    PlotError::Draw(x.to_string())
}

/// One controller's points for the figures.
#[derive(Clone, Debug)]
pub struct Series {
    /// The label (`nash`, `lqr`).
    pub label: String,
    /// Every feasible design's objectives.
    pub feasible: Vec<Vec<f64>>,
    /// The front's objectives.
    pub front: Vec<Vec<f64>>,
}

const COLORS: [RGBColor; 2] = [RGBColor(31, 119, 180), RGBColor(214, 39, 40)];
const FONT: &str = rollnash_viz::font::FAMILY;

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The legend of a chart, in the house style (white box, black border, `size` pt text).
fn legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    size: u32,
) -> Result<(), PlotError> {
    chart
        .configure_series_labels()
        .label_font((FONT, size))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(e)
}

fn range(series: &[Series], k: usize) -> (f64, f64) {
    let vals = series
        .iter()
        .flat_map(|s| s.feasible.iter().chain(&s.front))
        .map(|p| p[k]);
    let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-12);
    (lo - pad, hi + pad)
}

fn pairs<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    series: &[Series],
    names: &[String],
) -> Result<(), PlotError> {
    root.fill(&WHITE).map_err(e)?;
    let n = names.len();
    let pairs: Vec<(usize, usize)> = (0..n)
        .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
        .collect();
    let cols = pairs.len().clamp(1, 3);
    let rows = pairs.len().div_ceil(cols).max(1);
    let areas = root.split_evenly((rows, cols));
    for (area, &(i, j)) in areas.iter().zip(&pairs) {
        let (x0, x1) = range(series, i);
        let (y0, y1) = range(series, j);
        let mut chart = ChartBuilder::on(area)
            .margin(8)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc(names[i].as_str())
            .y_desc(names[j].as_str())
            .label_style((FONT, 12))
            .axis_desc_style((FONT, 13))
            .x_labels(5)
            .y_labels(5)
            .draw()
            .map_err(e)?;
        for (s, c) in series.iter().zip(COLORS.iter().cycle()) {
            chart
                .draw_series(
                    s.feasible
                        .iter()
                        .map(|p| Circle::new((p[i], p[j]), 2, c.mix(0.2).filled())),
                )
                .map_err(e)?;
            let mut front: Vec<(f64, f64)> = s.front.iter().map(|p| (p[i], p[j])).collect();
            front.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart
                .draw_series(front.iter().map(|&p| Circle::new(p, 4, c.filled())))
                .map_err(e)?
                .label(format!("{} front", s.label))
                .legend(move |(x, y)| Circle::new((x, y), 4, c.filled()));
        }
        legend(&mut chart, 12)?;
    }
    Ok(())
}

fn parallel<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    series: &[Series],
    names: &[String],
    reference: &[f64],
) -> Result<(), PlotError> {
    root.fill(&WHITE).map_err(e)?;
    let n = names.len();
    let top = series
        .iter()
        .flat_map(|s| &s.front)
        .flat_map(|p| p.iter().zip(reference).map(|(x, r)| x / r))
        .fold(1.0f64, f64::max);
    let mut chart = ChartBuilder::on(root)
        .margin(16)
        .margin_right(70)
        .caption("Fronts, each objective / reference point", (FONT, 18))
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..(n as f64 - 1.0), 0.0..top * 1.05)
        .map_err(e)?;
    let labels = names.to_vec();
    chart
        .configure_mesh()
        .x_labels(n)
        .x_label_formatter(&|x| {
            let k = x.round() as usize;
            labels.get(k).cloned().unwrap_or_default()
        })
        .y_desc("objective / reference")
        .label_style((FONT, 12))
        .axis_desc_style((FONT, 13))
        .draw()
        .map_err(e)?;
    for (s, c) in series.iter().zip(COLORS.iter().cycle()) {
        let mut first = true;
        for p in &s.front {
            let line: Vec<(f64, f64)> = p
                .iter()
                .zip(reference)
                .enumerate()
                .map(|(k, (x, r))| (k as f64, x / r))
                .collect();
            let drawn = chart
                .draw_series(LineSeries::new(line, c.mix(0.6).stroke_width(1)))
                .map_err(e)?;
            if first {
                drawn
                    .label(format!("{} front", s.label))
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c));
                first = false;
            }
        }
    }
    legend(&mut chart, 13)?;
    Ok(())
}

/// Draws `fronts_pairs.{svg,png}` and `fronts_parallel.{svg,png}` into `dir`; returns the files.
///
/// # Errors
/// [`PlotError`]: the font or a backend failed.
pub fn draw_all(
    dir: &Path,
    series: &[Series],
    names: &[String],
    reference: &[f64],
) -> Result<Vec<PathBuf>, PlotError> {
    rollnash_viz::font::register().map_err(PlotError::Font)?;
    let mut out = Vec::new();
    let n_pairs = names.len() * names.len().saturating_sub(1) / 2;
    let cols = n_pairs.clamp(1, 3) as u32;
    let rows = n_pairs.div_ceil(3).max(1) as u32;
    let size = (420 * cols, 360 * rows);
    let base = dir.join("fronts_pairs");
    let svg = base.with_extension("svg");
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        pairs(&root, series, names)?;
        root.present().map_err(e)?;
    }
    let png = base.with_extension("png");
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        pairs(&root, series, names)?;
        root.present().map_err(e)?;
    }
    out.extend([svg, png]);
    let base = dir.join("fronts_parallel");
    let svg = base.with_extension("svg");
    {
        let root = SVGBackend::new(&svg, (900, 480)).into_drawing_area();
        parallel(&root, series, names, reference)?;
        root.present().map_err(e)?;
    }
    let png = base.with_extension("png");
    {
        let root = BitMapBackend::new(&png, (900, 480)).into_drawing_area();
        parallel(&root, series, names, reference)?;
        root.present().map_err(e)?;
    }
    out.extend([svg, png]);
    Ok(out)
}

/// One controller's Bayesian optimization for the convergence figure.
#[derive(Clone, Debug)]
pub struct Convergence {
    /// The label (`nash`, `lqr`).
    pub label: String,
    /// The scalarized objective of each evaluation, in order (None: infeasible).
    pub values: Vec<Option<f64>>,
    /// The best scalarized objective of the NSGA-II search over its first designs, as many as
    /// the Bayesian optimization's (or all, if fewer), and that count, if it ran.
    pub nsga2_same_budget: Option<(f64, usize)>,
}

/// A labelled horizontal line of the convergence figure (e.g. J = 1 for the baseline).
#[derive(Clone, Debug)]
pub struct Level {
    /// The value.
    pub value: f64,
    /// The legend text.
    pub label: String,
}

/// The y range of the convergence panels: every value (`zoom` false), or from the best value to
/// 20 % above the best of the NSGA-II lines and the level (`zoom` true), padded by 5 %.
fn convergence_range(series: &[Convergence], level: Option<&Level>, zoom: bool) -> (f64, f64) {
    let all: Vec<f64> = series
        .iter()
        .flat_map(|s| {
            s.values
                .iter()
                .flatten()
                .copied()
                .chain(s.nsga2_same_budget.map(|(j, _)| j))
        })
        .chain(level.map(|l| l.value))
        .filter(|v| v.is_finite())
        .collect();
    let lo = all.iter().copied().fold(f64::INFINITY, f64::min);
    let mut hi = all.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if zoom {
        let anchor = series
            .iter()
            .filter_map(|s| s.nsga2_same_budget.map(|(j, _)| j))
            .chain(level.map(|l| l.value))
            .fold(lo, f64::max);
        hi = hi.min(anchor + 0.2 * (anchor - lo).max(0.05 * lo.abs()));
    }
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9);
    (lo - pad, hi + pad)
}

fn convergence<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    series: &[Convergence],
    ylabel: &str,
    level: Option<&Level>,
    zoom: bool,
) -> Result<(), PlotError> {
    let n = series
        .iter()
        .map(|s| s.values.len())
        .max()
        .unwrap_or(1)
        .max(2);
    let (lo, hi) = convergence_range(series, level, zoom);
    let inside = move |v: f64| (lo..=hi).contains(&v);
    let mut chart = ChartBuilder::on(root)
        .caption(
            if zoom {
                "near the best"
            } else {
                "each evaluation (dots) and the best so far (line)"
            },
            (FONT, 15),
        )
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(60)
        .build_cartesian_2d(0.5..(n as f64 + 0.5), lo..hi)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("evaluation")
        .y_desc(ylabel)
        .x_label_formatter(&|v| format!("{v:.0}"))
        .label_style((FONT, 12))
        .draw()
        .map_err(e)?;
    if let Some(l) = level {
        chart
            .draw_series(LineSeries::new(
                [(0.5, l.value), (n as f64 + 0.5, l.value)],
                BLACK.stroke_width(1),
            ))
            .map_err(e)?
            .label(l.label.clone())
            .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], BLACK.stroke_width(1)));
    }
    for (si, s) in series.iter().enumerate() {
        let c = COLORS[si % COLORS.len()];
        chart
            .draw_series(s.values.iter().enumerate().filter_map(|(i, v)| {
                v.filter(|v| inside(*v))
                    .map(|v| Circle::new(((i + 1) as f64, v), 2, c.mix(0.35).filled()))
            }))
            .map_err(e)?;
        let mut best: Option<f64> = None;
        let line: Vec<(f64, f64)> = s
            .values
            .iter()
            .enumerate()
            .filter_map(|(i, v)| {
                if let Some(v) = v {
                    best = Some(best.map_or(*v, |b| b.min(*v)));
                }
                best.map(|b| ((i + 1) as f64, b.min(hi)))
            })
            .collect();
        chart
            .draw_series(LineSeries::new(line, c.stroke_width(2)))
            .map_err(e)?
            .label(format!("{} (Bayesian optimization)", s.label))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], c.stroke_width(2)));
        if let Some((v, count)) = s.nsga2_same_budget {
            chart
                .draw_series(DashedLineSeries::new(
                    [(0.5, v), (n as f64 + 0.5, v)],
                    6,
                    4,
                    c.stroke_width(1),
                ))
                .map_err(e)?
                .label(format!(
                    "{}: best of NSGA-II's first {count} designs",
                    s.label
                ))
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], c.stroke_width(1)));
        }
    }
    if zoom {
        legend(&mut chart, 12)?;
    }
    Ok(())
}

fn convergence_panels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    series: &[Convergence],
    ylabel: &str,
    level: Option<&Level>,
) -> Result<(), PlotError> {
    root.fill(&WHITE).map_err(e)?;
    let root = root
        .titled(
            "Bayesian optimization of the scalarized objective",
            (FONT, 17),
        )
        .map_err(e)?;
    let (left, right) = root.split_horizontally(520);
    convergence(&left, series, ylabel, level, false)?;
    convergence(&right, series, ylabel, level, true)
}

/// Draws `bayes_convergence.{svg,png}` into `dir`; returns the files.
///
/// # Errors
/// [`PlotError`]: the font or a backend failed.
pub fn draw_convergence(
    dir: &Path,
    series: &[Convergence],
    ylabel: &str,
    level: Option<&Level>,
) -> Result<Vec<PathBuf>, PlotError> {
    rollnash_viz::font::register().map_err(PlotError::Font)?;
    let base = dir.join("bayes_convergence");
    let svg = base.with_extension("svg");
    {
        let root = SVGBackend::new(&svg, (1200, 500)).into_drawing_area();
        convergence_panels(&root, series, ylabel, level)?;
        root.present().map_err(e)?;
    }
    let png = base.with_extension("png");
    {
        let root = BitMapBackend::new(&png, (1200, 500)).into_drawing_area();
        convergence_panels(&root, series, ylabel, level)?;
        root.present().map_err(e)?;
    }
    Ok(vec![svg, png])
}
