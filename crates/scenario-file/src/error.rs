//! Typed errors of the scenarios crate: loading/validating scenarios and writing outputs.
//!
//! Failures *during* a closed-loop run (slack cable, divergence, controller failure) are not errors:
//! they are recorded in `rollnash_sim::metrics::Flags` with their time, so a run always returns a result.

use std::path::PathBuf;

pub use rollnash_model::fmt_num;

/// " , data row N" for a CSV error (nothing for row 0: the header or the file as a whole).
fn csv_row(row: usize) -> String {
    if row == 0 {
        String::new()
    } else {
        format!(", data row {row} (line {})", row + 1)
    }
}

/// The message of a `design`/`plant` parameter error, with the dotted field when there is one.
fn params_message(table: &str, error: &rollnash_model::ParamError) -> String {
    match error.field() {
        Some(f) => format!("field `{table}.{f}`: {error}"),
        None => format!("`{table}` parameters: {error}"),
    }
}

impl ScenarioError {
    /// The error of reading the file of scenario field `field` (IO errors as [`Self::Io`]).
    pub(crate) fn read(field: &'static str, e: rollnash_infile::ReadError) -> Self {
        match e {
            rollnash_infile::ReadError::Io { path, source } => Self::Io {
                field,
                path,
                error: source,
            },
            source => Self::Read { field, source },
        }
    }

    /// The error of a `design`/`plant` table: a two-drone parameter as [`ScenarioError::Params`]
    /// (its message names the dotted field), the per-drone form as
    /// [`ScenarioError::FleetParams`].
    pub(crate) fn model_params(
        field: &'static str,
        error: rollnash_model::ModelParamsError,
    ) -> Self {
        match error {
            rollnash_model::ModelParamsError::Params(error) => {
                ScenarioError::Params { field, error }
            }
            error => ScenarioError::FleetParams { field, error },
        }
    }
}

/// Why a scenario could not be loaded, validated or realized.
///
/// Every message is complete on its own line: a wrapped error (IO, parameters, model, trim) is
/// part of the message and not returned again by `source()`, so an error chain prints it once.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The TOML text is malformed, has an unknown or misplaced field, a missing required field or a
    /// wrong type (the message names the line, the column and the dotted field path).
    #[error("scenario {origin}: {message}")]
    Parse {
        /// Where the text came from (a path, or "<string>").
        origin: String,
        /// The parser's description (names the offending field).
        message: String,
    },
    /// A file named by the scenario (the scenario itself or a CSV it refers to) could not be read.
    #[error("cannot read `{field}` file {}: {error}", path.display())]
    Io {
        /// The scenario field holding the path (e.g. "disturbance.file"), or "scenario" for the
        /// scenario file itself.
        field: &'static str,
        /// The path as resolved (relative paths are taken relative to the scenario file).
        path: PathBuf,
        /// The underlying IO error.
        error: std::io::Error,
    },
    /// A file named by the scenario (the scenario itself or a CSV it refers to) is larger than
    /// its limit (counted on the bytes read: an endless input such as /dev/zero stops there) or
    /// is not UTF-8.
    #[error("`{field}` file {source}")]
    Read {
        /// The scenario field holding the path, or "scenario" for the scenario file itself.
        field: &'static str,
        /// The reader's error, naming the file and the limit.
        source: rollnash_infile::ReadError,
    },
    /// A field has a value outside its domain or above a documented limit ([`crate::limits`]).
    #[error("scenario field `{field}` = {value}: {reason}")]
    InvalidField {
        /// The dotted field name, e.g. "duration_s" or "disturbance.square.duty".
        field: String,
        /// The offending value as written.
        value: String,
        /// What the field must satisfy.
        reason: String,
    },
    /// A CSV file named by the scenario has bad content.
    #[error("`{field}` CSV {}{}: {reason}", path.display(), csv_row(*.row))]
    Csv {
        /// The scenario field holding the path ("disturbance.file" or "reference.file").
        field: &'static str,
        /// The CSV path.
        path: PathBuf,
        /// 1-based data row (0 = the header or the file as a whole).
        row: usize,
        /// What is wrong with it (names the column by its header name when it is about one).
        reason: String,
    },
    /// The `design` or `plant` parameter table is invalid.
    #[error("scenario {}", params_message(field, error))]
    Params {
        /// "design" or "plant".
        field: &'static str,
        /// The model crate's error (names the parameter).
        error: rollnash_model::ParamError,
    },
    /// The per-drone form of the `design` or `plant` table is invalid (the drone count, or a
    /// payload or drone parameter, naming the drone).
    #[error("scenario field `{field}`: {error}")]
    FleetParams {
        /// "design" or "plant".
        field: &'static str,
        /// The model crate's error.
        error: rollnash_model::ModelParamsError,
    },
    /// The model could not be evaluated at the given trim (e.g. a singular mass matrix).
    #[error("scenario `{field}` model at the trim: {error}")]
    Model {
        /// "design" or "plant".
        field: &'static str,
        /// The model crate's error.
        error: rollnash_model::ModelError,
    },
    /// The trim of the design or plant model was not found.
    #[error("scenario `{field}` trim: {error}")]
    Trim {
        /// "design" or "plant".
        field: &'static str,
        /// The trim solver's error.
        error: rollnash_linearize::TrimError,
    },
    /// A trim state handed to [`crate::config::Scenario::realize`] is not finite.
    #[error("{which} trim state entry {index} is not finite ({})", fmt_num(*.value))]
    NonFiniteTrim {
        /// "design state", "design input" or "plant state".
        which: &'static str,
        /// The failing index.
        index: usize,
        /// The value.
        value: f64,
    },
}

/// Why writing a run's outputs failed.
///
/// The message says what could not be written; the underlying error is its `source()` (an error
/// chain prints it on the next line), not repeated in the message.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// Creating the output directory or a file failed.
    #[error("cannot write {}", path.display())]
    Io {
        /// The directory or file.
        path: PathBuf,
        /// The underlying IO error.
        #[source]
        source: std::io::Error,
    },
    /// The CSV writer failed.
    #[error("cannot write CSV {}", path.display())]
    Csv {
        /// The CSV file.
        path: PathBuf,
        /// The csv crate's error.
        #[source]
        source: csv::Error,
    },
    /// JSON serialization failed.
    #[error("cannot write JSON {}", path.display())]
    Json {
        /// The JSON file.
        path: PathBuf,
        /// serde_json's error.
        #[source]
        source: serde_json::Error,
    },
    /// The data handed to a writer is inconsistent (e.g. columns of different lengths).
    #[error("inconsistent data for {}: {reason}", path.display())]
    Inconsistent {
        /// The file that was to be written.
        path: PathBuf,
        /// What does not match.
        reason: String,
    },
}
