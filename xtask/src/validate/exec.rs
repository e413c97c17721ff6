//! Executing a run list: designs once per distinct design (in parallel, shared through `Arc`), then
//! every run in parallel, results collected in run order (so the records do not depend on the thread
//! count), with a progress bar on stderr.

use super::backend::{self, Design, DesignInfo, DesignKey};
use super::spec::{PlannedRun, RunConfig, Spec, SpecError};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use rollnash_model::index::{CABLE_ANGLES, pos};
use rollnash_scenarios::{Metrics, Scenario, SimResult, SolveTimeStats};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::io::IsTerminal;
use std::sync::Arc;
use std::time::Instant;

/// The outcome class of a run (the first that applies, in this order).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// The design could not be computed (e.g. no stabilizing DARE solution, no Nash solution).
    DesignError,
    /// The run could not be set up (e.g. the plant has no trim).
    RunError,
    /// The controller failed during the run.
    ControllerError,
    /// The state diverged (non-finite, out of the simulation's bounds, model failure).
    Diverged,
    /// Fewer than M samples without any other flag (does not happen with the current simulator).
    Incomplete,
    /// Completed, but some sample had a cable tension <= 0.
    Slack,
    /// Completed without any flag.
    Ok,
}

/// JSON writes NaN as `null`; read it back as NaN.
fn f64_or_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// Quantities of the trajectory beyond the Table 2 metrics (NaN, written `null`, when no sample
/// was recorded).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Extra {
    /// |xi_Q1 - r| at the last recorded sample (m).
    #[serde(deserialize_with = "f64_or_null")]
    pub final_pos_error_m: f64,
    /// max_j |xi_Q1[j] - r[j]| (m).
    #[serde(deserialize_with = "f64_or_null")]
    pub max_pos_error_m: f64,
    /// max_j of the largest cable-angle deviation from the design trim (deg).
    #[serde(deserialize_with = "f64_or_null")]
    pub max_swing_deg: f64,
    /// Largest cable-angle deviation at the last recorded sample (deg).
    #[serde(deserialize_with = "f64_or_null")]
    pub final_swing_deg: f64,
}

/// Wall-clock data (machine dependent; excluded when runs are compared).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Timing {
    /// Wall time of the run (s), set-up and simulation.
    pub run_s: f64,
    /// Wall time of computing the run's design (s; shared with the other runs of the design).
    pub design_s: f64,
    /// Per-sample control-call times against the 1/f_s budget.
    pub solve: Option<SolveTimeStats>,
}

/// One line of runs.jsonl.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// Run id (position in the spec's run list).
    pub id: usize,
    /// Canonical configuration key.
    pub key: String,
    /// Blocks containing the configuration.
    pub blocks: Vec<String>,
    /// Axis values.
    pub config: RunConfig,
    /// Outcome class.
    pub status: Status,
    /// Design ok, completed, no divergence, no controller failure (slack allowed: see `status`).
    pub stable: bool,
    /// The design or set-up error, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Table 2 metrics and the flags with their times (absent on design or set-up errors).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub metrics: Option<Metrics>,
    /// Further trajectory statistics.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extra: Option<Extra>,
    /// Design statistics.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub design: Option<DesignInfo>,
    /// Wall-clock data.
    pub timing: Timing,
}

impl Record {
    /// The record as one JSON line.
    pub fn to_line(&self) -> String {
        // Serializing plain data with string keys cannot fail.
        serde_json::to_string(self).unwrap_or_default()
    }

    #[cfg(test)]
    /// The record without its wall-clock data, as JSON (for bit-exact comparisons: serde_json
    /// writes the shortest representation that round-trips, so equal text means equal bits).
    pub fn deterministic_line(&self) -> String {
        let mut r = self.clone();
        r.timing = Timing::default();
        r.to_line()
    }
}

fn status_of(m: &Metrics) -> Status {
    let f = &m.flags;
    if f.controller_error.is_some() {
        Status::ControllerError
    } else if f.diverged.is_some() {
        Status::Diverged
    } else if !f.completed {
        Status::Incomplete
    } else if f.slack.is_some() {
        Status::Slack
    } else {
        Status::Ok
    }
}

fn extra_of(r: &SimResult) -> Extra {
    let t = &r.trajectory;
    let mut e = Extra {
        final_pos_error_m: f64::NAN,
        max_pos_error_m: f64::NAN,
        max_swing_deg: f64::NAN,
        final_swing_deg: f64::NAN,
    };
    for j in 0..t.len() {
        let b = &t.bodies[j];
        let xr = &t.x_ref[j];
        let d = (0..3)
            .map(|i| (b.drone1[i] - xr[pos(i)]).powi(2))
            .sum::<f64>()
            .sqrt();
        let s = CABLE_ANGLES
            .iter()
            .map(|&c| {
                (t.x[j][pos(c)] - r.design.x_trim[pos(c)])
                    .to_degrees()
                    .abs()
            })
            .fold(0.0, f64::max);
        // NaN-propagating max: a NaN sample makes the statistic NaN rather than vanish.
        let nan_max = |acc: f64, v: f64| {
            if j > 0 && acc.is_nan() {
                acc
            } else if j == 0 || v.is_nan() {
                v
            } else {
                acc.max(v)
            }
        };
        e.max_pos_error_m = nan_max(e.max_pos_error_m, d);
        e.max_swing_deg = nan_max(e.max_swing_deg, s);
        e.final_pos_error_m = d;
        e.final_swing_deg = s;
    }
    e
}

fn record_of(
    p: &PlannedRun,
    design: &DesignResult,
    out: Result<SimResult, String>,
    run_s: f64,
) -> Record {
    let mut rec = Record {
        id: p.id,
        key: p.key.clone(),
        blocks: p.blocks.clone(),
        config: p.config.clone(),
        status: Status::DesignError,
        stable: false,
        error: None,
        metrics: None,
        extra: None,
        design: None,
        timing: Timing {
            run_s,
            design_s: design.wall_s,
            solve: None,
        },
    };
    let d = match &design.design {
        Ok(d) => d,
        Err(e) => {
            rec.error = Some(format!("design: {e}"));
            return rec;
        }
    };
    rec.design = Some(backend::design_info(d));
    match out {
        Err(e) => {
            rec.status = Status::RunError;
            rec.error = Some(e);
        }
        Ok(r) => {
            rec.status = status_of(&r.metrics);
            rec.stable = matches!(rec.status, Status::Ok | Status::Slack);
            rec.extra = Some(extra_of(&r));
            rec.timing.solve = Some(r.solve_time.clone());
            rec.metrics = Some(r.metrics);
        }
    }
    rec
}

struct DesignResult {
    design: Result<Arc<Design>, String>,
    wall_s: f64,
}

fn progress_bar(len: u64, msg: &'static str, show: bool) -> ProgressBar {
    let draw = show
        && std::io::stderr().is_terminal()
        && std::env::var("CI")
            .map(|v| v != "true" && v != "1")
            .unwrap_or(true);
    let pb = if draw {
        ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    if let Ok(style) = ProgressStyle::with_template(
        "{msg:>8} [{elapsed_precise}] {wide_bar} {pos}/{len} ({per_sec}, ETA {eta})",
    ) {
        pb.set_style(style);
    }
    pb.set_message(msg);
    pb
}

/// Statistics of an execution.
#[derive(Clone, Debug, Default)]
pub struct ExecStats {
    /// Distinct designs computed.
    pub designs: usize,
    /// Wall time of the design phase (s).
    pub design_s: f64,
    /// Wall time of the run phase (s).
    pub run_s: f64,
    /// CPU time each worker thread spent in the run phase (s; empty where the OS does not report
    /// per-thread CPU time). Their sum over their maximum is the speed-up the run phase would have
    /// on idle cores (load balance and serial parts included, memory contention not).
    pub worker_cpu_s: Vec<f64>,
}

/// CPU time of the calling thread (s), from /proc/thread-self/schedstat (Linux); None elsewhere.
fn thread_cpu_s() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

/// The CPU time of every thread of the current rayon pool.
fn pool_cpu_s() -> Option<Vec<f64>> {
    rayon::broadcast(|_| thread_cpu_s()).into_iter().collect()
}

/// Builds every run's scenario (so that a bad combination fails before any run), computes each
/// distinct design once, runs everything on the current rayon pool and returns the records in the
/// order of `runs`.
pub fn execute(
    spec: &Spec,
    runs: &[PlannedRun],
    show_progress: bool,
) -> Result<(Vec<Record>, ExecStats), SpecError> {
    let bases = backend::load_scenarios(spec)?;
    let mut scenarios: Vec<Scenario> = Vec::with_capacity(runs.len());
    for p in runs {
        let s =
            backend::scenario_for(spec, &bases, &p.config).map_err(|reason| SpecError::Field {
                origin: String::new(),
                field: format!("block \"{}\"", p.blocks.first().map_or("", String::as_str)),
                context: format!(" (run {}, {})", p.id, p.key),
                reason,
            })?;
        scenarios.push(s);
    }
    // Distinct designs in first-use order (the order does not matter for the results).
    let mut keys: Vec<DesignKey> = Vec::new();
    let mut first_use: HashMap<DesignKey, usize> = HashMap::new();
    let mut run_design: Vec<usize> = Vec::with_capacity(runs.len());
    for (i, s) in scenarios.iter().enumerate() {
        let k = backend::design_key(s);
        let idx = *first_use.entry(k.clone()).or_insert_with(|| {
            keys.push(k);
            i
        });
        run_design.push(idx);
    }
    let mut stats = ExecStats {
        designs: keys.len(),
        ..ExecStats::default()
    };
    let t0 = Instant::now();
    let design_runs: Vec<usize> = {
        let mut v: Vec<usize> = first_use.values().copied().collect();
        v.sort_unstable();
        v
    };
    let pb = progress_bar(design_runs.len() as u64, "designs", show_progress);
    let computed: Vec<(usize, DesignResult)> = design_runs
        .par_iter()
        .map(|&i| {
            let t = Instant::now();
            let design = backend::design_for(&scenarios[i]).map(Arc::new);
            pb.inc(1);
            (
                i,
                DesignResult {
                    design,
                    wall_s: t.elapsed().as_secs_f64(),
                },
            )
        })
        .collect();
    pb.finish_and_clear();
    stats.design_s = t0.elapsed().as_secs_f64();
    let designs: HashMap<usize, DesignResult> = computed.into_iter().collect();

    let cpu0 = pool_cpu_s();
    let t1 = Instant::now();
    let pb = progress_bar(runs.len() as u64, "runs", show_progress);
    let records: Vec<Record> = runs
        .par_iter()
        .zip(scenarios.par_iter())
        .zip(run_design.par_iter())
        .map(|((p, s), di)| {
            let t = Instant::now();
            // Every run's design index is a key of `designs` by construction.
            let rec = match designs.get(di) {
                Some(d) => {
                    let out = match &d.design {
                        Ok(design) => backend::run(s, design),
                        Err(_) => Err(String::new()),
                    };
                    record_of(p, d, out, t.elapsed().as_secs_f64())
                }
                None => record_of(
                    p,
                    &DesignResult {
                        design: Err("internal: design missing".into()),
                        wall_s: 0.0,
                    },
                    Err(String::new()),
                    0.0,
                ),
            };
            pb.inc(1);
            rec
        })
        .collect();
    pb.finish_and_clear();
    stats.run_s = t1.elapsed().as_secs_f64();
    if let (Some(a), Some(b)) = (cpu0, pool_cpu_s()) {
        stats.worker_cpu_s = b.iter().zip(&a).map(|(b, a)| b - a).collect();
    }
    Ok((records, stats))
}

/// Why a record read back (by `validate merge`) is impossible: the dotted field and the reason.
pub type RecordProblem = (String, String);

fn status_name(s: Status) -> String {
    serde_json::to_value(s)
        .ok()
        .and_then(|v| v.as_str().map(String::from))
        .unwrap_or_default()
}

impl Record {
    /// Checks that the record could have been written by a run: the status agrees with the
    /// flags and the fields present, RMS values and efforts are >= 0, tensions are consistent with
    /// the slack flag, sample counts agree, and a `null` (NaN) metric appears only in a run that
    /// stopped (divergence, controller failure) or recorded no sample, which explains it.
    pub fn check(&self) -> Result<(), RecordProblem> {
        let bad = |f: &str, why: String| Err((f.to_string(), why));
        let st = status_name(self.status);
        let setup_error = matches!(self.status, Status::DesignError | Status::RunError);
        if self.stable != matches!(self.status, Status::Ok | Status::Slack) {
            return bad(
                "stable",
                format!("{} contradicts status `{st}`", self.stable),
            );
        }
        if setup_error {
            if self.metrics.is_some() {
                return bad(
                    "metrics",
                    format!("present, but status `{st}` means the run did not start"),
                );
            }
            if self.error.is_none() {
                return bad(
                    "error",
                    format!("missing: status `{st}` needs the error text"),
                );
            }
        }
        if self.status == Status::DesignError && self.design.is_some() {
            return bad("design", "present, but the status is `design_error`".into());
        }
        for (f, v) in [
            ("timing.run_s", self.timing.run_s),
            ("timing.design_s", self.timing.design_s),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(
                    f,
                    format!(
                        "{} is impossible (a wall time is finite and >= 0)",
                        super::limits::num(v)
                    ),
                );
            }
        }
        if let Some(d) = &self.design
            && d.spectral_radius < 0.0
        {
            return bad(
                "design.spectral_radius",
                format!(
                    "{} is impossible (a spectral radius is >= 0)",
                    super::limits::num(d.spectral_radius)
                ),
            );
        }
        let Some(m) = &self.metrics else {
            if !setup_error {
                return bad("metrics", format!("missing for status `{st}`"));
            }
            return Ok(());
        };
        let f = &m.flags;
        let want = status_of(m);
        if want != self.status {
            return bad(
                "status",
                format!(
                    "`{st}` contradicts metrics.flags, which give `{}`",
                    status_name(want)
                ),
            );
        }
        let stopped = f.diverged.is_some() || f.controller_error.is_some() || f.samples == 0;
        if f.completed && f.samples == 0 {
            return bad("metrics.flags.completed", "true with 0 samples".into());
        }
        let events = [
            ("diverged", &f.diverged),
            ("controller_error", &f.controller_error),
        ];
        for (name, e) in events {
            if let Some(e) = e {
                if e.sample > f.samples {
                    return bad(
                        &format!("metrics.flags.{name}.sample"),
                        format!("{} is past the {} recorded samples", e.sample, f.samples),
                    );
                }
                if !(e.t_s.is_finite() && e.t_s >= 0.0) {
                    return bad(
                        &format!("metrics.flags.{name}.t_s"),
                        format!(
                            "{} is impossible (a time is finite and >= 0)",
                            super::limits::num(e.t_s)
                        ),
                    );
                }
            }
        }
        if let Some(s) = &f.slack
            && (s.count == 0 || s.count > f.samples || s.first_sample >= f.samples)
        {
            return bad(
                "metrics.flags.slack",
                format!(
                    "count {} from sample {} does not fit the {} recorded samples",
                    s.count, s.first_sample, f.samples
                ),
            );
        }
        let explained = |field: &str, v: f64| -> Result<(), RecordProblem> {
            if v.is_nan() && !stopped {
                return Err((
                    field.to_string(),
                    format!(
                        "null (NaN) in a run with status `{st}` and {} samples: only a run that stopped (diverged, controller error) or has no sample may have one",
                        f.samples
                    ),
                ));
            }
            Ok(())
        };
        for (name, v) in [
            ("pos_rmse_m", m.pos_rmse_m),
            ("swing_rmse_deg", m.swing_rmse_deg),
            ("formation_rmse_m", m.formation_rmse_m),
            ("effort", m.effort),
            ("effort_delta", m.effort_delta),
        ] {
            let field = format!("metrics.{name}");
            if v < 0.0 {
                return bad(
                    &field,
                    format!(
                        "{} is impossible (an RMS value is >= 0)",
                        super::limits::num(v)
                    ),
                );
            }
            explained(&field, v)?;
        }
        explained("metrics.min_tension_n", m.min_tension_n)?;
        explained("metrics.max_tension_n", m.max_tension_n)?;
        if m.min_tension_n > m.max_tension_n {
            return bad(
                "metrics.min_tension_n",
                format!(
                    "{} is above max_tension_n = {}",
                    super::limits::num(m.min_tension_n),
                    super::limits::num(m.max_tension_n)
                ),
            );
        }
        if m.min_tension_n.is_finite() && (m.min_tension_n <= 0.0) != f.slack.is_some() {
            return bad(
                "metrics.min_tension_n",
                format!(
                    "{} N contradicts metrics.flags.slack ({}): a tension <= 0 is exactly a slack sample",
                    super::limits::num(m.min_tension_n),
                    if f.slack.is_some() { "set" } else { "absent" }
                ),
            );
        }
        if let Some(e) = &self.extra {
            for (name, v) in [
                ("final_pos_error_m", e.final_pos_error_m),
                ("max_pos_error_m", e.max_pos_error_m),
                ("max_swing_deg", e.max_swing_deg),
                ("final_swing_deg", e.final_swing_deg),
            ] {
                let field = format!("extra.{name}");
                if v < 0.0 {
                    return bad(
                        &field,
                        format!(
                            "{} is impossible (a distance or angle magnitude is >= 0)",
                            super::limits::num(v)
                        ),
                    );
                }
                explained(&field, v)?;
            }
        }
        Ok(())
    }
}
