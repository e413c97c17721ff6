//! The typed errors of the crate: every one names the file (and where it applies the line, the
//! column or the limit) it is about.

use std::path::PathBuf;

/// Why a run directory could not be read, or a plot, an animation or a report not drawn.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum VizError {
    /// The run directory does not exist or is not a directory.
    #[error("{}: not a run directory (it does not exist or is not a directory)", dir.display())]
    NoDir {
        /// The directory given.
        dir: PathBuf,
    },
    /// The directory holds no trajectory.csv (empty, or not the output of a run).
    #[error(
        "{}: not a run directory: it has no trajectory.csv (expected the output of `cargo xtask simulate --out DIR`)",
        dir.display()
    )]
    NotARun {
        /// The directory given.
        dir: PathBuf,
    },
    /// An input file is larger than its limit (an endless input such as /dev/zero) or is not
    /// UTF-8.
    #[error(transparent)]
    Read(rollnash_infile::ReadError),
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The IO error.
        #[source]
        source: std::io::Error,
    },
    /// trajectory.csv is not valid CSV or a row has the wrong number of fields (a truncated file).
    #[error("{}: {reason}", path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// What is wrong, with the line.
        reason: String,
    },
    /// A column a run's trajectory.csv always has is missing (a foreign CSV file).
    #[error("{}: no column `{column}` in the header (not a rollnash trajectory.csv)", path.display())]
    MissingColumn {
        /// The file.
        path: PathBuf,
        /// The missing column.
        column: String,
    },
    /// A field is not a number.
    #[error("{}: line {line}, column `{column}`: `{value}` is not a number", path.display())]
    NotANumber {
        /// The file.
        path: PathBuf,
        /// 1-based line of the file.
        line: u64,
        /// The column.
        column: String,
        /// The text found.
        value: String,
    },
    /// trajectory.csv has a header but no sample.
    #[error("{}: no samples (only a header)", path.display())]
    NoSamples {
        /// The file.
        path: PathBuf,
    },
    /// metrics.json is not valid JSON or a field has the wrong type.
    #[error("{}: {reason}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A limit of the drawing was exceeded (too many runs, frames or pixels); the message names it.
    #[error("{what}: {value} is over the limit {limit}")]
    Limit {
        /// What was counted.
        what: String,
        /// The value asked for.
        value: f64,
        /// The limit.
        limit: f64,
    },
    /// An argument is out of its range (fps, speed).
    #[error("{name} = {value}: {reason}")]
    BadArgument {
        /// The argument.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The range it must be in.
        reason: &'static str,
    },
    /// Staging a report's file in its output directory failed.
    #[error(transparent)]
    OutDir(#[from] rollnash_outdir::OutDirError),
    /// plotters or the GIF encoder failed.
    #[error("drawing {}: {reason}", path.display())]
    Draw {
        /// The file being drawn.
        path: PathBuf,
        /// The backend's message.
        reason: String,
    },
}

impl From<rollnash_infile::ReadError> for VizError {
    fn from(e: rollnash_infile::ReadError) -> Self {
        match e {
            rollnash_infile::ReadError::Io { path, source } => Self::Io { path, source },
            other => Self::Read(other),
        }
    }
}

/// Why a figure ([`crate::figures`]) or a plot of a validation summary ([`crate::matrix`]) could
/// not be drawn.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// The shipped font could not be registered.
    #[error("plot font: {0}")]
    Font(crate::font::FontError),
    /// plotters failed to draw or to write a file (the message names the file where known).
    #[error("{0}")]
    Draw(String),
    /// The output directory could not be created.
    #[error("creating {}", path.display())]
    Io {
        /// The directory.
        path: PathBuf,
        /// The IO error.
        #[source]
        source: std::io::Error,
    },
    /// The data cannot be drawn (too few samples, a missing run).
    #[error("{0}")]
    Data(String),
}

impl PlotError {
    /// Registers the shipped font ([`crate::font::register`]) for a figure or a plot.
    pub(crate) fn register_font() -> Result<(), PlotError> {
        crate::font::register().map_err(PlotError::Font)
    }
}
