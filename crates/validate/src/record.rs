//! One line of runs.jsonl: a run's configuration, outcome, metrics and timing, and the check that
//! a record read back (by a merge) could have been written by a run.

use crate::backend::DesignInfo;
use crate::limits::num;
use crate::spec::RunConfig;
use rollnash_model::FleetLayout;
use rollnash_scenarios::fleet_sim::Trajectory;
use rollnash_scenarios::{Metric, Metrics, SolveTimeStats};
use serde::{Deserialize, Serialize};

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
/// was recorded). With N drones: Drone 1's position error, and the swing over all 2N cable angles.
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

    /// The record without its wall-clock data, as JSON (for bit-exact comparisons: serde_json
    /// writes the shortest representation that round-trips, so equal text means equal bits).
    pub fn deterministic_line(&self) -> String {
        let mut r = self.clone();
        r.timing = Timing::default();
        r.to_line()
    }
}

pub(crate) fn status_of(m: &Metrics) -> Status {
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

/// [`Extra`] of a run of N drones: Drone 1's distance to its reference, and the largest deviation
/// of the 2N cable angles (alpha_j, beta_j) from the reference's (the design trim `trim_x`'s, or a
/// scheduled formation's: both are in `x_ref`, so `trim_x` only sizes the check).
pub(crate) fn extra_of(t: &Trajectory, trim_x: &[f64]) -> Extra {
    let lay = FleetLayout::new(t.drones);
    let nx = lay.nx();
    // State index of every cable angle: coordinate c sits at state 2c.
    let angles: Vec<usize> = (0..t.drones)
        .flat_map(|d| {
            let c = lay.cable(d);
            [2 * c, 2 * (c + 1)]
        })
        .collect();
    // A trajectory whose buffers do not have the layout's sizes gives NaN, not a panic.
    let whole = t.x.len() == t.len() * nx
        && t.x_ref.len() == t.len() * nx
        && t.bodies.len() == t.len() * (t.drones + 1)
        && trim_x.len() == nx;
    extra_from(
        if whole { t.len() } else { 0 },
        |j| {
            // bodies: payload, then Drone 1..N; x_ref: Drone 1's position at states 0, 2, 4.
            let b = &t.bodies[j * (t.drones + 1) + 1];
            let xr = &t.x_ref[j * nx..(j + 1) * nx];
            (0..3)
                .map(|i| (b[i] - xr[2 * i]).powi(2))
                .sum::<f64>()
                .sqrt()
        },
        |j| {
            let x = &t.x[j * nx..(j + 1) * nx];
            let xr = &t.x_ref[j * nx..(j + 1) * nx];
            angles
                .iter()
                .map(|&i| (x[i] - xr[i]).to_degrees().abs())
                .fold(0.0, f64::max)
        },
    )
}

/// The extra statistics over `len` samples from the position error `pos_err(j)` and the largest
/// swing `swing(j)` of sample j.
fn extra_from(len: usize, pos_err: impl Fn(usize) -> f64, swing: impl Fn(usize) -> f64) -> Extra {
    let mut e = Extra {
        final_pos_error_m: f64::NAN,
        max_pos_error_m: f64::NAN,
        max_swing_deg: f64::NAN,
        final_swing_deg: f64::NAN,
    };
    for j in 0..len {
        let (d, s) = (pos_err(j), swing(j));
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

/// The order in which [`Record::check`] examines the metrics (it reports the first problem): the
/// RMS values in the summary's column order, then the tensions. A test keeps it a permutation of
/// [`Metric::ALL`], so that no metric goes unchecked.
const CHECK_ORDER: [Metric; 7] = [
    Metric::PosRmse,
    Metric::SwingRmse,
    Metric::FormationRmse,
    Metric::Effort,
    Metric::EffortDelta,
    Metric::MinTension,
    Metric::MaxTension,
];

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
                    format!("{} is impossible (a wall time is finite and >= 0)", num(v)),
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
                    num(d.spectral_radius)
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
                        format!("{} is impossible (a time is finite and >= 0)", num(e.t_s)),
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
        for metric in CHECK_ORDER {
            let field = format!("metrics.{metric}");
            let v = metric.value(m);
            if metric.is_rms() && v < 0.0 {
                return bad(
                    &field,
                    format!("{} is impossible (an RMS value is >= 0)", num(v)),
                );
            }
            explained(&field, v)?;
        }
        if m.min_tension_n > m.max_tension_n {
            return bad(
                "metrics.min_tension_n",
                format!(
                    "{} is above max_tension_n = {}",
                    num(m.min_tension_n),
                    num(m.max_tension_n)
                ),
            );
        }
        if m.min_tension_n.is_finite() && (m.min_tension_n <= 0.0) != f.slack.is_some() {
            return bad(
                "metrics.min_tension_n",
                format!(
                    "{} N contradicts metrics.flags.slack ({}): a tension <= 0 is exactly a slack sample",
                    num(m.min_tension_n),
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
                            num(v)
                        ),
                    );
                }
                explained(&field, v)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_order_covers_every_metric_once() {
        let mut a = CHECK_ORDER.to_vec();
        let mut b = Metric::ALL.to_vec();
        a.sort();
        b.sort();
        assert_eq!(a, b);
    }
}
