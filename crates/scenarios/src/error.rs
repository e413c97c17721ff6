//! Typed errors of the scenarios crate: loading/validating scenarios and writing outputs.
//!
//! Failures *during* a closed-loop run (slack cable, divergence, controller failure) are not errors:
//! they are recorded in [`crate::metrics::Flags`] with their time, so a run always returns a result.

use std::path::PathBuf;

/// Why a scenario could not be loaded, validated or realized.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The TOML text is malformed, has an unknown field, a missing required field or a wrong type
    /// (the message from the TOML parser names the field and its line).
    #[error("scenario {origin}: {message}")]
    Parse {
        /// Where the text came from (a path, or "<string>").
        origin: String,
        /// The parser's description (names the offending field).
        message: String,
    },
    /// A file named by the scenario (the scenario itself or a CSV it refers to) could not be read.
    #[error("cannot read `{field}` file {}: {source}", path.display())]
    Io {
        /// The scenario field holding the path (e.g. "disturbance.file"), or "scenario" for the
        /// scenario file itself.
        field: &'static str,
        /// The path as resolved (relative paths are taken relative to the scenario file).
        path: PathBuf,
        /// The underlying IO error.
        #[source]
        source: std::io::Error,
    },
    /// A field has a value outside its domain.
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
    #[error("`{field}` CSV {}, row {row}: {reason}", path.display())]
    Csv {
        /// The scenario field holding the path ("disturbance.file" or "reference.file").
        field: &'static str,
        /// The CSV path.
        path: PathBuf,
        /// 1-based data row (0 = the header or the file as a whole).
        row: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// The `design` or `plant` parameter table is invalid.
    #[error("scenario `{field}` parameters: {source}")]
    Params {
        /// "design" or "plant".
        field: &'static str,
        /// The model crate's error (names the parameter).
        #[source]
        source: rollnash_model::ParamError,
    },
    /// The model could not be evaluated at the given trim (e.g. a singular mass matrix).
    #[error("scenario `{field}` model at the trim: {source}")]
    Model {
        /// "design" or "plant".
        field: &'static str,
        /// The model crate's error.
        #[source]
        source: rollnash_model::ModelError,
    },
    /// The trim of the design or plant model was not found.
    #[error("scenario `{field}` trim: {source}")]
    Trim {
        /// "design" or "plant".
        field: &'static str,
        /// The trim solver's error.
        #[source]
        source: rollnash_linearize::TrimError,
    },
    /// A trim state handed to [`crate::config::Scenario::realize`] is not finite.
    #[error("{which} trim state entry {index} is not finite ({value})")]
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
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// Creating the output directory or a file failed.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The directory or file.
        path: PathBuf,
        /// The underlying IO error.
        #[source]
        source: std::io::Error,
    },
    /// The CSV writer failed.
    #[error("cannot write CSV {}: {source}", path.display())]
    Csv {
        /// The CSV file.
        path: PathBuf,
        /// The csv crate's error.
        #[source]
        source: csv::Error,
    },
    /// JSON serialization failed.
    #[error("cannot write JSON {}: {source}", path.display())]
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
