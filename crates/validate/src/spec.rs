//! The validation matrix spec (TOML) and its expansion into an ordered list of runs.
//!
//! A spec is a list of named blocks; each block is a full factorial over the axes it lists, every
//! other axis at its nominal value. The run list is the blocks' factorials in block order, each in
//! the fixed axis order of [`Axis::ALL`] (the last axis, `seed`, varying fastest), with a configuration
//! that appears in several blocks run once (it keeps its first position and lists every block).
//! Run `id` is the position in that list, so it is the same on every machine and in every shard.

use crate::limits::{
    MAX_BOOTSTRAP_RESAMPLES, MAX_DURATION_S, MAX_RUNS, MIN_BOOTSTRAP_RESAMPLES, num,
};
pub use rollnash_scenarios::config::Adaptation;
use rollnash_scenarios::practical::{ActuatorSpec, Intensity, TurbulenceSpec};
pub use rollnash_scenarios::practical::{EstimatorKind, Execution, MAX_DELAY_SAMPLES, Station};
use rollnash_scenarios::schedule::DesignSchedule;
use rollnash_scenarios::{ControllerKind, ControllerMode};
use serde::de::{self, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeSet, HashMap, HashSet};
use std::fmt;
use std::hash::Hash;
use std::path::PathBuf;

/// An axis of the matrix. Its [`name`](Axis::name) is the spec's field name, the key's
/// `axis=` prefix and the column name of summary.csv.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[non_exhaustive]
pub enum Axis {
    /// The controller ([`Controller`]).
    Controller,
    /// The scenario (built in, or a key of `[scenarios]`).
    Scenario,
    /// The number of drones N (2..=[`rollnash_model::MAX_DRONES`]); nominal: the base scenario's
    /// own count.
    Drones,
    /// The coalition structure of the rolling Nash game (1-based drone lists); nominal: every
    /// drone alone.
    Coalitions,
    /// How the controller follows the design's schedule (`controller.adaptation`:
    /// [`Adaptation`]); nominal: the base scenario's own.
    Adaptation,
    /// Whether the design knows the plant's schedule ([`ScheduleKnowledge`]: `schedule.design`
    /// = `"plant"` or `"none"`); nominal: the base scenario's own.
    Schedule,
    /// rho_w1, the factor of R_11.
    RhoW1,
    /// rho_w2, the factor of R_22.
    RhoW2,
    /// The formation angle alpha_F (deg).
    AlphaFDeg,
    /// The square-wave amplitude of the disturbance (N).
    DisturbanceN,
    /// Plant payload mass / design payload mass.
    PayloadMassFactor,
    /// Plant cable length / design cable length.
    CableLengthFactor,
    /// Where the controller runs (`controller.execution`: [`Execution`]); nominal: the base
    /// scenario's own (rolling Nash distributed, the LQR central).
    Execution,
    /// Where a central controller runs (`controller.station`: [`Station`]); nominal: the base
    /// scenario's own. A distributed run has none ([`RunConfig::normalize`]).
    Station,
    /// The communication delay in control samples (`communication.delay_samples`, at most
    /// [`MAX_DELAY_SAMPLES`]); nominal: the base scenario's own.
    Delay,
    /// The packet-loss probability (`communication.loss`, in [0, 1]); nominal: the base
    /// scenario's own.
    Loss,
    /// The factor of every sensor noise sigma (`sensors.noise_scale`, >= 0); nominal: the base
    /// scenario's own.
    NoiseScale,
    /// What the controllers get (`sensors.estimator`: [`EstimatorKind`]); nominal: the base
    /// scenario's own.
    Estimator,
    /// Dryden turbulence of a named intensity ([`TurbulenceLevel`]: `wind.turbulence`);
    /// nominal: the base scenario's own.
    Turbulence,
    /// The rotor-model input limits on or off ([`Saturation`]: `[actuators]`); nominal: the base
    /// scenario's own.
    Saturation,
    /// The noise seed (of the disturbance, and of the sensors, the links and the turbulence:
    /// [`stream_seed`]).
    Seed,
}

impl Axis {
    /// Every axis, in expansion order (the last varies fastest).
    pub const ALL: [Axis; 21] = [
        Axis::Controller,
        Axis::Scenario,
        Axis::Drones,
        Axis::Coalitions,
        Axis::Adaptation,
        Axis::Schedule,
        Axis::RhoW1,
        Axis::RhoW2,
        Axis::AlphaFDeg,
        Axis::DisturbanceN,
        Axis::PayloadMassFactor,
        Axis::CableLengthFactor,
        Axis::Execution,
        Axis::Station,
        Axis::Delay,
        Axis::Loss,
        Axis::NoiseScale,
        Axis::Estimator,
        Axis::Turbulence,
        Axis::Saturation,
        Axis::Seed,
    ];

    /// The axes of the practical constraints (issue 14, docs/robustness.md), in expansion order: a
    /// run whose block lists any of them runs on the N-drone closed loop with its constraints
    /// ([`RunConfig::is_practical`]).
    pub const PRACTICAL: [Axis; 8] = [
        Axis::Execution,
        Axis::Station,
        Axis::Delay,
        Axis::Loss,
        Axis::NoiseScale,
        Axis::Estimator,
        Axis::Turbulence,
        Axis::Saturation,
    ];

    /// The real-valued axes, in expansion order.
    pub const REALS: [Axis; 6] = [
        Axis::RhoW1,
        Axis::RhoW2,
        Axis::AlphaFDeg,
        Axis::DisturbanceN,
        Axis::PayloadMassFactor,
        Axis::CableLengthFactor,
    ];

    /// The name in the spec, the keys and the outputs.
    pub fn name(self) -> &'static str {
        match self {
            Axis::Controller => "controller",
            Axis::Scenario => "scenario",
            Axis::Drones => "drones",
            Axis::Coalitions => "coalitions",
            Axis::Adaptation => "adaptation",
            Axis::Schedule => "schedule",
            Axis::RhoW1 => "rho_w1",
            Axis::RhoW2 => "rho_w2",
            Axis::AlphaFDeg => "alpha_f_deg",
            Axis::DisturbanceN => "disturbance_n",
            Axis::PayloadMassFactor => "payload_mass_factor",
            Axis::CableLengthFactor => "cable_length_factor",
            Axis::Execution => "execution",
            Axis::Station => "station",
            Axis::Delay => "delay",
            Axis::Loss => "loss",
            Axis::NoiseScale => "noise_scale",
            Axis::Estimator => "estimator",
            Axis::Turbulence => "turbulence",
            Axis::Saturation => "saturation",
            Axis::Seed => "seed",
        }
    }

    /// The axis of a name (None for a name that is no axis).
    pub fn from_name(name: &str) -> Option<Axis> {
        Axis::ALL.into_iter().find(|a| a.name() == name)
    }

    /// The position among [`Axis::REALS`] (None for controller, scenario, drones, coalitions,
    /// adaptation, schedule, the practical axes and seed).
    pub(crate) fn real_index(self) -> Option<usize> {
        Axis::REALS.iter().position(|a| *a == self)
    }
}

impl fmt::Display for Axis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A controller of the matrix, written in the spec by its name (`nash`, `nash_feedback`, `lqr`); an
/// unknown name is a parse error that lists the known ones.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Controller {
    /// The rolling open-loop Nash controller (the paper's).
    Nash,
    /// The centralized LQR baseline.
    Lqr,
    /// The rolling feedback Nash controller (`controller.equilibrium = "feedback"`).
    NashFeedback,
}

impl Controller {
    /// Every controller.
    pub const ALL: [Controller; 3] = [Controller::Nash, Controller::Lqr, Controller::NashFeedback];

    /// The name in the spec, the keys and the outputs (the scenarios crate's
    /// `ControllerSpec::output_name`).
    pub fn name(self) -> &'static str {
        match self {
            Controller::Nash => "nash",
            Controller::Lqr => "lqr",
            Controller::NashFeedback => "nash_feedback",
        }
    }

    /// The scenarios crate's controller kind.
    pub fn kind(self) -> ControllerKind {
        match self {
            Controller::Nash | Controller::NashFeedback => ControllerKind::Nash,
            Controller::Lqr => ControllerKind::Lqr,
        }
    }

    /// The equilibrium of a Nash controller (open-loop for the LQR, which has one player).
    pub fn equilibrium(self) -> rollnash_scenarios::config::InformationStructure {
        match self {
            Controller::NashFeedback => rollnash_scenarios::config::InformationStructure::Feedback,
            Controller::Nash | Controller::Lqr => {
                rollnash_scenarios::config::InformationStructure::OpenLoop
            }
        }
    }
}

impl fmt::Display for Controller {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A value of the `schedule` axis: whether the controller's design is told the plant's schedule.
/// Written in the spec by its name (`known`, `unknown`); an unknown name is a parse error that
/// lists the known ones.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum ScheduleKnowledge {
    /// The design knows the plant's schedule: `schedule.design = "plant"`.
    Known,
    /// The change is unknown to the design, which stays at its `[design]` parameters:
    /// `schedule.design = "none"`.
    Unknown,
}

impl ScheduleKnowledge {
    /// Both values.
    pub const ALL: [ScheduleKnowledge; 2] = [ScheduleKnowledge::Known, ScheduleKnowledge::Unknown];

    /// The name in the spec, the keys and the outputs.
    pub fn name(self) -> &'static str {
        match self {
            ScheduleKnowledge::Known => "known",
            ScheduleKnowledge::Unknown => "unknown",
        }
    }

    /// The scenario's `schedule.design` of this value.
    pub fn design_schedule(self) -> DesignSchedule {
        match self {
            ScheduleKnowledge::Known => DesignSchedule::Plant,
            ScheduleKnowledge::Unknown => DesignSchedule::None,
        }
    }
}

impl fmt::Display for ScheduleKnowledge {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A value of the `turbulence` axis: no turbulence, or Dryden turbulence of one of
/// MIL-HDBK-1797's low-altitude intensities (`rollnash_scenarios::practical::Intensity`: wind
/// speed at 6 m of 15, 30 and 45 knots) with the other turbulence fields at their defaults
/// ([`TurbulenceSpec::of`]). Written in the spec by its name; an unknown name is a parse error
/// that lists the known ones.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum TurbulenceLevel {
    /// `wind.turbulence` absent (the `[wind]` table, with its drag, is still there).
    None,
    /// W20 = 15 knots.
    Light,
    /// W20 = 30 knots.
    Moderate,
    /// W20 = 45 knots.
    Severe,
}

impl TurbulenceLevel {
    /// Every level, mildest first.
    pub const ALL: [TurbulenceLevel; 4] = [
        TurbulenceLevel::None,
        TurbulenceLevel::Light,
        TurbulenceLevel::Moderate,
        TurbulenceLevel::Severe,
    ];

    /// The name in the spec, the keys and the outputs.
    pub fn name(self) -> &'static str {
        match self {
            TurbulenceLevel::None => "none",
            TurbulenceLevel::Light => "light",
            TurbulenceLevel::Moderate => "moderate",
            TurbulenceLevel::Severe => "severe",
        }
    }

    /// The intensity (None for no turbulence).
    pub fn intensity(self) -> Option<Intensity> {
        match self {
            TurbulenceLevel::None => None,
            TurbulenceLevel::Light => Some(Intensity::Light),
            TurbulenceLevel::Moderate => Some(Intensity::Moderate),
            TurbulenceLevel::Severe => Some(Intensity::Severe),
        }
    }

    /// The scenario's `wind.turbulence` of this level.
    pub fn spec(self) -> Option<TurbulenceSpec> {
        self.intensity().map(TurbulenceSpec::of)
    }
}

impl fmt::Display for TurbulenceLevel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A value of the `saturation` axis: the plant's input limits of the rotor model
/// (`rollnash_scenarios::practical::ActuatorSpec`) off or on. Written in the spec by its name;
/// an unknown name is a parse error that lists the known ones.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Saturation {
    /// No `[actuators]` table: the plant applies every commanded input.
    Off,
    /// `[actuators]` at its defaults ([`ActuatorSpec::default`]: four 4 N rotors on 0.12 m arms).
    On,
}

impl Saturation {
    /// Both values.
    pub const ALL: [Saturation; 2] = [Saturation::Off, Saturation::On];

    /// The name in the spec, the keys and the outputs.
    pub fn name(self) -> &'static str {
        match self {
            Saturation::Off => "off",
            Saturation::On => "on",
        }
    }

    /// The scenario's `[actuators]` of this value.
    pub fn spec(self) -> Option<ActuatorSpec> {
        match self {
            Saturation::Off => None,
            Saturation::On => Some(ActuatorSpec::default()),
        }
    }
}

impl fmt::Display for Saturation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A random stream of a run besides the disturbance noise (whose seed is the run's seed).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Stream {
    /// The measurement noise (`sensors.seed`).
    Sensors,
    /// The packet losses (`communication.seed`).
    Communication,
    /// The Dryden turbulence (`wind.turbulence.seed`).
    Turbulence,
}

/// Offset between the seeds of two streams of one run ([`stream_seed`]).
pub const STREAM_SEED_STRIDE: u64 = 1_000_000;

/// The seed of `stream` in a run of seed `seed`: `seed + k * 1_000_000` (wrapping), k = 1 for the
/// sensors, 2 for the communication, 3 for the turbulence. Each stream is
/// `ChaCha8Rng::seed_from_u64` of its seed, so equal seeds would give equal draws: the offsets
/// keep the four streams of a run (the disturbance's has the run's seed itself) apart, and a seed
/// axis of n seeds gives n independent realizations of every stream (a stream of one run meets a
/// stream of another only when their seeds differ by a multiple of 1_000_000: never within a
/// seed range of fewer than 1_000_000 seeds).
pub fn stream_seed(seed: u64, stream: Stream) -> u64 {
    let k = match stream {
        Stream::Sensors => 1,
        Stream::Communication => 2,
        Stream::Turbulence => 3,
    };
    seed.wrapping_add(k * STREAM_SEED_STRIDE)
}

/// The built-in scenario names (the paper's two), from `rollnash_scenarios::builtin`.
pub const BUILTIN_SCENARIOS: [&str; 2] = rollnash_scenarios::builtin::BUILTIN_NAMES;

/// Why a spec file is rejected (before any run starts). Every message names the spec file (or
/// the manifest that holds the spec text) and the dotted field path.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SpecError {
    /// The spec file could not be read.
    #[error("cannot read spec {}: {source}", path.display())]
    Io {
        /// The spec path.
        path: PathBuf,
        /// The IO error.
        #[source]
        source: std::io::Error,
    },
    /// The spec file is larger than [`crate::limits::MAX_SPEC_BYTES`] (counted on the bytes
    /// read: an endless input such as /dev/zero stops there) or is not UTF-8.
    #[error("spec {source}")]
    Read {
        /// The reader's error, naming the file and the limit.
        source: rollnash_infile::ReadError,
    },
    /// Malformed TOML, an unknown field, or a value of the wrong type: the line, the dotted path of
    /// the field (where the parser locates it) and what is accepted.
    #[error("spec {origin}{}: {}{message}", line.map(|l| format!(" line {l}")).unwrap_or_default(), if field.is_empty() { String::new() } else { format!("`{field}`: ") })]
    Parse {
        /// Where the text came from.
        origin: String,
        /// 1-based line of the offending text, where the parser reports it.
        line: Option<usize>,
        /// The dotted field path (empty when the parser does not locate the error in a field).
        field: String,
        /// The parser's message (what is wrong and what is accepted).
        message: String,
    },
    /// A field's value is out of its domain or over a limit (names the field, the value and what
    /// is accepted).
    #[error("spec {origin}: `{field}`{context}: {reason}")]
    Field {
        /// Where the text came from.
        origin: String,
        /// The dotted field path, e.g. `block[1].rho_w1[2]`.
        field: String,
        /// Which block or criterion, e.g. ` (block "weights")` (may be empty).
        context: String,
        /// What is wrong, with the value and the accepted range.
        reason: String,
    },
    /// A scenario of the spec (an entry of `[scenarios]`) could not be loaded or does not suit
    /// the matrix.
    #[error("spec {origin}: scenario `{name}`: {reason}")]
    Scenario {
        /// Where the spec came from.
        origin: String,
        /// The scenario name.
        name: String,
        /// What is wrong.
        reason: String,
    },
}

impl SpecError {
    /// The error with its origin (spec file or manifest) set.
    pub fn in_origin(mut self, from: &str) -> Self {
        match &mut self {
            SpecError::Parse { origin, .. }
            | SpecError::Field { origin, .. }
            | SpecError::Scenario { origin, .. } => *origin = from.to_string(),
            SpecError::Io { .. } | SpecError::Read { .. } => {}
        }
        self
    }
}

/// What a seed field accepts (messages).
const SEED_EXPECTED: &str = "a seed: an integer >= 0";

/// A number written as a TOML integer or float.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Num(f64);

impl<'de> Deserialize<'de> for Num {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Num;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a number (an integer or a float, e.g. 1 or 0.5)")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Num, E> {
                Ok(Num(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Num, E> {
                Ok(Num(v as f64))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Num, E> {
                Ok(Num(v))
            }
        }
        d.deserialize_any(V)
    }
}

/// A seed (an integer >= 0), with a message that says so.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Seed(u64);

impl<'de> Deserialize<'de> for Seed {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Seed;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(SEED_EXPECTED)
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Seed, E> {
                u64::try_from(v)
                    .map(Seed)
                    .map_err(|_| E::invalid_value(de::Unexpected::Signed(v), &self))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Seed, E> {
                Ok(Seed(v))
            }
        }
        d.deserialize_any(V)
    }
}

fn de_f64_list<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<Vec<f64>>, D::Error> {
    let v: Option<Vec<Num>> = Option::deserialize(d)?;
    Ok(v.map(|v| v.into_iter().map(|n| n.0).collect()))
}

fn de_f64<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Num::deserialize(d)?.0)
}

fn de_seed<'de, D: serde::Deserializer<'de>>(d: D) -> Result<u64, D::Error> {
    Ok(Seed::deserialize(d)?.0)
}

fn de_count<'de, D: serde::Deserializer<'de>>(d: D) -> Result<usize, D::Error> {
    // Counts above usize (64-bit: never) saturate; the limit check then names the value.
    Ok(usize::try_from(Seed::deserialize(d)?.0).unwrap_or(usize::MAX))
}

/// What a drone field holds, for the parser's message.
#[derive(Clone, Copy)]
enum DroneField {
    /// A drone count N (the `drones` axis).
    Count,
    /// A 1-based drone number (a member of a coalition).
    Number,
}

/// An integer >= 0 for a drone field; its range is checked by [`Spec::validate`], which names the
/// field, the value and the limit.
struct DroneVisitor(DroneField);

impl Visitor<'_> for DroneVisitor {
    type Value = usize;
    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let max = rollnash_model::MAX_DRONES;
        match self.0 {
            DroneField::Count => write!(f, "a drone count: an integer in 2..={max}"),
            DroneField::Number => write!(f, "a drone number: an integer in 1..={max}"),
        }
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<usize, E> {
        u64::try_from(v)
            .map_err(|_| E::invalid_value(de::Unexpected::Signed(v), &self))
            .and_then(|v| self.visit_u64(v))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<usize, E> {
        // Above usize (64-bit: never) saturates; the range check then names the value.
        Ok(usize::try_from(v).unwrap_or(usize::MAX))
    }
}

/// A communication delay (control samples) of the `delay` axis; its limit is checked by
/// [`Spec::validate`], which names the field, the value and the limit.
struct Delay(usize);

impl<'de> Deserialize<'de> for Delay {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = usize;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(
                    f,
                    "a delay in control samples: an integer in 0..={MAX_DELAY_SAMPLES}"
                )
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<usize, E> {
                u64::try_from(v)
                    .map_err(|_| E::invalid_value(de::Unexpected::Signed(v), &self))
                    .and_then(|v| self.visit_u64(v))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<usize, E> {
                // Above usize (64-bit: never) saturates; the limit check then names the value.
                Ok(usize::try_from(v).unwrap_or(usize::MAX))
            }
        }
        d.deserialize_any(V).map(Delay)
    }
}

fn de_delays<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<Vec<usize>>, D::Error> {
    let v: Option<Vec<Delay>> = Option::deserialize(d)?;
    Ok(v.map(|v| v.into_iter().map(|n| n.0).collect()))
}

/// A drone count N of the `drones` axis.
struct DroneCount(usize);

impl<'de> Deserialize<'de> for DroneCount {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(DroneVisitor(DroneField::Count))
            .map(DroneCount)
    }
}

/// A 1-based drone number in a coalition.
struct DroneNumber(usize);

impl<'de> Deserialize<'de> for DroneNumber {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(DroneVisitor(DroneField::Number))
            .map(DroneNumber)
    }
}

fn de_drones<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<Vec<usize>>, D::Error> {
    let v: Option<Vec<DroneCount>> = Option::deserialize(d)?;
    Ok(v.map(|v| v.into_iter().map(|n| n.0).collect()))
}

/// A list of coalition structures: each structure a list of coalitions, each a list of drones.
type Structures = Vec<Vec<Vec<usize>>>;

fn de_coalitions<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<Structures>, D::Error> {
    let v: Option<Vec<Vec<Vec<DroneNumber>>>> = Option::deserialize(d)?;
    Ok(v.map(|v| {
        v.into_iter()
            .map(|s| {
                s.into_iter()
                    .map(|c| c.into_iter().map(|n| n.0).collect())
                    .collect()
            })
            .collect()
    }))
}

/// The canonical form of a coalition structure (1-based drone lists): each coalition's drones
/// sorted, coalitions of one drone left out (a drone alone is its own player either way), the rest
/// sorted. Equal structures have equal forms, and the N-drone design gives them the same players
/// (`rollnash_scenarios::fleet_design`: every unlisted drone alone, players ordered by their
/// smallest drone). `[]` is every drone alone.
pub fn canonical_coalitions(structure: &[Vec<usize>]) -> Vec<Vec<usize>> {
    let mut v: Vec<Vec<usize>> = structure
        .iter()
        .filter(|c| c.len() > 1)
        .map(|c| {
            let mut c = c.clone();
            c.sort_unstable();
            c
        })
        .collect();
    v.sort();
    v
}

/// A coalition structure as text (keys, summaries, plots): `none` when every drone is alone, else
/// each coalition of two or more drones in braces, in canonical order, e.g. `{1,2}` or
/// `{1,2}{3,4}`.
pub fn coalitions_text(structure: &[Vec<usize>]) -> String {
    let c = canonical_coalitions(structure);
    if c.is_empty() {
        return "none".into();
    }
    c.iter()
        .map(|m| {
            let d: Vec<String> = m.iter().map(|d| d.to_string()).collect();
            format!("{{{}}}", d.join(","))
        })
        .collect()
}

/// Seeds: a list, or an inclusive range `{ from = 1, to = 10 }`.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum SeedAxis {
    /// Explicit seeds.
    List(Vec<u64>),
    /// `from..=to`.
    Range {
        /// First seed.
        from: u64,
        /// Last seed (inclusive).
        to: u64,
    },
}

impl<'de> Deserialize<'de> for SeedAxis {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = SeedAxis;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(
                    "seeds: a list of integers >= 0 (e.g. [1, 2, 3]) or an inclusive range { from = 1, to = 10 }",
                )
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut a: A) -> Result<SeedAxis, A::Error> {
                let mut v = Vec::new();
                while let Some(Seed(s)) = a.next_element()? {
                    v.push(s);
                }
                Ok(SeedAxis::List(v))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut a: A) -> Result<SeedAxis, A::Error> {
                const FIELDS: &[&str] = &["from", "to"];
                let (mut from, mut to) = (None, None);
                while let Some(k) = a.next_key::<String>()? {
                    let slot = match k.as_str() {
                        "from" => &mut from,
                        "to" => &mut to,
                        other => return Err(de::Error::unknown_field(other, FIELDS)),
                    };
                    if slot.is_some() {
                        return Err(de::Error::custom(format!("duplicate field `{k}`")));
                    }
                    *slot = Some(a.next_value::<Seed>()?.0);
                }
                match (from, to) {
                    (Some(from), Some(to)) => Ok(SeedAxis::Range { from, to }),
                    (None, _) => Err(de::Error::missing_field("from")),
                    (_, None) => Err(de::Error::missing_field("to")),
                }
            }
        }
        d.deserialize_any(V)
    }
}

impl SeedAxis {
    fn values(&self) -> Vec<u64> {
        match self {
            SeedAxis::List(v) => v.clone(),
            SeedAxis::Range { from, to } if from <= to => (*from..=*to).collect(),
            SeedAxis::Range { .. } => Vec::new(),
        }
    }

    fn len(&self) -> u128 {
        match self {
            SeedAxis::List(v) => v.len() as u128,
            SeedAxis::Range { from, to } if from <= to => (*to - *from) as u128 + 1,
            SeedAxis::Range { .. } => 0,
        }
    }
}

/// The axis values of the runs a block does not vary (defaults: the paper's configuration).
///
/// `drones` and `coalitions` have no entry here: a block that does not list them runs the base
/// scenario's own drone count (its `drones`, or the paper's two-drone pipeline without it) with
/// every drone alone. Nor have `adaptation` and `schedule`: a block that does not list them runs
/// the base scenario's own `controller.adaptation` and `schedule.design`. Nor have the practical
/// axes ([`Axis::PRACTICAL`]): a block that does not list them runs the base scenario's own
/// `[sensors]`, `[communication]`, `[actuators]`, `[wind]` and `controller.execution`/`station`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Nominal {
    /// The controller.
    pub controller: Controller,
    /// Scenario name (built in, or a key of `[scenarios]`).
    pub scenario: String,
    /// rho_w1 (scales R_11).
    #[serde(deserialize_with = "de_f64")]
    pub rho_w1: f64,
    /// rho_w2 (scales R_22).
    #[serde(deserialize_with = "de_f64")]
    pub rho_w2: f64,
    /// Formation angle alpha_F (deg); the design is re-linearized and the scenario rotated with it.
    #[serde(deserialize_with = "de_f64")]
    pub alpha_f_deg: f64,
    /// Square-wave amplitude of the disturbance (N); the white noise (sigma 0.1 N) stays.
    #[serde(deserialize_with = "de_f64")]
    pub disturbance_n: f64,
    /// Noise seed.
    #[serde(deserialize_with = "de_seed")]
    pub seed: u64,
    /// Plant payload mass / design payload mass.
    #[serde(deserialize_with = "de_f64")]
    pub payload_mass_factor: f64,
    /// Plant cable length / design cable length.
    #[serde(deserialize_with = "de_f64")]
    pub cable_length_factor: f64,
}

impl Nominal {
    /// The values of the real axes, in [`Axis::REALS`] order.
    pub fn reals(&self) -> [f64; 6] {
        [
            self.rho_w1,
            self.rho_w2,
            self.alpha_f_deg,
            self.disturbance_n,
            self.payload_mass_factor,
            self.cable_length_factor,
        ]
    }
}

impl Default for Nominal {
    fn default() -> Self {
        Self {
            controller: Controller::Nash,
            scenario: "paper-scenario1".into(),
            rho_w1: 1.0,
            rho_w2: 1.0,
            alpha_f_deg: 0.0,
            disturbance_n: 0.5,
            seed: 1,
            payload_mass_factor: 1.0,
            cable_length_factor: 1.0,
        }
    }
}

/// One block: a full factorial over the axes it lists.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Block {
    /// Block name (unique, used in outputs and criteria).
    pub name: String,
    /// Controllers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<Vec<Controller>>,
    /// Scenario names.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario: Option<Vec<String>>,
    /// Drone counts N (2..=[`rollnash_model::MAX_DRONES`]).
    #[serde(
        default,
        deserialize_with = "de_drones",
        skip_serializing_if = "Option::is_none"
    )]
    pub drones: Option<Vec<usize>>,
    /// Coalition structures, each a list of coalitions of 1-based drones (`[]`: every drone
    /// alone).
    #[serde(
        default,
        deserialize_with = "de_coalitions",
        skip_serializing_if = "Option::is_none"
    )]
    pub coalitions: Option<Vec<Vec<Vec<usize>>>>,
    /// Adaptations (`fixed`, `frozen`, `ltv`); anything but `fixed` needs a run on the N-drone
    /// model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adaptation: Option<Vec<Adaptation>>,
    /// Schedule knowledge (`known`, `unknown`); only for base scenarios with a `[schedule]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub schedule: Option<Vec<ScheduleKnowledge>>,
    /// rho_w1 values.
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub rho_w1: Option<Vec<f64>>,
    /// rho_w2 values.
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub rho_w2: Option<Vec<f64>>,
    /// alpha_F values (deg).
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub alpha_f_deg: Option<Vec<f64>>,
    /// Square-wave amplitudes (N).
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub disturbance_n: Option<Vec<f64>>,
    /// Payload mass factors.
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub payload_mass_factor: Option<Vec<f64>>,
    /// Cable length factors.
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub cable_length_factor: Option<Vec<f64>>,
    /// Executions (`distributed`, `central`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub execution: Option<Vec<Execution>>,
    /// Stations of a central controller (`drone1`, `ground`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub station: Option<Vec<Station>>,
    /// Communication delays (control samples, at most [`MAX_DELAY_SAMPLES`]).
    #[serde(
        default,
        deserialize_with = "de_delays",
        skip_serializing_if = "Option::is_none"
    )]
    pub delay: Option<Vec<usize>>,
    /// Packet-loss probabilities, in [0, 1].
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub loss: Option<Vec<f64>>,
    /// Sensor noise scales (>= 0).
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub noise_scale: Option<Vec<f64>>,
    /// Estimators (`none`, `kalman`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimator: Option<Vec<EstimatorKind>>,
    /// Turbulence levels (`none`, `light`, `moderate`, `severe`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turbulence: Option<Vec<TurbulenceLevel>>,
    /// Input saturation (`off`, `on`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub saturation: Option<Vec<Saturation>>,
    /// Noise seeds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<SeedAxis>,
}

impl Block {
    /// True when the block lists axis `axis` (has its field): for an axis without a `[nominal]`
    /// entry, exactly when its runs set the axis ([`RunConfig::sets`]).
    pub fn lists(&self, axis: Axis) -> bool {
        match axis {
            Axis::Controller => self.controller.is_some(),
            Axis::Scenario => self.scenario.is_some(),
            Axis::Drones => self.drones.is_some(),
            Axis::Coalitions => self.coalitions.is_some(),
            Axis::Adaptation => self.adaptation.is_some(),
            Axis::Schedule => self.schedule.is_some(),
            Axis::RhoW1 => self.rho_w1.is_some(),
            Axis::RhoW2 => self.rho_w2.is_some(),
            Axis::AlphaFDeg => self.alpha_f_deg.is_some(),
            Axis::DisturbanceN => self.disturbance_n.is_some(),
            Axis::PayloadMassFactor => self.payload_mass_factor.is_some(),
            Axis::CableLengthFactor => self.cable_length_factor.is_some(),
            Axis::Execution => self.execution.is_some(),
            Axis::Station => self.station.is_some(),
            Axis::Delay => self.delay.is_some(),
            Axis::Loss => self.loss.is_some(),
            Axis::NoiseScale => self.noise_scale.is_some(),
            Axis::Estimator => self.estimator.is_some(),
            Axis::Turbulence => self.turbulence.is_some(),
            Axis::Saturation => self.saturation.is_some(),
            Axis::Seed => self.seed.is_some(),
        }
    }
}

/// A condition every selected run must meet.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Requirement {
    /// The design exists (no DARE / Nash existence failure at design time).
    DesignOk,
    /// No divergence (non-finite state, bounds of the simulation exceeded, model failure).
    NoDivergence,
    /// No controller failure during the run (e.g. no Nash solution).
    NoControllerError,
    /// All M samples were simulated.
    Completed,
    /// `stable`: design ok, completed, no divergence, no controller error.
    Stable,
    /// No sample with a cable tension <= 0.
    NoSlack,
}

impl Requirement {
    /// The name used in the spec.
    pub fn name(self) -> &'static str {
        match self {
            Requirement::DesignOk => "design_ok",
            Requirement::NoDivergence => "no_divergence",
            Requirement::NoControllerError => "no_controller_error",
            Requirement::Completed => "completed",
            Requirement::Stable => "stable",
            Requirement::NoSlack => "no_slack",
        }
    }
}

/// Restricts a criterion to runs whose axis values are in the given lists.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Where {
    /// Controllers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<Vec<Controller>>,
    /// Scenario names.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario: Option<Vec<String>>,
    /// Drone counts N (2..=[`rollnash_model::MAX_DRONES`]): runs whose block lists one of them
    /// (a run at the base scenario's own count has no `drones` value and is not selected).
    #[serde(
        default,
        deserialize_with = "de_drones",
        skip_serializing_if = "Option::is_none"
    )]
    pub drones: Option<Vec<usize>>,
    /// Coalition structures (compared in canonical form; `[]` selects the runs where every drone
    /// is alone, the LQR's included).
    #[serde(
        default,
        deserialize_with = "de_coalitions",
        skip_serializing_if = "Option::is_none"
    )]
    pub coalitions: Option<Vec<Vec<Vec<usize>>>>,
    /// Adaptations: runs whose block lists one of them (a run at the base scenario's own
    /// adaptation has no `adaptation` value and is not selected).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adaptation: Option<Vec<Adaptation>>,
    /// Schedule knowledge: runs whose block lists one of them (as for `adaptation`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub schedule: Option<Vec<ScheduleKnowledge>>,
    /// rho_w1 values.
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub rho_w1: Option<Vec<f64>>,
    /// rho_w2 values.
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub rho_w2: Option<Vec<f64>>,
    /// alpha_F values.
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub alpha_f_deg: Option<Vec<f64>>,
    /// Amplitudes.
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub disturbance_n: Option<Vec<f64>>,
    /// Payload mass factors.
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub payload_mass_factor: Option<Vec<f64>>,
    /// Cable length factors.
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub cable_length_factor: Option<Vec<f64>>,
    /// Executions: runs whose block lists one of them (as for `adaptation`; so for every practical
    /// axis below).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub execution: Option<Vec<Execution>>,
    /// Stations of a central controller (`drone1`, `ground`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub station: Option<Vec<Station>>,
    /// Communication delays (control samples, at most [`MAX_DELAY_SAMPLES`]).
    #[serde(
        default,
        deserialize_with = "de_delays",
        skip_serializing_if = "Option::is_none"
    )]
    pub delay: Option<Vec<usize>>,
    /// Packet-loss probabilities, in [0, 1].
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub loss: Option<Vec<f64>>,
    /// Sensor noise scales (>= 0).
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub noise_scale: Option<Vec<f64>>,
    /// Estimators (`none`, `kalman`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimator: Option<Vec<EstimatorKind>>,
    /// Turbulence levels (`none`, `light`, `moderate`, `severe`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turbulence: Option<Vec<TurbulenceLevel>>,
    /// Input saturation (`off`, `on`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub saturation: Option<Vec<Saturation>>,
    /// Seeds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<SeedAxis>,
}

/// A named pass/fail criterion: every selected run meets every requirement.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Criterion {
    /// Name (unique).
    pub name: String,
    /// What it checks, in words (printed in the summary).
    #[serde(default)]
    pub description: String,
    /// The requirements (at least one).
    pub require: Vec<Requirement>,
    /// Only runs belonging to one of these blocks (absent: all blocks).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub blocks: Option<Vec<String>>,
    /// Only runs whose axis values are in these lists (absent: no restriction).
    #[serde(default, rename = "where")]
    pub filter: Where,
}

/// Summary settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SummarySpec {
    /// The ratio `numerator / denominator` controller pair (default nash / lqr).
    pub ratio: [Controller; 2],
    /// Bootstrap resamples for the ratio confidence intervals.
    #[serde(deserialize_with = "de_count")]
    pub bootstrap_resamples: usize,
    /// Seed of the bootstrap generator (the intervals are deterministic).
    #[serde(deserialize_with = "de_seed")]
    pub bootstrap_seed: u64,
    /// Confidence level of the intervals, in (0, 1).
    #[serde(deserialize_with = "de_f64")]
    pub confidence: f64,
}

impl Default for SummarySpec {
    fn default() -> Self {
        Self {
            ratio: [Controller::Nash, Controller::Lqr],
            bootstrap_resamples: 2000,
            bootstrap_seed: 1,
            confidence: 0.95,
        }
    }
}

/// A validation matrix spec (the TOML file).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// Name of the spec (outputs, manifests).
    pub name: String,
    /// Controller mode of every run (default cached: the first-stage gain computed once, equal to
    /// resolve for the time-invariant design to 1e-10).
    #[serde(default = "default_mode")]
    pub mode: ControllerMode,
    /// Optional cap on every scenario's duration (s): shorter runs for smoke tests. Absent: the
    /// scenarios' own durations.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_duration_s: Option<f64>,
    /// Extra scenario files by name (paths relative to the spec file).
    #[serde(default)]
    pub scenarios: std::collections::BTreeMap<String, PathBuf>,
    /// Values of the axes a block does not list.
    #[serde(default)]
    pub nominal: Nominal,
    /// Summary settings.
    #[serde(default)]
    pub summary: SummarySpec,
    /// The blocks (at least one).
    #[serde(rename = "block")]
    pub blocks: Vec<Block>,
    /// Pass/fail criteria.
    #[serde(default, rename = "criterion")]
    pub criteria: Vec<Criterion>,
    /// Directory the `[scenarios]` paths are relative to (the spec file's; not part of the spec).
    #[serde(skip)]
    pub base_dir: Option<PathBuf>,
}

fn default_mode() -> ControllerMode {
    ControllerMode::Cached
}

/// One run's configuration (one value per axis).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// Controller.
    pub controller: Controller,
    /// Scenario name.
    pub scenario: String,
    /// Drones N; None (absent in JSON, left out of the key): the base scenario's own count, 2 for
    /// a scenario without `drones`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drones: Option<usize>,
    /// The coalitions of the rolling Nash game in canonical form ([`canonical_coalitions`]);
    /// empty (absent in JSON, left out of the key): every drone alone. Always empty for the LQR,
    /// which has no players ([`RunConfig::normalize`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub coalitions: Vec<Vec<usize>>,
    /// The controller's adaptation; None (absent in JSON, left out of the key): the base
    /// scenario's own `controller.adaptation`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adaptation: Option<Adaptation>,
    /// Whether the design knows the plant's schedule; None (absent in JSON, left out of the key):
    /// the base scenario's own `schedule.design`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub schedule: Option<ScheduleKnowledge>,
    /// rho_w1.
    pub rho_w1: f64,
    /// rho_w2.
    pub rho_w2: f64,
    /// alpha_F (deg).
    pub alpha_f_deg: f64,
    /// Square-wave amplitude (N).
    pub disturbance_n: f64,
    /// Plant payload mass factor.
    pub payload_mass_factor: f64,
    /// Plant cable length factor.
    pub cable_length_factor: f64,
    /// `controller.execution`; None (absent in JSON, left out of the key, as for every practical
    /// axis below): the base scenario's own.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub execution: Option<Execution>,
    /// `controller.station`; always None for a distributed run ([`RunConfig::normalize`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub station: Option<Station>,
    /// `communication.delay_samples`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delay: Option<usize>,
    /// `communication.loss`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub loss: Option<f64>,
    /// `sensors.noise_scale`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_scale: Option<f64>,
    /// `sensors.estimator`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimator: Option<EstimatorKind>,
    /// `wind.turbulence`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turbulence: Option<TurbulenceLevel>,
    /// `[actuators]` off or on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub saturation: Option<Saturation>,
    /// Noise seed.
    pub seed: u64,
}

/// A value of one axis, for grouping and display.
#[derive(Clone, Debug, PartialEq)]
pub enum AxisValue {
    /// A controller.
    Controller(Controller),
    /// A scenario name.
    Name(String),
    /// A drone count (None: the base scenario's own, shown empty).
    Drones(Option<usize>),
    /// A coalition structure, canonical (shown as [`coalitions_text`] gives it).
    Coalitions(Vec<Vec<usize>>),
    /// An adaptation (None: the base scenario's own, shown empty).
    Adaptation(Option<Adaptation>),
    /// Schedule knowledge (None: the base scenario's own, shown empty).
    Schedule(Option<ScheduleKnowledge>),
    /// A real value.
    Real(f64),
    /// An execution (None: the base scenario's own, shown empty; so for the values below).
    Execution(Option<Execution>),
    /// A station.
    Station(Option<Station>),
    /// A communication delay (control samples).
    Delay(Option<usize>),
    /// A real value of an axis without a `[nominal]` entry (`loss`, `noise_scale`).
    OptReal(Option<f64>),
    /// An estimator.
    Estimator(Option<EstimatorKind>),
    /// A turbulence level.
    Turbulence(Option<TurbulenceLevel>),
    /// Saturation off or on.
    Saturation(Option<Saturation>),
    /// A seed.
    Seed(u64),
}

impl fmt::Display for AxisValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AxisValue::Controller(c) => write!(f, "{c}"),
            AxisValue::Name(s) => write!(f, "{s}"),
            AxisValue::Drones(Some(n)) => write!(f, "{n}"),
            AxisValue::Drones(None) => Ok(()),
            AxisValue::Coalitions(c) => f.write_str(&coalitions_text(c)),
            AxisValue::Adaptation(Some(a)) => f.write_str(a.name()),
            AxisValue::Schedule(Some(k)) => f.write_str(k.name()),
            AxisValue::Adaptation(None) | AxisValue::Schedule(None) => Ok(()),
            AxisValue::Real(v) => write!(f, "{v}"),
            AxisValue::Execution(Some(e)) => f.write_str(e.name()),
            AxisValue::Station(Some(st)) => f.write_str(st.name()),
            AxisValue::Delay(Some(d)) => write!(f, "{d}"),
            AxisValue::OptReal(Some(v)) => write!(f, "{v}"),
            AxisValue::Estimator(Some(e)) => f.write_str(e.name()),
            AxisValue::Turbulence(Some(t)) => f.write_str(t.name()),
            AxisValue::Saturation(Some(x)) => f.write_str(x.name()),
            AxisValue::Execution(None)
            | AxisValue::Station(None)
            | AxisValue::Delay(None)
            | AxisValue::OptReal(None)
            | AxisValue::Estimator(None)
            | AxisValue::Turbulence(None)
            | AxisValue::Saturation(None) => Ok(()),
            AxisValue::Seed(s) => write!(f, "{s}"),
        }
    }
}

impl RunConfig {
    /// The value of axis `axis`.
    pub fn get(&self, axis: Axis) -> AxisValue {
        match axis {
            Axis::Controller => AxisValue::Controller(self.controller),
            Axis::Scenario => AxisValue::Name(self.scenario.clone()),
            Axis::Drones => AxisValue::Drones(self.drones),
            Axis::Coalitions => AxisValue::Coalitions(self.coalitions.clone()),
            Axis::Adaptation => AxisValue::Adaptation(self.adaptation),
            Axis::Schedule => AxisValue::Schedule(self.schedule),
            Axis::RhoW1 => AxisValue::Real(self.rho_w1),
            Axis::RhoW2 => AxisValue::Real(self.rho_w2),
            Axis::AlphaFDeg => AxisValue::Real(self.alpha_f_deg),
            Axis::DisturbanceN => AxisValue::Real(self.disturbance_n),
            Axis::PayloadMassFactor => AxisValue::Real(self.payload_mass_factor),
            Axis::CableLengthFactor => AxisValue::Real(self.cable_length_factor),
            Axis::Execution => AxisValue::Execution(self.execution),
            Axis::Station => AxisValue::Station(self.station),
            Axis::Delay => AxisValue::Delay(self.delay),
            Axis::Loss => AxisValue::OptReal(self.loss),
            Axis::NoiseScale => AxisValue::OptReal(self.noise_scale),
            Axis::Estimator => AxisValue::Estimator(self.estimator),
            Axis::Turbulence => AxisValue::Turbulence(self.turbulence),
            Axis::Saturation => AxisValue::Saturation(self.saturation),
            Axis::Seed => AxisValue::Seed(self.seed),
        }
    }

    /// True when the run sets axis `axis` (false for an axis whose value is the base scenario's
    /// own: `drones`, `adaptation`, `schedule`, the practical axes when None, `coalitions` when
    /// every drone is alone); the key shows exactly these axes and the always-set ones.
    pub fn sets(&self, axis: Axis) -> bool {
        match axis {
            Axis::Drones => self.drones.is_some(),
            Axis::Coalitions => !self.coalitions.is_empty(),
            Axis::Adaptation => self.adaptation.is_some(),
            Axis::Schedule => self.schedule.is_some(),
            Axis::Execution => self.execution.is_some(),
            Axis::Station => self.station.is_some(),
            Axis::Delay => self.delay.is_some(),
            Axis::Loss => self.loss.is_some(),
            Axis::NoiseScale => self.noise_scale.is_some(),
            Axis::Estimator => self.estimator.is_some(),
            Axis::Turbulence => self.turbulence.is_some(),
            Axis::Saturation => self.saturation.is_some(),
            _ => true,
        }
    }

    /// True when the run sets a practical axis ([`Axis::PRACTICAL`]): it runs on the N-drone
    /// closed loop with its constraints (`backend::scenario_for` gives it a practical table in
    /// any case, so that every run of its block takes the same path).
    pub fn is_practical(&self) -> bool {
        Axis::PRACTICAL.iter().any(|a| self.sets(*a))
    }

    /// The value of a numeric axis (the real axes, `drones`, `delay`, `loss`, `noise_scale`,
    /// `seed`), None for another axis or an axis the run does not set.
    pub fn number(&self, axis: Axis) -> Option<f64> {
        match axis {
            Axis::Drones => self.drones.map(|n| n as f64),
            Axis::Delay => self.delay.map(|d| d as f64),
            Axis::Loss => self.loss,
            Axis::NoiseScale => self.noise_scale,
            Axis::Seed => Some(self.seed as f64),
            a => a.real_index().map(|i| self.reals()[i]),
        }
    }

    /// The execution in effect as far as the configuration says: its `execution`, else the
    /// scenarios crate's default for its controller (rolling Nash distributed, the LQR central;
    /// a base scenario file's own `controller.execution` is not known here).
    pub fn execution_or_default(&self) -> Execution {
        self.execution.unwrap_or(match self.controller {
            Controller::Nash | Controller::NashFeedback => Execution::Distributed,
            Controller::Lqr => Execution::Central,
        })
    }

    /// The values of the real axes, in [`Axis::REALS`] order.
    pub fn reals(&self) -> [f64; 6] {
        [
            self.rho_w1,
            self.rho_w2,
            self.alpha_f_deg,
            self.disturbance_n,
            self.payload_mass_factor,
            self.cable_length_factor,
        ]
    }

    /// Brings the configuration to the form the run list uses: coalitions in canonical form, and
    /// none for the LQR (the centralized controller has no players, so its runs over coalition
    /// structures are one run, and a Nash run of any structure pairs with it in the ratios).
    ///
    /// Likewise a distributed run has no station (`controller.station` applies to a central
    /// controller only): a station on a run whose execution is distributed
    /// ([`RunConfig::execution_or_default`]) is dropped and the execution written out instead, so
    /// the run keeps a practical axis and its block's path ([`RunConfig::is_practical`]), and its
    /// runs over stations are one run. A loss or noise scale of -0 is written 0 (the same value).
    pub fn normalize(&mut self) {
        if self.controller == Controller::Lqr {
            self.coalitions.clear();
        } else {
            self.coalitions = canonical_coalitions(&self.coalitions);
        }
        if self.station.is_some() && self.execution_or_default() == Execution::Distributed {
            self.station = None;
            self.execution = Some(Execution::Distributed);
        }
        for v in [&mut self.loss, &mut self.noise_scale]
            .into_iter()
            .flatten()
        {
            if *v == 0.0 {
                *v = 0.0;
            }
        }
    }

    /// The canonical key `axis=value,...` in [`Axis::ALL`] order (values in Rust's shortest
    /// round-trip form, so equal keys mean bit-equal configurations). `drones` appears only when
    /// the run sets it, `coalitions` only when some drones form a coalition (e.g.
    /// `coalitions={1,2}`), `adaptation` and `schedule` only when the run sets them (e.g.
    /// `adaptation=ltv,schedule=known`), and so every practical axis (e.g. `delay=2,loss=0.1`),
    /// so the keys of specs without these axes are what they always were.
    pub fn key(&self) -> String {
        self.key_without(&[])
    }

    /// The key with some axes left out (e.g. `seed`, to group runs over seeds).
    pub fn key_without(&self, skip: &[Axis]) -> String {
        let mut s = String::new();
        for a in Axis::ALL {
            if !self.sets(a) || skip.contains(&a) {
                continue;
            }
            if !s.is_empty() {
                s.push(',');
            }
            s.push_str(&format!("{a}={}", self.get(a)));
        }
        s
    }
}

/// One entry of the run list.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlannedRun {
    /// Position in the run list (stable: same spec, same id).
    pub id: usize,
    /// [`RunConfig::key`].
    pub key: String,
    /// The blocks that contain this configuration (first one first).
    pub blocks: Vec<String>,
    /// The configuration.
    pub config: RunConfig,
}

/// A shard `K/N` (1 <= K <= N): run `id` belongs to it when `id mod N == K - 1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// 1-based shard index K.
    pub k: usize,
    /// Number of shards N.
    pub n: usize,
}

impl Shard {
    /// The whole run list.
    pub const ALL: Shard = Shard { k: 1, n: 1 };

    /// Parses `K/N`.
    pub fn parse(s: &str) -> Result<Shard, String> {
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| format!("shard `{s}` must be K/N, e.g. 1/4"))?;
        let k: usize = k
            .trim()
            .parse()
            .map_err(|_| format!("shard `{s}`: K = `{k}` is not a positive integer"))?;
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| format!("shard `{s}`: N = `{n}` is not a positive integer"))?;
        if n == 0 || k == 0 || k > n {
            return Err(format!("shard `{s}`: need 1 <= K <= N"));
        }
        Ok(Shard { k, n })
    }

    /// True when run `id` belongs to this shard.
    pub fn contains(&self, id: usize) -> bool {
        id % self.n == self.k - 1
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

/// Controllers as text for messages: "`nash`, `lqr`" (or "no controller").
fn controller_list(controllers: &[Controller]) -> String {
    if controllers.is_empty() {
        return "no controller".into();
    }
    controllers
        .iter()
        .map(|c| format!("`{}`", c.name()))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Whether the spec text sets `summary.ratio` itself (its value was parsed with the spec).
fn ratio_given(text: &str) -> bool {
    #[derive(Deserialize)]
    struct Probe {
        #[serde(default)]
        summary: Option<SummaryProbe>,
    }
    #[derive(Deserialize)]
    struct SummaryProbe {
        #[serde(default)]
        ratio: Option<de::IgnoredAny>,
    }
    toml::from_str::<Probe>(text)
        .ok()
        .and_then(|p| p.summary)
        .is_some_and(|s| s.ratio.is_some())
}

fn field_err(
    field: impl Into<String>,
    context: impl Into<String>,
    reason: impl Into<String>,
) -> SpecError {
    SpecError::Field {
        origin: String::new(),
        field: field.into(),
        context: context.into(),
        reason: reason.into(),
    }
}

/// Checks one value of a real axis; `field` is its dotted path.
fn check_real(field: &str, ctx: &str, axis: Axis, v: f64) -> Result<(), SpecError> {
    let bad = |why: &str| Err(field_err(field, ctx, format!("{} {why}", num(v))));
    if !v.is_finite() {
        return bad("is not finite");
    }
    match axis {
        Axis::RhoW1 | Axis::RhoW2 | Axis::PayloadMassFactor | Axis::CableLengthFactor
            if v <= 0.0 =>
        {
            bad("must be > 0")
        }
        Axis::DisturbanceN if v < 0.0 => bad("must be >= 0 (the sign is the axis direction)"),
        Axis::Loss if !(0.0..=1.0).contains(&v) => {
            bad("must be a packet-loss probability in [0, 1]")
        }
        Axis::NoiseScale if v < 0.0 => bad("must be >= 0 (it multiplies every sensor sigma)"),
        _ => Ok(()),
    }
}

/// The practical axes' lists of a block or of a criterion's `where`.
struct PracticalLists<'a> {
    execution: Option<&'a Vec<Execution>>,
    station: Option<&'a Vec<Station>>,
    delay: Option<&'a Vec<usize>>,
    loss: Option<&'a Vec<f64>>,
    noise_scale: Option<&'a Vec<f64>>,
    estimator: Option<&'a Vec<EstimatorKind>>,
    turbulence: Option<&'a Vec<TurbulenceLevel>>,
    saturation: Option<&'a Vec<Saturation>>,
}

macro_rules! practical_lists {
    ($x:expr) => {
        PracticalLists {
            execution: $x.execution.as_ref(),
            station: $x.station.as_ref(),
            delay: $x.delay.as_ref(),
            loss: $x.loss.as_ref(),
            noise_scale: $x.noise_scale.as_ref(),
            estimator: $x.estimator.as_ref(),
            turbulence: $x.turbulence.as_ref(),
            saturation: $x.saturation.as_ref(),
        }
    };
}

/// Checks the practical axes' lists: none empty or with a value twice, delays at most
/// [`MAX_DELAY_SAMPLES`], losses in [0, 1], noise scales >= 0 (every value finite); `at(axis)` is
/// the dotted path of the list.
fn check_practical(
    at: &dyn Fn(&str) -> String,
    ctx: &str,
    p: &PracticalLists<'_>,
) -> Result<(), SpecError> {
    if let Some(v) = p.execution {
        check_list(
            &at("execution"),
            ctx,
            v,
            |e| *e,
            |e| format!("`{}`", e.name()),
        )?;
    }
    if let Some(v) = p.station {
        check_list(
            &at("station"),
            ctx,
            v,
            |e| *e,
            |e| format!("`{}`", e.name()),
        )?;
    }
    if let Some(v) = p.delay {
        let field = at("delay");
        for (i, &d) in v.iter().enumerate() {
            if d > MAX_DELAY_SAMPLES {
                return Err(field_err(
                    format!("{field}[{i}]"),
                    ctx,
                    format!(
                        "{d} samples is more than the limit of {MAX_DELAY_SAMPLES} samples (rollnash_scenarios::practical::MAX_DELAY_SAMPLES)"
                    ),
                ));
            }
        }
        check_list(&field, ctx, v, |d| *d, |d| d.to_string())?;
    }
    if let Some(v) = p.loss {
        check_reals(&at("loss"), ctx, Axis::Loss, v)?;
    }
    if let Some(v) = p.noise_scale {
        check_reals(&at("noise_scale"), ctx, Axis::NoiseScale, v)?;
    }
    if let Some(v) = p.estimator {
        check_list(
            &at("estimator"),
            ctx,
            v,
            |e| *e,
            |e| format!("`{}`", e.name()),
        )?;
    }
    if let Some(v) = p.turbulence {
        check_list(&at("turbulence"), ctx, v, |e| *e, |e| format!("`{e}`"))?;
    }
    if let Some(v) = p.saturation {
        check_list(&at("saturation"), ctx, v, |e| *e, |e| format!("`{e}`"))?;
    }
    Ok(())
}

/// A grid must list at least one value and none twice (`key` identifies equal values; hashing
/// keeps this linear for long lists).
fn check_list<T, K: Hash + Eq>(
    field: &str,
    ctx: &str,
    v: &[T],
    key: impl Fn(&T) -> K,
    show: impl Fn(&T) -> String,
) -> Result<(), SpecError> {
    if v.is_empty() {
        return Err(field_err(
            field,
            ctx,
            "the grid is empty (list at least one value)",
        ));
    }
    let mut seen = HashSet::with_capacity(v.len());
    for (i, a) in v.iter().enumerate() {
        if !seen.insert(key(a)) {
            return Err(field_err(
                format!("{field}[{i}]"),
                ctx,
                format!("value {} is listed twice", show(a)),
            ));
        }
    }
    Ok(())
}

/// Equal reals (0 and -0 too) have equal keys.
fn real_key(v: &f64) -> u64 {
    if *v == 0.0 { 0 } else { v.to_bits() }
}

fn check_reals(field: &str, ctx: &str, axis: Axis, list: &[f64]) -> Result<(), SpecError> {
    for (i, &v) in list.iter().enumerate() {
        check_real(&format!("{field}[{i}]"), ctx, axis, v)?;
    }
    check_list(field, ctx, list, real_key, |v| num(*v))
}

fn check_names_list<T: Clone + Hash + Eq + fmt::Display>(
    field: &str,
    ctx: &str,
    list: &[T],
) -> Result<(), SpecError> {
    check_list(field, ctx, list, |s| s.clone(), |s| format!("`{s}`"))
}

fn check_seeds(field: &str, ctx: &str, seed: &SeedAxis) -> Result<(), SpecError> {
    match seed {
        SeedAxis::List(l) => check_list(field, ctx, l, |s| *s, |s| s.to_string()),
        SeedAxis::Range { from, to } if from > to => Err(field_err(
            field,
            ctx,
            format!("the range {{ from = {from}, to = {to} }} is empty (from > to)"),
        )),
        SeedAxis::Range { .. } => Ok(()),
    }
}

/// Checks the drone counts of a `drones` grid (2..=MAX_DRONES, none twice).
fn check_drones(field: &str, ctx: &str, list: &[usize]) -> Result<(), SpecError> {
    let max = rollnash_model::MAX_DRONES;
    for (i, &n) in list.iter().enumerate() {
        if !(2..=max).contains(&n) {
            return Err(field_err(
                format!("{field}[{i}]"),
                ctx,
                format!(
                    "{n} drones: the N-drone model takes 2..={max} drones (rollnash_model::MAX_DRONES)"
                ),
            ));
        }
    }
    check_list(field, ctx, list, |n| *n, |n| n.to_string())
}

/// Checks what a coalition structure is on its own (no empty coalition, drones numbered
/// 1..=MAX_DRONES, no drone twice) and that a grid lists no structure twice (equal canonical
/// forms). Whether a structure fits a run's drone count is checked with the scenarios
/// (`backend::check_blocks`, by the scenario's own validation).
/// A coalition as an error message shows it: at most 20 drones, then how many more (a long
/// list would make the message unreadable).
fn members_text(members: &[usize]) -> String {
    const SHOWN: usize = 20;
    if members.len() <= SHOWN {
        format!("{members:?}")
    } else {
        let head: Vec<String> = members[..SHOWN].iter().map(|d| d.to_string()).collect();
        format!("[{}, ... ({} drones)]", head.join(", "), members.len())
    }
}

fn check_coalitions(field: &str, ctx: &str, list: &[Vec<Vec<usize>>]) -> Result<(), SpecError> {
    let max = rollnash_model::MAX_DRONES;
    for (i, structure) in list.iter().enumerate() {
        let mut seen: Vec<Option<usize>> = vec![None; max + 1];
        for (c, members) in structure.iter().enumerate() {
            let at = format!("{field}[{i}][{c}]");
            if members.is_empty() {
                return Err(field_err(
                    at,
                    ctx,
                    "the coalition [] is empty: a coalition needs at least one drone (write the structure as [] for every drone alone)",
                ));
            }
            for &d in members {
                if d == 0 || d > max {
                    return Err(field_err(
                        at,
                        ctx,
                        format!(
                            "{} names drone {d}: drones are numbered from 1, and no run has more than {max} (rollnash_model::MAX_DRONES)",
                            members_text(members)
                        ),
                    ));
                }
                if let Some(other) = seen[d] {
                    let where_ = if other == c {
                        "twice in this coalition".to_string()
                    } else {
                        format!("already in {field}[{i}][{other}]")
                    };
                    return Err(field_err(
                        at,
                        ctx,
                        format!(
                            "{} names drone {d}, {where_} (a drone belongs to one coalition)",
                            members_text(members)
                        ),
                    ));
                }
                seen[d] = Some(c);
            }
        }
    }
    check_list(
        field,
        ctx,
        list,
        |s| canonical_coalitions(s),
        |s| format!("`{}`", coalitions_text(s)),
    )
}

struct Lists {
    controller: Vec<Controller>,
    scenario: Vec<String>,
    /// None: the base scenario's own count.
    drones: Vec<Option<usize>>,
    /// Canonical structures.
    coalitions: Vec<Vec<Vec<usize>>>,
    /// None: the base scenario's own.
    adaptation: Vec<Option<Adaptation>>,
    /// None: the base scenario's own.
    schedule: Vec<Option<ScheduleKnowledge>>,
    reals: [Vec<f64>; 6],
    /// The practical axes; None: the base scenario's own.
    execution: Vec<Option<Execution>>,
    station: Vec<Option<Station>>,
    delay: Vec<Option<usize>>,
    loss: Vec<Option<f64>>,
    noise_scale: Vec<Option<f64>>,
    estimator: Vec<Option<EstimatorKind>>,
    turbulence: Vec<Option<TurbulenceLevel>>,
    saturation: Vec<Option<Saturation>>,
    seed: Vec<u64>,
}

impl Lists {
    /// The sizes of the practical axes' lists, in [`Axis::PRACTICAL`] order.
    fn practical_sizes(&self) -> [usize; 8] {
        [
            self.execution.len(),
            self.station.len(),
            self.delay.len(),
            self.loss.len(),
            self.noise_scale.len(),
            self.estimator.len(),
            self.turbulence.len(),
            self.saturation.len(),
        ]
    }
}

/// A block's list of an axis without a `[nominal]` entry: its values, or the one value None (the
/// base scenario's own) when the block does not list it.
fn own_or<T: Clone>(list: &Option<Vec<T>>) -> Vec<Option<T>> {
    list.as_ref()
        .map(|v| v.iter().cloned().map(Some).collect())
        .unwrap_or_else(|| vec![None])
}

/// 1-based line of byte offset `at` in `text`.
fn line_of(text: &str, at: usize) -> usize {
    text.as_bytes()
        .iter()
        .take(at)
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// The dotted path of the deepest key or value of the TOML document `text` whose span contains
/// `span` (empty when the document does not parse or nothing contains it). Every node is
/// searched: a table's span is only its header, so a parent need not contain its children.
fn path_at(text: &str, span: std::ops::Range<usize>) -> String {
    use toml::de::{DeTable, DeValue};
    type Found = Option<(usize, String)>;
    struct Search {
        span: std::ops::Range<usize>,
        best: Found,
    }
    impl Search {
        fn hit(&mut self, s: std::ops::Range<usize>, depth: usize, path: &str) {
            if s.start <= self.span.start
                && self.span.end <= s.end
                && self.best.as_ref().is_none_or(|(d, _)| depth > *d)
            {
                self.best = Some((depth, path.to_string()));
            }
        }
        fn table(&mut self, t: &DeTable<'_>, depth: usize, path: &str) {
            for (k, v) in t.iter() {
                let p = if path.is_empty() {
                    k.get_ref().to_string()
                } else {
                    format!("{path}.{}", k.get_ref())
                };
                self.hit(k.span(), depth + 1, &p);
                self.hit(v.span(), depth + 1, &p);
                self.value(v.get_ref(), depth + 1, &p);
            }
        }
        fn value(&mut self, v: &DeValue<'_>, depth: usize, path: &str) {
            match v {
                DeValue::Table(t) => self.table(t, depth, path),
                DeValue::Array(a) => {
                    for (i, e) in a.iter().enumerate() {
                        let p = format!("{path}[{i}]");
                        self.hit(e.span(), depth + 1, &p);
                        self.value(e.get_ref(), depth + 1, &p);
                    }
                }
                _ => {}
            }
        }
    }
    if span.is_empty() {
        // An empty span (a missing top-level field) locates nothing.
        return String::new();
    }
    let mut s = Search { span, best: None };
    if let Ok(doc) = DeTable::parse(text) {
        s.table(doc.get_ref(), 0, "");
    }
    s.best.map(|(_, p)| p).unwrap_or_default()
}

/// Reads a spec file of at most [`MAX_SPEC_BYTES`](crate::limits::MAX_SPEC_BYTES) bytes (the size
/// is checked before the file is read).
pub fn read_file(path: &std::path::Path) -> Result<String, SpecError> {
    use crate::limits::MAX_SPEC_BYTES;
    rollnash_infile::read_text(path, MAX_SPEC_BYTES).map_err(|e| match e {
        rollnash_infile::ReadError::Io { path, source } => SpecError::Io { path, source },
        source => SpecError::Read { source },
    })
}

impl Spec {
    /// Parses and validates spec text (no file access); errors name `origin`, the line (for
    /// parse errors) and the dotted field path.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Spec, SpecError> {
        let spec: Spec = toml::from_str(text).map_err(|e| {
            let (line, field) = match e.span() {
                Some(s) if !s.is_empty() => (Some(line_of(text, s.start)), path_at(text, s)),
                _ => (None, String::new()),
            };
            SpecError::Parse {
                origin: origin.to_string(),
                line,
                field,
                message: e.message().trim().to_string(),
            }
        })?;
        spec.validate().map_err(|e| e.in_origin(origin))?;
        if ratio_given(text) {
            spec.check_ratio_run().map_err(|e| e.in_origin(origin))?;
        }
        Ok(spec)
    }

    /// The controllers the matrix runs, in [`Controller::ALL`] order: every block's `controller`
    /// list, and the nominal controller for a block that lists none.
    pub fn controllers_run(&self) -> Vec<Controller> {
        Controller::ALL
            .into_iter()
            .filter(|c| {
                self.blocks.iter().any(|b| match &b.controller {
                    Some(list) => list.contains(c),
                    None => self.nominal.controller == *c,
                })
            })
            .collect()
    }

    /// A given `summary.ratio` must name two controllers the matrix runs
    /// ([`Spec::controllers_run`]): a ratio of a controller that no block runs pairs no run, and
    /// its table would be empty without a word. The default (nash / lqr) is not checked, so a
    /// matrix of one controller needs no `[summary]`.
    fn check_ratio_run(&self) -> Result<(), SpecError> {
        let run = self.controllers_run();
        for (c, role) in self.summary.ratio.iter().zip(["numerator", "denominator"]) {
            if !run.contains(c) {
                return Err(field_err(
                    "summary.ratio",
                    "",
                    format!(
                        "the {role} `{}` is a controller the matrix does not run (its blocks run {}): name two of those, or add `{}` to a block's `controller`",
                        c.name(),
                        controller_list(&run),
                        c.name()
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The path of scenario file `name` of `[scenarios]`, resolved against the spec's directory.
    pub fn scenario_path(&self, name: &str) -> Option<PathBuf> {
        let p = self.scenarios.get(name)?;
        Some(match &self.base_dir {
            Some(base) if p.is_relative() => base.join(p),
            _ => p.clone(),
        })
    }

    fn known_scenario(&self, name: &str) -> bool {
        BUILTIN_SCENARIOS.contains(&name) || self.scenarios.contains_key(name)
    }

    /// Checks scenario names (controllers are typed: the parser checks them); `field(i)` is the
    /// dotted path of value `i`.
    fn check_names(
        &self,
        ctx: &str,
        field: &dyn Fn(usize) -> String,
        scenarios: &[String],
    ) -> Result<(), SpecError> {
        for (i, s) in scenarios.iter().enumerate() {
            if !self.known_scenario(s) {
                let mut known: Vec<String> =
                    BUILTIN_SCENARIOS.iter().map(|s| s.to_string()).collect();
                known.extend(self.scenarios.keys().cloned());
                return Err(field_err(
                    field(i),
                    ctx,
                    format!(
                        "unknown scenario `{s}` (known: {}; more can be listed in [scenarios])",
                        known.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Checks every value and limit before anything is allocated or run; the error names the
    /// dotted field, the block or criterion, the value and what is accepted. The origin of the
    /// error is left empty ([`Spec::from_toml_str`] sets it).
    pub fn validate(&self) -> Result<(), SpecError> {
        if self.name.trim().is_empty() {
            return Err(field_err("name", "", "must not be empty"));
        }
        if let Some(d) = self.max_duration_s
            && !(d.is_finite() && d > 0.0 && d <= MAX_DURATION_S)
        {
            return Err(field_err(
                "max_duration_s",
                "",
                format!(
                    "{} must be finite, > 0 and at most the limit of {} s",
                    num(d),
                    num(MAX_DURATION_S)
                ),
            ));
        }
        for (name, path) in self.scenarios.iter() {
            if BUILTIN_SCENARIOS.contains(&name.as_str()) {
                return Err(field_err(
                    format!("scenarios.{name}"),
                    "",
                    "shadows a built-in scenario; choose another name",
                ));
            }
            if path.as_os_str().is_empty() {
                return Err(field_err(
                    format!("scenarios.{name}"),
                    "",
                    "the path is empty (a scenario TOML file, relative to the spec file)",
                ));
            }
        }
        let n = &self.nominal;
        self.check_names(
            "",
            &|_| "nominal.scenario".into(),
            std::slice::from_ref(&n.scenario),
        )?;
        for (axis, v) in Axis::REALS.into_iter().zip(n.reals()) {
            check_real(&format!("nominal.{axis}"), "", axis, v)?;
        }
        let s = &self.summary;
        if s.ratio[0] == s.ratio[1] {
            return Err(field_err(
                "summary.ratio",
                "",
                format!(
                    "numerator and denominator are both `{}`; they must differ (the matrix runs {})",
                    s.ratio[0].name(),
                    controller_list(&self.controllers_run())
                ),
            ));
        }
        if !(MIN_BOOTSTRAP_RESAMPLES..=MAX_BOOTSTRAP_RESAMPLES).contains(&s.bootstrap_resamples) {
            return Err(field_err(
                "summary.bootstrap_resamples",
                "",
                format!(
                    "{} is outside the accepted {MIN_BOOTSTRAP_RESAMPLES}..={MAX_BOOTSTRAP_RESAMPLES} (limit MAX_BOOTSTRAP_RESAMPLES)",
                    s.bootstrap_resamples
                ),
            ));
        }
        if !(s.confidence > 0.0 && s.confidence < 1.0) {
            return Err(field_err(
                "summary.confidence",
                "",
                format!("{} must be in (0, 1)", num(s.confidence)),
            ));
        }
        if self.blocks.is_empty() {
            return Err(field_err("block", "", "the spec has no [[block]]"));
        }
        // The run count first, with checked arithmetic, before any list is looked at or built.
        let mut total: u128 = 0;
        for (bi, b) in self.blocks.iter().enumerate() {
            let size = Self::block_size(b);
            match size.and_then(|s| total.checked_add(s)) {
                Some(t) if t <= MAX_RUNS as u128 => total = t,
                _ => {
                    // Exact below 1e15, else in exponent form; never a saturated count.
                    let n = match size.and_then(|s| total.checked_add(s)) {
                        Some(t) if t < 1_000_000_000_000_000 => t.to_string(),
                        // Three significant digits: `about 2.77e19`.
                        Some(t) => {
                            let r = format!("{:.2e}", t as f64).parse().unwrap_or(t as f64);
                            format!("about {}", num(r))
                        }
                        None => "more than 2^128".into(),
                    };
                    return Err(field_err(
                        format!("block[{bi}]"),
                        format!(" (block \"{}\")", b.name),
                        format!(
                            "the blocks up to this one expand to {n} runs, more than the limit of {MAX_RUNS} runs in a matrix (MAX_RUNS); shorten its grids or seed range"
                        ),
                    ));
                }
            }
        }
        for (bi, b) in self.blocks.iter().enumerate() {
            if b.name.trim().is_empty() {
                return Err(field_err(
                    format!("block[{bi}].name"),
                    "",
                    "must not be empty",
                ));
            }
            if self.blocks[..bi].iter().any(|o| o.name == b.name) {
                return Err(field_err(
                    format!("block[{bi}].name"),
                    "",
                    format!("`{}` is used twice", b.name),
                ));
            }
            let ctx = format!(" (block \"{}\")", b.name);
            let at = |axis: &str| format!("block[{bi}].{axis}");
            if let Some(c) = &b.controller {
                check_names_list(&at("controller"), &ctx, c)?;
            }
            if let Some(c) = &b.scenario {
                check_names_list(&at("scenario"), &ctx, c)?;
            }
            self.check_names(
                &ctx,
                &|i| format!("block[{bi}].scenario[{i}]"),
                b.scenario.as_deref().unwrap_or(&[]),
            )?;
            if let Some(d) = &b.drones {
                check_drones(&at("drones"), &ctx, d)?;
            }
            if let Some(c) = &b.coalitions {
                check_coalitions(&at("coalitions"), &ctx, c)?;
            }
            if let Some(a) = &b.adaptation {
                check_list(
                    &at("adaptation"),
                    &ctx,
                    a,
                    |a| *a,
                    |a| format!("`{}`", a.name()),
                )?;
            }
            if let Some(k) = &b.schedule {
                check_names_list(&at("schedule"), &ctx, k)?;
            }
            for (axis, list) in Axis::REALS.into_iter().zip(block_reals(b)) {
                if let Some(list) = list {
                    check_reals(&at(axis.name()), &ctx, axis, list)?;
                }
            }
            check_practical(&at, &ctx, &practical_lists!(b))?;
            // A station applies to a central controller only: a block whose every run is
            // distributed would drop it from every run (RunConfig::normalize) without a word.
            if b.station.is_some() {
                let controllers = b.controller.clone().unwrap_or_else(|| vec![n.controller]);
                let central = controllers.iter().any(|&c| {
                    let probe = |execution| {
                        RunConfig {
                            controller: c,
                            execution,
                            ..self.nominal_config()
                        }
                        .execution_or_default()
                            == Execution::Central
                    };
                    match &b.execution {
                        Some(v) => v.iter().any(|e| probe(Some(*e))),
                        None => probe(None),
                    }
                });
                if !central {
                    return Err(field_err(
                        at("station"),
                        &ctx,
                        "every run of the block is distributed (rolling Nash is by default), and a station applies to a central controller only: list execution = [\"central\"] (or the LQR) in the block, or drop `station`",
                    ));
                }
            }
            if let Some(seed) = &b.seed {
                check_seeds(&at("seed"), &ctx, seed)?;
            }
        }
        for (ci, c) in self.criteria.iter().enumerate() {
            let at = |f: &str| format!("criterion[{ci}].{f}");
            if c.name.trim().is_empty() {
                return Err(field_err(at("name"), "", "must not be empty"));
            }
            if self.criteria[..ci].iter().any(|o| o.name == c.name) {
                return Err(field_err(
                    at("name"),
                    "",
                    format!("`{}` is used twice", c.name),
                ));
            }
            let ctx = format!(" (criterion \"{}\")", c.name);
            if c.require.is_empty() {
                return Err(field_err(at("require"), &ctx, "lists no requirement"));
            }
            if let Some(bl) = &c.blocks {
                if bl.is_empty() {
                    return Err(field_err(at("blocks"), &ctx, "is empty"));
                }
                for (i, b) in bl.iter().enumerate() {
                    if !self.blocks.iter().any(|x| &x.name == b) {
                        return Err(field_err(
                            format!("criterion[{ci}].blocks[{i}]"),
                            &ctx,
                            format!("no block named `{b}`"),
                        ));
                    }
                }
            }
            let w = &c.filter;
            let at = |axis: &str| format!("criterion[{ci}].where.{axis}");
            if let Some(v) = &w.controller {
                check_names_list(&at("controller"), &ctx, v)?;
            }
            if let Some(v) = &w.scenario {
                check_names_list(&at("scenario"), &ctx, v)?;
            }
            self.check_names(
                &ctx,
                &|i| format!("criterion[{ci}].where.scenario[{i}]"),
                w.scenario.as_deref().unwrap_or(&[]),
            )?;
            if let Some(d) = &w.drones {
                check_drones(&at("drones"), &ctx, d)?;
            }
            if let Some(c) = &w.coalitions {
                check_coalitions(&at("coalitions"), &ctx, c)?;
            }
            if let Some(a) = &w.adaptation {
                check_list(
                    &at("adaptation"),
                    &ctx,
                    a,
                    |a| *a,
                    |a| format!("`{}`", a.name()),
                )?;
            }
            if let Some(k) = &w.schedule {
                check_names_list(&at("schedule"), &ctx, k)?;
            }
            for (axis, list) in Axis::REALS.into_iter().zip(where_reals(w)) {
                if let Some(list) = list {
                    check_reals(&at(axis.name()), &ctx, axis, list)?;
                }
            }
            check_practical(&at, &ctx, &practical_lists!(w))?;
            if let Some(seed) = &w.seed {
                check_seeds(&at("seed"), &ctx, seed)?;
            }
        }
        Ok(())
    }

    /// A configuration of the nominal values (every axis without a `[nominal]` entry at the base
    /// scenario's own), for checks that need one.
    fn nominal_config(&self) -> RunConfig {
        let n = &self.nominal;
        RunConfig {
            controller: n.controller,
            scenario: n.scenario.clone(),
            drones: None,
            coalitions: Vec::new(),
            adaptation: None,
            schedule: None,
            rho_w1: n.rho_w1,
            rho_w2: n.rho_w2,
            alpha_f_deg: n.alpha_f_deg,
            disturbance_n: n.disturbance_n,
            payload_mass_factor: n.payload_mass_factor,
            cable_length_factor: n.cable_length_factor,
            execution: None,
            station: None,
            delay: None,
            loss: None,
            noise_scale: None,
            estimator: None,
            turbulence: None,
            saturation: None,
            seed: n.seed,
        }
    }

    /// An upper bound of the run count ([`Spec::expand`] removes duplicates): the sum over the
    /// blocks of the product of their axis sizes. None when it overflows `u128`. A validated spec
    /// has a bound of at most [`MAX_RUNS`].
    pub fn run_bound(&self) -> Option<u128> {
        self.blocks
            .iter()
            .try_fold(0u128, |t, b| t.checked_add(Self::block_size(b)?))
    }

    fn lists(&self, b: &Block) -> Lists {
        let n = &self.nominal;
        let nominal_reals = n.reals();
        let br = block_reals(b);
        Lists {
            controller: b.controller.clone().unwrap_or_else(|| vec![n.controller]),
            scenario: b
                .scenario
                .clone()
                .unwrap_or_else(|| vec![n.scenario.clone()]),
            drones: b
                .drones
                .as_ref()
                .map(|v| v.iter().copied().map(Some).collect())
                .unwrap_or_else(|| vec![None]),
            coalitions: b
                .coalitions
                .as_ref()
                .map(|v| v.iter().map(|s| canonical_coalitions(s)).collect())
                .unwrap_or_else(|| vec![Vec::new()]),
            adaptation: b
                .adaptation
                .as_ref()
                .map(|v| v.iter().copied().map(Some).collect())
                .unwrap_or_else(|| vec![None]),
            schedule: b
                .schedule
                .as_ref()
                .map(|v| v.iter().copied().map(Some).collect())
                .unwrap_or_else(|| vec![None]),
            reals: std::array::from_fn(|i| {
                br[i].cloned().unwrap_or_else(|| vec![nominal_reals[i]])
            }),
            execution: own_or(&b.execution),
            station: own_or(&b.station),
            delay: own_or(&b.delay),
            loss: own_or(&b.loss),
            noise_scale: own_or(&b.noise_scale),
            estimator: own_or(&b.estimator),
            turbulence: own_or(&b.turbulence),
            saturation: own_or(&b.saturation),
            seed: b
                .seed
                .as_ref()
                .map(|s| s.values())
                .unwrap_or_else(|| vec![n.seed]),
        }
    }

    /// The product of a block's axis sizes (None when it overflows `u128`).
    fn block_size(b: &Block) -> Option<u128> {
        let mut sizes: Vec<u128> = vec![
            b.controller.as_ref().map_or(1, |v| v.len() as u128),
            b.scenario.as_ref().map_or(1, |v| v.len() as u128),
            b.drones.as_ref().map_or(1, |v| v.len() as u128),
            b.coalitions.as_ref().map_or(1, |v| v.len() as u128),
            b.adaptation.as_ref().map_or(1, |v| v.len() as u128),
            b.schedule.as_ref().map_or(1, |v| v.len() as u128),
        ];
        sizes.extend(
            block_reals(b)
                .iter()
                .map(|l| l.map_or(1, |v| v.len() as u128)),
        );
        sizes.extend([
            b.execution.as_ref().map_or(1, |v| v.len() as u128),
            b.station.as_ref().map_or(1, |v| v.len() as u128),
            b.delay.as_ref().map_or(1, |v| v.len() as u128),
            b.loss.as_ref().map_or(1, |v| v.len() as u128),
            b.noise_scale.as_ref().map_or(1, |v| v.len() as u128),
            b.estimator.as_ref().map_or(1, |v| v.len() as u128),
            b.turbulence.as_ref().map_or(1, |v| v.len() as u128),
            b.saturation.as_ref().map_or(1, |v| v.len() as u128),
        ]);
        sizes.push(b.seed.as_ref().map_or(1, |s| s.len()));
        sizes.into_iter().try_fold(1u128, u128::checked_mul)
    }

    /// The axes a block varies (lists more than one value for), in [`Axis::ALL`] order.
    pub fn varied_axes(&self, block: &str) -> Vec<Axis> {
        let Some(b) = self.blocks.iter().find(|b| b.name == block) else {
            return Vec::new();
        };
        let l = self.lists(b);
        let mut out = Vec::new();
        if l.controller.len() > 1 {
            out.push(Axis::Controller);
        }
        if l.scenario.len() > 1 {
            out.push(Axis::Scenario);
        }
        if l.drones.len() > 1 {
            out.push(Axis::Drones);
        }
        if l.coalitions.len() > 1 {
            out.push(Axis::Coalitions);
        }
        if l.adaptation.len() > 1 {
            out.push(Axis::Adaptation);
        }
        if l.schedule.len() > 1 {
            out.push(Axis::Schedule);
        }
        for (i, a) in Axis::REALS.into_iter().enumerate() {
            if l.reals[i].len() > 1 {
                out.push(a);
            }
        }
        for (a, n) in Axis::PRACTICAL.into_iter().zip(l.practical_sizes()) {
            if n > 1 {
                out.push(a);
            }
        }
        if l.seed.len() > 1 {
            out.push(Axis::Seed);
        }
        out
    }

    /// True when some block lists axis `axis` ([`Block::lists`]).
    pub fn lists_axis(&self, axis: Axis) -> bool {
        self.blocks.iter().any(|b| b.lists(axis))
    }

    /// The values block `block` lists for `axis` (the nominal value when it does not list it).
    pub fn block_values(&self, block: &str, axis: Axis) -> Vec<AxisValue> {
        let Some(b) = self.blocks.iter().find(|b| b.name == block) else {
            return Vec::new();
        };
        let l = self.lists(b);
        match axis {
            Axis::Controller => l
                .controller
                .into_iter()
                .map(AxisValue::Controller)
                .collect(),
            Axis::Scenario => l.scenario.into_iter().map(AxisValue::Name).collect(),
            Axis::Drones => l.drones.into_iter().map(AxisValue::Drones).collect(),
            Axis::Coalitions => l
                .coalitions
                .into_iter()
                .map(AxisValue::Coalitions)
                .collect(),
            Axis::Adaptation => l
                .adaptation
                .into_iter()
                .map(AxisValue::Adaptation)
                .collect(),
            Axis::Schedule => l.schedule.into_iter().map(AxisValue::Schedule).collect(),
            Axis::Execution => l.execution.into_iter().map(AxisValue::Execution).collect(),
            Axis::Station => l.station.into_iter().map(AxisValue::Station).collect(),
            Axis::Delay => l.delay.into_iter().map(AxisValue::Delay).collect(),
            Axis::Loss => l.loss.into_iter().map(AxisValue::OptReal).collect(),
            Axis::NoiseScale => l.noise_scale.into_iter().map(AxisValue::OptReal).collect(),
            Axis::Estimator => l.estimator.into_iter().map(AxisValue::Estimator).collect(),
            Axis::Turbulence => l
                .turbulence
                .into_iter()
                .map(AxisValue::Turbulence)
                .collect(),
            Axis::Saturation => l
                .saturation
                .into_iter()
                .map(AxisValue::Saturation)
                .collect(),
            Axis::Seed => l.seed.into_iter().map(AxisValue::Seed).collect(),
            real => match real.real_index() {
                Some(i) => l.reals[i].iter().map(|&v| AxisValue::Real(v)).collect(),
                None => Vec::new(),
            },
        }
    }

    /// The full, ordered, de-duplicated run list (module docs). Each configuration is
    /// [normalized](RunConfig::normalize) before it is looked up, so an LQR run listed with several
    /// coalition structures is one run.
    pub fn expand(&self) -> Vec<PlannedRun> {
        let mut runs: Vec<PlannedRun> = Vec::new();
        let mut index: HashMap<String, usize> = HashMap::new();
        for b in &self.blocks {
            let l = self.lists(b);
            // One digit per axis in Axis::ALL order; the last (seed) turns fastest.
            let [ex, st, de, lo, no, es, tu, sa] = l.practical_sizes();
            let sizes = [
                l.controller.len(),
                l.scenario.len(),
                l.drones.len(),
                l.coalitions.len(),
                l.adaptation.len(),
                l.schedule.len(),
                l.reals[0].len(),
                l.reals[1].len(),
                l.reals[2].len(),
                l.reals[3].len(),
                l.reals[4].len(),
                l.reals[5].len(),
                ex,
                st,
                de,
                lo,
                no,
                es,
                tu,
                sa,
                l.seed.len(),
            ];
            if sizes.contains(&0) {
                continue;
            }
            let mut at = [0usize; Axis::ALL.len()];
            'block: loop {
                let mut config = RunConfig {
                    controller: l.controller[at[0]],
                    scenario: l.scenario[at[1]].clone(),
                    drones: l.drones[at[2]],
                    coalitions: l.coalitions[at[3]].clone(),
                    adaptation: l.adaptation[at[4]],
                    schedule: l.schedule[at[5]],
                    rho_w1: l.reals[0][at[6]],
                    rho_w2: l.reals[1][at[7]],
                    alpha_f_deg: l.reals[2][at[8]],
                    disturbance_n: l.reals[3][at[9]],
                    payload_mass_factor: l.reals[4][at[10]],
                    cable_length_factor: l.reals[5][at[11]],
                    execution: l.execution[at[12]],
                    station: l.station[at[13]],
                    delay: l.delay[at[14]],
                    loss: l.loss[at[15]],
                    noise_scale: l.noise_scale[at[16]],
                    estimator: l.estimator[at[17]],
                    turbulence: l.turbulence[at[18]],
                    saturation: l.saturation[at[19]],
                    seed: l.seed[at[20]],
                };
                config.normalize();
                let key = config.key();
                match index.get(&key) {
                    Some(&i) => {
                        if !runs[i].blocks.contains(&b.name) {
                            runs[i].blocks.push(b.name.clone());
                        }
                    }
                    None => {
                        index.insert(key.clone(), runs.len());
                        runs.push(PlannedRun {
                            id: runs.len(),
                            key,
                            blocks: vec![b.name.clone()],
                            config,
                        });
                    }
                }
                // The next combination: the last digit that can still turn turns, those after it
                // start over.
                let mut k = sizes.len();
                loop {
                    if k == 0 {
                        break 'block;
                    }
                    k -= 1;
                    at[k] += 1;
                    if at[k] < sizes[k] {
                        break;
                    }
                    at[k] = 0;
                }
            }
        }
        runs
    }

    /// The scenario names the spec uses anywhere.
    pub fn used_scenarios(&self) -> BTreeSet<String> {
        let mut s = BTreeSet::new();
        s.insert(self.nominal.scenario.clone());
        for b in &self.blocks {
            for n in b.scenario.iter().flatten() {
                s.insert(n.clone());
            }
        }
        s
    }

    /// A stable 64-bit fingerprint of the spec (FNV-1a of its canonical JSON), written to every
    /// shard's manifest so that merging shards of different specs fails.
    pub fn fingerprint(&self) -> String {
        let json = serde_json::to_string(self).unwrap_or_default();
        format!("{:016x}", fnv1a(json.as_bytes()))
    }
}

/// FNV-1a, 64 bit.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn block_reals(b: &Block) -> [Option<&Vec<f64>>; 6] {
    [
        b.rho_w1.as_ref(),
        b.rho_w2.as_ref(),
        b.alpha_f_deg.as_ref(),
        b.disturbance_n.as_ref(),
        b.payload_mass_factor.as_ref(),
        b.cable_length_factor.as_ref(),
    ]
}

fn where_reals(w: &Where) -> [Option<&Vec<f64>>; 6] {
    [
        w.rho_w1.as_ref(),
        w.rho_w2.as_ref(),
        w.alpha_f_deg.as_ref(),
        w.disturbance_n.as_ref(),
        w.payload_mass_factor.as_ref(),
        w.cable_length_factor.as_ref(),
    ]
}

impl Where {
    /// True when `c` satisfies every listed axis restriction.
    pub fn matches(&self, c: &RunConfig) -> bool {
        if let Some(v) = &self.controller
            && !v.contains(&c.controller)
        {
            return false;
        }
        if let Some(v) = &self.scenario
            && !v.contains(&c.scenario)
        {
            return false;
        }
        // A run at the base scenario's own drone count has no `drones` value to match.
        if let Some(v) = &self.drones
            && !c.drones.is_some_and(|n| v.contains(&n))
        {
            return false;
        }
        if let Some(v) = &self.coalitions
            && !v.iter().any(|s| canonical_coalitions(s) == c.coalitions)
        {
            return false;
        }
        // As for `drones`: a run at the base scenario's own value has none to match.
        if let Some(v) = &self.adaptation
            && !c.adaptation.is_some_and(|a| v.contains(&a))
        {
            return false;
        }
        if let Some(v) = &self.schedule
            && !c.schedule.is_some_and(|k| v.contains(&k))
        {
            return false;
        }
        for (list, v) in where_reals(self).into_iter().zip(c.reals()) {
            if let Some(list) = list
                && !list.contains(&v)
            {
                return false;
            }
        }
        // As for `adaptation`: a run at the base scenario's own value has none to match.
        fn selects<T: PartialEq>(list: &Option<Vec<T>>, v: &Option<T>) -> bool {
            match list {
                Some(l) => v.as_ref().is_some_and(|v| l.contains(v)),
                None => true,
            }
        }
        if !(selects(&self.execution, &c.execution)
            && selects(&self.station, &c.station)
            && selects(&self.delay, &c.delay)
            && selects(&self.loss, &c.loss)
            && selects(&self.noise_scale, &c.noise_scale)
            && selects(&self.estimator, &c.estimator)
            && selects(&self.turbulence, &c.turbulence)
            && selects(&self.saturation, &c.saturation))
        {
            return false;
        }
        if let Some(s) = &self.seed {
            let ok = match s {
                SeedAxis::List(l) => l.contains(&c.seed),
                SeedAxis::Range { from, to } => (*from..=*to).contains(&c.seed),
            };
            if !ok {
                return false;
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = r#"
name = "t"
[[block]]
name = "a"
controller = ["nash", "lqr"]
rho_w1 = [1, 2.5]
seed = { from = 1, to = 3 }
[[block]]
name = "b"
controller = ["nash"]
alpha_f_deg = [0, 90]
seed = [1, 2]
"#;

    /// `summary.ratio` names two different controllers that the matrix runs; the error names the
    /// spec, the field and the controllers the blocks run.
    #[test]
    fn ratio_names_two_controllers_the_matrix_runs() {
        let spec = |summary: &str, blocks: &str| {
            Spec::from_toml_str(
                &format!("name = \"t\"\n{summary}{blocks}"),
                "validation/r.toml",
            )
        };
        let two = "[[block]]\nname = \"a\"\ncontroller = [\"nash\", \"lqr\"]\n";
        // Given and both run; the controllers of several blocks count together.
        assert!(spec("[summary]\nratio = [\"lqr\", \"nash\"]\n", two).is_ok());
        let split =
            "[[block]]\nname = \"a\"\ncontroller = [\"nash_feedback\"]\n[[block]]\nname = \"b\"\n";
        let s = spec("[summary]\nratio = [\"nash_feedback\", \"nash\"]\n", split).unwrap();
        assert_eq!(
            s.controllers_run(),
            [Controller::Nash, Controller::NashFeedback]
        );
        // The default ratio is not checked: a one-controller matrix needs no [summary].
        let lqr_only = "[[block]]\nname = \"a\"\ncontroller = [\"lqr\"]\n";
        assert!(spec("", lqr_only).is_ok());
        assert!(spec("[summary]\nbootstrap_resamples = 500\n", lqr_only).is_ok());
        // A controller no block runs: the numerator, then the denominator (the nominal controller
        // of a block without a list is what it runs).
        for (summary, blocks, named, runs) in [
            (
                "[summary]\nratio = [\"nash_feedback\", \"lqr\"]\n",
                two,
                "numerator `nash_feedback`",
                "`nash`, `lqr`",
            ),
            (
                "[summary]\nratio = [\"nash\", \"lqr\"]\n",
                "[[block]]\nname = \"a\"\n",
                "denominator `lqr`",
                "its blocks run `nash`)",
            ),
            (
                "[summary]\nratio = [\"nash\", \"lqr\"]\n",
                "[nominal]\ncontroller = \"lqr\"\n[[block]]\nname = \"a\"\ncontroller = [\"nash_feedback\", \"lqr\"]\n",
                "numerator `nash`",
                "`lqr`, `nash_feedback`",
            ),
        ] {
            let e = spec(summary, blocks).unwrap_err().to_string();
            assert!(
                e.starts_with("spec validation/r.toml: `summary.ratio`: ")
                    && e.contains(named)
                    && e.contains("the matrix does not run")
                    && e.contains(runs),
                "{e}"
            );
        }
        // The same controller twice.
        let e = spec("[summary]\nratio = [\"lqr\", \"lqr\"]\n", two)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("spec validation/r.toml: `summary.ratio`: ")
                && e.contains("both `lqr`")
                && e.contains("must differ")
                && e.contains("the matrix runs `nash`, `lqr`"),
            "{e}"
        );
    }

    #[test]
    fn expansion_order_dedup_and_ids() {
        let spec = Spec::from_toml_str(SMALL, "t").unwrap();
        let runs = spec.expand();
        // block a: 2 x 2 x 3 = 12; block b: 2 x 2 = 4 of which (nash, alpha 0, seeds 1, 2) already in a.
        assert_eq!(runs.len(), 12 + 2);
        for (i, r) in runs.iter().enumerate() {
            assert_eq!(r.id, i);
            assert_eq!(r.key, r.config.key());
        }
        // seed fastest, then rho_w1, then controller.
        assert_eq!(runs[0].config.seed, 1);
        assert_eq!(runs[1].config.seed, 2);
        assert_eq!(runs[3].config.rho_w1, 2.5);
        assert_eq!(runs[6].config.controller, Controller::Lqr);
        assert_eq!(runs[0].blocks, vec!["a".to_string(), "b".to_string()]);
        assert_eq!(runs[2].blocks, vec!["a".to_string()]); // seed 3 is not in block b
        assert_eq!(runs[12].config.alpha_f_deg, 90.0);
        assert_eq!(runs[12].blocks, vec!["b".to_string()]);
        // Deterministic: the same text expands to the same list.
        assert_eq!(runs, Spec::from_toml_str(SMALL, "t").unwrap().expand());
        assert_eq!(
            spec.varied_axes("a"),
            vec![Axis::Controller, Axis::RhoW1, Axis::Seed]
        );
    }

    #[test]
    fn shards_partition_the_run_list() {
        let runs = Spec::from_toml_str(SMALL, "t").unwrap().expand();
        for n in 1..=5 {
            let mut seen = vec![0; runs.len()];
            for k in 1..=n {
                let sh = Shard { k, n };
                for r in runs.iter().filter(|r| sh.contains(r.id)) {
                    seen[r.id] += 1;
                }
            }
            assert!(seen.iter().all(|&c| c == 1), "n = {n}: {seen:?}");
        }
        assert_eq!(Shard::parse("2/3").unwrap(), Shard { k: 2, n: 3 });
        for bad in ["0/3", "4/3", "1/0", "x/2", "3", "1/-2", ""] {
            assert!(Shard::parse(bad).is_err(), "{bad} accepted");
        }
    }

    fn err(text: &str) -> String {
        match Spec::from_toml_str(text, "t") {
            Ok(_) => panic!("accepted:\n{text}"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn bad_specs_name_the_axis_and_value() {
        let e = err("name = \"t\"\n[[block]]\nname = \"a\"\nrho_w3 = [1]\n");
        assert!(e.contains("rho_w3"), "{e}");
        let e = err("name = \"t\"\n[[block]]\nname = \"a\"\nrho_w1 = []\n");
        assert!(
            e.contains("rho_w1") && e.contains("empty") && e.contains("\"a\""),
            "{e}"
        );
        let e = err("name = \"t\"\n[[block]]\nname = \"m\"\npayload_mass_factor = [1, -0.5]\n");
        assert!(
            e.contains("payload_mass_factor") && e.contains("-0.5") && e.contains("> 0"),
            "{e}"
        );
        let e = err("name = \"t\"\n[[block]]\nname = \"m\"\ncable_length_factor = [0]\n");
        assert!(
            e.contains("cable_length_factor") && e.contains("> 0"),
            "{e}"
        );
        let e = err("name = \"t\"\n[[block]]\nname = \"a\"\ncontroller = [\"pid\"]\n");
        assert!(e.contains("controller") && e.contains("pid"), "{e}");
        let e = err("name = \"t\"\n[[block]]\nname = \"a\"\nscenario = [\"paper-scenario3\"]\n");
        assert!(
            e.contains("paper-scenario3") && e.contains("paper-scenario1"),
            "{e}"
        );
        let e = err("name = \"t\"\n[[block]]\nname = \"a\"\nseed = { from = 5, to = 1 }\n");
        assert!(e.contains("seed") && e.contains("empty"), "{e}");
        let e = err("name = \"t\"\n[[block]]\nname = \"a\"\ndisturbance_n = [0.5, 0.5]\n");
        assert!(e.contains("twice"), "{e}");
        let e = err("name = \"t\"\n[[block]]\nname = \"a\"\ndisturbance_n = [-1]\n");
        assert!(e.contains("disturbance_n"), "{e}");
        let e = err("name = \"t\"\n");
        assert!(e.contains("block"), "{e}");
        let e = err("name = \"t\"\n[[block]]\nname = \"a\"\n[[block]]\nname = \"a\"\n");
        assert!(e.contains("twice"), "{e}");
        let e = err("name = \"t\"\n[nominal]\nrho_w1 = 0\n[[block]]\nname = \"a\"\n");
        assert!(e.contains("nominal") && e.contains("rho_w1"), "{e}");
        let e = err(
            "name = \"t\"\n[[block]]\nname = \"a\"\n[[criterion]]\nname = \"c\"\nrequire = [\"stable\"]\nblocks = [\"zz\"]\n",
        );
        assert!(e.contains("zz"), "{e}");
        let e = err(
            "name = \"t\"\n[[block]]\nname = \"a\"\n[[criterion]]\nname = \"c\"\nrequire = [\"fast\"]\n",
        );
        assert!(e.contains("fast"), "{e}");
        let e = err(
            "name = \"t\"\n[[block]]\nname = \"a\"\n[[criterion]]\nname = \"c\"\nrequire = [\"stable\"]\n[criterion.where]\nmass = [1]\n",
        );
        assert!(e.contains("mass"), "{e}");
        let e =
            err("name = \"t\"\n[[block]]\nname = \"a\"\nseed = { from = 1, to = 100000000000 }\n");
        assert!(e.contains("more than"), "{e}");
    }

    #[test]
    fn where_filters() {
        let spec = Spec::from_toml_str(SMALL, "t").unwrap();
        let runs = spec.expand();
        let w = Where {
            controller: Some(vec![Controller::Lqr]),
            seed: Some(SeedAxis::Range { from: 2, to: 3 }),
            ..Where::default()
        };
        let n = runs.iter().filter(|r| w.matches(&r.config)).count();
        assert_eq!(n, 2 * 2); // lqr x rho_w1 {1, 2.5} x seeds {2, 3}
    }

    #[test]
    fn fingerprint_changes_with_the_spec() {
        let a = Spec::from_toml_str(SMALL, "t").unwrap();
        let b = Spec::from_toml_str(&SMALL.replace("2.5", "3"), "t").unwrap();
        assert_ne!(a.fingerprint(), b.fingerprint());
        assert_eq!(a.fingerprint(), a.clone().fingerprint());
    }
}
