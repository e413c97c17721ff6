//! Parameter files of either model: the paper's two-drone keys ([`Params`]), or a payload and an
//! array of drones ([`FleetParams`]), read into one [`ModelParams`] (docs/model.md, section 12).
//!
//! A file without a `drones` key is exactly a [`Params`] file (missing keys take Table 1). A file
//! with `drones = [...]` (in TOML also `[[drones]]` tables) gives `m_p`, `g`, `f_s` and one table
//! per drone, `{ m_q, inertia_q, l_r, azimuth_deg }`; every key may be left out:
//!
//! - `m_p`, `g`, `f_s`: Table 1 (0.2 kg, 9.81 m/s^2, 50 Hz);
//! - `m_q`, `inertia_q`: Table 1's `m_q1`, `inertia_q1` for Drone 1 and `m_q2`, `inertia_q2` for the
//!   others; `inertia_q` is the diagonal `[Ixx, Iyy, Izz]` or the full 3x3 matrix;
//! - `l_r`: Table 1's `l_r` (1 m);
//! - `azimuth_deg`: the regular polygon 360 (j - 1) / N.
//!
//! Beside `drones` the two-drone keys `m_q1`, `m_q2`, `l_r`, `inertia_q1`, `inertia_q2` are an
//! error, so that a file cannot say two different things about one drone.
//!
//! The [`Deserialize`] impl reads a private raw form and converts it, rather than serde's
//! `untagged`, which would replace the field path and the line of an error by "did not match any
//! variant".

use crate::error::ParamError;
use crate::fleet::{DroneParams, FleetError, FleetParams, MAX_DRONES};
use crate::params::Params;
use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::Path;

/// The parameters a file may give: the paper's two-drone keys, or a payload and an array of drones.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum ModelParams {
    /// The paper's two drones (no `drones` key): [`Params`], missing keys from Table 1.
    TwoDrone(Params),
    /// A payload and N drones (a `drones` array), N the array's length.
    Fleet(FleetParams),
}

impl Default for ModelParams {
    /// Table 1 of the paper, two drones.
    fn default() -> Self {
        ModelParams::TwoDrone(Params::default())
    }
}

/// Why a parameter file of either model was rejected.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelParamsError {
    /// The file could not be read or parsed (the message names the line, column and field), or a
    /// two-drone parameter is out of its range.
    #[error(transparent)]
    Params(#[from] ParamError),
    /// A payload or drone parameter of a `drones` file is out of its range (naming the drone and
    /// the field).
    #[error(transparent)]
    Fleet(#[from] FleetError),
    /// The `drones` array has fewer than 2 or more than [`MAX_DRONES`] entries.
    #[error(
        "`drones` must have 2 to {MAX_DRONES} entries (rollnash_model::MAX_DRONES), got {drones}"
    )]
    DroneCount {
        /// The array's length.
        drones: usize,
    },
    /// [`ModelParams::fleet`] was asked for a number of drones other than the `drones` array's
    /// length.
    #[error("`drones` gives N = {file} but N = {asked} was asked for: the two must agree")]
    DroneCountMismatch {
        /// The array's length.
        file: usize,
        /// The number asked for.
        asked: usize,
    },
}

impl ModelParams {
    /// Number of drones: 2 for [`ModelParams::TwoDrone`], the array's length for
    /// [`ModelParams::Fleet`].
    pub fn drones(&self) -> usize {
        match self {
            ModelParams::TwoDrone(_) => 2,
            ModelParams::Fleet(f) => f.drones(),
        }
    }

    /// The control (sampling) frequency f_s (Hz).
    pub fn f_s(&self) -> f64 {
        match self {
            ModelParams::TwoDrone(p) => p.f_s,
            ModelParams::Fleet(f) => f.f_s,
        }
    }

    /// Replaces the control (sampling) frequency f_s (Hz); not validated here.
    pub fn set_f_s(&mut self, f_s: f64) {
        match self {
            ModelParams::TwoDrone(p) => p.f_s = f_s,
            ModelParams::Fleet(f) => f.f_s = f_s,
        }
    }

    /// The N-drone parameters: for two-drone parameters `FleetParams::regular(n, p)` with
    /// `n = drones.unwrap_or(2)` (not validated: check `n` against 2..=[`MAX_DRONES`] first, or
    /// call [`FleetParams::validate`]); for a `drones` array the array itself.
    ///
    /// # Errors
    /// [`ModelParamsError::DroneCountMismatch`] when `drones` is `Some(n)` and the array does not
    /// have `n` entries.
    pub fn fleet(&self, drones: Option<usize>) -> Result<FleetParams, ModelParamsError> {
        match self {
            ModelParams::TwoDrone(p) => Ok(FleetParams::regular(drones.unwrap_or(2), p)),
            ModelParams::Fleet(f) => match drones {
                Some(asked) if asked != f.drones() => Err(ModelParamsError::DroneCountMismatch {
                    file: f.drones(),
                    asked,
                }),
                _ => Ok(f.clone()),
            },
        }
    }

    /// Checks every parameter ([`Params::validate`], or the drone count and
    /// [`FleetParams::validate`]); the error names the first failing field (and drone).
    pub fn validate(&self) -> Result<(), ModelParamsError> {
        match self {
            ModelParams::TwoDrone(p) => Ok(p.validate()?),
            ModelParams::Fleet(f) => {
                // Named here as the file's array (FleetError::DroneCount speaks of the model).
                if !(2..=MAX_DRONES).contains(&f.drones()) {
                    return Err(ModelParamsError::DroneCount { drones: f.drones() });
                }
                Ok(f.validate()?)
            }
        }
    }

    /// Parses TOML text (either form) and validates it. A parse error names the line, the column
    /// and the field, as [`Params::from_toml_str`]'s.
    pub fn from_toml_str(s: &str) -> Result<Self, ModelParamsError> {
        let p: ModelParams = crate::params::parse_toml(s)?;
        p.validate()?;
        Ok(p)
    }

    /// Parses JSON text (either form) and validates it. A parse error names the field, the line
    /// and the column, as [`Params::from_json_str`]'s.
    pub fn from_json_str(s: &str) -> Result<Self, ModelParamsError> {
        let p: ModelParams = crate::params::parse_json(s)?;
        p.validate()?;
        Ok(p)
    }

    /// Reads a `.toml` or `.json` file (chosen by extension, case-insensitive) and validates it.
    pub fn from_path(path: &Path) -> Result<Self, ModelParamsError> {
        match crate::params::read_param_file(path)? {
            (text, true) => Self::from_toml_str(&text),
            (text, false) => Self::from_json_str(&text),
        }
    }

    /// The TOML text of these parameters (round-trips through [`ModelParams::from_toml_str`]).
    pub fn to_toml_string(&self) -> String {
        // Numbers, fixed arrays and a vector of tables cannot fail to serialize; no panic regardless.
        toml::to_string(self).unwrap_or_else(|e| format!("# serialisation failed: {e}"))
    }

    /// The JSON text of these parameters (round-trips through [`ModelParams::from_json_str`]).
    pub fn to_json_string(&self) -> String {
        serde_json::to_string_pretty(self)
            .unwrap_or_else(|e| format!("\"serialisation failed: {e}\""))
    }
}

/// A field that is present: `Some(value)`. Absent fields take `None` by `#[serde(default)]`; unlike
/// a plain `Option` this refuses a JSON `null`, as [`Params`] does.
fn present<'de, D: Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<Option<T>, D::Error> {
    T::deserialize(d).map(Some)
}

/// [`present`] for a 3x3 matrix, read strictly: a fourth row or entry is refused as a missing
/// one is ([`rollnash_infile::strict`]).
fn present_matrix<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[[f64; 3]; 3]>, D::Error> {
    rollnash_infile::strict::matrix(d).map(Some)
}

/// What a file says, before the defaults and the choice of form. The order of the fields is the
/// order of an unknown-field message's list.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParams {
    #[serde(default, deserialize_with = "present")]
    m_q1: Option<f64>,
    #[serde(default, deserialize_with = "present")]
    m_q2: Option<f64>,
    #[serde(default, deserialize_with = "present")]
    m_p: Option<f64>,
    #[serde(default, deserialize_with = "present")]
    l_r: Option<f64>,
    #[serde(default, deserialize_with = "present_matrix")]
    inertia_q1: Option<[[f64; 3]; 3]>,
    #[serde(default, deserialize_with = "present_matrix")]
    inertia_q2: Option<[[f64; 3]; 3]>,
    #[serde(default, deserialize_with = "present")]
    g: Option<f64>,
    #[serde(default, deserialize_with = "present")]
    f_s: Option<f64>,
    #[serde(default, deserialize_with = "present")]
    drones: Option<Vec<RawDrone>>,
}

/// One entry of `drones`, before the defaults.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDrone {
    #[serde(default, deserialize_with = "present")]
    m_q: Option<f64>,
    #[serde(default, deserialize_with = "present")]
    inertia_q: Option<Inertia>,
    #[serde(default, deserialize_with = "present")]
    l_r: Option<f64>,
    #[serde(default, deserialize_with = "present")]
    azimuth_deg: Option<f64>,
}

/// A drone's inertia as a file gives it: the diagonal `[Ixx, Iyy, Izz]` (the form) or the
/// full matrix `[[..], [..], [..]]` (the two-drone files' form).
struct Inertia([[f64; 3]; 3]);

/// One element of an inertia array: a number (a diagonal entry) or a row of three.
enum InertiaEntry {
    Number(f64),
    Row([f64; 3]),
}

const INERTIA_FORMS: &str = "an inertia in kg m^2: the diagonal [Ixx, Iyy, Izz] or the 3x3 matrix [[Ixx, Ixy, Ixz], [Iyx, Iyy, Iyz], [Izx, Izy, Izz]]";

impl<'de> Deserialize<'de> for Inertia {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Inertia;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(INERTIA_FORMS)
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Inertia, A::Error> {
                let mut items = Vec::with_capacity(3);
                while let Some(e) = seq.next_element::<InertiaEntry>()? {
                    // Stop at the fourth element: nothing longer is an inertia.
                    if items.len() == 3 {
                        return Err(de::Error::invalid_length(4, &self));
                    }
                    items.push(e);
                }
                use InertiaEntry::{Number, Row};
                match items.as_slice() {
                    [Number(a), Number(b), Number(c)] => {
                        Ok(Inertia([[*a, 0.0, 0.0], [0.0, *b, 0.0], [0.0, 0.0, *c]]))
                    }
                    [Row(a), Row(b), Row(c)] => Ok(Inertia([*a, *b, *c])),
                    [_, _, _] => Err(de::Error::custom(format!(
                        "mixes numbers and rows; expected {INERTIA_FORMS}"
                    ))),
                    _ => Err(de::Error::invalid_length(items.len(), &self)),
                }
            }
        }
        d.deserialize_seq(V)
    }
}

impl<'de> Deserialize<'de> for InertiaEntry {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = InertiaEntry;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number (a diagonal entry) or a row of three numbers")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<InertiaEntry, E> {
                Ok(InertiaEntry::Number(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<InertiaEntry, E> {
                Ok(InertiaEntry::Number(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<InertiaEntry, E> {
                Ok(InertiaEntry::Number(v as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<InertiaEntry, A::Error> {
                // Element by element, so that a fourth one is an error in every format.
                let mut row = [0.0; 3];
                for (i, v) in row.iter_mut().enumerate() {
                    *v = seq
                        .next_element::<f64>()?
                        .ok_or_else(|| de::Error::invalid_length(i, &"a row of three numbers"))?;
                }
                if seq.next_element::<de::IgnoredAny>()?.is_some() {
                    return Err(de::Error::invalid_length(4, &"a row of three numbers"));
                }
                Ok(InertiaEntry::Row(row))
            }
        }
        // Self-describing formats only (TOML, JSON): the element's own type says which form.
        d.deserialize_any(V)
    }
}

/// The two-drone keys a `drones` file must not give, with the per-drone key that replaces each.
const TWO_DRONE_KEYS: [(&str, &str); 5] = [
    ("m_q1", "m_q"),
    ("m_q2", "m_q"),
    ("l_r", "l_r"),
    ("inertia_q1", "inertia_q"),
    ("inertia_q2", "inertia_q"),
];

impl RawParams {
    /// The defaults filled in and the form chosen; the error names the offending key.
    fn into_params(self) -> Result<ModelParams, String> {
        let t1 = Params::default();
        let Some(drones) = self.drones else {
            return Ok(ModelParams::TwoDrone(Params {
                m_q1: self.m_q1.unwrap_or(t1.m_q1),
                m_q2: self.m_q2.unwrap_or(t1.m_q2),
                m_p: self.m_p.unwrap_or(t1.m_p),
                l_r: self.l_r.unwrap_or(t1.l_r),
                inertia_q1: self.inertia_q1.unwrap_or(t1.inertia_q1),
                inertia_q2: self.inertia_q2.unwrap_or(t1.inertia_q2),
                g: self.g.unwrap_or(t1.g),
                f_s: self.f_s.unwrap_or(t1.f_s),
            }));
        };
        let given = [
            self.m_q1.is_some(),
            self.m_q2.is_some(),
            self.l_r.is_some(),
            self.inertia_q1.is_some(),
            self.inertia_q2.is_some(),
        ];
        if let Some(((key, per_drone), _)) = TWO_DRONE_KEYS.iter().zip(given).find(|(_, g)| *g) {
            return Err(format!(
                "`{key}` is a two-drone key; with `drones` give each drone's `{per_drone}`"
            ));
        }
        let n = drones.len();
        let drones = drones
            .into_iter()
            .enumerate()
            .map(|(j, d)| DroneParams {
                m_q: d.m_q.unwrap_or(if j == 0 { t1.m_q1 } else { t1.m_q2 }),
                inertia_q: d
                    .inertia_q
                    .map_or(if j == 0 { t1.inertia_q1 } else { t1.inertia_q2 }, |i| i.0),
                l_r: d.l_r.unwrap_or(t1.l_r),
                // The formula of FleetParams::regular, so that a file without azimuths is that.
                azimuth_deg: d.azimuth_deg.unwrap_or(360.0 * j as f64 / n as f64),
            })
            .collect();
        Ok(ModelParams::Fleet(FleetParams {
            m_p: self.m_p.unwrap_or(t1.m_p),
            g: self.g.unwrap_or(t1.g),
            f_s: self.f_s.unwrap_or(t1.f_s),
            drones,
        }))
    }
}

impl<'de> Deserialize<'de> for ModelParams {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        RawParams::deserialize(d)?
            .into_params()
            .map_err(de::Error::custom)
    }
}
