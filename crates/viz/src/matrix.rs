//! The plots of a validation summary (`rollnash_validate::Summary`; SVG and PNG, plotters, the
//! shipped font of [`crate::font`]), under the names of `rollnash_validate::plot_names`:
//!
//! - `heatmap_<block>_<scenario>.{svg,png}`: for a block that varies rho_w1 and rho_w2, the median
//!   over seeds of the paired position-RMSE ratio (numerator / denominator controller) per grid cell,
//!   the value printed in each cell, the colour a sequential log scale over the map's own range
//!   (light: smallest, dark: largest; the range is in the title);
//! - `box_<block>_<scenario>_<metric>.{svg,png}`: for a block that varies one axis besides
//!   controller, scenario and seed, boxes over seeds per axis value and controller (box: quartiles,
//!   line: median, whiskers: min and max of the completed runs);
//! - `line_<axis>_<scenario>_<metric>.{svg,png}`: for each robustness axis (`delay`, `loss`,
//!   `noise_scale`, `turbulence`) that some block varies, each Table 2 metric against the axis
//!   value over the runs of those blocks, one line per controller variant (controller, execution,
//!   station, and any other axis that tells the lines apart), per scenario: the median over the
//!   completed seeds with a bar from the first to the third quartile; a cross marks a value with
//!   runs that did not complete taut, labelled `k/n` (k of the n runs there are not `ok`), drawn
//!   at the top of the plot when none of them completed.
//!
//! [`draw_all`] draws into a directory; [`plot_files`] returns the files as bytes for a caller
//! that stages its outputs.

use crate::error::PlotError;
use crate::font::FAMILY;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use rollnash_scenarios::Metric;
use rollnash_validate::plot_names::{
    BOX_METRICS, LINE_AXES, LINE_METRICS, box_base, heatmap_base, is_other, line_base, line_blocks,
    line_scenarios,
};
use rollnash_validate::record::{Record, Status};
use rollnash_validate::spec::{Axis, AxisValue, Spec, TurbulenceLevel};
use rollnash_validate::summary::{Dist, METRICS, Summary, metric, survived, variant_text};
use std::path::{Path, PathBuf};

/// The metric whose paired ratio the heat maps show (one of [`METRICS`]).
const HEAT_METRIC: Metric = Metric::PosRmse;

/// Draws a plot into an SVG file.
type SvgPainter<'a> =
    dyn for<'b> Fn(&DrawingArea<SVGBackend<'b>, Shift>) -> Result<(), PlotError> + 'a;

/// Draws a plot into a PNG file.
type PngPainter<'a> =
    dyn for<'b> Fn(&DrawingArea<BitMapBackend<'b>, Shift>) -> Result<(), PlotError> + 'a;

/// Draws with `f` into `<base>.svg` and `<base>.png`.
fn both(
    base: &Path,
    size: (u32, u32),
    f: &SvgPainter<'_>,
    g: &PngPainter<'_>,
    out: &mut Vec<PathBuf>,
) -> Result<(), PlotError> {
    let svg = base.with_extension("svg");
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        f(&root)?;
        root.present()
            .map_err(|e| PlotError::Draw(format!("{}: {e}", svg.display())))?;
    }
    out.push(svg);
    let png = base.with_extension("png");
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        g(&root)?;
        root.present()
            .map_err(|e| PlotError::Draw(format!("{}: {e}", png.display())))?;
    }
    out.push(png);
    Ok(())
}

fn e<E: std::fmt::Display>(x: E) -> PlotError {
    PlotError::Draw(x.to_string())
}

/// The heat-map data of one block and scenario.
struct Heat {
    title: String,
    x_name: String,
    y_name: String,
    xs: Vec<f64>,
    ys: Vec<f64>,
    /// cell[i][j]: ratio at xs[i], ys[j] (NaN: no pair).
    cell: Vec<Vec<f64>>,
}

/// Colour of a ratio on a sequential scale over the map's own range [lo, hi] (log scale): light
/// for the smallest value, dark for the largest; grey for a missing cell. The printed values carry
/// the numbers; the colour shows the shape of the map.
fn ratio_color(r: f64, lo: f64, hi: f64) -> RGBColor {
    if !r.is_finite() || r <= 0.0 {
        return RGBColor(200, 200, 200);
    }
    let t = if hi > lo {
        ((r.ln() - lo.ln()) / (hi.ln() - lo.ln())).clamp(0.0, 1.0)
    } else {
        0.5
    };
    let mix = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
    // The dark end stays light enough for black text.
    RGBColor(mix(239.0, 66.0), mix(243.0, 146.0), mix(255.0, 198.0))
}

fn draw_heat<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, h: &Heat) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(e)?;
    let nx = h.xs.len() as i32;
    let ny = h.ys.len() as i32;
    let mut chart = ChartBuilder::on(root)
        .caption(&h.title, (FAMILY, 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        // Integer ranges are inclusive in plotters: 0..n-1 gives n segments.
        .build_cartesian_2d((0..nx - 1).into_segmented(), (0..ny - 1).into_segmented())
        .map_err(e)?;
    let xs = h.xs.clone();
    let ys = h.ys.clone();
    let fx = move |v: &SegmentValue<i32>| match v {
        SegmentValue::CenterOf(i) | SegmentValue::Exact(i) => xs
            .get(*i as usize)
            .map(|x| format!("{x}"))
            .unwrap_or_default(),
        SegmentValue::Last => String::new(),
    };
    let fy = move |v: &SegmentValue<i32>| match v {
        SegmentValue::CenterOf(i) | SegmentValue::Exact(i) => ys
            .get(*i as usize)
            .map(|y| format!("{y}"))
            .unwrap_or_default(),
        SegmentValue::Last => String::new(),
    };
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(&h.x_name)
        .y_desc(&h.y_name)
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .label_style((FAMILY, 14))
        .draw()
        .map_err(e)?;
    let edge = |i: i32, n: i32| {
        if i + 1 >= n {
            SegmentValue::Last
        } else {
            SegmentValue::Exact(i + 1)
        }
    };
    let finite = h
        .cell
        .iter()
        .flatten()
        .copied()
        .filter(|r| r.is_finite() && *r > 0.0);
    let lo = finite.clone().fold(f64::INFINITY, f64::min);
    let hi = finite.fold(f64::NEG_INFINITY, f64::max);
    for i in 0..nx {
        for j in 0..ny {
            let r = h.cell[i as usize][j as usize];
            let fill = ratio_color(r, lo, hi);
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [
                        (SegmentValue::Exact(i), SegmentValue::Exact(j)),
                        (edge(i, nx), edge(j, ny)),
                    ],
                    fill.filled(),
                )))
                .map_err(e)?;
            let label = if r.is_finite() {
                format!("{r:.2}")
            } else {
                "n/a".into()
            };
            chart
                .draw_series(std::iter::once(Text::new(
                    label,
                    (SegmentValue::CenterOf(i), SegmentValue::CenterOf(j)),
                    (FAMILY, 14)
                        .into_font()
                        .color(&BLACK)
                        .pos(Pos::new(HPos::Center, VPos::Center)),
                )))
                .map_err(e)?;
        }
    }
    Ok(())
}

/// Box data: per category, per controller.
struct Boxes {
    title: String,
    x_name: String,
    y_name: String,
    categories: Vec<String>,
    controllers: Vec<String>,
    /// dist[c][k]: category c, controller k.
    dist: Vec<Vec<Dist>>,
}

fn draw_boxes<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, b: &Boxes) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(e)?;
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for row in &b.dist {
        for d in row {
            if d.n > 0 {
                lo = lo.min(d.min);
                hi = hi.max(d.max);
            }
        }
    }
    if !lo.is_finite() {
        lo = 0.0;
        hi = 1.0;
    }
    let pad = ((hi - lo) * 0.08).max(hi.abs() * 0.02).max(1e-9);
    let (y0, y1) = ((lo - pad).max(0.0), hi + pad);
    let nc = b.categories.len() as f64;
    let mut chart = ChartBuilder::on(root)
        .caption(&b.title, (FAMILY, 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(-0.5..nc - 0.5, y0..y1)
        .map_err(e)?;
    let cats = b.categories.clone();
    let fx = move |x: &f64| {
        let i = x.round();
        if (x - i).abs() < 1e-6 && i >= 0.0 {
            cats.get(i as usize).cloned().unwrap_or_default()
        } else {
            String::new()
        }
    };
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(b.categories.len().max(2) * 2 + 1)
        .x_label_formatter(&fx)
        .y_label_formatter(&crate::style::tick)
        .x_desc(&b.x_name)
        .y_desc(&b.y_name)
        .label_style((FAMILY, 14))
        .draw()
        .map_err(e)?;
    let nk = b.controllers.len().max(1) as f64;
    let w = 0.7 / nk;
    for (k, name) in b.controllers.iter().enumerate() {
        let col = PALETTE[k % 4];
        let mut first = true;
        for (c, row) in b.dist.iter().enumerate() {
            let d = row[k];
            if d.n == 0 {
                continue;
            }
            let x = c as f64 - 0.35 + w * (k as f64 + 0.5);
            let (l, r) = (x - 0.4 * w, x + 0.4 * w);
            let series = chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(l, d.q1), (r, d.q3)],
                    col.mix(0.25).filled(),
                )))
                .map_err(e)?;
            if first {
                series.label(name.clone()).legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 14, y + 5)], col.filled())
                });
                first = false;
            }
            let lines = [
                vec![(l, d.q1), (r, d.q1), (r, d.q3), (l, d.q3), (l, d.q1)],
                vec![(l, d.median), (r, d.median)],
                vec![(x, d.q3), (x, d.max)],
                vec![(x, d.q1), (x, d.min)],
                vec![(x - 0.2 * w, d.max), (x + 0.2 * w, d.max)],
                vec![(x - 0.2 * w, d.min), (x + 0.2 * w, d.min)],
            ];
            for (i, pts) in lines.into_iter().enumerate() {
                let width = if i == 1 { 3 } else { 1 };
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        pts,
                        col.stroke_width(width),
                    )))
                    .map_err(e)?;
            }
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FAMILY, 14))
        .draw()
        .map_err(e)?;
    Ok(())
}

/// One point of a line: the runs of one line at one axis value.
struct LinePoint {
    /// Position on the x axis (the value, or the category's index).
    x: f64,
    /// The metric over the completed runs.
    dist: Dist,
    /// Runs at this value.
    runs: usize,
    /// Of which not `ok` (slack, diverged, controller error, design or set-up error).
    not_ok: usize,
}

/// One line of a line plot.
struct Line {
    label: String,
    /// Ascending x.
    points: Vec<LinePoint>,
}

/// A line plot's data.
struct Lines {
    title: String,
    x_name: String,
    y_name: String,
    /// The category names of a categorical axis (x = index), None for a numeric one.
    categories: Option<Vec<String>>,
    /// The numeric axis takes whole numbers only (ticks only there).
    integer_x: bool,
    lines: Vec<Line>,
}

/// The line plot of `m` against `axis` on scenario `sc` over the runs of `blocks`; None when no
/// run has data.
fn line_data(
    s: &Summary,
    axis: Axis,
    blocks: &[String],
    sc: &AxisValue,
    m: Metric,
) -> Option<Lines> {
    let recs: Vec<&Record> = s
        .records
        .iter()
        .filter(|r| r.blocks.iter().any(|b| blocks.contains(b)))
        .filter(|r| &r.config.get(Axis::Scenario) == sc && r.config.sets(axis))
        .collect();
    if recs.is_empty() {
        return None;
    }
    // A categorical axis (the turbulence level): the levels present, mildest first.
    let categories: Option<Vec<AxisValue>> = (axis == Axis::Turbulence).then(|| {
        TurbulenceLevel::ALL
            .into_iter()
            .map(|t| AxisValue::Turbulence(Some(t)))
            .filter(|v| recs.iter().any(|r| &r.config.get(axis) == v))
            .collect()
    });
    let x_of = |r: &Record| -> Option<f64> {
        match &categories {
            Some(c) => c
                .iter()
                .position(|v| v == &r.config.get(axis))
                .map(|i| i as f64),
            None => r.config.number(axis),
        }
    };
    // One line per configuration without the seed, the axis and the scenario.
    let skip = [Axis::Seed, axis, Axis::Scenario];
    let mut keys: Vec<String> = Vec::new();
    let mut members: Vec<Vec<&Record>> = Vec::new();
    for r in &recs {
        let k = r.config.key_without(&skip);
        match keys.iter().position(|x| *x == k) {
            Some(i) => members[i].push(r),
            None => {
                keys.push(k);
                members.push(vec![r]);
            }
        }
    }
    // Axes besides the variant that tell the lines apart go into their labels.
    let apart: Vec<Axis> = Axis::ALL
        .into_iter()
        .filter(|a| {
            !skip.contains(a) && !matches!(a, Axis::Controller | Axis::Execution | Axis::Station)
        })
        .filter(|a| {
            let v0 = members[0][0].config.get(*a);
            members.iter().any(|g| g[0].config.get(*a) != v0)
        })
        .collect();
    let lines = members
        .iter()
        .map(|g| {
            let c = &g[0].config;
            let mut label = variant_text(c);
            for a in &apart {
                label.push_str(&format!(", {a}={}", c.get(*a)));
            }
            let mut xs: Vec<f64> = g.iter().filter_map(|r| x_of(r)).collect();
            xs.sort_by(f64::total_cmp);
            xs.dedup();
            let points = xs
                .into_iter()
                .map(|x| {
                    let at: Vec<&&Record> = g.iter().filter(|r| x_of(r) == Some(x)).collect();
                    let vals: Vec<f64> = at
                        .iter()
                        .filter(|r| matches!(r.status, Status::Ok | Status::Slack))
                        .map(|r| metric(r, m))
                        .collect();
                    LinePoint {
                        x,
                        dist: Dist::of(&vals),
                        runs: at.len(),
                        not_ok: at.iter().filter(|r| !survived(r)).count(),
                    }
                })
                .collect();
            Line { label, points }
        })
        .collect();
    Some(Lines {
        title: format!("{m} vs {axis} ({sc}): median over seeds, bars: quartiles"),
        x_name: match axis {
            Axis::Delay => "delay (control samples)".into(),
            Axis::Loss => "packet-loss probability".into(),
            Axis::NoiseScale => "sensor noise scale".into(),
            _ => axis.to_string(),
        },
        y_name: if m.unit().is_empty() {
            m.to_string()
        } else {
            format!("{m} ({})", m.unit())
        },
        categories: categories.map(|c| c.iter().map(|v| v.to_string()).collect()),
        integer_x: axis == Axis::Delay,
        lines,
    })
}

fn draw_lines<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, l: &Lines) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(e)?;
    // The legend in a strip of its own on the right, so that it hides no point.
    let (w, _) = root.dim_in_pixel();
    let (plot, legend) = root.split_horizontally(w.saturating_sub(LEGEND_W));
    let pts = l.lines.iter().flat_map(|k| k.points.iter());
    let hi = pts
        .clone()
        .filter(|p| p.dist.n > 0)
        .flat_map(|p| [p.dist.q3, p.dist.median])
        .filter(|v| v.is_finite())
        .fold(0.0_f64, f64::max);
    let y1 = if hi > 0.0 { hi * 1.15 } else { 1.0 };
    let (x0, x1) = match &l.categories {
        Some(c) => (-0.5, c.len().max(1) as f64 - 0.5),
        None => {
            let lo = pts.clone().map(|p| p.x).fold(f64::INFINITY, f64::min);
            let hi = pts.map(|p| p.x).fold(f64::NEG_INFINITY, f64::max);
            if !lo.is_finite() {
                (0.0, 1.0)
            } else {
                let pad = ((hi - lo) * 0.06).max(if hi > lo { 0.0 } else { 0.5 });
                (lo - pad, hi + pad)
            }
        }
    };
    let mut chart = ChartBuilder::on(&plot)
        .caption(&l.title, (FAMILY, 16))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, 0.0..y1)
        .map_err(e)?;
    let cats = l.categories.clone();
    let integers = l.integer_x;
    let fx = move |x: &f64| {
        let i = x.round();
        let whole = (x - i).abs() < 1e-6;
        match &cats {
            Some(c) if whole && i >= 0.0 => c.get(i as usize).cloned().unwrap_or_default(),
            Some(_) => String::new(),
            // A delay is a whole number of samples: no tick between.
            None if integers && !whole => String::new(),
            // Six decimals at most: 0.6, not 0.6000000000000001; and 0, not -0.
            None => {
                let v = (x * 1e6).round() / 1e6;
                format!("{}", if v == 0.0 { 0.0 } else { v })
            }
        }
    };
    let mut mesh = chart.configure_mesh();
    mesh.x_label_formatter(&fx)
        .y_label_formatter(&crate::style::tick)
        .x_desc(&l.x_name)
        .y_desc(&l.y_name)
        .label_style((FAMILY, 14));
    if let Some(c) = &l.categories {
        mesh.disable_x_mesh().x_labels(c.len().max(2) * 2 + 1);
    }
    mesh.draw().map_err(e)?;
    let nk = l.lines.len().max(1) as f64;
    // Lines side by side: a small offset each, so that equal values stay readable.
    let step = 0.012 * (x1 - x0);
    for (k, line) in l.lines.iter().enumerate() {
        let col = PALETTE[k % PALETTE.len()];
        let dx = (k as f64 - (nk - 1.0) / 2.0) * step;
        let done: Vec<(f64, f64)> = line
            .points
            .iter()
            .filter(|p| p.dist.n > 0)
            .map(|p| (p.x + dx, p.dist.median))
            .collect();
        chart
            .draw_series(LineSeries::new(done.clone(), col.stroke_width(2)))
            .map_err(e)?;
        chart
            .draw_series(
                done.iter()
                    .map(|&(x, y)| Circle::new((x, y), 4, col.filled())),
            )
            .map_err(e)?;
        for p in line.points.iter().filter(|p| p.dist.n > 0) {
            let x = p.x + dx;
            let cap = 0.3 * step;
            for pts in [
                vec![(x, p.dist.q1), (x, p.dist.q3)],
                vec![(x - cap, p.dist.q1), (x + cap, p.dist.q1)],
                vec![(x - cap, p.dist.q3), (x + cap, p.dist.q3)],
            ] {
                chart
                    .draw_series(std::iter::once(PathElement::new(pts, col.stroke_width(1))))
                    .map_err(e)?;
            }
        }
        // Runs that did not complete taut: a cross at the median of the completed ones, or at
        // the top when none completed, with k/n.
        for p in line.points.iter().filter(|p| p.not_ok > 0) {
            let x = p.x + dx;
            let y = if p.dist.n > 0 {
                p.dist.median
            } else {
                0.96 * y1
            };
            chart
                .draw_series(std::iter::once(Cross::new((x, y), 7, col.stroke_width(2))))
                .map_err(e)?;
            chart
                .draw_series(std::iter::once(Text::new(
                    format!("{}/{}", p.not_ok, p.runs),
                    (x + 0.6 * step, y),
                    (FAMILY, 12)
                        .into_font()
                        .color(&col)
                        .pos(Pos::new(HPos::Left, VPos::Bottom)),
                )))
                .map_err(e)?;
        }
    }
    let font = (FAMILY, 13)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    let mut y = 50;
    for (k, line) in l.lines.iter().enumerate() {
        let col = PALETTE[k % PALETTE.len()];
        legend
            .draw(&PathElement::new(
                vec![(8, y), (28, y)],
                col.stroke_width(2),
            ))
            .map_err(e)?;
        legend
            .draw(&Circle::new((18, y), 4, col.filled()))
            .map_err(e)?;
        legend
            .draw(&Text::new(line.label.clone(), (34, y), font.clone()))
            .map_err(e)?;
        y += 22;
    }
    legend
        .draw(&Cross::new((18, y + 6), 6, BLACK.stroke_width(2)))
        .map_err(e)?;
    legend
        .draw(&Text::new("k/n: runs not ok", (34, y + 6), font))
        .map_err(e)?;
    Ok(())
}

/// Width of the line plots' legend strip (pixels).
const LEGEND_W: u32 = 290;

/// The line colours (and the box plots').
const PALETTE: [RGBColor; 6] = [
    RGBColor(33, 102, 172),
    RGBColor(178, 24, 43),
    RGBColor(27, 120, 55),
    RGBColor(118, 42, 131),
    RGBColor(224, 130, 20),
    RGBColor(90, 90, 90),
];

fn real(v: &AxisValue) -> f64 {
    match v {
        AxisValue::Real(x) => *x,
        AxisValue::Seed(s) => *s as f64,
        AxisValue::Drones(Some(n)) => *n as f64,
        AxisValue::Delay(Some(d)) => *d as f64,
        AxisValue::OptReal(Some(v)) => *v,
        AxisValue::Delay(None)
        | AxisValue::OptReal(None)
        | AxisValue::Execution(_)
        | AxisValue::Station(_)
        | AxisValue::Estimator(_)
        | AxisValue::Turbulence(_)
        | AxisValue::Saturation(_)
        | AxisValue::Drones(None)
        | AxisValue::Coalitions(_)
        | AxisValue::Adaptation(_)
        | AxisValue::Schedule(_)
        | AxisValue::Name(_)
        | AxisValue::Controller(_) => f64::NAN,
    }
}

/// Draws every plot of the summary into `out` (which must exist), under the names of
/// `rollnash_validate::plot_names::file_names`, those whose data exist; returns the files written.
pub fn draw_all(s: &Summary, spec: &Spec, out: &Path) -> Result<Vec<PathBuf>, PlotError> {
    PlotError::register_font()?;
    let mut files = Vec::new();
    let [num, den] = &spec.summary.ratio;
    for b in &spec.blocks {
        let varied = spec.varied_axes(&b.name);
        let others: Vec<Axis> = varied.iter().copied().filter(|a| is_other(*a)).collect();
        let scenarios = spec.block_values(&b.name, Axis::Scenario);
        // Heat map over the rho grid.
        if varied.contains(&Axis::RhoW1)
            && varied.contains(&Axis::RhoW2)
            && let Some(heat) = METRICS.iter().position(|m| *m == HEAT_METRIC)
        {
            let xs: Vec<f64> = spec
                .block_values(&b.name, Axis::RhoW1)
                .iter()
                .map(real)
                .collect();
            let ys: Vec<f64> = spec
                .block_values(&b.name, Axis::RhoW2)
                .iter()
                .map(real)
                .collect();
            for sc in &scenarios {
                let mut cell = vec![vec![f64::NAN; ys.len()]; xs.len()];
                let mut any = false;
                for g in s.groups.iter().filter(|g| g.block == b.name) {
                    let c = &s.records[g.first].config;
                    if &c.get(Axis::Scenario) != sc || &c.controller != num {
                        continue;
                    }
                    // Other varied axes (if any) at the nominal value only; drones and
                    // coalitions, which have no [nominal] entry, at the block's first value.
                    let nominal_ok = others.iter().all(|a| match a.real_index() {
                        Some(_) if matches!(a, Axis::RhoW1 | Axis::RhoW2) => true,
                        Some(i) => c.reals()[i] == spec.nominal.reals()[i],
                        None => spec.block_values(&b.name, *a).first() == Some(&c.get(*a)),
                    });
                    if !nominal_ok {
                        continue;
                    }
                    let (Some(i), Some(j)) = (
                        xs.iter().position(|x| *x == c.rho_w1),
                        ys.iter().position(|y| *y == c.rho_w2),
                    ) else {
                        continue;
                    };
                    if let Some(r) = g.ratios.as_ref().and_then(|r| r.get(heat)) {
                        cell[i][j] = r.median;
                        any = true;
                    }
                }
                if !any {
                    continue;
                }
                let fin: Vec<f64> = cell
                    .iter()
                    .flatten()
                    .copied()
                    .filter(|r| r.is_finite())
                    .collect();
                let lo = fin.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = fin.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                let h = Heat {
                    title: format!(
                        "{num}/{den} position RMSE ratio, median over seeds ({sc}): {lo:.3} to {hi:.3}"
                    ),
                    x_name: "rho_w1 (scales R_11)".into(),
                    y_name: "rho_w2 (scales R_22)".into(),
                    xs: xs.clone(),
                    ys: ys.clone(),
                    cell,
                };
                let base = out.join(heatmap_base(&b.name, sc));
                both(
                    &base,
                    (800, 640),
                    &|r| draw_heat(r, &h),
                    &|r| draw_heat(r, &h),
                    &mut files,
                )?;
            }
        }
        // Box plots over seeds for one-axis blocks.
        if others.len() == 1 {
            let axis = others[0];
            let values = spec.block_values(&b.name, axis);
            let controllers: Vec<String> = spec
                .block_values(&b.name, Axis::Controller)
                .iter()
                .map(|v| v.to_string())
                .collect();
            for sc in &scenarios {
                for m in BOX_METRICS {
                    let dist: Vec<Vec<Dist>> = values
                        .iter()
                        .map(|v| {
                            controllers
                                .iter()
                                .map(|c| {
                                    let vals: Vec<f64> = s
                                        .records
                                        .iter()
                                        .filter(|r| r.blocks.contains(&b.name))
                                        .filter(|r| r.config.controller.name() == c)
                                        .filter(|r| &r.config.get(Axis::Scenario) == sc)
                                        .filter(|r| &r.config.get(axis) == v)
                                        .filter(|r| matches!(r.status, Status::Ok | Status::Slack))
                                        .map(|r| metric(r, m))
                                        .collect();
                                    Dist::of(&vals)
                                })
                                .collect()
                        })
                        .collect();
                    let bx = Boxes {
                        title: format!("{m} over seeds vs {axis} ({sc})"),
                        x_name: axis.to_string(),
                        y_name: format!("{m} ({})", m.unit()),
                        categories: values.iter().map(|v| v.to_string()).collect(),
                        controllers: controllers.clone(),
                        dist,
                    };
                    let base = out.join(box_base(&b.name, sc, m));
                    both(
                        &base,
                        (800, 560),
                        &|r| draw_boxes(r, &bx),
                        &|r| draw_boxes(r, &bx),
                        &mut files,
                    )?;
                }
            }
        }
    }
    // Line plots against the robustness axes, over every block that varies the axis.
    for axis in LINE_AXES {
        let blocks = line_blocks(spec, axis);
        for sc in line_scenarios(spec, &blocks) {
            for m in LINE_METRICS {
                let Some(l) = line_data(s, axis, &blocks, &sc, m) else {
                    continue;
                };
                let base = out.join(line_base(axis, &sc, m));
                both(
                    &base,
                    (1190, 600),
                    &|r| draw_lines(r, &l),
                    &|r| draw_lines(r, &l),
                    &mut files,
                )?;
            }
        }
    }
    Ok(files)
}

/// Why the plots could not be drawn into memory.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlotFilesError {
    /// The scratch directory the plots are drawn into could not be created.
    #[error("cannot create a scratch directory for the plots")]
    Scratch(#[source] std::io::Error),
    /// A plot could not be drawn.
    #[error(transparent)]
    Draw(#[from] PlotError),
    /// A drawn plot could not be read back.
    #[error("cannot read {}", path.display())]
    Read {
        /// The drawn file (in the scratch directory).
        path: PathBuf,
        /// The IO error.
        #[source]
        source: std::io::Error,
    },
}

/// Draws every plot of the summary ([`draw_all`]) into a scratch directory and returns each
/// file's name (relative to the run directory) and bytes: all of them or an error, so a plot that
/// fails leaves no half-drawn file to stage.
pub fn plot_files(s: &Summary, spec: &Spec) -> Result<Vec<(PathBuf, Vec<u8>)>, PlotFilesError> {
    let tmp = tempfile::tempdir().map_err(PlotFilesError::Scratch)?;
    let files = draw_all(s, spec, tmp.path())?;
    files
        .iter()
        .map(|f| {
            let name = f.strip_prefix(tmp.path()).unwrap_or(f).to_path_buf();
            let bytes = std::fs::read(f).map_err(|source| PlotFilesError::Read {
                path: f.clone(),
                source,
            })?;
            Ok((name, bytes))
        })
        .collect()
}
