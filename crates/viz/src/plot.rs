//! The standard figures of one or more runs, drawn with plotters as SVG and PNG (the shipped font,
//! [`crate::font`]).
//!
//! [`Figure::ALL`] lists them: the planar (x-y) and side (x-z) paths of every drone and the
//! payload with Drone 1's reference; Drone 1's position error against its reference; the cable
//! angles; the tensions with the slack line T = 0; the inputs about the nominal trim
//! ([`crate::run::nominal_trim`]); the disturbance on the payload and, when a run had wind, the
//! wind. Several runs are overlaid: the first run's lines are solid, the second's dashed, the
//! third's dotted, with the run named in the legend. A slack cable, a divergence or a controller
//! failure is a red vertical line at its time on every time plot (and its panel title says so).
//!
//! Lines are drawn through at most [`MAX_POINTS`] samples of each run (every k-th sample), which
//! keeps an inline SVG small; non-finite samples break the line.

use crate::error::VizError;
use crate::font::{FAMILY, register};
use crate::run::{Run, nominal_trim};
use crate::style;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// The most samples of a run a line is drawn through.
pub const MAX_POINTS: usize = 800;
/// The most runs one figure overlays (one line style each).
pub const MAX_RUNS: usize = 3;

/// One standard figure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Figure {
    /// Planar (x-y) and side (x-z) paths.
    Paths,
    /// Drone 1's position error against its reference (x, y, z).
    Errors,
    /// Cable azimuths alpha_j and elevations beta_j (deg).
    Cables,
    /// Cable tensions T_j (N) with the slack line.
    Tensions,
    /// Thrusts and moments about the nominal trim.
    Inputs,
    /// The disturbance force on the payload, and the wind when there is one.
    Disturbance,
}

impl Figure {
    /// Every figure, in the report's order.
    pub const ALL: [Figure; 6] = [
        Figure::Paths,
        Figure::Errors,
        Figure::Cables,
        Figure::Tensions,
        Figure::Inputs,
        Figure::Disturbance,
    ];

    /// The file stem (`paths` -> paths.svg, paths.png).
    pub fn stem(self) -> &'static str {
        match self {
            Figure::Paths => "paths",
            Figure::Errors => "errors",
            Figure::Cables => "cables",
            Figure::Tensions => "tensions",
            Figure::Inputs => "inputs",
            Figure::Disturbance => "disturbance",
        }
    }

    /// The figure's title.
    pub fn title(self) -> &'static str {
        match self {
            Figure::Paths => "Paths: planar (x-y) and side (x-z)",
            Figure::Errors => "Drone 1 position error (position - reference)",
            Figure::Cables => "Cable angles",
            Figure::Tensions => "Cable tensions (slack at T <= 0)",
            Figure::Inputs => "Inputs about the nominal trim",
            Figure::Disturbance => "Disturbance on the payload and wind",
        }
    }

    /// Pixel size of the figure.
    pub fn size(self) -> (u32, u32) {
        match self {
            Figure::Paths | Figure::Cables | Figure::Inputs | Figure::Disturbance => (1200, 480),
            Figure::Errors | Figure::Tensions => (1000, 420),
        }
    }
}

fn de<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> VizError + '_ {
    move |e| VizError::Draw {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

/// One line of a panel.
struct Series {
    label: String,
    color: RGBColor,
    /// Which run (line style).
    run: usize,
    points: Vec<(f64, f64)>,
}

/// A vertical red line on a time panel.
struct Marker {
    t: f64,
}

fn stride(run: &Run) -> usize {
    run.len().div_ceil(MAX_POINTS).max(1)
}

fn run_suffix(runs: &[Run], r: usize) -> String {
    if runs.len() > 1 {
        format!(" [{}]", runs[r].label())
    } else {
        String::new()
    }
}

/// One time series of a run: its label, colour and the value of sample k.
type Item<'a> = (String, RGBColor, Box<dyn Fn(usize) -> f64 + 'a>);

/// Time series `f(run, k)` of every run, one per `items` entry (label, colour, value of sample k).
fn time_series(runs: &[Run], items: impl Fn(&Run) -> Vec<Item<'_>>) -> Vec<Series> {
    let mut out = Vec::new();
    for (r, run) in runs.iter().enumerate() {
        let s = stride(run);
        for (label, color, f) in items(run) {
            out.push(Series {
                label: label + &run_suffix(runs, r),
                color,
                run: r,
                points: (0..run.len())
                    .step_by(s)
                    .map(|k| (run.t[k], f(k)))
                    .collect(),
            });
        }
    }
    out
}

fn markers(runs: &[Run]) -> Vec<Marker> {
    runs.iter()
        .flat_map(|r| {
            let m = &r.metrics;
            [&m.slack, &m.diverged, &m.controller_error]
                .into_iter()
                .flatten()
                .filter(|e| e.t_s.is_finite())
                .map(|e| Marker { t: e.t_s })
                .collect::<Vec<_>>()
        })
        .collect()
}

/// [min, max] of the finite values, padded by 5 % on each side (at least `min_span` wide);
/// (-1, 1) when there is none. The axis range of every plot of the workspace (the paper's figures
/// in `rollnash-validate` too).
pub fn padded_range(values: impl Iterator<Item = f64>, min_span: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let span = (hi - lo).max(min_span);
    let mid = 0.5 * (lo + hi);
    (mid - 0.55 * span, mid + 0.55 * span)
}

/// The finite stretches of a line.
fn segments(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for &p in points {
        if p.0.is_finite() && p.1.is_finite() {
            cur.push(p);
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

type Chart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

fn draw_lines<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    series: &[Series],
    path: &Path,
) -> Result<(), VizError> {
    for s in series {
        let style = s.color.stroke_width(if s.run == 0 { 2 } else { 1 });
        let mut first = true;
        for seg in segments(&s.points) {
            let anno = match s.run {
                0 => chart.draw_series(LineSeries::new(seg, style)),
                1 => chart.draw_series(DashedLineSeries::new(seg, 8, 5, style)),
                _ => chart.draw_series(DashedLineSeries::new(seg, 2, 4, style)),
            }
            .map_err(de(path))?;
            if first {
                let (run, color) = (s.run, s.color);
                anno.label(s.label.clone()).legend(move |(x, y)| {
                    let st = color.stroke_width(2);
                    match run {
                        0 => PathElement::new(vec![(x, y), (x + 24, y)], st).into_dyn(),
                        _ => plotters::element::DashedPathElement::new(
                            vec![(x, y), (x + 24, y)],
                            5,
                            3,
                            st,
                        )
                        .into_dyn(),
                    }
                });
                first = false;
            }
        }
    }
    Ok(())
}

/// One panel: `series` against x, with `markers` as red vertical lines and `hline` (a red
/// horizontal line, the slack line).
fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[Series],
    markers: &[Marker],
    hline: Option<f64>,
    path: &Path,
) -> Result<(), VizError> {
    let xs = series.iter().flat_map(|s| s.points.iter().map(|p| p.0));
    let ys = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .chain(hline);
    let (x0, x1) = padded_range(xs, 1e-3);
    let (y0, y1) = padded_range(ys, 1e-3);
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FAMILY, 17))
        .margin(10)
        .x_label_area_size(38)
        .y_label_area_size(62)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(de(path))?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_label_formatter(&crate::style::tick)
        .y_label_formatter(&crate::style::tick)
        .label_style((FAMILY, 13))
        .axis_desc_style((FAMILY, 14))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(de(path))?;
    if let Some(h) = hline {
        chart
            .draw_series(LineSeries::new(
                [(x0, h), (x1, h)],
                style::ALARM.stroke_width(1),
            ))
            .map_err(de(path))?
            .label("slack line T = 0")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style::ALARM));
    }
    for m in markers {
        chart
            .draw_series(LineSeries::new(
                [(m.t, y0), (m.t, y1)],
                style::ALARM.mix(0.7).stroke_width(1),
            ))
            .map_err(de(path))?;
    }
    draw_lines(&mut chart, series, path)?;
    chart
        .configure_series_labels()
        .label_font((FAMILY, 12))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(de(path))?;
    Ok(())
}

fn flag_note(runs: &[Run]) -> String {
    let notes: Vec<String> = runs
        .iter()
        .filter_map(|r| r.metrics.flag_text().map(|f| format!("{}: {f}", r.label())))
        .collect();
    if notes.is_empty() {
        String::new()
    } else {
        format!(" ({})", notes.join("; "))
    }
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: Figure,
    runs: &[Run],
    path: &Path,
) -> Result<(), VizError> {
    root.fill(&WHITE).map_err(de(path))?;
    let names: Vec<String> = runs.iter().map(Run::label).collect();
    let title = format!("{}: {}", fig.title(), names.join(" vs "));
    let root = root
        .titled(&title, (FAMILY, 20).into_font().color(&BLACK))
        .map_err(de(path))?;
    let note = flag_note(runs);
    let m = markers(runs);
    let t_desc = "time t (s)";
    let drone_items = |run: &Run, axes: [usize; 2]| -> Vec<Series> {
        let mut v = Vec::new();
        for j in 0..run.drones {
            v.push((format!("Drone {}", j + 1), style::drone(j), &run.drone[j]));
        }
        v.push(("payload".to_string(), style::PAYLOAD, &run.payload));
        v.push((
            "Drone 1 reference".to_string(),
            style::REFERENCE,
            &run.reference,
        ));
        let s = stride(run);
        v.into_iter()
            .map(|(label, color, pts)| Series {
                label,
                color,
                run: 0,
                points: pts
                    .iter()
                    .step_by(s)
                    .map(|p| (p[axes[0]], p[axes[1]]))
                    .collect(),
            })
            .collect()
    };
    match fig {
        Figure::Paths => {
            let halves = root.split_evenly((1, 2));
            for (h, (axes, name, yd)) in halves
                .iter()
                .zip([([0, 1], "planar", "y (m)"), ([0, 2], "side", "z (m)")])
            {
                let mut series = Vec::new();
                for (r, run) in runs.iter().enumerate() {
                    for mut s in drone_items(run, axes) {
                        s.run = r;
                        s.label += &run_suffix(runs, r);
                        series.push(s);
                    }
                }
                panel(
                    h,
                    &format!("{name} path{note}"),
                    "x (m)",
                    yd,
                    &series,
                    &[],
                    None,
                    path,
                )?;
            }
        }
        Figure::Errors => {
            let series = time_series(runs, |run| {
                (0..3)
                    .map(|a| {
                        let f: Box<dyn Fn(usize) -> f64 + '_> =
                            Box::new(move |k| run.drone[0][k][a] - run.reference[k][a]);
                        (
                            format!("e_{}", ["x", "y", "z"][a]),
                            [style::drone(0), style::drone(1), style::drone(2)][a],
                            f,
                        )
                    })
                    .collect()
            });
            panel(
                &root,
                &format!("Drone 1{note}"),
                t_desc,
                "error (m)",
                &series,
                &m,
                None,
                path,
            )?;
        }
        Figure::Cables => {
            let halves = root.split_evenly((1, 2));
            for (h, (i, name)) in halves
                .iter()
                .zip([(0, "azimuth alpha_j"), (1, "elevation beta_j")])
            {
                let series = time_series(runs, |run| {
                    (0..run.drones)
                        .map(|j| {
                            let f: Box<dyn Fn(usize) -> f64 + '_> =
                                Box::new(move |k| run.cable[j][k][i].to_degrees());
                            (
                                format!("{}{}", ["alpha", "beta"][i], j + 1),
                                style::drone(j),
                                f,
                            )
                        })
                        .collect()
                });
                panel(h, name, t_desc, "angle (deg)", &series, &m, None, path)?;
            }
        }
        Figure::Tensions => {
            let series = time_series(runs, |run| {
                (0..run.drones)
                    .map(|j| {
                        let f: Box<dyn Fn(usize) -> f64 + '_> =
                            Box::new(move |k| run.tension[j][k]);
                        (format!("T{}", j + 1), style::drone(j), f)
                    })
                    .collect()
            });
            panel(
                &root,
                &format!("tensions{note}"),
                t_desc,
                "T (N)",
                &series,
                &m,
                Some(0.0),
                path,
            )?;
        }
        Figure::Inputs => {
            let halves = root.split_evenly((1, 2));
            for (h, (moments, name, yd)) in halves.iter().zip([
                (false, "thrust Fz_j - Fz_trim", "thrust (N)"),
                (true, "moments M_j - M_trim", "moment (N m)"),
            ]) {
                let series = time_series(runs, |run| {
                    // The trim inputs do not depend on the formation angle (a turn of the whole
                    // formation about z), so alpha_F = 0.
                    let trim = nominal_trim(run.drones, 0.0);
                    let mut v: Vec<Item<'_>> = Vec::new();
                    for j in 0..run.drones {
                        let tr = trim
                            .as_ref()
                            .and_then(|t| t.get(j).copied())
                            .unwrap_or([0.0; 4]);
                        let comps: &[usize] = if moments { &[1, 2, 3] } else { &[0] };
                        for &c in comps {
                            let color = if moments {
                                let base = style::drone(j);
                                // Mx, My, Mz of one drone: its colour, darker for My and Mz.
                                let f = [1.0, 0.7, 0.45][c - 1];
                                RGBColor(
                                    (base.0 as f64 * f) as u8,
                                    (base.1 as f64 * f) as u8,
                                    (base.2 as f64 * f) as u8,
                                )
                            } else {
                                style::drone(j)
                            };
                            let f: Box<dyn Fn(usize) -> f64 + '_> =
                                Box::new(move |k| run.input[j][k][c] - tr[c]);
                            v.push((
                                format!("{}{}", ["Fz", "Mx", "My", "Mz"][c], j + 1),
                                color,
                                f,
                            ));
                        }
                    }
                    v
                });
                panel(h, name, t_desc, yd, &series, &m, None, path)?;
            }
        }
        Figure::Disturbance => {
            let wind = runs.iter().any(|r| r.wind.is_some());
            let areas = if wind {
                root.split_evenly((1, 2))
            } else {
                vec![root.clone()]
            };
            let series = time_series(runs, |run| {
                (0..3)
                    .map(|a| {
                        let f: Box<dyn Fn(usize) -> f64 + '_> =
                            Box::new(move |k| run.disturbance[k][a]);
                        (format!("F{}P", ["x", "y", "z"][a]), style::drone(a), f)
                    })
                    .collect()
            });
            panel(
                &areas[0],
                "disturbance force on the payload",
                t_desc,
                "force (N)",
                &series,
                &m,
                None,
                path,
            )?;
            if wind {
                let series = time_series(runs, |run| match &run.wind {
                    Some(w) => (0..3)
                        .map(|a| {
                            let f: Box<dyn Fn(usize) -> f64 + '_> = Box::new(move |k| w[k][a]);
                            (format!("wind_{}", ["x", "y", "z"][a]), style::drone(a), f)
                        })
                        .collect(),
                    None => Vec::new(),
                });
                panel(
                    &areas[1],
                    "wind velocity",
                    t_desc,
                    "wind (m/s)",
                    &series,
                    &m,
                    None,
                    path,
                )?;
            }
        }
    }
    Ok(())
}

fn check_runs(runs: &[Run]) -> Result<(), VizError> {
    if runs.is_empty() || runs.len() > MAX_RUNS {
        return Err(VizError::Limit {
            what: "runs in one figure (at least 1)".to_string(),
            value: runs.len() as f64,
            limit: MAX_RUNS as f64,
        });
    }
    Ok(())
}

/// The figure `fig` of `runs` as an SVG document (for inlining in HTML).
pub fn svg(fig: Figure, runs: &[Run]) -> Result<String, VizError> {
    check_runs(runs)?;
    let path = PathBuf::from(format!("{}.svg", fig.stem()));
    register().map_err(|e| VizError::Draw {
        path: path.clone(),
        reason: e.to_string(),
    })?;
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, fig.size()).into_drawing_area();
        draw(&root, fig, runs, &path)?;
        root.present().map_err(de(&path))?;
    }
    Ok(buf)
}

/// Draws the figure `fig` of `runs` as a PNG file at `path`.
pub fn png(fig: Figure, runs: &[Run], path: &Path) -> Result<(), VizError> {
    check_runs(runs)?;
    register().map_err(|e| VizError::Draw {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    let root = BitMapBackend::new(path, fig.size()).into_drawing_area();
    draw(&root, fig, runs, path)?;
    root.present().map_err(de(path))
}

/// Writes every figure of `runs` into `dir` (created if missing) as `<stem>.svg` and
/// `<stem>.png`; returns the files written, in [`Figure::ALL`]'s order. The figures are drawn in
/// parallel (each into its own files).
pub fn write_all(runs: &[Run], dir: &Path) -> Result<Vec<PathBuf>, VizError> {
    use rayon::prelude::*;
    check_runs(runs)?;
    std::fs::create_dir_all(dir).map_err(|source| VizError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let files: Vec<Vec<PathBuf>> = Figure::ALL
        .par_iter()
        .map(|&fig| {
            let s = dir.join(format!("{}.svg", fig.stem()));
            let text = svg(fig, runs)?;
            std::fs::write(&s, text).map_err(|source| VizError::Io {
                path: s.clone(),
                source,
            })?;
            let p = dir.join(format!("{}.png", fig.stem()));
            png(fig, runs, &p)?;
            Ok(vec![s, p])
        })
        .collect::<Result<_, VizError>>()?;
    Ok(files.into_iter().flatten().collect())
}

/// The files [`write_all`] writes: each figure's stem with `.svg` and `.png`.
pub fn output_files() -> Vec<String> {
    Figure::ALL
        .iter()
        .flat_map(|f| ["svg", "png"].map(|e| format!("{}.{e}", f.stem())))
        .collect()
}
