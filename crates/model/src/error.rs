//! Typed errors of the model crate: [`ParamError`] for parameters (files, values) and [`ModelError`]
//! for evaluations of the dynamics.

use std::path::PathBuf;

/// A number as error messages print it: ordinary magnitudes (1e-4 <= |v| < 1e15, and 0) in the
/// shortest round-trip decimal form (`0.55`, `-1`, `50`), very large or very small ones in exponent
/// form (`1e300`, `2.5e-8`) instead of hundreds of digits; `NaN`, `inf` and `-inf` as such.
///
/// The one number formatter of the model crate's messages; the scenarios crate uses it too.
pub fn fmt_num(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() || (1e-4..1e15).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Why a parameter set (or the file it came from) was rejected.
///
/// Every variant names the offending field (the serde name in [`crate::Params`]) or file.
#[derive(Debug, thiserror::Error)]
pub enum ParamError {
    /// The parameter file is too large (an endless input such as /dev/zero) or not UTF-8.
    #[error(transparent)]
    Read(rollnash_infile::ReadError),
    /// A scalar parameter (or an inertia entry) is NaN or infinite.
    #[error("parameter `{field}` is not finite (got {})", fmt_num(*.value))]
    NonFinite {
        /// Name of the field (for an inertia entry: `inertia_q1[r][c]`).
        field: String,
        /// The offending value.
        value: f64,
    },
    /// A parameter that must be strictly positive (mass, cable length, g, f_s) is not.
    #[error("parameter `{field}` must be > 0 (got {})", fmt_num(*.value))]
    NonPositive {
        /// Name of the field.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// An inertia matrix is not symmetric (relative tolerance 1e-12 of its largest entry).
    #[error(
        "inertia `{field}` is not symmetric: entry [{row}][{col}] = {} but [{col}][{row}] = {}",
        fmt_num(*.upper),
        fmt_num(*.lower)
    )]
    InertiaNotSymmetric {
        /// `inertia_q1` or `inertia_q2`.
        field: &'static str,
        /// Row of the upper entry.
        row: usize,
        /// Column of the upper entry.
        col: usize,
        /// Value at `[row][col]`.
        upper: f64,
        /// Value at `[col][row]`.
        lower: f64,
    },
    /// An inertia matrix is symmetric but not positive definite (a Cholesky pivot is <= 0),
    /// e.g. singular or indefinite.
    #[error(
        "inertia `{field}` is not positive definite (Cholesky pivot {pivot} = {})",
        fmt_num(*.value)
    )]
    InertiaNotPositiveDefinite {
        /// `inertia_q1` or `inertia_q2`.
        field: &'static str,
        /// Index (0..3) of the failing Cholesky pivot.
        pivot: usize,
        /// The pivot value before the square root.
        value: f64,
    },
    /// The formation angle given to [`crate::Model::new`] is NaN or infinite.
    #[error("formation angle alpha_f is not finite (got {})", fmt_num(*.value))]
    NonFiniteFormationAngle {
        /// The offending value.
        value: f64,
    },
    /// A parameter is finite but outside its documented range (the limits are the `*_MIN`/`*_MAX`
    /// constants of [`crate::Params`], e.g. [`crate::Params::F_S_MAX_HZ`]).
    #[error(
        "parameter `{field}` = {} {unit} is out of range: must be in [{}, {}] {unit}",
        fmt_num(*.value),
        fmt_num(*.min),
        fmt_num(*.max)
    )]
    OutOfRange {
        /// Name of the field.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// Smallest accepted value.
        min: f64,
        /// Largest accepted value.
        max: f64,
        /// Unit of the field (e.g. "Hz").
        unit: &'static str,
    },
    /// The text could not be parsed as the given format (syntax error, wrong type, unknown or
    /// misspelled field: the message names the dotted field path and, for TOML and JSON, the line).
    #[error("cannot parse parameters as {format}: {message}")]
    Parse {
        /// `"TOML"` or `"JSON"`.
        format: &'static str,
        /// The parser's message (names the field or line).
        message: String,
    },
    /// The parameter file could not be read.
    #[error("cannot read parameter file {}: {error}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating-system error (part of the message, not a separate `source()`, so an
        /// error chain prints it once).
        error: std::io::Error,
    },
    /// The parameter file's extension is neither `.toml` nor `.json`.
    #[error("parameter file {path} must end in .toml or .json")]
    UnsupportedExtension {
        /// The file.
        path: PathBuf,
    },
}

impl ParamError {
    /// The name of the offending field (`m_q1`, `inertia_q2[0][0]`, ...) when the error is about
    /// one field's value, None for file and syntax errors.
    pub fn field(&self) -> Option<&str> {
        match self {
            ParamError::NonFinite { field, .. } => Some(field),
            ParamError::NonPositive { field, .. }
            | ParamError::InertiaNotSymmetric { field, .. }
            | ParamError::InertiaNotPositiveDefinite { field, .. }
            | ParamError::OutOfRange { field, .. } => Some(field),
            ParamError::NonFiniteFormationAngle { .. } => Some("alpha_f"),
            ParamError::Read(_)
            | ParamError::Parse { .. }
            | ParamError::Io { .. }
            | ParamError::UnsupportedExtension { .. } => None,
        }
    }
}

/// Why an evaluation of the dynamics or of a derived quantity failed.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The mass matrix G(q) is not (numerically) positive definite: a Cholesky pivot is <= 0 or NaN.
    /// Happens at the model's singularities: a drone at pitch theta_i = +-90 deg (Euler-angle gimbal
    /// lock, W_i singular) or a cable at beta_i = +-90 deg (alpha_i undefined).
    #[error(
        "mass matrix not positive definite at coordinate `{coordinate}` (index {pivot} of q, pivot {})",
        fmt_num(*.value)
    )]
    MassMatrixNotPositiveDefinite {
        /// Index in q of the generalized coordinate whose pivot failed.
        pivot: usize,
        /// Its name (see [`crate::index::COORD_NAMES`]).
        coordinate: &'static str,
        /// The pivot value (real part) before the square root.
        value: f64,
    },
    /// A state entry is NaN or infinite.
    #[error("state entry `{name}` (index {index}) is not finite")]
    NonFiniteState {
        /// Index in x.
        index: usize,
        /// Its name (see [`crate::index::STATE_NAMES`]).
        name: &'static str,
    },
    /// An input entry is NaN or infinite.
    #[error("input `{name}` (index {index}) is not finite")]
    NonFiniteInput {
        /// Index in u.
        index: usize,
        /// Its name (see [`crate::index::INPUT_NAMES`]).
        name: &'static str,
    },
    /// A disturbance entry is NaN or infinite.
    #[error("disturbance `{name}` (index {index}) is not finite")]
    NonFiniteDisturbance {
        /// Index in w.
        index: usize,
        /// Its name (see [`crate::index::DISTURBANCE_NAMES`]).
        name: &'static str,
    },
    /// The two cables are (nearly) parallel, |rho1 . rho2| ~ 1, so the two tensions are not
    /// determined by the payload's equation of motion (2x2 normal equations singular).
    #[error(
        "cable tensions undetermined: cables parallel (rho1 . rho2 = {})",
        fmt_num(*.cosine)
    )]
    CablesParallel {
        /// rho1 . rho2.
        cosine: f64,
    },
    /// A slice given to the [`crate::Plant`] interface has the wrong length (the closed-form
    /// model has fixed sizes: 26 states, 8 inputs, 13 coordinates, 2 drones).
    #[error("{what}: expected {expected} entries, found {found}")]
    Length {
        /// Which slice (e.g. "state", "input", "tensions").
        what: &'static str,
        /// The length the model needs.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// A parameter change refused (e.g. a payload mass that is not finite and > 0).
    #[error(transparent)]
    Param(#[from] ParamError),
    /// Air drag was asked of the closed-form two-drone model, which has none: wind runs on the
    /// N-drone model ([`crate::Fleet`]), which adds the drag at every evaluation.
    #[error("the closed-form two-drone model has no air drag (wind runs on the N-drone model)")]
    NoAirDrag,
}
