//! Physical parameters (paper, Table 1) with serde (TOML/JSON) and validation.

use crate::error::ParamError;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Physical parameters of the two quadrotors, the payload and the cables.
///
/// `Default` is the paper's Table 1. Files may give any subset of the fields (missing ones take the
/// Table 1 value); unknown fields are an error, so a misspelled field cannot be silently ignored.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// m_Q1: mass of Drone 1 (kg).
    pub m_q1: f64,
    /// m_Q2: mass of Drone 2 (kg).
    pub m_q2: f64,
    /// m_P: mass of the payload (kg).
    pub m_p: f64,
    /// L_r: cable length (m), both cables.
    pub l_r: f64,
    /// I_Q1: Drone 1's inertia in its body frame (kg m^2), symmetric positive definite.
    #[serde(deserialize_with = "rollnash_infile::strict::matrix")]
    pub inertia_q1: [[f64; 3]; 3],
    /// I_Q2: Drone 2's inertia in its body frame (kg m^2).
    #[serde(deserialize_with = "rollnash_infile::strict::matrix")]
    pub inertia_q2: [[f64; 3]; 3],
    /// g: gravity acceleration (m/s^2), acting along ground -z.
    pub g: f64,
    /// f_s: control (sampling) frequency (Hz).
    pub f_s: f64,
}

impl Default for Params {
    /// Table 1 of the paper.
    fn default() -> Self {
        let inertia = [[0.0023, 0.0, 0.0], [0.0, 0.0028, 0.0], [0.0, 0.0, 0.0046]];
        Self {
            m_q1: 0.55,
            m_q2: 0.55,
            m_p: 0.2,
            l_r: 1.0,
            inertia_q1: inertia,
            inertia_q2: inertia,
            g: 9.81,
            f_s: 50.0,
        }
    }
}

pub(crate) fn positive(field: &'static str, value: f64) -> Result<(), ParamError> {
    if !value.is_finite() {
        return Err(ParamError::NonFinite {
            field: field.to_string(),
            value,
        });
    }
    if value <= 0.0 {
        return Err(ParamError::NonPositive { field, value });
    }
    Ok(())
}

/// Finite, > 0 and in [`min`, `max`] (`unit` for the message).
pub(crate) fn in_range(
    field: &'static str,
    value: f64,
    min: f64,
    max: f64,
    unit: &'static str,
) -> Result<(), ParamError> {
    positive(field, value)?;
    if !(min..=max).contains(&value) {
        return Err(ParamError::OutOfRange {
            field,
            value,
            min,
            max,
            unit,
        });
    }
    Ok(())
}

/// Symmetric and positive definite (Cholesky: every pivot > 0), all entries finite.
pub(crate) fn check_inertia(field: &'static str, m: &[[f64; 3]; 3]) -> Result<(), ParamError> {
    let mut scale = 0.0_f64;
    for r in 0..3 {
        for c in 0..3 {
            let v = m[r][c];
            if !v.is_finite() {
                return Err(ParamError::NonFinite {
                    field: format!("{field}[{r}][{c}]"),
                    value: v,
                });
            }
            scale = scale.max(v.abs());
        }
    }
    for r in 0..3 {
        for c in (r + 1)..3 {
            if (m[r][c] - m[c][r]).abs() > 1e-12 * scale {
                return Err(ParamError::InertiaNotSymmetric {
                    field,
                    row: r,
                    col: c,
                    upper: m[r][c],
                    lower: m[c][r],
                });
            }
        }
    }
    // Cholesky on the lower triangle; the pivot is checked before its square root.
    let mut l = [[0.0_f64; 3]; 3];
    for j in 0..3 {
        let mut d = m[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        // Relative threshold: a pivot at rounding level of the largest entry means singular.
        if d.is_nan() || d <= 1e-14 * scale {
            return Err(ParamError::InertiaNotPositiveDefinite {
                field,
                pivot: j,
                value: d,
            });
        }
        let djj = d.sqrt();
        l[j][j] = djj;
        for i in (j + 1)..3 {
            let mut s = m[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s / djj;
        }
    }
    Ok(())
}

/// Where a TOML deserialization error is, as one line: `line L, column C, field `a.b.c`: message`
/// (line and column 1-based, from the error's span in `text`; the field is the dotted path
/// `serde_path_to_error` tracked; either part is left out when unknown).
///
/// Shared by every TOML reader of the workspace (parameter files here, scenario files in
/// `rollnash-scenarios`) so that their messages have one form.
pub fn toml_error_message(text: &str, path: &str, err: &toml::de::Error) -> String {
    let mut out = String::new();
    if let Some(span) = err.span() {
        let start = span.start.min(text.len());
        let before = text.get(..start).unwrap_or("");
        let line = before.matches('\n').count() + 1;
        let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        out.push_str(&format!("line {line}, column {column}, "));
    }
    if !path.is_empty() && path != "." {
        out.push_str(&format!("field `{path}`: "));
    }
    out.push_str(err.message().trim_end());
    out
}

impl Params {
    /// Smallest accepted control (sampling) frequency f_s (Hz). A sample period of up to 1 s
    /// keeps the zero-order hold e^(A/f_s) finite and is far below any real controller (paper: 50 Hz).
    pub const F_S_MIN_HZ: f64 = 1.0;
    /// Largest accepted control (sampling) frequency f_s (Hz): 2000 times the paper's 50 Hz. With the
    /// scenario limit on samples (`rollnash_scenarios::limits::MAX_SAMPLES`) it bounds the work and
    /// memory of a run; the plant integrator takes 20 RK4 sub-steps per period at any f_s.
    pub const F_S_MAX_HZ: f64 = 100_000.0;
    /// Smallest accepted mass (kg) of a drone or the payload: 1 g.
    pub const MASS_MIN_KG: f64 = 1e-3;
    /// Largest accepted mass (kg): 10 t. Beyond the mass ratios this allows the trim's
    /// Gauss-Newton Jacobian is singular in double precision (m_P = 1e6 kg beside the paper's
    /// 0.55 kg drones already is), so the design fails with no word of the mass.
    pub const MASS_MAX_KG: f64 = 1e4;
    /// Smallest accepted cable length L_r (m): 1 mm.
    pub const L_R_MIN_M: f64 = 1e-3;
    /// Largest accepted cable length L_r (m): 1 km.
    pub const L_R_MAX_M: f64 = 1e3;
    /// Smallest accepted gravity g (m/s^2).
    pub const G_MIN_M_S2: f64 = 1e-3;
    /// Largest accepted gravity g (m/s^2): a hundred times the Earth's.
    pub const G_MAX_M_S2: f64 = 1e3;

    /// [`in_range`] for a mass field.
    pub(crate) fn check_mass(field: &'static str, value: f64) -> Result<(), ParamError> {
        in_range(field, value, Self::MASS_MIN_KG, Self::MASS_MAX_KG, "kg")
    }

    /// [`in_range`] for a cable length field.
    pub(crate) fn check_cable(field: &'static str, value: f64) -> Result<(), ParamError> {
        in_range(field, value, Self::L_R_MIN_M, Self::L_R_MAX_M, "m")
    }

    /// [`in_range`] for g.
    pub(crate) fn check_g(value: f64) -> Result<(), ParamError> {
        in_range("g", value, Self::G_MIN_M_S2, Self::G_MAX_M_S2, "m/s^2")
    }

    /// Checks every field: masses, cable length and g finite and > 0; f_s in
    /// [[`Params::F_S_MIN_HZ`], [`Params::F_S_MAX_HZ`]]; inertias finite, symmetric and positive
    /// definite. The error names the first failing field.
    pub fn validate(&self) -> Result<(), ParamError> {
        Self::check_mass("m_q1", self.m_q1)?;
        Self::check_mass("m_q2", self.m_q2)?;
        Self::check_mass("m_p", self.m_p)?;
        Self::check_cable("l_r", self.l_r)?;
        check_inertia("inertia_q1", &self.inertia_q1)?;
        check_inertia("inertia_q2", &self.inertia_q2)?;
        Self::check_g(self.g)?;
        positive("f_s", self.f_s)?;
        if !(Self::F_S_MIN_HZ..=Self::F_S_MAX_HZ).contains(&self.f_s) {
            return Err(ParamError::OutOfRange {
                field: "f_s",
                value: self.f_s,
                min: Self::F_S_MIN_HZ,
                max: Self::F_S_MAX_HZ,
                unit: "Hz",
            });
        }
        Ok(())
    }

    /// Parses TOML text (fields as in this struct) and validates it. A parse error names the line,
    /// the column and the field.
    pub fn from_toml_str(s: &str) -> Result<Self, ParamError> {
        let p: Params = parse_toml(s)?;
        p.validate()?;
        Ok(p)
    }

    /// Parses JSON text and validates it. A parse error names the field, the line and the column.
    pub fn from_json_str(s: &str) -> Result<Self, ParamError> {
        let p: Params = parse_json(s)?;
        p.validate()?;
        Ok(p)
    }

    /// Reads a `.toml` or `.json` file (chosen by extension, case-insensitive) and validates it.
    pub fn from_path(path: &Path) -> Result<Self, ParamError> {
        match read_param_file(path)? {
            (text, true) => Self::from_toml_str(&text),
            (text, false) => Self::from_json_str(&text),
        }
    }

    /// The TOML text of these parameters (round-trips through [`Params::from_toml_str`]).
    pub fn to_toml_string(&self) -> String {
        // Serialising a struct of f64 and fixed arrays cannot fail; fall back to Debug text just in case
        // rather than panicking.
        toml::to_string(self).unwrap_or_else(|e| format!("# serialisation failed: {e}"))
    }

    /// The JSON text of these parameters (round-trips through [`Params::from_json_str`]).
    pub fn to_json_string(&self) -> String {
        serde_json::to_string_pretty(self)
            .unwrap_or_else(|e| format!("\"serialisation failed: {e}\""))
    }
}

/// Deserializes TOML text into `T`; a parse error names the line, the column and the dotted field
/// (the parameter files of both models share it).
pub(crate) fn parse_toml<T: serde::de::DeserializeOwned>(s: &str) -> Result<T, ParamError> {
    let parse_err = |message: String| ParamError::Parse {
        format: "TOML",
        message,
    };
    let de = toml::Deserializer::parse(s).map_err(|e| parse_err(toml_error_message(s, "", &e)))?;
    serde_path_to_error::deserialize(de)
        .map_err(|e| parse_err(toml_error_message(s, &e.path().to_string(), e.inner())))
}

/// Deserializes JSON text into `T` (nothing may follow the value); a parse error names the field,
/// the line and the column.
pub(crate) fn parse_json<T: serde::de::DeserializeOwned>(s: &str) -> Result<T, ParamError> {
    let parse_err = |message: String| ParamError::Parse {
        format: "JSON",
        message,
    };
    let mut de = serde_json::Deserializer::from_str(s);
    let v: T = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        parse_err(if path.is_empty() || path == "." {
            e.inner().to_string()
        } else {
            format!("field `{path}`: {}", e.inner())
        })
    })?;
    // Trailing characters after the object.
    de.end().map_err(|e| parse_err(e.to_string()))?;
    Ok(v)
}

/// The text of a parameter file and whether it is TOML (true) or JSON (false), chosen by its
/// extension (case-insensitive).
pub(crate) fn read_param_file(path: &Path) -> Result<(String, bool), ParamError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    let is_toml = match ext.as_deref() {
        Some("toml") => true,
        Some("json") => false,
        _ => {
            return Err(ParamError::UnsupportedExtension {
                path: path.to_path_buf(),
            });
        }
    };
    let text =
        rollnash_infile::read_text(path, rollnash_infile::TEXT_LIMIT).map_err(|e| match e {
            rollnash_infile::ReadError::Io { path, source } => ParamError::Io {
                path,
                error: source,
            },
            other => ParamError::Read(other),
        })?;
    Ok((text, is_toml))
}
