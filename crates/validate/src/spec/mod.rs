//! The validation matrix spec (TOML) and its expansion into an ordered list of runs.
//!
//! A spec is a list of named blocks; each block is a full factorial over the axes it lists, every
//! other axis at its nominal value. The run list is the blocks' factorials in block order, each in
//! the fixed axis order of [`Axis::ALL`] (the last axis, `seed`, varying fastest), with a configuration
//! that appears in several blocks run once (it keeps its first position and lists every block).
//! Run `id` is the position in that list, so it is the same on every machine and in every shard.
//!
//! One file a job: `axes` declares every axis once (the table the rest loops over); `values`
//! the axes' typed values; `model` the spec's structs and a run's configuration; `parse` the
//! TOML deserializers and [`Spec::from_toml_str`]; `check` every value and limit
//! ([`Spec::validate`], the run count before anything is built); `expand` the run list
//! ([`Spec::expand`], de-duplication, `where` filters); `shard` the shards of the list.

mod axes;
mod check;
mod expand;
mod model;
mod parse;
mod shard;
#[cfg(test)]
mod tests;
mod values;

pub use axes::{Axis, apply_axes};
pub use expand::fnv1a;
pub use model::{
    Block, Criterion, Nominal, PlannedRun, Requirement, RunConfig, Spec, SummarySpec, Where,
};
pub use parse::read_file;
pub use rollnash_scenarios::config::Adaptation;
pub use rollnash_scenarios::practical::{EstimatorKind, Execution, MAX_DELAY_SAMPLES, Station};
pub use shard::{Shard, ShardError};
pub use values::{
    AxisValue, Controller, STREAM_SEED_STRIDE, Saturation, ScheduleKnowledge, SeedAxis, Stream,
    TurbulenceLevel, canonical_coalitions, coalitions_text, stream_seed,
};

use std::path::PathBuf;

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

pub(crate) use axes::{NO_SCHEDULE, apply_practical_axes};
