//! Table 2 metrics (conventions, "Metrics"), over the recorded control samples j = 0..M-1 (the state
//! x[j] at which u[j] is computed), and the failure flags of a run.
//!
//! With M the number of recorded samples, N the drones, r[j] Drone 1's reference position, a_ref[j]
//! the reference's cable angles (the design trim's, or a scheduled formation's), u_eq the design
//! trim input, d_k = xi_Qk - xi_Q1 at the design trim:
//! - pos_rmse_m = sqrt(1/M sum_j |xi_Q1[j] - r[j]|^2) (3-D);
//! - swing_rmse_deg = sqrt(1/(2NM) sum_j sum_{a in alpha_k, beta_k} (a[j] - a_ref[j])^2), degrees
//!   (for two drones the four angles alpha1, beta1, alpha2, beta2);
//! - effort = sqrt(1/M sum_j |u[j]|^2) (all 4N inputs, trim included);
//! - effort_delta = sqrt(1/M sum_j |u[j] - u_eq|^2);
//! - formation_rmse_m = sqrt(1/((N-1)M) sum_j sum_{k >= 2} |(xi_Qk[j] - xi_Q1[j]) - d_k|^2);
//! - min_tension_n, max_tension_n: the extremes of T_1[j], ..., T_N[j] over the samples.
//!
//! Each sum runs over the samples in order, each sample's terms in the order written (axes x, y,
//! z; cables 1..N; inputs in drone order), and the mean is the sum times 1/M: one order for every
//! run, so that two runs of the same samples give the same bits.
//!
//! Under plant mismatch (`[plant]` differs from `[design]`) the plant settles at its own trim, not
//! the design's: with 1.5 m cables in the plant the trim separation is 2.12 m against the
//! design's 1.41 m, so `formation_rmse_m` then mostly measures the mismatch itself. The
//! [`PlantTrimMetrics`] measure the same two quantities against the plant's trim
//! (d_trim and the cable angles of the plant's trim at the scenario's beta):
//! - formation_rmse_plant_trim_m = sqrt(1/M sum_j |(xi_Q2[j] - xi_Q1[j]) - d_trim,plant|^2);
//! - swing_rmse_plant_trim_deg = sqrt(1/(4M) sum_j sum_a (a[j] - a_eq,plant)^2), degrees.
//!
//! With the plant equal to the design they equal `formation_rmse_m` and `swing_rmse_deg` bit for
//! bit (the same sums over the same trim). The Table 2 keys keep their meaning (design trim).
//!
//! If a run stopped early (divergence, controller error), the metrics cover the samples recorded
//! before the stop and [`Flags::completed`] is false. With no sample at all the metrics are NaN
//! (serialized as JSON `null`).
//!
//! [`Metric`] names each number of [`Metrics`]: its metrics.json key, unit and description, and
//! reads it; every table, CSV column, plot and comparison that picks a metric by name goes through
//! it.

use crate::trajectory::Trajectory;
pub use crate::trajectory::{EventFlag, Flags, SlackFlag};
use rollnash_model::FleetLayout;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

fn f64_or_null<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// The Table 2 metrics of one run (field names as in metrics.json).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// RMSE of Drone 1's 3-D position against the reference (m).
    #[serde(deserialize_with = "f64_or_null")]
    pub pos_rmse_m: f64,
    /// RMS deviation of the four cable angles from the trim (deg).
    #[serde(deserialize_with = "f64_or_null")]
    pub swing_rmse_deg: f64,
    /// RMS norm of the full input u (trim included; N and N m mixed, as in the paper's Table 2).
    #[serde(deserialize_with = "f64_or_null")]
    pub effort: f64,
    /// RMS norm of u - u_eq.
    #[serde(deserialize_with = "f64_or_null")]
    pub effort_delta: f64,
    /// RMSE of Drone 2's position relative to Drone 1 against the trim relative position (m).
    #[serde(deserialize_with = "f64_or_null")]
    pub formation_rmse_m: f64,
    /// Smallest cable tension over the samples and both cables (N).
    #[serde(deserialize_with = "f64_or_null")]
    pub min_tension_n: f64,
    /// Largest cable tension over the samples and both cables (N).
    #[serde(deserialize_with = "f64_or_null")]
    pub max_tension_n: f64,
    /// Failure flags.
    pub flags: Flags,
}

/// One number of [`Metrics`], by name: the one metric type of the workspace (Table 2, the golden
/// comparison, the validation summary, its CSV columns and plots all use it).
///
/// Serialized (serde) and parsed ([`FromStr`](std::str::FromStr)) by its metrics.json key
/// [`Metric::name`]; [`Display`](std::fmt::Display) writes the same name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[non_exhaustive]
pub enum Metric {
    /// [`Metrics::pos_rmse_m`]: RMSE of Drone 1's 3-D position against the reference (m).
    PosRmse,
    /// [`Metrics::swing_rmse_deg`]: RMS deviation of the four cable angles from the trim (deg).
    SwingRmse,
    /// [`Metrics::effort`]: RMS norm of the full input u, trim included.
    Effort,
    /// [`Metrics::effort_delta`]: RMS norm of u - u_eq.
    EffortDelta,
    /// [`Metrics::formation_rmse_m`]: RMSE of Drone 2's position relative to Drone 1 against the
    /// trim relative position (m).
    FormationRmse,
    /// [`Metrics::min_tension_n`]: smallest cable tension over the samples and both cables (N).
    MinTension,
    /// [`Metrics::max_tension_n`]: largest cable tension over the samples and both cables (N).
    MaxTension,
}

impl Metric {
    /// Every metric, in the field order of [`Metrics`] (and of metrics.json).
    pub const ALL: &'static [Metric] = &[
        Metric::PosRmse,
        Metric::SwingRmse,
        Metric::Effort,
        Metric::EffortDelta,
        Metric::FormationRmse,
        Metric::MinTension,
        Metric::MaxTension,
    ];

    /// The metric's key in metrics.json (the field name in [`Metrics`]), e.g. `"pos_rmse_m"`.
    pub fn name(self) -> &'static str {
        match self {
            Metric::PosRmse => "pos_rmse_m",
            Metric::SwingRmse => "swing_rmse_deg",
            Metric::Effort => "effort",
            Metric::EffortDelta => "effort_delta",
            Metric::FormationRmse => "formation_rmse_m",
            Metric::MinTension => "min_tension_n",
            Metric::MaxTension => "max_tension_n",
        }
    }

    /// The unit (`"m"`, `"deg"`, `"N"`); empty for the efforts, which mix N and N m (as the
    /// paper's "norm of u" does).
    pub fn unit(self) -> &'static str {
        match self {
            Metric::PosRmse | Metric::FormationRmse => "m",
            Metric::SwingRmse => "deg",
            Metric::Effort | Metric::EffortDelta => "",
            Metric::MinTension | Metric::MaxTension => "N",
        }
    }

    /// What the metric is, as the Table 2 report labels its row (the paper's row label for the
    /// four metrics the paper prints), unit included where there is one.
    pub fn description(self) -> &'static str {
        match self {
            Metric::PosRmse => "RMSE of Drone 1 position (m)",
            Metric::SwingRmse => "RMSE of payload swing angle (deg)",
            Metric::Effort => "Control effort (norm of u)",
            Metric::EffortDelta => "Control effort about the trim (norm of u - u_eq)",
            Metric::FormationRmse => "Formation maintenance error (m)",
            Metric::MinTension => "Smallest cable tension (N)",
            Metric::MaxTension => "Largest cable tension (N)",
        }
    }

    /// True for the root-mean-square metrics, which are >= 0 by construction (NaN aside); false for
    /// the tension extremes, which are <= 0 on a slack cable.
    pub fn is_rms(self) -> bool {
        !matches!(self, Metric::MinTension | Metric::MaxTension)
    }

    /// The metric's value in `m`.
    pub fn value(self, m: &Metrics) -> f64 {
        match self {
            Metric::PosRmse => m.pos_rmse_m,
            Metric::SwingRmse => m.swing_rmse_deg,
            Metric::Effort => m.effort,
            Metric::EffortDelta => m.effort_delta,
            Metric::FormationRmse => m.formation_rmse_m,
            Metric::MinTension => m.min_tension_n,
            Metric::MaxTension => m.max_tension_n,
        }
    }
}

/// A name that is not the [`Metric::name`] of any metric.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown metric `{0}`: expected one of {names}", names = metric_names())]
pub struct UnknownMetric(pub String);

/// The valid names, comma separated (for [`UnknownMetric`]'s message).
fn metric_names() -> String {
    Metric::ALL
        .iter()
        .map(|m| m.name())
        .collect::<Vec<_>>()
        .join(", ")
}

impl std::str::FromStr for Metric {
    type Err = UnknownMetric;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Metric::ALL
            .iter()
            .copied()
            .find(|m| m.name() == s)
            .ok_or_else(|| UnknownMetric(s.to_string()))
    }
}

impl std::fmt::Display for Metric {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl Serialize for Metric {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for Metric {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        name.parse().map_err(serde::de::Error::custom)
    }
}

/// Formation and swing of a run against the plant's own trim (module docs): the mismatch-aware
/// companions of [`Metrics::formation_rmse_m`] and [`Metrics::swing_rmse_deg`], written to
/// metrics.json beside them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlantTrimMetrics {
    /// RMSE of Drone 2's position relative to Drone 1 against the plant trim's relative
    /// position (m).
    #[serde(deserialize_with = "f64_or_null")]
    pub formation_rmse_plant_trim_m: f64,
    /// RMS deviation of the four cable angles from the plant trim's angles (deg).
    #[serde(deserialize_with = "f64_or_null")]
    pub swing_rmse_plant_trim_deg: f64,
}

/// The running sums of the metrics over a run's samples: the one implementation of the formulas
/// (module docs), which the closed loop feeds sample by sample and [`compute_metrics`] feeds from a
/// recorded trajectory, so both give the same bits.
#[derive(Clone, Debug)]
pub(crate) struct MetricSums {
    drones: usize,
    samples: usize,
    pos: f64,
    swing: f64,
    effort: f64,
    effort_delta: f64,
    formation: f64,
    t_min: f64,
    t_max: f64,
}

/// One recorded sample, in the order of [`rollnash_model::FleetLayout`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct Sample<'a> {
    /// The state x[j].
    pub x: &'a [f64],
    /// The reference x_ref[j] (Drone 1's position and the cable angles are measured against it).
    pub x_ref: &'a [f64],
    /// The input u[j].
    pub u: &'a [f64],
    /// The cable tensions.
    pub tensions: &'a [f64],
    /// Drone 1..N's positions.
    pub drones: &'a [[f64; 3]],
}

/// Adds to `s`, term by term, (a - a_ref)^2 in degrees^2 over the 2N cable angles (cable 1's
/// alpha, beta, then cable 2's, ...: for two drones the order of
/// `rollnash_model::index::CABLE_ANGLES`). Each term goes into the running sum itself, not into a
/// per-sample subtotal: the order of the paper pipeline's sums, whose bits Table 2 holds.
fn add_swing(s: &mut f64, x: &[f64], angle_ref: &[f64], lay: &FleetLayout) {
    for j in 0..lay.drones() {
        let c = lay.cable(j);
        // Past the end of the state no later cable has terms either: a hand-built trajectory with
        // an absurd drone count costs the state's length, not N.
        if x.get(2 * c).is_none() {
            break;
        }
        for a in [c, c + 1] {
            if let (Some(xa), Some(ra)) = (x.get(2 * a), angle_ref.get(2 * a)) {
                let e = (xa - ra).to_degrees();
                *s += e * e;
            }
        }
    }
}

/// Adds to `s`, term by term (as [`add_swing`]), |(xi_Qj - xi_Q1) - offset_j|^2 over the followers
/// and the axes.
fn add_formation(s: &mut f64, drones: &[[f64; 3]], offsets: &[[f64; 3]]) {
    for (d, o) in drones.iter().zip(offsets).skip(1) {
        for i in 0..3 {
            let f = (d[i] - drones[0][i]) - o[i];
            *s += f * f;
        }
    }
}

impl MetricSums {
    /// No sample yet.
    pub(crate) fn new(drones: usize) -> Self {
        Self {
            drones,
            samples: 0,
            pos: 0.0,
            swing: 0.0,
            effort: 0.0,
            effort_delta: 0.0,
            formation: 0.0,
            t_min: f64::INFINITY,
            t_max: f64::NEG_INFINITY,
        }
    }

    /// Adds sample `s`, with `u_trim` the trim input the effort is measured about and `offsets`
    /// the followers' positions relative to Drone 1 the formation is measured against.
    pub(crate) fn add(&mut self, s: Sample<'_>, u_trim: &[f64], offsets: &[[f64; 3]]) {
        let lay = FleetLayout::new(self.drones);
        if let (Some(d1), Some(r)) = (s.drones.first(), s.x_ref.get(..5)) {
            for i in 0..3 {
                let e = d1[i] - r[2 * i];
                self.pos += e * e;
            }
        }
        add_swing(&mut self.swing, s.x, s.x_ref, &lay);
        for (&uk, &ek) in s.u.iter().zip(u_trim) {
            self.effort += uk * uk;
            let d = uk - ek;
            self.effort_delta += d * d;
        }
        add_formation(&mut self.formation, s.drones, offsets);
        for &t in s.tensions {
            self.t_min = self.t_min.min(t);
            self.t_max = self.t_max.max(t);
        }
        self.samples += 1;
    }

    /// The metrics of the samples added, with `flags`; NaN without a sample.
    pub(crate) fn finish(&self, flags: Flags) -> Metrics {
        let mean = inv_len(self.samples);
        let (t_min, t_max) = if self.samples == 0 {
            (f64::NAN, f64::NAN)
        } else {
            (self.t_min, self.t_max)
        };
        let n = self.drones as f64;
        Metrics {
            pos_rmse_m: (self.pos * mean).sqrt(),
            swing_rmse_deg: (self.swing * mean / (2.0 * n)).sqrt(),
            effort: (self.effort * mean).sqrt(),
            effort_delta: (self.effort_delta * mean).sqrt(),
            formation_rmse_m: (self.formation * mean / (n - 1.0)).sqrt(),
            min_tension_n: t_min,
            max_tension_n: t_max,
            flags,
        }
    }
}

/// 1/M, NaN without samples.
fn inv_len(m: usize) -> f64 {
    match m {
        0 => f64::NAN,
        m => 1.0 / m as f64,
    }
}

/// Formation and swing of `traj` against a plant's own trim (module docs): `x_trim` its trim
/// state, `offsets` the drones' positions relative to Drone 1 at that trim (Drone 1's first).
pub fn compute_plant_trim_metrics(
    traj: &Trajectory,
    x_trim: &[f64],
    offsets: &[[f64; 3]],
) -> PlantTrimMetrics {
    let lay = FleetLayout::new(traj.drones);
    let (mut formation, mut swing) = (0.0, 0.0);
    for j in 0..traj.len() {
        add_formation(
            &mut formation,
            traj.body_positions(j).get(1..).unwrap_or(&[]),
            offsets,
        );
        add_swing(&mut swing, traj.state(j), x_trim, &lay);
    }
    let mean = inv_len(traj.len());
    let n = traj.drones as f64;
    PlantTrimMetrics {
        formation_rmse_plant_trim_m: (formation * mean / (n - 1.0)).sqrt(),
        swing_rmse_plant_trim_deg: (swing * mean / (2.0 * n)).sqrt(),
    }
}

/// The metrics over the recorded samples of `traj` (module docs give the formulas): Drone 1's
/// position and the cable angles against the recorded reference, the effort about `u_trim`, the
/// formation against `offsets` (the drones' positions relative to Drone 1 at the design trim,
/// Drone 1's first). The closed loop computes its metrics with the same sums, so for a run without
/// a scheduled formation this gives its metrics bit for bit.
pub fn compute_metrics(
    traj: &Trajectory,
    u_trim: &[f64],
    offsets: &[[f64; 3]],
    flags: Flags,
) -> Metrics {
    let mut sums = MetricSums::new(traj.drones);
    for j in 0..traj.len() {
        sums.add(
            Sample {
                x: traj.state(j),
                x_ref: traj.reference(j),
                u: traj.input(j),
                tensions: traj.tensions(j),
                drones: traj.body_positions(j).get(1..).unwrap_or(&[]),
            },
            u_trim,
            offsets,
        );
    }
    sums.finish(flags)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Metrics whose fields all differ (and differ from their positions), flags default.
    fn distinct() -> Metrics {
        Metrics {
            pos_rmse_m: 1.5,
            swing_rmse_deg: 2.5,
            effort: 3.5,
            effort_delta: 4.5,
            formation_rmse_m: 5.5,
            min_tension_n: -6.5,
            max_tension_n: 7.5,
            flags: Flags::default(),
        }
    }

    #[test]
    fn names_round_trip_for_every_metric() {
        assert_eq!(Metric::ALL.len(), 7);
        for &m in Metric::ALL {
            assert_eq!(m.name().parse::<Metric>(), Ok(m));
            assert_eq!(m.to_string(), m.name());
            let json = serde_json::to_string(&m).unwrap();
            assert_eq!(json, format!("\"{}\"", m.name()));
            assert_eq!(serde_json::from_str::<Metric>(&json).unwrap(), m);
        }
        let mut names: Vec<&str> = Metric::ALL.iter().map(|m| m.name()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), Metric::ALL.len(), "names are distinct");
    }

    #[test]
    fn names_are_the_metrics_json_keys_in_field_order() {
        let m = distinct();
        let text = serde_json::to_string(&m).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        // Every number of metrics.json is a metric, read by its key ...
        let numbers = v.as_object().unwrap().values().filter(|x| x.is_number());
        assert_eq!(numbers.count(), Metric::ALL.len());
        for &k in Metric::ALL {
            assert_eq!(v[k.name()].as_f64(), Some(k.value(&m)), "{k}");
        }
        // ... and ALL lists them in the order the struct writes them.
        let at: Vec<usize> = Metric::ALL
            .iter()
            .map(|k| text.find(&format!("\"{}\":", k.name())).unwrap())
            .collect();
        assert!(at.windows(2).all(|w| w[0] < w[1]), "{text}");
    }

    #[test]
    fn value_reads_its_own_field() {
        let m = distinct();
        let want = [
            (Metric::PosRmse, 1.5),
            (Metric::SwingRmse, 2.5),
            (Metric::Effort, 3.5),
            (Metric::EffortDelta, 4.5),
            (Metric::FormationRmse, 5.5),
            (Metric::MinTension, -6.5),
            (Metric::MaxTension, 7.5),
        ];
        assert_eq!(want.map(|(k, _)| k).as_slice(), Metric::ALL);
        for (k, v) in want {
            assert_eq!(k.value(&m), v, "{k}");
        }
    }

    #[test]
    fn unknown_name_is_a_typed_error_listing_the_names() {
        let e = "pos_rmse".parse::<Metric>().unwrap_err();
        assert_eq!(e, UnknownMetric("pos_rmse".into()));
        assert_eq!(
            e.to_string(),
            "unknown metric `pos_rmse`: expected one of pos_rmse_m, swing_rmse_deg, effort, \
             effort_delta, formation_rmse_m, min_tension_n, max_tension_n"
        );
        assert!(serde_json::from_str::<Metric>("\"Effort\"").is_err());
        assert!(serde_json::from_str::<Metric>("3").is_err());
    }

    #[test]
    fn units_descriptions_and_rms() {
        let units: Vec<&str> = Metric::ALL.iter().map(|m| m.unit()).collect();
        assert_eq!(units, ["m", "deg", "", "", "m", "N", "N"]);
        for &m in Metric::ALL {
            assert!(!m.description().is_empty(), "{m}");
            assert_eq!(m.is_rms(), !m.name().contains("tension"), "{m}");
        }
    }
}
