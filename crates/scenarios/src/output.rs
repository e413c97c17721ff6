//! Run outputs: `DIR/trajectory.csv` and `DIR/metrics.json`.
//!
//! trajectory.csv has one row per recorded sample and the columns of [`trajectory_columns`]: for
//! two drones `t`, the 26 state names, the 8 input names, `FxP,FyP,FzP`, `ref_` + the 26 state
//! names, `T1,T2`, and then the plant's body positions `xP,yP,zP,xQ2,yQ2,zQ2` (m); N drones have
//! the same groups over their layout, and a run with practical constraints the groups of
//! [`Extras`]. Numbers are written with Rust's shortest round-trip formatting, so the file
//! reproduces the f64 values exactly. One writer ([`write_trajectory_csv`]) writes every run.
//!
//! metrics.json holds the scenario and controller names, f_s, the [`crate::Metrics`] fields
//! (pos_rmse_m, swing_rmse_deg, effort, effort_delta, formation_rmse_m, min_tension_n, max_tension_n,
//! flags) at the top level, for the scenario runs also the plant-trim metrics
//! (formation_rmse_plant_trim_m, swing_rmse_plant_trim_deg; [`crate::metrics::PlantTrimMetrics`]),
//! and `solve_time` (wall-time statistics, which vary between runs).
//!
//! [`comparison_markdown`] and [`comparison_csv`] are the table of several controllers' runs of one
//! scenario (`cargo xtask simulate FILE --controller nash,lqr`): each metric per controller and its
//! ratio to the first controller's.

use crate::error::OutputError;
use crate::metrics::Metrics;
use crate::sim::{SimResult, SolveTimeStats, Trajectory};
use rollnash_model::index::DISTURBANCE_NAMES;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// Writes a CSV file of `header` and `rows` rows, row j's numbers from `row(j)` (shortest
/// round-trip formatting, so they parse back to the same f64): the one CSV writer of the run
/// outputs.
fn write_csv_rows<I: Iterator<Item = f64>>(
    path: &Path,
    header: Vec<String>,
    rows: usize,
    mut row: impl FnMut(usize) -> I,
) -> Result<(), OutputError> {
    let cerr = |source| OutputError::Csv {
        path: path.to_path_buf(),
        source,
    };
    let mut wtr = csv::Writer::from_path(path).map_err(cerr)?;
    wtr.write_record(header).map_err(cerr)?;
    let mut buf = String::new();
    for j in 0..rows {
        for v in row(j) {
            buf.clear();
            // Writing to a String cannot fail.
            let _ = write!(buf, "{v}");
            wtr.write_field(buf.as_bytes()).map_err(cerr)?;
        }
        wtr.write_record(None::<&[u8]>).map_err(cerr)?;
    }
    wtr.flush().map_err(|source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Writes `value` as pretty-printed JSON with a final newline: the one JSON writer of the run
/// outputs.
pub(crate) fn write_json(path: &Path, value: &impl Serialize) -> Result<(), OutputError> {
    let text = serde_json::to_string_pretty(value).map_err(|source| OutputError::Json {
        path: path.to_path_buf(),
        source,
    })?;
    std::fs::write(path, text + "\n").map_err(|source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// The content of metrics.json, for every run: the scenario and controller names, f_s, the
/// [`Metrics`] and flags at the top level, then `solve_time`. An N-drone run adds `drones`,
/// `players` and `spectral_radius` (before the metrics) and, with practical constraints,
/// `constraints` (last); a two-drone scenario run adds the plant-trim metrics (after the metrics).
/// Absent parts are not written, so each kind of run keeps its file's keys.
#[derive(Serialize)]
pub struct MetricsFile<'a> {
    /// Scenario name.
    pub scenario: &'a str,
    /// Controller name (`nash`, `nash_feedback`, `lqr`).
    pub controller: &'a str,
    /// Control frequency (Hz).
    pub f_s: f64,
    /// Drones N (N-drone runs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub drones: Option<usize>,
    /// The players (1-based drone lists; N-drone runs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub players: Option<&'a [Vec<usize>]>,
    /// Spectral radius of the designed linear closed loop (N-drone runs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spectral_radius: Option<f64>,
    /// The metrics and flags, flattened to the top level.
    #[serde(flatten)]
    pub metrics: &'a Metrics,
    /// Formation and swing against the plant's own trim, flattened (absent when not computed).
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub plant_trim: Option<&'a crate::metrics::PlantTrimMetrics>,
    /// Wall-time statistics of the control calls.
    pub solve_time: &'a SolveTimeStats,
    /// What the practical constraints measured (absent without constraints).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub constraints: Option<&'a crate::constraints::ConstraintsReport>,
}

impl<'a> MetricsFile<'a> {
    /// The file of a two-drone run on the paper's pipeline.
    pub fn of_run(result: &'a SimResult) -> Self {
        Self {
            scenario: &result.scenario,
            controller: &result.controller,
            f_s: result.trajectory.f_s,
            drones: None,
            players: None,
            spectral_radius: None,
            metrics: &result.metrics,
            plant_trim: result.plant_trim.as_ref(),
            solve_time: &result.solve_time,
            constraints: None,
        }
    }

    /// The file of an N-drone run.
    pub fn of_fleet(result: &'a crate::fleet_scenario::FleetResult) -> Self {
        Self {
            scenario: &result.scenario,
            controller: result.controller,
            f_s: result.trajectory.f_s,
            drones: Some(result.run.drones),
            players: Some(&result.players),
            spectral_radius: Some(result.spectral_radius),
            metrics: &result.run.metrics,
            plant_trim: None,
            solve_time: &result.run.solve_time,
            constraints: result.run.constraints.as_ref(),
        }
    }
}

/// Writes `file` as metrics.json to `path` (pretty-printed): the one metrics writer.
pub fn write_metrics_json(path: &Path, file: &MetricsFile<'_>) -> Result<(), OutputError> {
    write_json(path, file)
}

/// A run's summary as `cargo xtask simulate` prints it (four lines, no final newline; five, and a
/// longer first line, under plant mismatch): samples and the **design** loop's linear
/// spectral radius `design_rho` (the controller on its design model at the design trim), with
/// `plant_rho` = `Some(rho(A_p - B_p K))` (the design controller on the plant model linearized at
/// the plant's trim, [`crate::controllers::plant_loop_spectral_radius`]) when the plant differs;
/// the Table 2 metrics, the plant-trim metrics under mismatch, the tensions and flags (as JSON),
/// and the control-call wall times against their budget.
pub fn run_summary(result: &SimResult, design_rho: f64, plant_rho: Option<f64>) -> String {
    let m = &result.metrics;
    // Flags serialize to JSON infallibly (plain fields; non-finite numbers become null).
    let flags = serde_json::to_string(&m.flags).unwrap_or_else(|e| format!("<{e}>"));
    let st = &result.solve_time;
    let (rho, mismatch) = match plant_rho {
        Some(p) => (
            format!(
                "linear closed-loop spectral radius {design_rho:.9} (design loop: the controller on \
                 its design model), {p:.9} (the design controller on the plant model, linearized at \
                 the plant's trim)"
            ),
            match &result.plant_trim {
                Some(pt) => format!(
                    "against the plant's own trim: formation_rmse_plant_trim_m {:.6}  \
                     swing_rmse_plant_trim_deg {:.6}\n",
                    pt.formation_rmse_plant_trim_m, pt.swing_rmse_plant_trim_deg
                ),
                None => String::new(),
            },
        ),
        None => (
            format!(
                "linear closed-loop spectral radius {design_rho:.6} (design loop; the plant is the \
                 design)"
            ),
            String::new(),
        ),
    };
    format!(
        "{} with {}: {} samples, {rho}\n\
         pos_rmse_m {:.6}  swing_rmse_deg {:.6}  effort {:.6}  effort_delta {:.6}  formation_rmse_m {:.6}\n\
         {mismatch}tension min {:.6} N, max {:.6} N; flags: {flags}\n\
         control call: median {:.3} ms, max {:.3} ms, {} over the {:.0} ms budget",
        result.scenario,
        result.controller,
        result.trajectory.len(),
        m.pos_rmse_m,
        m.swing_rmse_deg,
        m.effort,
        m.effort_delta,
        m.formation_rmse_m,
        m.min_tension_n,
        m.max_tension_n,
        st.median_s * 1e3,
        st.max_s * 1e3,
        st.over_budget,
        st.budget_s * 1e3
    )
}

/// The constraints' line of the summary (with its leading newline; empty when there is nothing to
/// say): the largest saturated fraction and its input, the filter's mean NIS.
fn constraints_text(c: &crate::constraints::ConstraintsReport) -> String {
    let mut parts = Vec::new();
    if let Some(f) = &c.saturated_fraction {
        let (i, v) =
            f.iter().enumerate().fold(
                (0, 0.0_f64),
                |(bi, bv), (i, &v)| if v > bv { (i, v) } else { (bi, bv) },
            );
        let drones = f.len() / 4;
        let name = rollnash_model::FleetLayout::new(drones.max(2))
            .input_names()
            .get(i)
            .cloned()
            .unwrap_or_default();
        parts.push(if v > 0.0 {
            format!(
                "saturated: {:.1} % of the samples at most ({name})",
                100.0 * v
            )
        } else {
            "saturated: never (no input reached its limit)".to_string()
        });
    }
    if let Some(i) = &c.innovation {
        parts.push(format!(
            "Kalman filter: mean NIS {:.1} over {} samples ({} for a consistent filter)",
            i.mean_nis, i.count, i.expected_nis
        ));
    }
    if parts.is_empty() {
        String::new()
    } else {
        format!("\n{}", parts.join("; "))
    }
}

/// The names of the files [`write_outputs`] writes, in its order.
pub const OUTPUT_FILES: [&str; 2] = ["trajectory.csv", "metrics.json"];

/// Creates `dir` (and parents) and writes `dir/trajectory.csv` and `dir/metrics.json`.
///
/// This writes in place; a caller that must not leave a mixed old/new set behind on failure
/// writes each file to a temporary path with [`write_trajectory_csv`] and [`write_metrics_json`]
/// and renames them (`cargo xtask simulate` does).
pub fn write_outputs(dir: &Path, result: &SimResult) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir).map_err(|source| OutputError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    write_trajectory_csv(&dir.join(OUTPUT_FILES[0]), &result.trajectory)?;
    write_metrics_json(&dir.join(OUTPUT_FILES[1]), &MetricsFile::of_run(result))
}

/// The trajectory.csv header of a run of N drones: `t`, the state names of the layout
/// (`rollnash_model::FleetLayout::state_names`; for two drones those of `rollnash_model::index`),
/// its input names, `FxP,FyP,FzP`, `ref_` + the state names, `T1..TN`, then the payload's and the
/// followers' positions `xP,yP,zP`, `xQ2,yQ2,zQ2`, ..., `xQN,yQN,zQN` (m).
pub fn trajectory_header(drones: usize) -> Vec<String> {
    trajectory_columns(drones, Extras::default())
}

/// Which optional column groups a trajectory.csv has (each present only when its
/// practical constraint is on, so that a run without constraints has the plain header).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Extras {
    /// `est_` + the state names: what the sensors (and the estimator) gave.
    pub estimate: bool,
    /// `cmd_` + the input names: the commanded inputs before the actuator limits.
    pub command: bool,
    /// `wind_x,wind_y,wind_z` (m/s), then the drag `FdP_x,FdP_y,FdP_z`, `FdQ1_x`, ... (N).
    pub wind: bool,
}

impl Extras {
    /// The groups a trajectory holds (a non-empty buffer).
    pub fn of(traj: &Trajectory) -> Self {
        Self {
            estimate: !traj.estimate.is_empty(),
            command: !traj.command.is_empty(),
            wind: !traj.air.is_empty(),
        }
    }
}

/// [`trajectory_header`] followed by the `extras` groups, in the order of [`Extras`]'s
/// fields.
pub fn trajectory_columns(drones: usize, extras: Extras) -> Vec<String> {
    let lay = rollnash_model::FleetLayout::new(drones);
    let states = lay.state_names();
    let mut h = vec!["t".to_string()];
    h.extend(states.iter().cloned());
    h.extend(lay.input_names());
    h.extend(DISTURBANCE_NAMES.iter().map(|s| s.to_string()));
    h.extend(states.iter().map(|s| format!("ref_{s}")));
    h.extend((1..=drones).map(|j| format!("T{j}")));
    h.extend(["xP", "yP", "zP"].map(String::from));
    for j in 2..=drones {
        h.extend([format!("xQ{j}"), format!("yQ{j}"), format!("zQ{j}")]);
    }
    if extras.estimate {
        h.extend(states.iter().map(|s| format!("est_{s}")));
    }
    if extras.command {
        h.extend(lay.input_names().iter().map(|s| format!("cmd_{s}")));
    }
    if extras.wind {
        h.extend(["wind_x", "wind_y", "wind_z"].map(String::from));
        let bodies = std::iter::once("P".to_string()).chain((1..=drones).map(|j| format!("Q{j}")));
        for b in bodies {
            h.extend(["x", "y", "z"].map(|a| format!("Fd{b}_{a}")));
        }
    }
    h
}

/// Writes a trajectory as CSV to `path` (columns: [`trajectory_columns`] with the groups it
/// holds; numbers shortest round-trip): the one trajectory writer, for any number of drones.
pub fn write_trajectory_csv(path: &Path, traj: &Trajectory) -> Result<(), OutputError> {
    if let Some(reason) = traj.inconsistency() {
        return Err(OutputError::Inconsistent {
            path: path.to_path_buf(),
            reason,
        });
    }
    let (n, len) = (traj.drones, traj.len());
    let (nx, nu) = (traj.nx(), 4 * n);
    let extras = Extras::of(traj);
    fn part(v: &[f64], on: bool, j: usize, k: usize) -> &[f64] {
        if on { &v[j * k..(j + 1) * k] } else { &v[0..0] }
    }
    write_csv_rows(path, trajectory_columns(n, extras), len, |j| {
        let bodies = &traj.bodies[j * (n + 1)..(j + 1) * (n + 1)];
        let drag: &[[f64; 3]] = if extras.wind {
            &traj.drag[j * (n + 1)..(j + 1) * (n + 1)]
        } else {
            &[]
        };
        let air: &[[f64; 3]] = if extras.wind {
            &traj.air[j..j + 1]
        } else {
            &[]
        };
        std::iter::once(traj.time(j))
            .chain(traj.x[j * nx..(j + 1) * nx].iter().copied())
            .chain(traj.u[j * nu..(j + 1) * nu].iter().copied())
            .chain(traj.w[j])
            .chain(traj.x_ref[j * nx..(j + 1) * nx].iter().copied())
            .chain(traj.tension[j * n..(j + 1) * n].iter().copied())
            // The payload, then the followers (Drone 1's position is in the state).
            .chain(bodies[0])
            .chain(bodies[2..].iter().flatten().copied())
            .chain(part(&traj.estimate, extras.estimate, j, nx).iter().copied())
            .chain(part(&traj.command, extras.command, j, nu).iter().copied())
            .chain(air.iter().flatten().copied())
            .chain(drag.iter().flatten().copied())
    })
}

/// An N-drone run's summary as `cargo xtask simulate` prints it (four lines, no final newline).
pub fn fleet_run_summary(result: &crate::fleet_scenario::FleetResult) -> String {
    let m = &result.run.metrics;
    let st = &result.run.solve_time;
    let flags = crate::fleet_scenario::flags_text(&m.flags).unwrap_or_else(|| "ok".to_string());
    format!(
        "{} with {} ({} drones, players {}): {} samples, linear closed-loop spectral radius {:.6} \
         (design loop: the controller on its design model)\n\
         pos_rmse_m {:.6}  swing_rmse_deg {:.6}  effort {:.6}  effort_delta {:.6}  formation_rmse_m {:.6}\n\
         tension min {:.6} N, max {:.6} N; flags: {flags}\n\
         control call: median {:.3} ms, p99 {:.3} ms, max {:.3} ms, {} over the {:.0} ms budget{}",
        result.scenario,
        result.controller,
        result.run.drones,
        crate::fleet_scenario::players_text(&result.players),
        m.flags.samples,
        result.spectral_radius,
        m.pos_rmse_m,
        m.swing_rmse_deg,
        m.effort,
        m.effort_delta,
        m.formation_rmse_m,
        m.min_tension_n,
        m.max_tension_n,
        st.median_s * 1e3,
        st.p99_s * 1e3,
        st.max_s * 1e3,
        st.over_budget,
        st.budget_s * 1e3,
        result
            .run
            .constraints
            .as_ref()
            .map(constraints_text)
            .unwrap_or_default()
    )
}

/// One run of a controller comparison: the controller's output name (`nash`, `nash_feedback`,
/// `lqr`), the run's metrics.json as written (so the table shows exactly the file's numbers) and
/// the samples the scenario asked for.
#[derive(Clone, Debug, PartialEq)]
pub struct ComparisonRun {
    /// The controller's output name (its subdirectory).
    pub controller: String,
    /// The run's metrics.json.
    pub metrics: serde_json::Value,
    /// The samples M of the scenario (a run that stopped early recorded fewer).
    pub planned_samples: usize,
}

impl ComparisonRun {
    /// The run's flags as metrics.json has them (`None` if the file has none).
    fn flags(&self) -> Option<crate::Flags> {
        serde_json::from_value(self.metrics.get("flags")?.clone()).ok()
    }
    /// Whether the run is flagged (diverged, slack, a controller failure, stopped early, or no
    /// flags in its metrics.json).
    pub fn flagged(&self) -> bool {
        self.flags().is_none_or(|f| !f.ok())
    }
    /// The samples the run recorded (0 when its metrics.json has no flags).
    pub fn samples(&self) -> usize {
        self.flags().map_or(0, |f| f.samples)
    }
    /// The run's status as the comparison states it: `complete, M samples`, or `FLAGGED: ` and
    /// the flags' summary (with times) and `K of M samples`.
    pub fn status(&self) -> String {
        match self.flags() {
            Some(f) if f.ok() => format!("complete, {} samples", f.samples),
            Some(f) => format!(
                "FLAGGED: {}; {} of {} samples",
                f.summary().unwrap_or_else(|| "flagged".into()),
                f.samples,
                self.planned_samples
            ),
            None => "FLAGGED: its metrics.json has no flags".into(),
        }
    }
}

/// The run the ratios divide by: the `lqr` run when there is one, so that every ratio has Table
/// 2's direction (controller / LQR), else the first run.
pub fn comparison_baseline(runs: &[ComparisonRun]) -> Option<&ComparisonRun> {
    runs.iter().find(|r| r.controller == "lqr").or(runs.first())
}

/// The plant-trim metrics' keys and row labels (present in two-drone scenario runs).
const PLANT_TRIM_ROWS: [(&str, &str); 2] = [
    (
        "formation_rmse_plant_trim_m",
        "Formation error against the plant's trim (m)",
    ),
    (
        "swing_rmse_plant_trim_deg",
        "RMSE of payload swing against the plant's trim (deg)",
    ),
];

/// The comparison's rows, as (metrics.json key, label): every [`crate::Metric`] in Table 2 order,
/// then the plant-trim metrics when the first run has them.
pub fn comparison_rows(runs: &[ComparisonRun]) -> Vec<(&'static str, &'static str)> {
    let mut rows: Vec<(&str, &str)> = crate::Metric::ALL
        .iter()
        .map(|m| (m.name(), m.description()))
        .collect();
    if let Some(first) = runs.first() {
        rows.extend(
            PLANT_TRIM_ROWS
                .iter()
                .filter(|(k, _)| first.metrics.get(k).is_some()),
        );
    }
    rows
}

/// The number under `key` in a run's metrics.json; NaN when absent or `null` (a run without
/// samples).
pub fn comparison_value(run: &ComparisonRun, key: &str) -> f64 {
    run.metrics
        .get(key)
        .and_then(serde_json::Value::as_f64)
        .unwrap_or(f64::NAN)
}

/// A value as the tables print it: four decimals (as the Table 2 report), `n/a` when not finite.
fn table_value(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.4}")
    } else {
        "n/a".into()
    }
}

/// The comparison table (markdown): a `Run` row with each run's status ([`ComparisonRun::status`]),
/// then one row per metric ([`comparison_rows`]); one column per run and after each run but the
/// baseline ([`comparison_baseline`]: lqr when present, Table 2's direction) its ratio to the
/// baseline (value / baseline's value; `n/a` when either is not finite or the baseline's is 0).
/// A note under the table names each flagged run and says its metrics cover only the samples it
/// recorded.
pub fn comparison_markdown(scenario: &str, runs: &[ComparisonRun]) -> String {
    let mut s = String::new();
    let base = comparison_baseline(runs);
    let base_name = base.map_or("", |r| r.controller.as_str());
    let _ = writeln!(
        s,
        "# {scenario}: controllers compared
"
    );
    let _ = writeln!(
        s,
        "Ratios are each controller's value over {base_name}'s ({}).\n",
        if base_name == "lqr" {
            "Table 2's direction: controller / LQR"
        } else {
            "no lqr run: the first run is the baseline"
        }
    );
    let mut head = String::from("| Metric | key |");
    let mut rule = String::from("|---|---|");
    let mut status = String::from("| Run | flags |");
    for r in runs {
        let _ = write!(head, " {} |", r.controller);
        rule.push_str("---:|");
        let _ = write!(status, " {} |", r.status());
        if r.controller != base_name {
            let _ = write!(head, " {} / {base_name} |", r.controller);
            rule.push_str("---:|");
            status.push_str(" |");
        }
    }
    let _ = writeln!(s, "{head}\n{rule}\n{status}");
    for (key, label) in comparison_rows(runs) {
        let mut line = format!("| {label} | `{key}` |");
        let b = base.map_or(f64::NAN, |r| comparison_value(r, key));
        for r in runs {
            let v = comparison_value(r, key);
            let _ = write!(line, " {} |", table_value(v));
            if r.controller != base_name {
                let ratio = v / b;
                if ratio.is_finite() {
                    let _ = write!(line, " {ratio:.3} |");
                } else {
                    line.push_str(" n/a |");
                }
            }
        }
        let _ = writeln!(s, "{line}");
    }
    for r in runs.iter().filter(|r| r.flagged()) {
        let _ = writeln!(
            s,
            "\n**{}'s run is flagged** ({}): its metrics cover the {} samples it recorded, not the \
             whole run, and are not comparable with a complete run's.",
            r.controller,
            r.status(),
            r.samples()
        );
    }
    let first = runs.first().map_or("", |r| r.controller.as_str());
    let _ = writeln!(
        s,
        "\nEach run's files are in its subdirectory (`{first}/metrics.json`, ...)."
    );
    s
}

/// The comparison as CSV, one row per metric and run:
/// `metric,controller,value,baseline,ratio_to_baseline,samples,flagged`, values with Rust's
/// shortest round-trip formatting (the metrics.json numbers exactly), empty for a missing or
/// non-finite value; `baseline` is [`comparison_baseline`]'s controller, `samples` the samples the
/// run recorded and `flagged` whether the run is flagged ([`ComparisonRun::flagged`]).
pub fn comparison_csv(runs: &[ComparisonRun]) -> String {
    let mut s =
        String::from("metric,controller,value,baseline,ratio_to_baseline,samples,flagged\n");
    let cell = |v: f64| {
        if v.is_finite() {
            format!("{v}")
        } else {
            String::new()
        }
    };
    let base = comparison_baseline(runs);
    let base_name = base.map_or("", |r| r.controller.as_str());
    for (key, _) in comparison_rows(runs) {
        let b = base.map_or(f64::NAN, |r| comparison_value(r, key));
        for r in runs {
            let v = comparison_value(r, key);
            let _ = writeln!(
                s,
                "{key},{},{},{base_name},{},{},{}",
                r.controller,
                cell(v),
                cell(v / b),
                r.samples(),
                r.flagged()
            );
        }
    }
    s
}

/// The run's set-up as `cargo xtask simulate` prints it before the runs (three lines, no final
/// newline): length and sampling, the disturbance with what each absent optional table means (an
/// absent table is its documented default, for `[disturbance.square]` and
/// `[disturbance.noise]` "none"; an empty table is the table with every field at its default,
/// the paper's values), and whether the plant differs from the design.
pub fn setup_text(scenario: &crate::Scenario) -> String {
    use crate::config::DisturbanceSpec;
    let d = NoiseDefaults::paper();
    let disturbance = match &scenario.disturbance {
        DisturbanceSpec::None => "none (kind = \"none\")".to_string(),
        DisturbanceSpec::Generated {
            axis,
            square,
            noise,
        } => {
            let square = match square {
                Some(s) => format!(
                    "square wave {} N, period {} s, duty {}, from {} s",
                    s.amplitude_n, s.period_s, s.duty, s.start_s
                ),
                None => format!(
                    "no square wave ([disturbance.square] absent; an empty table gives the paper's \
                     {} N, period {} s, duty {}, from {} s)",
                    d.square.amplitude_n, d.square.period_s, d.square.duty, d.square.start_s
                ),
            };
            let noise = match noise {
                Some(n) => format!("white noise sigma_n {} N, seed {}", n.sigma_n, n.seed),
                None => format!(
                    "no noise ([disturbance.noise] absent; an empty table gives the paper's \
                     sigma_n = {} N, seed {})",
                    d.noise.sigma_n, d.noise.seed
                ),
            };
            let axis = format!("{axis:?}").to_lowercase();
            format!("along {axis}: {square}; {noise}")
        }
        DisturbanceSpec::Csv { file } => format!("recorded, {}", file.display()),
    };
    let plant = match &scenario.plant {
        Some(p) if *p != scenario.design => {
            "differs from [design] (model mismatch): formation and swing are reported against \
             the design's trim (Table 2 keys) and the plant's own trim (*_plant_trim_* keys)"
        }
        _ => "= design ([plant] absent or equal)",
    };
    format!(
        "set-up: {}, {} s at f_s {} Hz ({} samples)\ndisturbance: {disturbance}\nplant: {plant}",
        scenario.name,
        scenario.duration_s,
        scenario.f_s(),
        scenario.samples()
    )
}

/// The defaults of an empty disturbance table (the paper's values).
struct NoiseDefaults {
    square: crate::config::SquareWaveSpec,
    noise: crate::config::NoiseSpec,
}

impl NoiseDefaults {
    fn paper() -> Self {
        Self {
            square: Default::default(),
            noise: Default::default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(controller: &str, pos: f64, flags: serde_json::Value) -> ComparisonRun {
        ComparisonRun {
            controller: controller.into(),
            metrics: serde_json::json!({"pos_rmse_m": pos, "flags": flags}),
            planned_samples: 400,
        }
    }

    fn complete() -> serde_json::Value {
        serde_json::json!({"completed": true, "samples": 400, "slack": null, "diverged": null,
            "controller_error": null})
    }

    /// The ratios divide by the lqr run wherever it is listed (Table 2's direction), a flagged
    /// run is marked in its status cell, in a note and in the CSV, and without an lqr run the
    /// first run is the baseline.
    #[test]
    fn comparisons_divide_by_the_lqr_and_mark_a_flagged_run() {
        let diverged = serde_json::json!({"completed": false, "samples": 23, "slack": null,
            "diverged": {"t_s": 0.46, "sample": 23, "reason": "phi2 out of bounds"},
            "controller_error": null});
        let runs = [run("lqr", 0.5, diverged), run("nash", 0.25, complete())];
        let md = comparison_markdown("s", &runs);
        assert!(
            md.contains("| Metric | key | lqr | nash | nash / lqr |"),
            "{md}"
        );
        assert!(md.contains("Table 2's direction: controller / LQR"), "{md}");
        let pos = md.lines().find(|l| l.contains("`pos_rmse_m`")).unwrap();
        assert!(pos.ends_with("| 0.5000 | 0.2500 | 0.500 |"), "{pos}");
        let status = md.lines().find(|l| l.starts_with("| Run |")).unwrap();
        assert!(
            status.contains(
                "| FLAGGED: diverged at t = 0.46 s (phi2 out of bounds); 23 of 400 samples |"
            ) && status.contains("| complete, 400 samples |"),
            "{status}"
        );
        assert!(
            md.contains("**lqr's run is flagged**") && md.contains("cover the 23 samples"),
            "{md}"
        );
        assert!(!md.contains("**nash's run is flagged**"), "{md}");
        let csv = comparison_csv(&runs);
        assert!(csv.contains("pos_rmse_m,lqr,0.5,lqr,1,23,true\n"), "{csv}");
        assert!(
            csv.contains("pos_rmse_m,nash,0.25,lqr,0.5,400,false\n"),
            "{csv}"
        );
        let runs = [
            run("nash", 0.25, complete()),
            run("nash_feedback", 0.5, complete()),
        ];
        let md = comparison_markdown("s", &runs);
        assert!(
            md.contains("| nash_feedback / nash |") && md.contains("the first run is the baseline"),
            "{md}"
        );
        assert!(!md.contains("is flagged"), "{md}");
    }
}
