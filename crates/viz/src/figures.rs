//! Figures of the paper (Figs. 3-6), drawn with plotters as SVG and PNG.
//!
//! Text is laid out with the shipped font of [`crate::font`] (DejaVu Sans, registered with plotters'
//! ab_glyph backend), so no system font is needed (SVG viewers render the text with their own
//! sans-serif font). The figures draw the in-memory results of the scenarios crate's runs
//! (`rollnash_scenarios::SimResult`, fleet runs, time-varying rows, gust runs), not run
//! directories.
//!
//! Each function writes `<out_dir>/<stem>.svg` and `<out_dir>/<stem>.png` and returns both paths:
//! - [`fig3_disturbance`]: the disturbance d(t) on the payload (held over each control period);
//! - [`fig4_planar`]: planar (x-y) trajectories of Drone 1, the payload and Drone 2, Nash beside LQR;
//! - [`fig5_y_errors`]: y-position errors of Drone 1, the payload and Drone 2 against their reference
//!   positions (Drone 1's reference plus the design-trim offset), Nash and LQR;
//! - [`fig6_star`]: Drone 1's star tracking with the reference, Nash beside LQR;
//! - [`payload_pickup`], [`turning_star`]: the transients of docs/time-varying.md;
//! - [`multi_drone_star`]: the star flown by N drones (docs/multi-drone.md);
//! - [`gust_response`]: the gust runs of docs/robustness.md;
//! - [`paper_figures`]: Figures 3-6 from the four runs of the paper's Table 2.
//!
//! A run that stopped early (divergence, controller failure) is drawn as far as it was recorded, and
//! its panel title says so.

use crate::error::PlotError;
use crate::font::FAMILY as FONT_NAME;
use crate::plot::padded_range;
use plotters::coord::Shift;
use plotters::prelude::*;
use rollnash_model::index::{X1, Y1, pos};
use rollnash_scenarios::SimResult;
use std::path::{Path, PathBuf};

type Result<T> = std::result::Result<T, PlotError>;

const NASH_COLOR: RGBColor = RGBColor(31, 119, 180);
const LQR_COLOR: RGBColor = RGBColor(214, 39, 40);
const DRONE1_COLOR: RGBColor = RGBColor(31, 119, 180);
const PAYLOAD_COLOR: RGBColor = RGBColor(44, 160, 44);
const DRONE2_COLOR: RGBColor = RGBColor(255, 127, 14);

fn de<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Draw(format!("drawing failed: {e}"))
}

/// Draws the same figure into an SVG and a PNG file.
macro_rules! svg_and_png {
    ($dir:expr, $stem:expr, $size:expr, |$root:ident| $body:expr) => {{
        PlotError::register_font()?;
        let dir: &Path = $dir;
        std::fs::create_dir_all(dir).map_err(|source| PlotError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        let svg = dir.join(format!("{}.svg", $stem));
        {
            let $root = SVGBackend::new(&svg, $size).into_drawing_area();
            $body?;
            $root.present().map_err(de)?;
        }
        let png = dir.join(format!("{}.png", $stem));
        {
            let $root = BitMapBackend::new(&png, $size).into_drawing_area();
            $body?;
            $root.present().map_err(de)?;
        }
        Ok(vec![svg, png])
    }};
}

fn panel_title(label: &str, r: &SimResult) -> String {
    let f = &r.metrics.flags;
    let mut s = label.to_string();
    if !f.completed {
        s.push_str(&format!(
            " (stopped at t = {:.2} s)",
            r.trajectory.time(r.trajectory.len())
        ));
    } else if f.diverged.is_some() {
        s.push_str(" (diverged)");
    }
    if let Some(sl) = &f.slack {
        s.push_str(&format!(" (slack from t = {:.2} s)", sl.first_t_s));
    }
    s
}

/// White background and the figure's title (24 px) above the drawing area it returns.
fn titled<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>> {
    root.fill(&WHITE).map_err(de)?;
    root.titled(title, caption_font(24)).map_err(de)
}

/// Axes, their descriptions (`font` + 2 px) and a light grid, as in every figure.
fn draw_mesh<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    x_desc: &str,
    y_desc: &str,
    font: u32,
) -> Result<()> {
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_label_formatter(&crate::style::tick)
        .y_label_formatter(&crate::style::tick)
        .label_style((FONT_NAME, font))
        .axis_desc_style((FONT_NAME, font + 2))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(de)
}

/// The legend of every figure: `font` px labels on a translucent white box with a black border.
fn draw_legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    font: u32,
    position: SeriesLabelPosition,
) -> Result<()> {
    chart
        .configure_series_labels()
        .label_font((FONT_NAME, font))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(position)
        .draw()
        .map_err(de)
}

fn caption_font(size: u32) -> TextStyle<'static> {
    TextStyle::from((FONT_NAME, size).into_font()).color(&BLACK)
}

/// Fig. 3: the disturbance force d(t) (N) against time (s), drawn as held over each control
/// period [t_j, t_j + dt). `t` and `d` are the sample times and values (equal lengths, t uniform).
pub fn fig3_disturbance(out_dir: &Path, t: &[f64], d: &[f64]) -> Result<Vec<PathBuf>> {
    if t.len() != d.len() || t.len() < 2 {
        return Err(PlotError::Data(format!(
            "fig3: need equally long t and d with at least 2 samples (got {} and {})",
            t.len(),
            d.len()
        )));
    }
    svg_and_png!(out_dir, "fig3_disturbance", (1000, 500), |root| draw_fig3(
        &root, t, d
    ))
}

fn draw_fig3<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    t: &[f64],
    d: &[f64],
) -> Result<()> {
    root.fill(&WHITE).map_err(de)?;
    let dt = t[1] - t[0];
    let t_end = t[t.len() - 1] + dt;
    let (lo, hi) = padded_range(d.iter().copied().chain([0.0]), 0.1);
    let mut chart = ChartBuilder::on(root)
        .caption(
            "Fig. 3: disturbance force on the payload (y axis): square wave + white noise",
            caption_font(22),
        )
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(t[0]..t_end, lo..hi)
        .map_err(de)?;
    draw_mesh(&mut chart, "time t (s)", "disturbance d(t) (N)", 15)?;
    let steps = t
        .iter()
        .zip(d)
        .flat_map(|(&tj, &dj)| [(tj, dj), (tj + dt, dj)]);
    chart
        .draw_series(LineSeries::new(steps, NASH_COLOR.stroke_width(1)))
        .map_err(de)?
        .label("d(t), held over each 20 ms control period")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 25, y)], NASH_COLOR.stroke_width(2)));
    draw_legend(&mut chart, 15, SeriesLabelPosition::UpperRight)?;
    Ok(())
}

/// Fig. 4: planar (x-y) trajectories of Drone 1, the payload and Drone 2 in scenario 1, Nash beside
/// LQR, on common axes (m). Start points are marked with a circle.
pub fn fig4_planar(out_dir: &Path, nash: &SimResult, lqr: &SimResult) -> Result<Vec<PathBuf>> {
    svg_and_png!(out_dir, "fig4_planar", (1400, 640), |root| draw_fig4(
        &root, nash, lqr
    ))
}

fn draw_fig4<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    nash: &SimResult,
    lqr: &SimResult,
) -> Result<()> {
    let root = titled(
        root,
        &format!(
            "Fig. 4: planar trajectories of both drones and the payload ({})",
            nash.scenario
        ),
    )?;
    let all = |f: fn(&[f64; 3]) -> f64| {
        [nash, lqr]
            .into_iter()
            .flat_map(move |r| {
                let tr = &r.trajectory;
                (0..tr.len()).flat_map(move |j| {
                    // Payload, Drone 1, Drone 2.
                    let b = tr.body_positions(j);
                    b.iter().map(f).collect::<Vec<f64>>()
                })
            })
            .collect::<Vec<f64>>()
    };
    let xr = padded_range(all(|p| p[0]).into_iter(), 0.2);
    let yr = padded_range(all(|p| p[1]).into_iter(), 0.02);
    let panels = root.split_evenly((1, 2));
    for (area, (label, r)) in panels
        .iter()
        .zip([(controller_label(&nash.controller), nash), ("LQR", lqr)])
    {
        let mut chart = ChartBuilder::on(area)
            .caption(panel_title(label, r), caption_font(20))
            .margin(12)
            .x_label_area_size(50)
            .y_label_area_size(75)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
            .map_err(de)?;
        draw_mesh(&mut chart, "x (m)", "y (m)", 14)?;
        let tr = &r.trajectory;
        // The index of each body in a sample's positions (payload, Drone 1, Drone 2).
        let series: [(&str, RGBColor, usize); 3] = [
            ("Drone 1", DRONE1_COLOR, 1),
            ("payload", PAYLOAD_COLOR, 0),
            ("Drone 2", DRONE2_COLOR, 2),
        ];
        for (name, color, body) in series {
            let path: Vec<[f64; 3]> = (0..tr.len())
                .filter_map(|j| tr.body_positions(j).get(body).copied())
                .collect();
            chart
                .draw_series(LineSeries::new(
                    path.iter().map(|p| (p[0], p[1])),
                    color.stroke_width(2),
                ))
                .map_err(de)?
                .label(name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 25, y)], color.stroke_width(2))
                });
            if let Some(p) = path.first() {
                chart
                    .draw_series(std::iter::once(Circle::new(
                        (p[0], p[1]),
                        5,
                        color.stroke_width(2),
                    )))
                    .map_err(de)?;
            }
        }
        // Legend entry for the start markers (drawn above, one per body).
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(de)?
            .label("start (t = 0)")
            .legend(|(x, y)| Circle::new((x + 12, y), 5, BLACK.stroke_width(2)));
        draw_legend(&mut chart, 14, SeriesLabelPosition::UpperLeft)?;
    }
    Ok(())
}

/// y-position error (m) of each body against its reference position: Drone 1's reference plus the
/// design-trim offset of the body (zero for Drone 1).
fn y_errors(r: &SimResult) -> [Vec<(f64, f64)>; 3] {
    let tr = &r.trajectory;
    let offs = [0.0, r.design.payload_offset[1], r.design.drone2_offset[1]];
    let mut out: [Vec<(f64, f64)>; 3] = Default::default();
    for j in 0..tr.len() {
        let t = tr.time(j);
        // Payload, Drone 1, Drone 2 (a sample without them is skipped).
        let (Some(ry), [p, d1, d2]) = (tr.reference(j).get(pos(Y1)), tr.body_positions(j)) else {
            continue;
        };
        let ry = *ry;
        for (k, y) in [d1[1], p[1], d2[1]].into_iter().enumerate() {
            out[k].push((t, y - (ry + offs[k])));
        }
    }
    out
}

/// Fig. 5: y-position errors (m) of Drone 1, the payload and Drone 2 against time (s), one panel per
/// body, Nash and LQR in each.
pub fn fig5_y_errors(out_dir: &Path, nash: &SimResult, lqr: &SimResult) -> Result<Vec<PathBuf>> {
    svg_and_png!(out_dir, "fig5_y_errors", (1000, 950), |root| draw_fig5(
        &root, nash, lqr
    ))
}

fn draw_fig5<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    nash: &SimResult,
    lqr: &SimResult,
) -> Result<()> {
    let root = titled(
        root,
        &format!("Fig. 5: y-position errors ({})", nash.scenario),
    )?;
    let (en, el) = (y_errors(nash), y_errors(lqr));
    let t_end = nash
        .trajectory
        .time(nash.trajectory.len())
        .max(lqr.trajectory.time(lqr.trajectory.len()));
    let panels = root.split_evenly((3, 1));
    let names = ["Drone 1", "payload", "Drone 2"];
    for (k, area) in panels.iter().enumerate() {
        let yr = padded_range(
            en[k].iter().chain(el[k].iter()).map(|p| p.1).chain([0.0]),
            0.01,
        );
        let mut chart = ChartBuilder::on(area)
            .caption(format!("{}: y - y_ref", names[k]), caption_font(18))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(80)
            .build_cartesian_2d(0.0..t_end.max(1e-3), yr.0..yr.1)
            .map_err(de)?;
        draw_mesh(&mut chart, "time t (s)", "y error (m)", 13)?;
        for (label, r, pts, color) in [
            (controller_label(&nash.controller), nash, &en[k], NASH_COLOR),
            ("LQR", lqr, &el[k], LQR_COLOR),
        ] {
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(2)))
                .map_err(de)?
                .label(panel_title(label, r))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 25, y)], color.stroke_width(2))
                });
        }
        draw_legend(&mut chart, 13, SeriesLabelPosition::UpperRight)?;
    }
    Ok(())
}

/// Fig. 6: star tracking in scenario 2: Drone 1's x-y path with its reference (dashed), Nash beside
/// LQR, equal scales on both axes (m).
pub fn fig6_star(out_dir: &Path, nash: &SimResult, lqr: &SimResult) -> Result<Vec<PathBuf>> {
    svg_and_png!(out_dir, "fig6_star", (1400, 760), |root| draw_fig6(
        &root, nash, lqr
    ))
}

fn draw_fig6<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    nash: &SimResult,
    lqr: &SimResult,
) -> Result<()> {
    let root = titled(
        root,
        &format!("Fig. 6: star tracking of Drone 1 ({})", nash.scenario),
    )?;
    let pts = |r: &SimResult| -> Vec<(f64, f64)> {
        let tr = &r.trajectory;
        (0..tr.len())
            .filter_map(|j| tr.body_positions(j).get(1))
            .map(|d1| (d1[0], d1[1]))
            .collect()
    };
    let refs = |r: &SimResult| -> Vec<(f64, f64)> {
        let tr = &r.trajectory;
        (0..tr.len())
            .map(|j| tr.reference(j))
            .map(|x| (x[pos(X1)], x[pos(Y1)]))
            .collect()
    };
    let (pn, pl, rn, rl) = (pts(nash), pts(lqr), refs(nash), refs(lqr));
    let all = || pn.iter().chain(&pl).chain(&rn).chain(&rl);
    let xr = padded_range(all().map(|p| p.0), 0.5);
    let yr = padded_range(all().map(|p| p.1), 0.5);
    // Equal scales: both axes get the larger span (the panels are close to square).
    let span = (xr.1 - xr.0).max(yr.1 - yr.0);
    let (xm, ym) = (0.5 * (xr.0 + xr.1), 0.5 * (yr.0 + yr.1));
    let (xr, yr) = (
        (xm - span / 2.0, xm + span / 2.0),
        (ym - span / 2.0, ym + span / 2.0),
    );
    let panels = root.split_evenly((1, 2));
    for (area, (label, r, p, rf, color)) in panels.iter().zip([
        (
            controller_label(&nash.controller),
            nash,
            &pn,
            &rn,
            NASH_COLOR,
        ),
        ("LQR", lqr, &pl, &rl, LQR_COLOR),
    ]) {
        let mut chart = ChartBuilder::on(area)
            .caption(panel_title(label, r), caption_font(20))
            .margin(12)
            .x_label_area_size(50)
            .y_label_area_size(65)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
            .map_err(de)?;
        draw_mesh(&mut chart, "x (m)", "y (m)", 14)?;
        chart
            .draw_series(DashedLineSeries::new(
                rf.iter().copied(),
                8,
                6,
                BLACK.stroke_width(2),
            ))
            .map_err(de)?
            .label("reference")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 25, y)], BLACK.stroke_width(2)));
        chart
            .draw_series(LineSeries::new(p.iter().copied(), color.stroke_width(2)))
            .map_err(de)?
            .label("Drone 1")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 25, y)], color.stroke_width(2))
            });
        if let Some(&p0) = p.first() {
            chart
                .draw_series(std::iter::once(Circle::new(p0, 6, BLACK.filled())))
                .map_err(de)?
                .label("start")
                .legend(|(x, y)| Circle::new((x + 12, y), 5, BLACK.filled()));
        }
        draw_legend(&mut chart, 14, SeriesLabelPosition::LowerRight)?;
    }
    Ok(())
}

/// The files [`multi_drone_star`] writes.
pub const MULTI_DRONE_FIGURE_FILES: [&str; 2] =
    ["fig_multi_drone_star.svg", "fig_multi_drone_star.png"];

/// The star tracked by N drones (docs/multi-drone.md): one panel per (N, controller) of `runs`
/// (`label`, the run), columns by N, Drone 1's path over its reference, with the start and a note
/// when a cable went slack.
pub fn multi_drone_star(
    out_dir: &Path,
    runs: &[(String, &rollnash_scenarios::fleet_sim::FleetRun)],
) -> Result<Vec<PathBuf>> {
    let cols = runs.len().div_ceil(2).max(1);
    svg_and_png!(
        out_dir,
        "fig_multi_drone_star",
        (520 * cols as u32, 1000),
        |root| draw_multi_star(&root, runs, cols)
    )
}

fn draw_multi_star<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    runs: &[(String, &rollnash_scenarios::fleet_sim::FleetRun)],
    cols: usize,
) -> Result<()> {
    let root = titled(
        root,
        "Star tracking of Drone 1 with N drones (paper scenario 2)",
    )?;
    let all = || {
        runs.iter()
            .flat_map(|(_, r)| r.leader_path.iter().chain(&r.reference_path))
    };
    let xr = padded_range(all().map(|p| p[0]), 0.5);
    let yr = padded_range(all().map(|p| p[1]), 0.5);
    let span = (xr.1 - xr.0).max(yr.1 - yr.0);
    let (xm, ym) = (0.5 * (xr.0 + xr.1), 0.5 * (yr.0 + yr.1));
    let (xr, yr) = (
        (xm - span / 2.0, xm + span / 2.0),
        (ym - span / 2.0, ym + span / 2.0),
    );
    // Rows: rolling Nash, then LQR; columns: the runs in the order given, two per column.
    let panels = root.split_evenly((2, cols));
    for (i, (label, r)) in runs.iter().enumerate() {
        let (col, row) = (i / 2, i % 2);
        let area = &panels[row * cols + col];
        let color = if row == 0 { NASH_COLOR } else { LQR_COLOR };
        let mut title = label.clone();
        let flags = &r.metrics.flags;
        if let Some(sl) = &flags.slack {
            title.push_str(&format!(
                " (cable {} slack from t = {:.2} s)",
                sl.first_cable, sl.first_t_s
            ));
        }
        if let Some(e) = &flags.diverged {
            title.push_str(&format!(" (diverged at t = {:.2} s)", e.t_s));
        }
        let mut chart = ChartBuilder::on(area)
            .caption(title, caption_font(18))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
            .map_err(de)?;
        draw_mesh(&mut chart, "x (m)", "y (m)", 13)?;
        chart
            .draw_series(DashedLineSeries::new(
                r.reference_path.iter().map(|p| (p[0], p[1])),
                8,
                6,
                BLACK.stroke_width(2),
            ))
            .map_err(de)?
            .label("reference")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 25, y)], BLACK.stroke_width(2)));
        chart
            .draw_series(LineSeries::new(
                r.leader_path.iter().map(|p| (p[0], p[1])),
                color.stroke_width(2),
            ))
            .map_err(de)?
            .label("Drone 1")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 25, y)], color.stroke_width(2))
            });
        if let Some(p0) = r.leader_path.first() {
            chart
                .draw_series(std::iter::once(Circle::new(
                    (p0[0], p0[1]),
                    6,
                    BLACK.filled(),
                )))
                .map_err(de)?;
        }
        draw_legend(&mut chart, 13, SeriesLabelPosition::LowerRight)?;
    }
    Ok(())
}

/// The files [`payload_pickup`] writes.
pub const PAYLOAD_PICKUP_FIGURE_FILES: [&str; 2] =
    ["fig_payload_pickup.svg", "fig_payload_pickup.png"];

/// A change of the plant's payload mass along a run: samples `first..=last` differ from their
/// predecessors (one sample: a step; more: a ramp), from `before` to `after` kg.
#[derive(Debug, PartialEq)]
struct MassChange {
    first: usize,
    last: usize,
    before: f64,
    after: f64,
}

/// The changes of a sampled payload mass, each maximal run of consecutive changing samples one.
fn mass_changes(m: &[f64]) -> Vec<MassChange> {
    let mut out: Vec<MassChange> = Vec::new();
    for j in 1..m.len() {
        if m[j] == m[j - 1] {
            continue;
        }
        match out.last_mut() {
            Some(c) if c.last + 1 == j => {
                c.last = j;
                c.after = m[j];
            }
            _ => out.push(MassChange {
                first: j,
                last: j,
                before: m[j - 1],
                after: m[j],
            }),
        }
    }
    out
}

/// A mass in kg as written in a scenario file: up to 3 decimals, no trailing zeros.
fn kg(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

/// " (slack from t = ... s)" and the like for a flagged run, empty for a clean one.
fn fleet_flag_note(run: &rollnash_scenarios::fleet_sim::FleetRun, f_s: f64) -> String {
    let f = &run.metrics.flags;
    let mut s = String::new();
    if let Some(sl) = &f.slack {
        s.push_str(&format!(
            " (cable {} slack from t = {:.2} s)",
            sl.first_cable, sl.first_t_s
        ));
    }
    if let Some(e) = f.diverged.as_ref().or(f.controller_error.as_ref()) {
        s.push_str(&format!(" (stopped at t = {:.2} s: {})", e.t_s, e.reason));
    } else if !f.completed {
        s.push_str(&format!(
            " (stopped at t = {:.2} s)",
            f.samples as f64 / f_s
        ));
    }
    s
}

/// The payload pickup's transient (docs/time-varying.md): |Drone 1's position error| (m) against
/// time (s), one panel per controller (rolling Nash above the LQR, on one y scale), one line per
/// adaptation (`fixed`, `frozen`, `ltv`) with the schedule known to the design and the `fixed`
/// run of the unknown schedule dashed; the plant's payload-mass changes, as its schedule was
/// sampled in the runs, are marked (a step by a vertical line, a ramp by a band) and labelled
/// with the masses. `rows` are the rows of `rollnash_scenarios::time_varying::pickup_table`.
///
/// # Errors
/// [`PlotError::Data`] when one of the eight runs drawn is missing or its samples cannot be put
/// on a time axis; else a font, drawing or IO error.
pub fn payload_pickup(
    out_dir: &Path,
    rows: &[rollnash_scenarios::time_varying::TimeVaryingRow],
) -> Result<Vec<PathBuf>> {
    use rollnash_scenarios::config::Adaptation;
    use rollnash_scenarios::time_varying::Knowledge;
    let find = |schedule: Knowledge, controller: &str, adaptation: Adaptation| {
        rows.iter()
            .find(|r| {
                r.schedule == schedule && r.controller == controller && r.adaptation == adaptation
            })
            .ok_or_else(|| {
                PlotError::Data(format!(
                    "fig_payload_pickup: no run with the schedule {}, {controller}, {}",
                    schedule.name(),
                    adaptation.name()
                ))
            })
    };
    let mut panels = Vec::new();
    for controller in ["nash", "lqr"] {
        let mut runs = Vec::new();
        for a in [Adaptation::Fixed, Adaptation::Frozen, Adaptation::Ltv] {
            runs.push(find(Knowledge::Known, controller, a)?);
        }
        runs.push(find(Knowledge::Unknown, controller, Adaptation::Fixed)?);
        panels.push(runs);
    }
    for r in panels.iter().flatten() {
        let f_s = r.transient.f_s;
        if !(f_s.is_finite() && f_s > 0.0) {
            return Err(PlotError::Data(format!(
                "fig_payload_pickup: the run {} {} {} has the sampling rate {f_s} Hz",
                r.schedule.name(),
                r.controller,
                r.adaptation.name()
            )));
        }
    }
    svg_and_png!(out_dir, "fig_payload_pickup", (1200, 1000), |root| {
        draw_payload_pickup(&root, &panels)
    })
}

fn draw_payload_pickup<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    panels: &[Vec<&rollnash_scenarios::time_varying::TimeVaryingRow>],
) -> Result<()> {
    let scenario = panels
        .first()
        .and_then(|p| p.first())
        .map_or("", |r| r.scenario.as_str());
    let root = titled(
        root,
        &format!("Payload pickup: Drone 1's position error (scenario {scenario})"),
    )?;
    let all = || panels.iter().flatten();
    let t_end = all()
        .map(|r| r.transient.time(r.transient.leader_error_m.len()))
        .fold(1e-3, f64::max);
    let e_max = all()
        .flat_map(|r| r.transient.leader_error_m.iter().copied())
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let y_top = if e_max > 0.0 { 1.08 * e_max } else { 1.0 };
    // The plant's schedule is the same in every row (only the design's knowledge changes): the
    // longest recorded series has every change the runs met.
    let mass = all()
        .max_by_key(|r| r.transient.plant_payload_kg.len())
        .map(|r| &r.transient);
    let changes = mass.map_or_else(Vec::new, |t| mass_changes(&t.plant_payload_kg));
    // Known schedule: one colour per adaptation; the unknown schedule's `fixed` run dashed black.
    // `fixed` and `frozen` are drawn wide so that a run drawn after them on the same curve (the
    // unknown `fixed` run is the known one when the design never reads its schedule; `ltv` is
    // close to `frozen`) leaves them visible at its edges.
    let styles: [(&str, RGBColor, u32); 3] = [
        ("fixed", RGBColor(31, 119, 180), 4),
        ("frozen", RGBColor(255, 127, 14), 4),
        ("ltv", RGBColor(44, 160, 44), 2),
    ];
    let mark = RGBColor(120, 120, 120);
    let areas = root.split_evenly((2, 1));
    for (area, (title, runs)) in areas
        .iter()
        .zip(["Rolling Nash", "LQR"].into_iter().zip(panels))
    {
        let mut chart = ChartBuilder::on(area)
            .caption(title, caption_font(22))
            .margin(12)
            // Room for the last tick label of the time axis, centred on the right edge.
            .margin_right(30)
            .x_label_area_size(55)
            .y_label_area_size(90)
            .build_cartesian_2d(0.0..t_end, 0.0..y_top)
            .map_err(de)?;
        draw_mesh(&mut chart, "time t (s)", "|Drone 1 position error| (m)", 18)?;
        if let Some(tr) = mass {
            for c in &changes {
                let label = format!("m_P {} → {} kg", kg(c.before), kg(c.after));
                let t0 = tr.time(c.first);
                if c.first == c.last {
                    chart
                        .draw_series(LineSeries::new(
                            [(t0, 0.0), (t0, y_top)],
                            mark.stroke_width(2),
                        ))
                        .map_err(de)?;
                } else {
                    // The mass changes over the periods from the sample before the first change
                    // to the last one.
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            [(tr.time(c.first - 1), 0.0), (tr.time(c.last), y_top)],
                            mark.mix(0.2).filled(),
                        )))
                        .map_err(de)?;
                }
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at((t0, y_top)) + Text::new(label, (6, 6), caption_font(19)),
                    ))
                    .map_err(de)?;
            }
        }
        for (&r, (name, color, width)) in runs.iter().zip(styles) {
            let pts = r
                .transient
                .leader_error_m
                .iter()
                .enumerate()
                .map(|(j, &e)| (r.transient.time(j), e));
            chart
                .draw_series(LineSeries::new(pts, color.stroke_width(width)))
                .map_err(de)?
                .label(format!(
                    "{name}, schedule known{}",
                    fleet_flag_note(&r.run, r.transient.f_s)
                ))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 25, y)], color.stroke_width(width))
                });
        }
        if let Some(&r) = runs.get(3) {
            let pts = r
                .transient
                .leader_error_m
                .iter()
                .enumerate()
                .map(|(j, &e)| (r.transient.time(j), e));
            chart
                .draw_series(DashedLineSeries::new(pts, 8, 6, BLACK.stroke_width(2)))
                .map_err(de)?
                .label(format!(
                    "fixed, schedule unknown{}",
                    fleet_flag_note(&r.run, r.transient.f_s)
                ))
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 10, y)], BLACK.stroke_width(2))
                });
        }
        draw_legend(&mut chart, 18, SeriesLabelPosition::UpperRight)?;
    }
    Ok(())
}

/// The files [`turning_star`] writes.
pub const TURNING_STAR_FIGURE_FILES: [&str; 2] = ["fig_turning_star.svg", "fig_turning_star.png"];

/// An angle in degrees as written in a scenario file: up to 1 decimal, no trailing zero.
fn deg(v: f64) -> String {
    let s = format!("{v:.1}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

/// The turning star (docs/time-varying.md): the formation error (m) against time (s), one panel
/// per controller (rolling Nash above the LQR, on one y scale), one line per adaptation
/// (`fixed`, `frozen`, `ltv`) with the schedule known to the design. A run that diverged or
/// stopped ends where it was last recorded, marked with an x and "diverged" (or "stopped"). The
/// plant's formation-angle turns, as its schedule was sampled in the runs, are shaded and
/// labelled "alpha_F a -> b deg". `rows` are the rows of
/// `rollnash_scenarios::time_varying::schedule_table`.
///
/// # Errors
/// [`PlotError::Data`] when one of the six runs drawn is missing or its samples cannot be put on
/// a time axis; else a font, drawing or IO error.
pub fn turning_star(
    out_dir: &Path,
    rows: &[rollnash_scenarios::time_varying::TimeVaryingRow],
) -> Result<Vec<PathBuf>> {
    use rollnash_scenarios::config::Adaptation;
    use rollnash_scenarios::time_varying::Knowledge;
    let mut panels = Vec::new();
    for controller in ["nash", "lqr"] {
        let mut runs = Vec::new();
        for a in [Adaptation::Fixed, Adaptation::Frozen, Adaptation::Ltv] {
            let r = rows
                .iter()
                .find(|r| {
                    r.schedule == Knowledge::Known
                        && r.controller == controller
                        && r.adaptation == a
                })
                .ok_or_else(|| {
                    PlotError::Data(format!(
                        "fig_turning_star: no run with the schedule known, {controller}, {}",
                        a.name()
                    ))
                })?;
            let f_s = r.transient.f_s;
            if !(f_s.is_finite() && f_s > 0.0) {
                return Err(PlotError::Data(format!(
                    "fig_turning_star: the run known {controller} {} has the sampling rate {f_s} Hz",
                    a.name()
                )));
            }
            runs.push(r);
        }
        panels.push(runs);
    }
    svg_and_png!(out_dir, "fig_turning_star", (1200, 1000), |root| {
        draw_turning_star(&root, &panels)
    })
}

fn draw_turning_star<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    panels: &[Vec<&rollnash_scenarios::time_varying::TimeVaryingRow>],
) -> Result<()> {
    let scenario = panels
        .first()
        .and_then(|p| p.first())
        .map_or("", |r| r.scenario.as_str());
    let root = titled(
        root,
        &format!("Turning formation: formation error, schedule known (scenario {scenario})"),
    )?;
    let all = || panels.iter().flatten();
    // The time axis spans the planned run (the longest schedule sampled), not only what the
    // diverged runs recorded.
    let t_end = all()
        .map(|r| {
            let t = &r.transient;
            t.time(t.formation_error_m.len().max(t.plant_alpha_f_deg.len()))
        })
        .fold(1e-3, f64::max);
    let e_max = all()
        .flat_map(|r| r.transient.formation_error_m.iter().copied())
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let y_top = if e_max > 0.0 { 1.12 * e_max } else { 1.0 };
    // The plant's schedule is the same in every row: the longest sampled series has every turn.
    let angle = all()
        .max_by_key(|r| r.transient.plant_alpha_f_deg.len())
        .map(|r| &r.transient);
    // The turns are found as the payload's changes are: maximal runs of changing samples.
    let turns = angle.map_or_else(Vec::new, |t| mass_changes(&t.plant_alpha_f_deg));
    let styles: [(&str, RGBColor, u32); 3] = [
        ("fixed", RGBColor(31, 119, 180), 3),
        ("frozen", RGBColor(255, 127, 14), 3),
        ("ltv", RGBColor(44, 160, 44), 2),
    ];
    let mark = RGBColor(120, 120, 120);
    let areas = root.split_evenly((2, 1));
    for (area, (title, runs)) in areas
        .iter()
        .zip(["Rolling Nash", "LQR"].into_iter().zip(panels))
    {
        let mut chart = ChartBuilder::on(area)
            .caption(title, caption_font(22))
            .margin(12)
            .margin_right(30)
            .x_label_area_size(55)
            .y_label_area_size(90)
            .build_cartesian_2d(0.0..t_end, 0.0..y_top)
            .map_err(de)?;
        draw_mesh(&mut chart, "time t (s)", "formation error (m)", 18)?;
        if let Some(tr) = angle {
            for c in &turns {
                // The angle changes over the periods from the sample before the first change to
                // the last one (a step: one period).
                let (t0, t1) = (tr.time(c.first - 1), tr.time(c.last));
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(t0, 0.0), (t1, y_top)],
                        mark.mix(0.2).filled(),
                    )))
                    .map_err(de)?;
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at((t0, y_top))
                            + Text::new(
                                format!("alpha_F {} → {} deg", deg(c.before), deg(c.after)),
                                (6, 6),
                                caption_font(17),
                            ),
                    ))
                    .map_err(de)?;
            }
        }
        for (&r, (name, color, width)) in runs.iter().zip(styles) {
            let t = &r.transient;
            let pts: Vec<(f64, f64)> = t
                .formation_error_m
                .iter()
                .enumerate()
                .map(|(j, &e)| (t.time(j), e))
                .collect();
            let f = &r.run.metrics.flags;
            let end = if f.diverged.is_some() {
                Some("diverged")
            } else if !f.completed {
                Some("stopped")
            } else {
                None
            };
            let label = match (end, f.diverged.as_ref().or(f.controller_error.as_ref())) {
                (Some(what), Some(e)) => format!("{name} ({what} at t = {:.2} s)", e.t_s),
                (Some(what), None) => format!("{name} ({what})"),
                (None, _) => name.to_string(),
            };
            chart
                .draw_series(LineSeries::new(
                    pts.iter().copied(),
                    color.stroke_width(width),
                ))
                .map_err(de)?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 25, y)], color.stroke_width(width))
                });
            if let (Some(what), Some(&(tl, el))) = (end, pts.last()) {
                // Clipped to the panel: a diverging error may leave it.
                let el = el.min(y_top);
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at((tl, el))
                            + Cross::new((0, 0), 8, color.stroke_width(3))
                            + Text::new(what.to_string(), (-70, -22), caption_font(17)),
                    ))
                    .map_err(de)?;
            }
        }
        // Between the turns' labels, above the hold at the turned angle.
        draw_legend(&mut chart, 18, SeriesLabelPosition::UpperMiddle)?;
    }
    Ok(())
}

/// The files [`paper_figures`] writes, each figure as SVG and PNG, in its order (the names are
/// validate's, which plans the paper report's files).
pub use rollnash_validate::paper::PAPER_FIGURE_FILES;

/// The legend label of a controller output name: "Rolling Nash" (`nash`), "Rolling feedback
/// Nash" (`nash_feedback`), "LQR" (`lqr`), else the name itself.
fn controller_label(name: &str) -> &str {
    match name {
        "nash" => "Rolling Nash",
        "nash_feedback" => "Rolling feedback Nash",
        "lqr" => "LQR",
        other => other,
    }
}

/// Figures 3-6 from the runs of the paper's Table 2 (`results` holds scenario 1 and 2 with the
/// controllers `nash` (or `nash_feedback`) and `lqr`): Fig. 3 is scenario 1's disturbance (its y component), Figs. 4
/// and 5 scenario 1, Fig. 6 scenario 2. Returns the files written into `dir`.
pub fn paper_figures(dir: &Path, results: &[SimResult]) -> Result<Vec<PathBuf>> {
    let find = |scenario: &str, controller: &str| {
        results
            .iter()
            .find(|r| r.scenario == scenario && r.controller == controller)
            .ok_or_else(|| PlotError::Data(format!("missing run {scenario} / {controller}")))
    };
    // The Nash run is the open-loop one or, for `reproduce-paper --equilibrium feedback`, the
    // feedback one: whichever of the two the results hold.
    let find_nash =
        |scenario: &str| find(scenario, "nash").or_else(|_| find(scenario, "nash_feedback"));
    let (s1n, s1l) = (
        find_nash("paper-scenario1")?,
        find("paper-scenario1", "lqr")?,
    );
    let (s2n, s2l) = (
        find_nash("paper-scenario2")?,
        find("paper-scenario2", "lqr")?,
    );
    let tr = &s1n.trajectory;
    let t: Vec<f64> = (0..tr.len()).map(|j| tr.time(j)).collect();
    let d: Vec<f64> = tr.w.iter().map(|w| w[1]).collect();
    let mut files = fig3_disturbance(dir, &t, &d)?;
    files.extend(fig4_planar(dir, s1n, s1l)?);
    files.extend(fig5_y_errors(dir, s1n, s1l)?);
    files.extend(fig6_star(dir, s2n, s2l)?);
    Ok(files)
}

/// The files [`gust_response`] writes.
pub const GUST_FIGURE_FILES: [&str; 2] = ["fig_gust.svg", "fig_gust.png"];

/// The gust response of docs/robustness.md: the air velocity across the formation (m/s), the
/// payload's lateral displacement from its start (m) and the swing (the root mean square over
/// the cables of the cable angles' deviation from the reference, deg), against time (s); one line
/// per run of `runs` (`rollnash_scenarios::robustness::gust_runs`): solid at no delay, dashed
/// with one. A run that stopped is drawn as far as it went, its legend says so.
///
/// # Errors
/// [`PlotError::Data`] for no run, a run without wind columns or a bad sampling rate; else a font,
/// drawing or IO error.
pub fn gust_response(
    out_dir: &Path,
    runs: &[rollnash_scenarios::robustness::GustRun],
) -> Result<Vec<PathBuf>> {
    if runs.is_empty() {
        return Err(PlotError::Data("fig_gust: no run".into()));
    }
    for r in runs {
        let t = &r.result.trajectory;
        if t.air.len() != t.len() || !(t.f_s.is_finite() && t.f_s > 0.0) {
            return Err(PlotError::Data(format!(
                "fig_gust: the run {} has no wind columns or a bad sampling rate ({} Hz)",
                r.label, t.f_s
            )));
        }
    }
    svg_and_png!(out_dir, "fig_gust", (1200, 1250), |root| {
        draw_gust(&root, runs)
    })
}

/// One sample of the gust figure: (t, wind_y, payload y - its start, swing rms deg).
type GustSample = (f64, f64, f64, f64);

/// A panel of the gust figure: its axis description and the value it draws.
type GustPanel = (&'static str, fn(&GustSample) -> f64);

/// Per sample: (t, wind_y, payload y - its start, swing rms deg) of one run.
fn gust_series(r: &rollnash_scenarios::robustness::GustRun) -> Vec<GustSample> {
    let t = &r.result.trajectory;
    let n = t.drones;
    let lay = rollnash_model::FleetLayout::new(n.max(2));
    let nx = lay.nx();
    let y0 = t.bodies.first().map_or(0.0, |p| p[1]);
    (0..t.len())
        .map(|j| {
            let x = &t.x[j * nx..(j + 1) * nx];
            let xr = &t.x_ref[j * nx..(j + 1) * nx];
            let mut s2 = 0.0;
            for c in 0..n {
                let k = lay.cable(c);
                for a in [k, k + 1] {
                    let d = (x[2 * a] - xr[2 * a]).to_degrees();
                    s2 += d * d;
                }
            }
            (
                t.time(j),
                t.air[j][1],
                t.bodies[j * (n + 1)][1] - y0,
                (s2 / (2 * n) as f64).sqrt(),
            )
        })
        .collect()
}

fn draw_gust<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    runs: &[rollnash_scenarios::robustness::GustRun],
) -> Result<()> {
    let scenario = &runs[0].result.scenario;
    let root = titled(root, &format!("Gust response ({scenario})"))?;
    let series: Vec<_> = runs.iter().map(gust_series).collect();
    let t_end = series
        .iter()
        .filter_map(|s| s.last().map(|p| p.0))
        .fold(1e-3, f64::max);
    let colors = [NASH_COLOR, LQR_COLOR, PAYLOAD_COLOR, DRONE2_COLOR];
    let areas = root.split_evenly((3, 1));
    let panels: [GustPanel; 3] = [
        ("air velocity y (m/s)", |p| p.1),
        ("payload y - start (m)", |p| p.2),
        ("swing rms (deg)", |p| p.3),
    ];
    for (i, (area, (desc, pick))) in areas.iter().zip(panels).enumerate() {
        let values = series.iter().flatten().map(pick);
        let (lo, hi) = padded_range(values, 1e-3);
        let mut chart = ChartBuilder::on(area)
            .margin(12)
            .margin_right(30)
            .x_label_area_size(50)
            .y_label_area_size(90)
            .build_cartesian_2d(0.0..t_end, lo..hi)
            .map_err(de)?;
        draw_mesh(&mut chart, "time t (s)", desc, 18)?;
        if i == 0 {
            // The air velocity is the same in every run: one line.
            let pts = series[0].iter().map(|p| (p.0, pick(p)));
            chart
                .draw_series(LineSeries::new(pts, BLACK.stroke_width(2)))
                .map_err(de)?;
            continue;
        }
        // Colours by controller and execution (the runs come delay by delay in the same order).
        let per_delay = runs
            .iter()
            .filter(|r| r.delay == runs[0].delay)
            .count()
            .max(1);
        for (k, (r, s)) in runs.iter().zip(&series).enumerate() {
            let color = colors[(k % per_delay) % colors.len()];
            // Earlier runs of a delay are drawn wider, so that a later run on the same curve
            // (central and distributed execution coincide without delay) leaves them visible.
            let width = 2 + 2 * (per_delay - 1 - k % per_delay) as u32;
            let pts: Vec<(f64, f64)> = s.iter().map(|p| (p.0, pick(p))).collect();
            let note = fleet_flag_note(&r.result.run, r.result.trajectory.f_s);
            let label = format!("{}{note}", r.label);
            if r.delay == 0 {
                chart
                    .draw_series(LineSeries::new(pts, color.stroke_width(width)))
                    .map_err(de)?
                    .label(label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 25, y)], color.stroke_width(width))
                    });
            } else {
                chart
                    .draw_series(DashedLineSeries::new(pts, 8, 6, color.stroke_width(width)))
                    .map_err(de)?
                    .label(label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 10, y)], color.stroke_width(width))
                    });
            }
        }
        if i == 1 {
            draw_legend(&mut chart, 16, SeriesLabelPosition::UpperRight)?;
        }
    }
    Ok(())
}

/// The files of [`time_varying_figure`]: [`TURNING_STAR_FIGURE_FILES`] when `turning`, else
/// [`PAYLOAD_PICKUP_FIGURE_FILES`].
pub fn time_varying_figure_files(turning: bool) -> [&'static str; 2] {
    if turning {
        TURNING_STAR_FIGURE_FILES
    } else {
        PAYLOAD_PICKUP_FIGURE_FILES
    }
}

/// The figure of a time-varying table (`cargo xtask time-varying`): [`turning_star`] when the
/// plant turns the formation (`turning`, `rollnash_scenarios::time_varying::turns_formation`),
/// else [`payload_pickup`].
///
/// # Errors
/// As [`turning_star`] and [`payload_pickup`].
pub fn time_varying_figure(
    out_dir: &Path,
    rows: &[rollnash_scenarios::time_varying::TimeVaryingRow],
    turning: bool,
) -> Result<Vec<PathBuf>> {
    if turning {
        turning_star(out_dir, rows)
    } else {
        payload_pickup(out_dir, rows)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rollnash_model::index::{MX1, PHI1};
    use rollnash_model::{NU, NX};
    use rollnash_scenarios::config::Scenario;
    use rollnash_scenarios::{
        Controller, ControllerError, SimOptions, paper_scenario1, paper_scenario2, simulate,
    };

    /// Trim input plus a weak attitude damping: enough to draw every figure without a controller
    /// design (the figures' content is checked by eye in reproduce-paper's output).
    struct Damped([f64; NU], f64);
    impl Controller for Damped {
        fn name(&self) -> &str {
            "damped"
        }
        fn control(
            &mut self,
            _j: usize,
            x: &[f64; NX],
            _refs: &[[f64; NX]],
        ) -> std::result::Result<[f64; NU], ControllerError> {
            let mut u = self.0;
            u[MX1] -= self.1 * x[pos(PHI1)];
            Ok(u)
        }
    }

    fn run(s: &Scenario, gain: f64) -> SimResult {
        let p = s.prepare().unwrap();
        let mut c = Damped(p.design_trim.u, gain);
        let opts = SimOptions {
            max_position_error_m: 1e3,
            ..SimOptions::default()
        };
        simulate(&p.plant_model, &p.realization, &mut c, &opts)
    }

    #[test]
    fn mass_changes_are_steps_and_ramps() {
        assert_eq!(mass_changes(&[0.2, 0.2, 0.2]), vec![]);
        assert_eq!(mass_changes(&[]), vec![]);
        assert_eq!(
            mass_changes(&[0.2, 0.2, 0.35, 0.35, 0.3, 0.25, 0.2, 0.2]),
            vec![
                MassChange {
                    first: 2,
                    last: 2,
                    before: 0.2,
                    after: 0.35
                },
                MassChange {
                    first: 4,
                    last: 6,
                    before: 0.35,
                    after: 0.2
                },
            ]
        );
        assert_eq!(kg(0.35), "0.35");
        assert_eq!(kg(0.2), "0.2");
        assert_eq!(kg(1.0), "1");
        assert_eq!(kg(0.27500000001), "0.275");
    }

    #[test]
    fn the_payload_pickup_figure_is_written_and_needs_its_runs() {
        use rollnash_scenarios::config::Adaptation;
        use rollnash_scenarios::fleet_sim::FleetRun;
        use rollnash_scenarios::time_varying::{Knowledge, TimeVaryingRow, Transient};
        let f_s = 50.0;
        let mut rows = Vec::new();
        for (schedule, controller, adaptation, gain) in [
            (Knowledge::Known, "nash", Adaptation::Fixed, 1.0),
            (Knowledge::Known, "nash", Adaptation::Frozen, 0.4),
            (Knowledge::Known, "nash", Adaptation::Ltv, 0.3),
            (Knowledge::Unknown, "nash", Adaptation::Fixed, 1.0),
            (Knowledge::Known, "lqr", Adaptation::Fixed, 1.2),
            (Knowledge::Known, "lqr", Adaptation::Frozen, 0.7),
            (Knowledge::Known, "lqr", Adaptation::Ltv, 0.6),
            (Knowledge::Unknown, "lqr", Adaptation::Fixed, 1.2),
        ] {
            let m = 500;
            let leader_error_m = (0..m)
                .map(|j| {
                    let t = j as f64 / f_s;
                    if t < 5.0 {
                        0.01
                    } else {
                        0.2 * gain * (-(t - 5.0)).exp() + 0.01
                    }
                })
                .collect();
            let plant_payload_kg = (0..m).map(|j| if j < 250 { 0.2 } else { 0.35 }).collect();
            let metrics = rollnash_scenarios::Metrics {
                pos_rmse_m: 0.1,
                swing_rmse_deg: 1.0,
                effort: 20.0,
                effort_delta: 1.0,
                formation_rmse_m: 0.1,
                min_tension_n: 1.0,
                max_tension_n: 3.0,
                flags: rollnash_scenarios::Flags {
                    completed: true,
                    samples: m,
                    ..Default::default()
                },
            };
            rows.push(TimeVaryingRow {
                scenario: "pickup".into(),
                schedule,
                controller,
                adaptation,
                players: vec![],
                spectral_radius: 0.9,
                run: FleetRun {
                    drones: 2,
                    metrics,
                    constraints: None,
                    solve_time: Default::default(),
                    leader_path: vec![],
                    reference_path: vec![],
                },
                transient: Transient {
                    f_s,
                    leader_error_m,
                    plant_payload_kg,
                    ..Transient::default()
                },
            });
        }
        let dir = std::env::temp_dir().join(format!("rollnash-pickup-fig-{}", std::process::id()));
        let files = payload_pickup(&dir, &rows).unwrap();
        let names: Vec<String> = files
            .iter()
            .map(|f| f.file_name().unwrap().to_string_lossy().to_string())
            .collect();
        assert_eq!(names, PAYLOAD_PICKUP_FIGURE_FILES);
        let svg = std::fs::read_to_string(&files[0]).unwrap();
        for text in [
            "Rolling Nash",
            "LQR",
            "m_P 0.2 → 0.35 kg",
            "fixed, schedule unknown",
            "time t (s)",
        ] {
            assert!(svg.contains(text), "the SVG lacks {text:?}");
        }
        assert!(std::fs::metadata(&files[1]).unwrap().len() > 1000);
        rows.retain(|r| !(r.controller == "lqr" && r.adaptation == Adaptation::Ltv));
        let e = payload_pickup(&dir, &rows).unwrap_err().to_string();
        assert!(e.contains("known, lqr, ltv"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn the_turning_star_figure_is_written_and_marks_a_divergence() {
        use rollnash_scenarios::EventFlag;
        use rollnash_scenarios::config::Adaptation;
        use rollnash_scenarios::fleet_sim::FleetRun;
        use rollnash_scenarios::time_varying::{Knowledge, TimeVaryingRow, Transient};
        let f_s = 50.0;
        let m = 1500;
        // 0 deg for 5 s, to 90 deg over 5 s, held, back over 20-25 s.
        let alpha = |t: f64| match t {
            t if t < 5.0 => 0.0,
            t if t < 10.0 => 18.0 * (t - 5.0),
            t if t < 20.0 => 90.0,
            t if t < 25.0 => 90.0 - 18.0 * (t - 20.0),
            _ => 0.0,
        };
        let mut rows = Vec::new();
        for controller in ["nash", "lqr"] {
            for (adaptation, gain) in [
                (Adaptation::Fixed, 1.0),
                (Adaptation::Frozen, 0.5),
                (Adaptation::Ltv, 0.3),
            ] {
                // The fixed run diverges at t = 13 s.
                let samples = if adaptation == Adaptation::Fixed {
                    650
                } else {
                    m
                };
                let formation_error_m = (0..samples)
                    .map(|j| 0.02 + gain * alpha(j as f64 / f_s) / 300.0)
                    .collect();
                let mut flags = rollnash_scenarios::Flags {
                    completed: samples == m,
                    samples,
                    ..Default::default()
                };
                if samples < m {
                    flags.diverged = Some(EventFlag {
                        t_s: 13.0,
                        sample: samples,
                        reason: "Drone 1 5.0 m from its reference".into(),
                    });
                }
                rows.push(TimeVaryingRow {
                    scenario: "turning-formation-star".into(),
                    schedule: Knowledge::Known,
                    controller,
                    adaptation,
                    players: vec![],
                    spectral_radius: 0.9,
                    run: FleetRun {
                        drones: 2,
                        metrics: rollnash_scenarios::Metrics {
                            pos_rmse_m: 0.1,
                            swing_rmse_deg: 1.0,
                            effort: 20.0,
                            effort_delta: 1.0,
                            formation_rmse_m: 0.1,
                            min_tension_n: 1.0,
                            max_tension_n: 3.0,
                            flags,
                        },
                        constraints: None,
                        solve_time: Default::default(),
                        leader_path: vec![],
                        reference_path: vec![],
                    },
                    transient: Transient {
                        f_s,
                        formation_error_m,
                        plant_alpha_f_deg: (0..samples).map(|j| alpha(j as f64 / f_s)).collect(),
                        ..Transient::default()
                    },
                });
            }
        }
        let dir = std::env::temp_dir().join(format!("rollnash-turning-fig-{}", std::process::id()));
        let files = turning_star(&dir, &rows).unwrap();
        let names: Vec<String> = files
            .iter()
            .map(|f| f.file_name().unwrap().to_string_lossy().to_string())
            .collect();
        assert_eq!(names, TURNING_STAR_FIGURE_FILES);
        let svg = std::fs::read_to_string(&files[0]).unwrap();
        for text in [
            "Rolling Nash",
            "LQR",
            "alpha_F 0 → 90 deg",
            "alpha_F 90 → 0 deg",
            "fixed (diverged at t = 13.00 s)",
            "formation error (m)",
        ] {
            assert!(svg.contains(text), "the SVG lacks {text:?}");
        }
        let marks = svg.lines().filter(|l| l.trim() == "diverged").count();
        assert_eq!(marks, 2, "one mark per panel");
        assert!(std::fs::metadata(&files[1]).unwrap().len() > 1000);
        rows.retain(|r| !(r.controller == "nash" && r.adaptation == Adaptation::Frozen));
        let e = turning_star(&dir, &rows).unwrap_err().to_string();
        assert!(e.contains("known, nash, frozen"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn all_figures_are_written() {
        let dir = std::env::temp_dir().join(format!("rollnash-figures-{}", std::process::id()));
        let s1 = paper_scenario1();
        let (a, b) = (run(&s1, 0.05), run(&s1, 0.02));
        let t: Vec<f64> = (0..a.trajectory.len())
            .map(|j| a.trajectory.time(j))
            .collect();
        let d: Vec<f64> = a.trajectory.w.iter().map(|w| w[1]).collect();
        let mut files = fig3_disturbance(&dir, &t, &d).unwrap();
        files.extend(fig4_planar(&dir, &a, &b).unwrap());
        files.extend(fig5_y_errors(&dir, &a, &b).unwrap());
        let mut s2 = paper_scenario2();
        s2.duration_s = 6.0;
        let (c, e) = (run(&s2, 0.05), run(&s2, 0.02));
        files.extend(fig6_star(&dir, &c, &e).unwrap());
        assert_eq!(files.len(), 8);
        let names: Vec<String> = files
            .iter()
            .map(|f| f.file_name().unwrap().to_string_lossy().to_string())
            .collect();
        assert_eq!(names, PAPER_FIGURE_FILES);
        for f in &files {
            let len = std::fs::metadata(f).unwrap().len();
            assert!(len > 1000, "{} is only {len} bytes", f.display());
        }
        let svg = std::fs::read_to_string(dir.join("fig3_disturbance.svg")).unwrap();
        assert!(svg.contains("time t (s)") && svg.contains("Fig. 3"));
        assert!(fig3_disturbance(&dir, &t[..1], &d[..1]).is_err());
        std::fs::remove_dir_all(&dir).ok();
    }
}
