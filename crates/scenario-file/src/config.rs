//! Scenario files: a serde TOML description of one closed-loop run (docs/scenarios.md lists every
//! field with its default and unit).
//!
//! Unknown fields are rejected everywhere (`deny_unknown_fields`) so that a misspelled field cannot
//! silently fall back to its default; in `[reference]` and `[disturbance]` a field of another `kind`
//! is rejected too (the two tables are read by hand: serde's internally tagged enums accept unknown
//! fields of unit variants and lose the position of an error). Parse errors name the line, the
//! column and the dotted field path. [`Scenario::validate`] checks every value and the size limits
//! of [`crate::limits`] and names the first failing field. Relative CSV paths are resolved against
//! the directory of the scenario file.

use crate::error::{ScenarioError, fmt_num};
use crate::limits::{
    MAX_HORIZON_STEPS, MAX_SAMPLES, MAX_SCHEDULE_POINTS, MAX_WAVE_SAMPLES, WEIGHT_FACTOR_MAX,
    WEIGHT_FACTOR_MIN, checked_samples,
};
use rollnash_model::{FleetParams, Model, ModelParams, Params, toml_error_message};
use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize};
use std::path::{Path, PathBuf};

fn default_beta_deg() -> f64 {
    45.0
}
fn default_true() -> bool {
    true
}
fn default_circumradius() -> f64 {
    1.5
}
fn default_lap() -> f64 {
    30.0
}

/// One closed-loop scenario (a scenario file).
///
/// The sampling rate f_s is the design parameters' `f_s`; the run has M = round(duration_s * f_s)
/// control samples j = 0..M-1.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name used in outputs.
    pub name: String,
    /// Number of drones N (2..=`rollnash_model::MAX_DRONES`). Absent, and no `drones` array in
    /// `[design]` or `[plant]`: the paper's two-drone model and pipeline. Otherwise (even N = 2)
    /// the N-drone model of docs/multi-drone.md ([`Scenario::drone_count`]): from the per-drone
    /// tables of `[design]`/`[plant]`, or a regular formation built from their two-drone keys
    /// (Drone 1 with `m_q1`, `inertia_q1`, every other drone with `m_q2`, `inertia_q2`, every cable
    /// `l_r`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drones: Option<usize>,
    /// Duration (s); M = round(duration_s * f_s) samples.
    pub duration_s: f64,
    /// Formation direction angle alpha_F (degrees, default 0); the model and the trim use it.
    #[serde(default)]
    pub alpha_f_deg: f64,
    /// Cable elevation angle beta at the trim (degrees, default 45).
    #[serde(default = "default_beta_deg")]
    pub beta_deg: f64,
    /// When true (default), the reference path and the disturbance direction are rotated by
    /// Rz(alpha_F) about Drone 1's start position, i.e. the file describes the scenario in the
    /// formation frame S; for alpha_F = 0 this changes nothing.
    #[serde(default = "default_true")]
    pub rotate_with_formation: bool,
    /// Start state: trim, at rest, with Drone 1 at `start.position_m` (default the origin).
    #[serde(default)]
    pub start: StartSpec,
    /// Drone 1's reference path.
    pub reference: ReferenceSpec,
    /// The disturbance force on the payload.
    pub disturbance: DisturbanceSpec,
    /// Controller selection and weights (read by the controller adapters, not by this crate).
    #[serde(default)]
    pub controller: ControllerSpec,
    /// Parameters the controller is designed with (default: Table 1): the two-drone keys, or a
    /// payload and a `drones` array (`rollnash_model::ModelParams`).
    #[serde(default)]
    pub design: ModelParams,
    /// Parameters that change along the run (N-drone scenarios only): the plant's schedule and
    /// what the design is told of it (`crate::schedule`; absent: nothing changes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub schedule: Option<crate::schedule::ScheduleSpec>,
    /// Parameters of the simulated plant (default: the design parameters), in either form. Must
    /// have the design's f_s (and, with a `drones` array, its drone count).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plant: Option<ModelParams>,
    /// Sensor noise, bias and the estimator (absent: the controllers see the true state;
    /// `crate::practical::SensorSpec`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensors: Option<crate::practical::SensorSpec>,
    /// Communication delay and packet loss between the drones (absent: ideal;
    /// `crate::practical::CommSpec`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub communication: Option<crate::practical::CommSpec>,
    /// Thrust and moment limits in the plant (absent: none; `crate::practical::ActuatorSpec`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actuators: Option<crate::practical::ActuatorSpec>,
    /// Wind and drag (absent: still air, no drag; `crate::practical::WindSpec`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wind: Option<crate::practical::WindSpec>,
}

/// The start of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StartSpec {
    /// Drone 1's start position in the ground frame (m); every other state is the plant's trim.
    #[serde(deserialize_with = "rollnash_infile::strict::array")]
    pub position_m: [f64; 3],
}

impl Default for StartSpec {
    fn default() -> Self {
        Self {
            position_m: [0.0; 3],
        }
    }
}

/// Drone 1's reference path. Every reference state other than Drone 1's position and velocity is
/// the design trim.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ReferenceSpec {
    /// Hold the start position (the reference is the start state).
    Hover,
    /// The pentagram of the conventions: vertices V_k = R [cos(pi/2 + 2 pi k/5), sin(pi/2 + 2 pi k/5)],
    /// visited V0, V2, V4, V1, V3, V0 at constant speed once per lap, at the start altitude, translated
    /// so that V0 is Drone 1's start position (the paper's start (0, 1.5, 0) puts the centre at the origin).
    Pentagram {
        /// Circumradius R (m, default 1.5).
        #[serde(default = "default_circumradius")]
        circumradius_m: f64,
        /// Time for one lap (s, default 30); the path repeats after a lap.
        #[serde(default = "default_lap")]
        lap_s: f64,
    },
    /// A circle of radius R at the start altitude, flown counter-clockwise (seen from above) at
    /// constant speed 2 pi R / lap, once per lap, starting at Drone 1's start position, which is
    /// the circle's top point: centre = start - (0, R, 0), p(t) = centre + R [cos(pi/2 + 2 pi t /
    /// lap), sin(pi/2 + 2 pi t / lap), 0] ([`crate::reference::circle_sample`]; rotated with the
    /// formation like every path when `rotate_with_formation`).
    Circle {
        /// Radius R (m, default 1.5).
        #[serde(default = "default_circumradius")]
        radius_m: f64,
        /// Time for one lap (s, default 30); the path repeats after a lap.
        #[serde(default = "default_lap")]
        lap_s: f64,
    },
    /// Piecewise-linear waypoints from a CSV file with header `t,x,y,z` (s, m, ground frame), times
    /// strictly increasing; held at the first/last point before/after (velocity 0 there).
    Waypoints {
        /// CSV path (relative to the scenario file).
        file: PathBuf,
    },
}

/// Axis of the generated disturbance force (in the formation frame when
/// `rotate_with_formation`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    /// Ground x.
    X,
    /// Ground y (the paper's).
    #[default]
    Y,
    /// Ground z.
    Z,
}

impl Axis {
    /// The unit vector of the axis.
    pub fn unit(self) -> [f64; 3] {
        match self {
            Axis::X => [1.0, 0.0, 0.0],
            Axis::Y => [0.0, 1.0, 0.0],
            Axis::Z => [0.0, 0.0, 1.0],
        }
    }
}

/// The disturbance force w = [FxP, FyP, FzP] on the payload, held over each control period.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum DisturbanceSpec {
    /// No disturbance.
    None,
    /// d[j] (N) = square wave + white Gaussian noise, applied along `axis`.
    Generated {
        /// Direction of the force (default y).
        #[serde(default)]
        axis: Axis,
        /// The square-wave part (absent: none).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        square: Option<SquareWaveSpec>,
        /// The noise part (absent: none).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        noise: Option<NoiseSpec>,
    },
    /// A recorded force: CSV with header `t,Fx,Fy,Fz`, exactly one row per control sample,
    /// t = j / f_s.
    Csv {
        /// CSV path (relative to the scenario file).
        file: PathBuf,
    },
}

/// The fields of every `[reference]` kind, deserialized straight from the document (no buffering:
/// a wrong type keeps its line and dotted path); [`ReferenceSpec::try_from_raw`] then checks that each
/// given field belongs to `kind`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawReference {
    kind: ReferenceKind,
    circumradius_m: Option<f64>,
    radius_m: Option<f64>,
    lap_s: Option<f64>,
    file: Option<PathBuf>,
}

#[derive(Clone, Copy, Deserialize)]
#[serde(rename_all = "snake_case")]
enum ReferenceKind {
    Hover,
    Pentagram,
    Circle,
    Waypoints,
}

/// The fields of every `[disturbance]` kind (see [`RawReference`]).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDisturbance {
    kind: DisturbanceKind,
    axis: Option<Axis>,
    square: Option<SquareWaveSpec>,
    noise: Option<NoiseSpec>,
    file: Option<PathBuf>,
}

#[derive(Clone, Copy, Deserialize)]
#[serde(rename_all = "snake_case")]
enum DisturbanceKind {
    None,
    Generated,
    Csv,
}

/// The error for fields given to a `kind` they do not belong to (`given` lists (name, present)).
fn check_kind_fields(
    table: &str,
    kind: &str,
    given: &[(&str, bool)],
    allowed: &[&str],
) -> Result<(), String> {
    match given
        .iter()
        .find(|(name, present)| *present && !allowed.contains(name))
    {
        None => Ok(()),
        Some((name, _)) => Err(format!(
            "`{table}.{name}` is not a field of {table} kind = \"{kind}\" ({})",
            if allowed.is_empty() {
                "that kind has no other fields".to_string()
            } else {
                format!("its fields: {}", allowed.join(", "))
            }
        )),
    }
}

impl ReferenceSpec {
    fn try_from_raw(r: RawReference) -> Result<Self, String> {
        let given = [
            ("circumradius_m", r.circumradius_m.is_some()),
            ("radius_m", r.radius_m.is_some()),
            ("lap_s", r.lap_s.is_some()),
            ("file", r.file.is_some()),
        ];
        Ok(match r.kind {
            ReferenceKind::Hover => {
                check_kind_fields("reference", "hover", &given, &[])?;
                ReferenceSpec::Hover
            }
            ReferenceKind::Pentagram => {
                check_kind_fields(
                    "reference",
                    "pentagram",
                    &given,
                    &["circumradius_m", "lap_s"],
                )?;
                ReferenceSpec::Pentagram {
                    circumradius_m: r.circumradius_m.unwrap_or_else(default_circumradius),
                    lap_s: r.lap_s.unwrap_or_else(default_lap),
                }
            }
            ReferenceKind::Circle => {
                check_kind_fields("reference", "circle", &given, &["radius_m", "lap_s"])?;
                ReferenceSpec::Circle {
                    radius_m: r.radius_m.unwrap_or_else(default_circumradius),
                    lap_s: r.lap_s.unwrap_or_else(default_lap),
                }
            }
            ReferenceKind::Waypoints => {
                check_kind_fields("reference", "waypoints", &given, &["file"])?;
                ReferenceSpec::Waypoints {
                    file: r.file.ok_or_else(|| {
                        "missing field `reference.file` (required by kind = \"waypoints\")"
                            .to_string()
                    })?,
                }
            }
        })
    }
}

impl<'de> Deserialize<'de> for ReferenceSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        ReferenceSpec::try_from_raw(RawReference::deserialize(d)?).map_err(D::Error::custom)
    }
}

impl DisturbanceSpec {
    fn try_from_raw(r: RawDisturbance) -> Result<Self, String> {
        let given = [
            ("axis", r.axis.is_some()),
            ("square", r.square.is_some()),
            ("noise", r.noise.is_some()),
            ("file", r.file.is_some()),
        ];
        Ok(match r.kind {
            DisturbanceKind::None => {
                check_kind_fields("disturbance", "none", &given, &[])?;
                DisturbanceSpec::None
            }
            DisturbanceKind::Generated => {
                check_kind_fields(
                    "disturbance",
                    "generated",
                    &given,
                    &["axis", "square", "noise"],
                )?;
                DisturbanceSpec::Generated {
                    axis: r.axis.unwrap_or_default(),
                    square: r.square,
                    noise: r.noise,
                }
            }
            DisturbanceKind::Csv => {
                check_kind_fields("disturbance", "csv", &given, &["file"])?;
                DisturbanceSpec::Csv {
                    file: r.file.ok_or_else(|| {
                        "missing field `disturbance.file` (required by kind = \"csv\")".to_string()
                    })?,
                }
            }
        })
    }
}

impl<'de> Deserialize<'de> for DisturbanceSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        DisturbanceSpec::try_from_raw(RawDisturbance::deserialize(d)?).map_err(D::Error::custom)
    }
}

/// A 0/1 square wave times `amplitude_n`, evaluated in integer samples: on where j >= j_on and
/// (j - j_on) mod j_period < j_on_len, with j_on = round(start_s f_s), j_period = round(period_s f_s),
/// j_on_len = round(duty period_s f_s).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SquareWaveSpec {
    /// Amplitude (N, default 0.5).
    pub amplitude_n: f64,
    /// Period (s, default 4).
    pub period_s: f64,
    /// Fraction of the period that is on, in [0, 1] (default 0.5).
    pub duty: f64,
    /// Time of the first switch-on (s, default 1).
    pub start_s: f64,
}

impl Default for SquareWaveSpec {
    fn default() -> Self {
        Self {
            amplitude_n: 0.5,
            period_s: 4.0,
            duty: 0.5,
            start_s: 1.0,
        }
    }
}

/// White Gaussian noise, one draw per control sample j = 0..M-1 from
/// `rand_chacha::ChaCha8Rng::seed_from_u64(seed)` with `rand_distr::Normal::new(0, sigma_n)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NoiseSpec {
    /// Standard deviation (N, default 0.1).
    pub sigma_n: f64,
    /// Generator seed (default 1).
    pub seed: u64,
}

impl Default for NoiseSpec {
    fn default() -> Self {
        Self {
            sigma_n: 0.1,
            seed: 1,
        }
    }
}

/// Which controller a scenario runs (the file's `controller.kind`; its names are those of
/// [`crate::ControllerChoice`], which with `equilibrium` makes the choice).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// The rolling open-loop Nash controller (paper).
    #[default]
    Nash,
    /// The centralized infinite-horizon LQR baseline.
    Lqr,
}

impl ControllerKind {
    /// The name in files and outputs: that of its controller at the default equilibrium
    /// ([`crate::ControllerChoice::from`]), `"nash"` or `"lqr"`.
    pub fn name(self) -> &'static str {
        crate::ControllerChoice::from(self).name()
    }
}

/// How the rolling Nash controller computes its gain: `rollnash_rhc::SolveMode` (`"resolve"`, the
/// paper's algorithm, or `"cached"`), under the name scenario files have always used.
pub use rollnash_rhc::InformationStructure;
pub use rollnash_rhc::SolveMode as ControllerMode;

/// Controller selection and weights (R_11 = rho_w1 diag(20,100,100,100), R_22 = rho_w2 I_4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerSpec {
    /// nash (default) or lqr.
    pub kind: ControllerKind,
    /// rho_w1 (default 1).
    pub rho_w1: f64,
    /// rho_w2 (default 1).
    pub rho_w2: f64,
    /// resolve (default) or cached (Nash only).
    pub mode: ControllerMode,
    /// The rolling Nash controller's equilibrium: `open-loop` (default, the paper) or `feedback`
    /// (Nash only: the LQR is the one-player game, whose two equilibria coincide).
    #[serde(skip_serializing_if = "is_open_loop")]
    pub equilibrium: InformationStructure,
    /// Horizon N in steps (default 100 = T_N f_s), 1..=[`crate::limits::MAX_HORIZON_STEPS`]; also the
    /// length of the reference padding.
    pub horizon_steps: usize,
    /// Give the Nash game the reference over the horizon (default false: x_ref[j] held).
    pub reference_preview: bool,
    /// Coalitions of drones (N-drone scenarios only): lists of 1-based drones, each list one
    /// player minimizing its members' summed cost; drones in no list play alone. Default empty:
    /// every drone alone (the Nash game).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub coalitions: Vec<Vec<usize>>,
    /// How the controller follows a schedule (N-drone scenarios only; default `fixed`).
    pub adaptation: Adaptation,
    /// Where the controller runs (`crate::practical::Execution`): `distributed` (every drone runs
    /// it on its own information; the default for nash) or `central` (the default for lqr).
    /// It matters only with a `[communication]` table.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub execution: Option<crate::practical::Execution>,
    /// Where a central controller runs: `drone1` (default) or `ground`.
    #[serde(skip_serializing_if = "is_default_station")]
    pub station: crate::practical::Station,
    /// Per-block scalings of the state weights (`[controller.q_scaling.q1]` for Drone 1's `Q_1`,
    /// `.q2` for every follower's `Q_j`; any N, every loop; every factor finite and in
    /// [`crate::limits::WEIGHT_FACTOR_MIN`], [`crate::limits::WEIGHT_FACTOR_MAX`]], default 1):
    /// the designs that `cargo xtask tune` finds (docs/tuning.md).
    /// [`crate::q_scaling::QScaling`] names the blocks.
    #[serde(skip_serializing_if = "crate::q_scaling::QScaling::is_identity")]
    pub q_scaling: crate::q_scaling::QScaling,
}

fn is_open_loop(e: &InformationStructure) -> bool {
    *e == InformationStructure::OpenLoop
}

fn is_default_station(s: &crate::practical::Station) -> bool {
    *s == crate::practical::Station::default()
}

impl ControllerSpec {
    /// The controller's name in outputs (metrics.json's `controller`, the manifest, tables):
    /// `"nash"` (rolling open-loop Nash), `"nash_feedback"` (rolling feedback Nash) or `"lqr"`.
    pub fn output_name(&self) -> &'static str {
        crate::ControllerChoice::of(self).name()
    }

    /// The execution in effect: `execution`, else distributed for nash and central for lqr.
    pub fn execution(&self) -> crate::practical::Execution {
        self.execution.unwrap_or(match self.kind {
            ControllerKind::Nash => crate::practical::Execution::Distributed,
            ControllerKind::Lqr => crate::practical::Execution::Central,
        })
    }
}

/// How a controller follows the design's schedule (docs/time-varying.md).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Adaptation {
    /// Designed at t = 0 and never changed.
    #[default]
    Fixed,
    /// At each sample, the time-invariant design at the current scheduled point.
    Frozen,
    /// At each sample, the rolling game (or the finite-horizon LQR) over the scheduled models of
    /// the horizon.
    Ltv,
}

impl Adaptation {
    /// Every adaptation, in the order the docs list them.
    pub const ALL: [Adaptation; 3] = [Adaptation::Fixed, Adaptation::Frozen, Adaptation::Ltv];

    /// The name in scenario files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Adaptation::Fixed => "fixed",
            Adaptation::Frozen => "frozen",
            Adaptation::Ltv => "ltv",
        }
    }
}

impl Default for ControllerSpec {
    fn default() -> Self {
        Self {
            kind: ControllerKind::Nash,
            rho_w1: 1.0,
            rho_w2: 1.0,
            mode: ControllerMode::Resolve,
            equilibrium: InformationStructure::OpenLoop,
            horizon_steps: 100,
            reference_preview: false,
            coalitions: Vec::new(),
            adaptation: Adaptation::Fixed,
            execution: None,
            station: crate::practical::Station::Drone1,
            q_scaling: crate::q_scaling::QScaling::default(),
        }
    }
}

fn invalid(field: &str, value: impl std::fmt::Display, reason: &str) -> ScenarioError {
    ScenarioError::InvalidField {
        field: field.to_string(),
        value: value.to_string(),
        reason: reason.to_string(),
    }
}

/// A coalition as an error message shows it: at most 20 drones, then how many there are (a long
/// list would bury the message).
fn members_text(members: &[usize]) -> String {
    const SHOWN: usize = 20;
    if members.len() <= SHOWN {
        format!("{members:?}")
    } else {
        let head: Vec<String> = members[..SHOWN].iter().map(|d| d.to_string()).collect();
        format!("[{}, ... ({} drones)]", head.join(", "), members.len())
    }
}

fn finite(field: &str, v: f64) -> Result<(), ScenarioError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(invalid(field, fmt_num(v), "must be finite"))
    }
}

fn positive(field: &str, v: f64) -> Result<(), ScenarioError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(invalid(field, fmt_num(v), "must be finite and > 0"))
    }
}

/// A weight factor: finite and in [`WEIGHT_FACTOR_MIN`], [`WEIGHT_FACTOR_MAX`]].
pub(crate) fn weight_factor(field: &str, v: f64) -> Result<(), ScenarioError> {
    if v.is_finite() && (WEIGHT_FACTOR_MIN..=WEIGHT_FACTOR_MAX).contains(&v) {
        Ok(())
    } else {
        Err(invalid(
            field,
            fmt_num(v),
            &format!(
                "must be in [{}, {}] (WEIGHT_FACTOR_MIN, WEIGHT_FACTOR_MAX: beyond them the game's stage systems are singular in double precision)",
                fmt_num(WEIGHT_FACTOR_MIN),
                fmt_num(WEIGHT_FACTOR_MAX)
            ),
        ))
    }
}

/// round(seconds * f_s) as a sample count, at most `max` (`limit` names the constant in errors).
fn samples_within(
    field: &str,
    seconds: f64,
    f_s: f64,
    max: usize,
    limit: &str,
) -> Result<usize, ScenarioError> {
    checked_samples(seconds * f_s, max).ok_or_else(|| {
        invalid(
            field,
            fmt_num(seconds),
            &format!(
                "gives round({field} * f_s) = {} samples at f_s = {} Hz, above the limit of {max} samples (rollnash_scenarios::limits::{limit})",
                fmt_num((seconds * f_s).round()),
                fmt_num(f_s)
            ),
        )
    })
}

/// The 1-based line of `key = ...` in table `[table]` of a TOML text (plain `[table]` headers and
/// `key = value` lines, a sub-table header `[table.key]`, or a top-level dotted `table.key = ...`;
/// None when the key is written some
/// other way, e.g. in an inline table).
fn key_line(text: &str, table: &str, key: &str) -> Option<usize> {
    let assigns = |rest: &str| rest.trim_start().starts_with(['=', '.']);
    let mut current = String::new();
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        if let Some(h) = l.strip_prefix('[') {
            current = h.split(']').next().unwrap_or("").trim().to_string();
            // A sub-table `[table.key]`.
            if current
                .strip_prefix(table)
                .and_then(|r| r.strip_prefix('.'))
                .and_then(|r| r.strip_prefix(key))
                .is_some_and(|r| r.is_empty() || r.starts_with('.'))
            {
                return Some(i + 1);
            }
        } else {
            // `key = ...` inside [table], or a top-level dotted `table.key = ...`.
            let in_table = current == table && l.strip_prefix(key).is_some_and(assigns);
            let dotted = current.is_empty()
                && l.strip_prefix(table)
                    .and_then(|r| r.strip_prefix('.'))
                    .and_then(|r| r.strip_prefix(key))
                    .is_some_and(assigns);
            if in_table || dotted {
                return Some(i + 1);
            }
        }
    }
    None
}

impl Scenario {
    /// Parses TOML text, resolves relative CSV paths against `base_dir` (None: the current
    /// directory) and validates every field. The CSV files it names are not read here:
    /// [`Scenario::load_files`] reads and checks them, once.
    pub fn from_toml_str(text: &str, base_dir: Option<&Path>) -> Result<Self, ScenarioError> {
        Self::parse(text, "<string>", base_dir)
    }

    /// Reads, parses and validates a scenario file; relative CSV paths are taken relative to it.
    pub fn from_path(path: &Path) -> Result<Self, ScenarioError> {
        let text = rollnash_infile::read_text(path, rollnash_infile::TEXT_LIMIT)
            .map_err(|e| ScenarioError::read("scenario", e))?;
        Self::parse(&text, &path.display().to_string(), path.parent())
    }

    fn parse(text: &str, origin: &str, base_dir: Option<&Path>) -> Result<Self, ScenarioError> {
        let parse_err = |message: String| ScenarioError::Parse {
            origin: origin.to_string(),
            message,
        };
        let de = toml::Deserializer::parse(text)
            .map_err(|e| parse_err(toml_error_message(text, "", &e)))?;
        let mut s: Scenario = serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            // A field of another kind is found only once the whole table is read, so the error's
            // span is the table's: point at the field's own line instead when it can be found.
            let misplaced = e
                .inner()
                .message()
                .strip_prefix(&format!("`{path}."))
                .and_then(|rest| rest.split_once("` is not a field of"))
                .and_then(|(key, _)| key_line(text, &path, key).map(|line| (key, line)));
            parse_err(match misplaced {
                Some((key, line)) => {
                    format!("line {line}, field `{path}.{key}`: {}", e.inner().message())
                }
                None => toml_error_message(text, &path, e.inner()),
            })
        })?;
        if let Some(base) = base_dir {
            s.resolve_paths(base);
        }
        s.validate()?;
        Ok(s)
    }

    /// Serializes to TOML (the format [`Scenario::from_toml_str`] reads).
    pub fn to_toml_string(&self) -> Result<String, ScenarioError> {
        toml::to_string(self).map_err(|e| ScenarioError::Parse {
            origin: self.name.clone(),
            message: e.to_string(),
        })
    }

    /// Makes relative CSV paths relative to `base` (the scenario file's directory).
    pub fn resolve_paths(&mut self, base: &Path) {
        let fix = |p: &mut PathBuf| {
            if p.is_relative() {
                *p = base.join(&*p);
            }
        };
        if let ReferenceSpec::Waypoints { file } = &mut self.reference {
            fix(file);
        }
        if let DisturbanceSpec::Csv { file } = &mut self.disturbance {
            fix(file);
        }
    }

    /// Checks every field (no file access); the error names the first failing field.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        if self.name.trim().is_empty() {
            return Err(invalid("name", "\"\"", "must not be empty"));
        }
        for (field, p) in [
            ("design", Some(&self.design)),
            ("plant", self.plant.as_ref()),
        ] {
            if let Some(p) = p {
                p.validate()
                    .map_err(|error| ScenarioError::model_params(field, error))?;
            }
        }
        if let Some(p) = &self.plant
            && p.f_s() != self.design.f_s()
        {
            return Err(invalid(
                "plant.f_s",
                fmt_num(p.f_s()),
                "must equal design.f_s (the plant is sampled at the controller's rate)",
            ));
        }
        positive("duration_s", self.duration_s)?;
        let m = samples_within(
            "duration_s",
            self.duration_s,
            self.f_s(),
            MAX_SAMPLES,
            "MAX_SAMPLES",
        )?;
        if m < 1 {
            return Err(invalid(
                "duration_s",
                fmt_num(self.duration_s),
                "must give at least one control sample (duration_s * f_s >= 0.5)",
            ));
        }
        finite("alpha_f_deg", self.alpha_f_deg)?;
        if !(self.beta_deg.is_finite() && self.beta_deg > 0.0 && self.beta_deg < 90.0) {
            return Err(invalid(
                "beta_deg",
                fmt_num(self.beta_deg),
                "must be in (0, 90) degrees",
            ));
        }
        for (i, &v) in self.start.position_m.iter().enumerate() {
            finite(&format!("start.position_m[{i}]"), v)?;
        }
        if let ReferenceSpec::Pentagram {
            circumradius_m,
            lap_s,
        } = &self.reference
        {
            positive("reference.circumradius_m", *circumradius_m)?;
            positive("reference.lap_s", *lap_s)?;
        }
        if let ReferenceSpec::Circle { radius_m, lap_s } = &self.reference {
            positive("reference.radius_m", *radius_m)?;
            positive("reference.lap_s", *lap_s)?;
        }
        if let DisturbanceSpec::Generated { square, noise, .. } = &self.disturbance {
            if let Some(sq) = square {
                finite("disturbance.square.amplitude_n", sq.amplitude_n)?;
                positive("disturbance.square.period_s", sq.period_s)?;
                let period = samples_within(
                    "disturbance.square.period_s",
                    sq.period_s,
                    self.f_s(),
                    MAX_WAVE_SAMPLES,
                    "MAX_WAVE_SAMPLES",
                )?;
                if period < 1 {
                    return Err(invalid(
                        "disturbance.square.period_s",
                        fmt_num(sq.period_s),
                        "must be at least one control period",
                    ));
                }
                if !(sq.duty.is_finite() && (0.0..=1.0).contains(&sq.duty)) {
                    return Err(invalid(
                        "disturbance.square.duty",
                        fmt_num(sq.duty),
                        "must be in [0, 1]",
                    ));
                }
                if !(sq.start_s.is_finite() && sq.start_s >= 0.0) {
                    return Err(invalid(
                        "disturbance.square.start_s",
                        fmt_num(sq.start_s),
                        "must be finite and >= 0",
                    ));
                }
                samples_within(
                    "disturbance.square.start_s",
                    sq.start_s,
                    self.f_s(),
                    MAX_WAVE_SAMPLES,
                    "MAX_WAVE_SAMPLES",
                )?;
            }
            if let Some(n) = noise
                && !(n.sigma_n.is_finite() && n.sigma_n >= 0.0)
            {
                return Err(invalid(
                    "disturbance.noise.sigma_n",
                    fmt_num(n.sigma_n),
                    "must be finite and >= 0",
                ));
            }
        }
        self.validate_drones()?;
        self.validate_schedule()?;
        self.validate_practical()?;
        weight_factor("controller.rho_w1", self.controller.rho_w1)?;
        weight_factor("controller.rho_w2", self.controller.rho_w2)?;
        if let Some((field, v)) = self.controller.q_scaling.first_invalid() {
            weight_factor(&format!("controller.q_scaling.{field}"), v)?;
        }
        let n = self.controller.horizon_steps;
        if n == 0 {
            return Err(invalid("controller.horizon_steps", 0, "must be >= 1"));
        }
        if n > MAX_HORIZON_STEPS {
            return Err(invalid(
                "controller.horizon_steps",
                n,
                &format!(
                    "must be <= {MAX_HORIZON_STEPS} (rollnash_scenarios::limits::MAX_HORIZON_STEPS)"
                ),
            ));
        }
        if self.controller.equilibrium == InformationStructure::Feedback {
            if self.controller.kind == ControllerKind::Lqr {
                return Err(invalid(
                    "controller.equilibrium",
                    "\"feedback\"",
                    "applies to kind = \"nash\" only (the LQR is the one-player game, whose feedback and open-loop laws coincide)",
                ));
            }
            if self.controller.adaptation == Adaptation::Ltv {
                return Err(invalid(
                    "controller.equilibrium",
                    "\"feedback\"",
                    "is not available with controller.adaptation = \"ltv\" (the time-varying rolling game is solved open-loop only); use \"fixed\" or \"frozen\"",
                ));
            }
        }
        Ok(())
    }

    /// Checks `[sensors]`, `[communication]`, `[actuators]`, `[wind]` and the execution fields.
    fn validate_practical(&self) -> Result<(), ScenarioError> {
        if let Some(s) = &self.sensors {
            s.validate()?;
        }
        if let Some(c) = &self.communication {
            c.validate()?;
        }
        if let Some(a) = &self.actuators {
            a.validate()?;
        }
        if let Some(w) = &self.wind {
            w.validate()?;
        }
        let c = &self.controller;
        if c.execution() == crate::practical::Execution::Distributed
            && c.station != crate::practical::Station::default()
        {
            return Err(invalid(
                "controller.station",
                format!("\"{}\"", c.station.name()),
                "applies to a central controller only: set controller.execution = \"central\"",
            ));
        }
        let adaptive = c.adaptation != Adaptation::Fixed;
        if adaptive
            && let Some(s) = &self.sensors
            && s.estimator == crate::practical::EstimatorKind::Kalman
        {
            return Err(invalid(
                "sensors.estimator",
                "\"kalman\"",
                &format!(
                    "the filter runs on the fixed design model; with controller.adaptation = \"{}\" it would need the scheduled models (not supported: use estimator = \"none\" or adaptation = \"fixed\")",
                    c.adaptation.name()
                ),
            ));
        }
        Ok(())
    }

    /// True when any practical constraint is on (a `[sensors]`, `[communication]`, `[actuators]`
    /// or `[wind]` table): such a run goes through the N-drone closed loop (for two drones the
    /// paper's model to round-off; docs/robustness.md).
    pub fn has_practical(&self) -> bool {
        self.sensors.is_some()
            || self.communication.is_some()
            || self.actuators.is_some()
            || self.wind.is_some()
    }

    /// Checks `[schedule]` and `controller.adaptation`.
    fn validate_schedule(&self) -> Result<(), ScenarioError> {
        use crate::schedule::DesignSchedule;
        let adaptation = self.controller.adaptation;
        if adaptation != Adaptation::Fixed && self.controller.reference_preview {
            return Err(invalid(
                "controller.adaptation",
                format!("\"{}\"", adaptation.name()),
                "is not supported with controller.reference_preview = true yet",
            ));
        }
        // Without `drones` an adaptation or a schedule runs on the N-drone loop with two drones
        // (`fleet_drone_count`).
        let Some(spec) = &self.schedule else {
            return Ok(());
        };
        match (spec.design, &spec.design_own) {
            (DesignSchedule::Own, None) => {
                return Err(invalid(
                    "schedule.design",
                    "\"own\"",
                    "needs a [schedule.design_own] table",
                ));
            }
            (DesignSchedule::Plant | DesignSchedule::None, Some(_)) => {
                return Err(invalid(
                    "schedule.design_own",
                    "(a table)",
                    "is read only with schedule.design = \"own\"",
                ));
            }
            _ => {}
        }
        for (side, set) in [
            ("plant", Some(&spec.plant)),
            ("design_own", spec.design_own.as_ref()),
        ] {
            let Some(set) = set else { continue };
            if set.payload_kg.is_some() && set.alpha_f_deg.is_some() {
                return Err(invalid(
                    &format!("schedule.{side}"),
                    "(payload_kg and alpha_f_deg)",
                    "a payload schedule and a formation-angle schedule together are not supported yet (the turned formation's reference is trimmed at the payload mass of t = 0)",
                ));
            }
            if let Some(a) = &set.alpha_f_deg {
                let field = format!("schedule.{side}.alpha_f_deg");
                a.check()
                    .map_err(|e| invalid(&field, "(breakpoints)", &e.to_string()))?;
                // Plant and design coordinates agree at t = 0 only if both start at alpha_f_deg.
                if a.at(0.0) != self.alpha_f_deg {
                    return Err(invalid(
                        &field,
                        format!("{} deg at t = 0", fmt_num(a.at(0.0))),
                        &format!(
                            "must start at the scenario's alpha_f_deg = {} deg",
                            fmt_num(self.alpha_f_deg)
                        ),
                    ));
                }
            }
            if let Some(m) = &set.payload_kg {
                let field = format!("schedule.{side}.payload_kg");
                m.check()
                    .map_err(|e| invalid(&field, "(breakpoints)", &e.to_string()))?;
                if let Some((i, p)) = m.points().iter().enumerate().find(|(_, p)| p[1] <= 0.0) {
                    return Err(invalid(
                        &format!("{field}[{i}]"),
                        format!("[{}, {}]", fmt_num(p[0]), fmt_num(p[1])),
                        "a payload mass must be > 0 kg",
                    ));
                }
            }
        }
        // The distinct scheduled points over the samples, counted before any is designed.
        let len = self.samples().saturating_add(self.controller.horizon_steps);
        let design = spec.design_set();
        let plant_alpha = spec.plant.alpha_f_deg.as_ref();
        let count_points = |f: &dyn Fn(f64) -> (u64, u64)| {
            let mut seen = std::collections::HashSet::new();
            for jj in 0..len {
                seen.insert(f(jj as f64 / self.f_s()));
                if seen.len() > MAX_SCHEDULE_POINTS {
                    break;
                }
            }
            seen.len()
        };
        let mut counts = vec![(
            "schedule.plant.alpha_f_deg",
            plant_alpha.map_or(0, |a| count_points(&|t| (a.at(t).to_bits(), 0))),
        )];
        if adaptation != Adaptation::Fixed {
            let field = if spec.design == crate::schedule::DesignSchedule::Own {
                "schedule.design_own"
            } else {
                "schedule.plant"
            };
            counts.push((
                field,
                count_points(&|t| {
                    (
                        design.payload_kg.as_ref().map_or(0, |m| m.at(t).to_bits()),
                        design.alpha_f_deg.as_ref().map_or(0, |a| a.at(t).to_bits()),
                    )
                }),
            ));
        }
        for (field, points) in counts {
            if points > MAX_SCHEDULE_POINTS {
                return Err(invalid(
                    field,
                    format!(
                        "more than {MAX_SCHEDULE_POINTS} distinct values over the run's samples"
                    ),
                    &format!(
                        "each distinct scheduled point is designed once: at most {MAX_SCHEDULE_POINTS} (rollnash_scenarios::limits::MAX_SCHEDULE_POINTS); use steps or a slower ramp"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Checks `drones` and `controller.coalitions`.
    fn validate_drones(&self) -> Result<(), ScenarioError> {
        let coalitions = &self.controller.coalitions;
        for (field, p) in [
            ("design", Some(&self.design)),
            ("plant", self.plant.as_ref()),
        ] {
            if let Some(ModelParams::Fleet(f)) = p {
                let count = self.drone_count().unwrap_or(2);
                if f.drones() != count {
                    return Err(invalid(
                        &format!("{field}.drones"),
                        format!("{} tables", f.drones()),
                        &if self.drones.is_some() {
                            format!("must have `drones` = {count} entries, one per drone")
                        } else {
                            format!(
                                "must have as many entries as the scenario has drones ({count}, from its first drones array)"
                            )
                        },
                    ));
                }
                // A formation that cannot hang at rest, named here rather than by the trim.
                if let Err(e) = f.check_formation() {
                    let az: Vec<String> = f.drones.iter().map(|d| fmt_num(d.azimuth_deg)).collect();
                    return Err(invalid(
                        &format!("{field}.drones"),
                        format!("azimuth_deg [{}]", az.join(", ")),
                        &e.to_string(),
                    ));
                }
            }
        }
        let Some(n) = self.fleet_drone_count() else {
            return Ok(());
        };
        let max = rollnash_model::MAX_DRONES;
        if !(2..=max).contains(&n) {
            return Err(invalid(
                "drones",
                n,
                &format!("must be in 2..={max} (rollnash_model::MAX_DRONES)"),
            ));
        }
        let mut seen = vec![None; n + 1];
        for (c, members) in coalitions.iter().enumerate() {
            let field = format!("controller.coalitions[{c}]");
            if members.is_empty() {
                return Err(invalid(
                    &field,
                    "[]",
                    "a coalition needs at least one drone",
                ));
            }
            for &d in members {
                if !(1..=n).contains(&d) {
                    return Err(invalid(
                        &field,
                        members_text(members),
                        &format!("names drone {d}, but the drones are 1..{n} (`drones` = {n})"),
                    ));
                }
                if let Some(other) = seen[d] {
                    return Err(invalid(
                        &field,
                        members_text(members),
                        &format!(
                            "names drone {d}, which is already in controller.coalitions[{other}]"
                        ),
                    ));
                }
                seen[d] = Some(c);
            }
        }
        Ok(())
    }

    /// Number of drones of an N-drone scenario: `drones`, else the length of a `drones` array in
    /// `[design]` or `[plant]`; None for a scenario of the paper's two-drone pipeline.
    pub fn drone_count(&self) -> Option<usize> {
        let array = |p: Option<&ModelParams>| match p {
            Some(ModelParams::Fleet(f)) => Some(f.drones()),
            _ => None,
        };
        self.drones
            .or_else(|| array(Some(&self.design)))
            .or_else(|| array(self.plant.as_ref()))
    }

    /// The drone count of the N-drone closed loop: [`Scenario::drone_count`], or 2 for a
    /// two-drone scenario that asks for what only that loop runs (a practical table, a
    /// `[schedule]`, an adaptation other than `fixed`, coalitions); None for the paper's
    /// two-drone pipeline. So no feature needs `drones = 2` in a file.
    pub fn fleet_drone_count(&self) -> Option<usize> {
        let needs_fleet = self.has_practical()
            || self.schedule.is_some()
            || self.controller.adaptation != Adaptation::Fixed
            || !self.controller.coalitions.is_empty();
        self.drone_count().or(needs_fleet.then_some(2))
    }

    /// Control (sampling) frequency f_s (Hz): the design parameters' `f_s`.
    pub fn f_s(&self) -> f64 {
        self.design.f_s()
    }

    /// Number of control samples M = round(duration_s * f_s); 0 when that is not finite, negative or
    /// above [`crate::limits::MAX_SAMPLES`] (which [`Scenario::validate`] rejects).
    pub fn samples(&self) -> usize {
        checked_samples(self.duration_s * self.f_s(), MAX_SAMPLES).unwrap_or(0)
    }

    /// alpha_F in radians.
    pub fn alpha_f_rad(&self) -> f64 {
        self.alpha_f_deg.to_radians()
    }

    /// Trim beta in radians.
    pub fn beta_rad(&self) -> f64 {
        self.beta_deg.to_radians()
    }

    /// The simulated plant's parameters, in either form (the design parameters unless `plant` is
    /// given).
    pub fn plant_model_params(&self) -> &ModelParams {
        self.plant.as_ref().unwrap_or(&self.design)
    }

    /// Makes the plant the current plant (or the design) with its payload mass m_P times
    /// `payload_mass_factor` and every cable length times `cable_length_factor` (model mismatch;
    /// either parameter form). Not validated here.
    pub fn scale_plant(&mut self, payload_mass_factor: f64, cable_length_factor: f64) {
        let mut p = self.plant_model_params().clone();
        match &mut p {
            ModelParams::TwoDrone(p) => {
                p.m_p *= payload_mass_factor;
                p.l_r *= cable_length_factor;
            }
            ModelParams::Fleet(f) => {
                f.m_p *= payload_mass_factor;
                for d in &mut f.drones {
                    d.l_r *= cable_length_factor;
                }
            }
        }
        self.plant = Some(p);
    }

    /// The design parameters of the two-drone pipeline.
    ///
    /// # Errors
    /// [`ScenarioError::InvalidField`] when `[design]` has a `drones` array (an N-drone scenario).
    pub fn design_params(&self) -> Result<&Params, ScenarioError> {
        two_drone("design", &self.design)
    }

    /// The simulated plant's parameters for the two-drone pipeline (the design parameters unless
    /// `plant` is given).
    ///
    /// # Errors
    /// [`ScenarioError::InvalidField`] when the table has a `drones` array (an N-drone scenario).
    pub fn plant_params(&self) -> Result<&Params, ScenarioError> {
        let field = if self.plant.is_some() {
            "plant"
        } else {
            "design"
        };
        two_drone(field, self.plant_model_params())
    }

    /// The N-drone design parameters for `drones` drones: the `drones` array of `[design]`, or a
    /// regular formation from its two-drone keys.
    ///
    /// # Errors
    /// A `drones` array of another length, naming the field.
    pub fn design_fleet(&self, drones: usize) -> Result<FleetParams, ScenarioError> {
        fleet_of("design", &self.design, drones)
    }

    /// The N-drone plant parameters for `drones` drones (see [`Scenario::design_fleet`]).
    ///
    /// # Errors
    /// A `drones` array of another length, naming the field.
    pub fn plant_fleet(&self, drones: usize) -> Result<FleetParams, ScenarioError> {
        let field = if self.plant.is_some() {
            "plant"
        } else {
            "design"
        };
        fleet_of(field, self.plant_model_params(), drones)
    }

    /// The model the controller is designed on (design parameters, alpha_F).
    pub fn design_model(&self) -> Result<Model, ScenarioError> {
        Model::new(self.design_params()?.clone(), self.alpha_f_rad()).map_err(|error| {
            ScenarioError::Params {
                field: "design",
                error,
            }
        })
    }

    /// The simulated plant model (plant parameters, alpha_F).
    pub fn plant_model(&self) -> Result<Model, ScenarioError> {
        Model::new(self.plant_params()?.clone(), self.alpha_f_rad()).map_err(|error| {
            ScenarioError::Params {
                field: "plant",
                error,
            }
        })
    }
}

/// The two-drone parameters of a `[design]`/`[plant]` table.
fn two_drone<'a>(field: &str, p: &'a ModelParams) -> Result<&'a Params, ScenarioError> {
    match p {
        ModelParams::TwoDrone(p) => Ok(p),
        ModelParams::Fleet(f) => Err(invalid(
            &format!("{field}.drones"),
            format!("{} tables", f.drones()),
            "per-drone tables run on the N-drone model, not the two-drone pipeline",
        )),
    }
}

/// The N-drone parameters of a `[design]`/`[plant]` table for `drones` drones.
fn fleet_of(field: &str, p: &ModelParams, drones: usize) -> Result<FleetParams, ScenarioError> {
    p.fleet(Some(drones)).map_err(|e| {
        invalid(
            &format!("{field}.drones"),
            format!("{} tables", p.drones()),
            &e.to_string(),
        )
    })
}
