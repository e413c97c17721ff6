//! The typed values of the axes (controllers, schedule knowledge, turbulence levels, saturation,
//! coalition structures, seeds) and [`AxisValue`], one axis's value for grouping and display.

use super::parse::Seed;
use rollnash_scenarios::ControllerChoice;
use rollnash_scenarios::config::Adaptation;
use rollnash_scenarios::practical::{
    ActuatorSpec, EstimatorKind, Execution, Intensity, Station, TurbulenceSpec,
};
use rollnash_scenarios::schedule::DesignSchedule;
use serde::de::{self, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Serialize};
use std::fmt;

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
    /// The seeds, in order (none for an empty range).
    pub(crate) fn values(&self) -> Vec<u64> {
        match self {
            SeedAxis::List(v) => v.clone(),
            SeedAxis::Range { from, to } if from <= to => (*from..=*to).collect(),
            SeedAxis::Range { .. } => Vec::new(),
        }
    }

    /// The number of seeds.
    pub(crate) fn len(&self) -> u128 {
        match self {
            SeedAxis::List(v) => v.len() as u128,
            SeedAxis::Range { from, to } if from <= to => (*to - *from) as u128 + 1,
            SeedAxis::Range { .. } => 0,
        }
    }
}

/// A value of one axis, for grouping and display.
#[derive(Clone, Debug, PartialEq)]
pub enum AxisValue {
    /// A controller.
    Controller(ControllerChoice),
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

impl AxisValue {
    /// True for the value of a run that leaves the axis at the base scenario's own (None, or no
    /// coalition): the key leaves such an axis out ([`super::RunConfig::sets`]).
    pub(crate) fn is_own(&self) -> bool {
        match self {
            AxisValue::Drones(v) | AxisValue::Delay(v) => v.is_none(),
            AxisValue::Coalitions(c) => c.is_empty(),
            AxisValue::Adaptation(v) => v.is_none(),
            AxisValue::Schedule(v) => v.is_none(),
            AxisValue::Execution(v) => v.is_none(),
            AxisValue::Station(v) => v.is_none(),
            AxisValue::OptReal(v) => v.is_none(),
            AxisValue::Estimator(v) => v.is_none(),
            AxisValue::Turbulence(v) => v.is_none(),
            AxisValue::Saturation(v) => v.is_none(),
            AxisValue::Controller(_)
            | AxisValue::Name(_)
            | AxisValue::Real(_)
            | AxisValue::Seed(_) => false,
        }
    }

    /// The value as a number (drone counts, delays, reals, seeds), None for another value or one
    /// at the base scenario's own.
    pub(crate) fn number(&self) -> Option<f64> {
        match self {
            AxisValue::Drones(v) | AxisValue::Delay(v) => v.map(|n| n as f64),
            AxisValue::Real(v) => Some(*v),
            AxisValue::OptReal(v) => *v,
            AxisValue::Seed(s) => Some(*s as f64),
            _ => None,
        }
    }
}
