//! The files of a run directory as the library computes them, for the caller to stage: the inputs
//! a run or a merge reads (which its output directory must not overwrite), and the summaries and
//! criteria of a complete run list (`rollnash_viz::matrix::plot_files` draws its plots).
//!
//! An unsharded run and a merge of its shards hold the same record lines, so [`finish`] gives them
//! the same summary.

use crate::manifest::{self, MANIFEST_FILE, MergeError, RUNS_FILE, SUMMARY_FILES};
use crate::spec::Spec;
use crate::summary::{self, ReportError, Summary, SummaryHooks};
use std::path::{Path, PathBuf};

/// Why the summary of a complete run list cannot be computed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FinishError {
    /// A record line does not parse or is impossible (the message names the file and the line).
    #[error(transparent)]
    Records(#[from] MergeError),
    /// A summary could not be formatted.
    #[error(transparent)]
    Report(#[from] ReportError),
}

/// The files a run of `spec` (read from `spec_path`) reads: the spec and every scenario file it
/// names.
pub fn run_inputs(spec_path: &Path, spec: &Spec) -> Vec<PathBuf> {
    let mut inputs = vec![spec_path.to_path_buf()];
    inputs.extend(spec.scenarios.keys().filter_map(|n| spec.scenario_path(n)));
    inputs
}

/// The paths a merge of `dirs` reads: each shard directory, its runs.jsonl and its manifest.
pub fn merge_inputs(dirs: &[PathBuf]) -> Vec<PathBuf> {
    dirs.iter()
        .flat_map(|d| [d.clone(), d.join(RUNS_FILE), d.join(MANIFEST_FILE)])
        .collect()
}

/// The files a merge writes whatever its spec: runs.jsonl, manifest.json and the summaries (the
/// plots' names are known once the shards' spec is read, [`manifest::output_files`]).
pub const MERGE_BASE_FILES: [&str; 4] =
    [RUNS_FILE, MANIFEST_FILE, SUMMARY_FILES[0], SUMMARY_FILES[1]];

/// The summary of a complete run list and its files' text.
#[derive(Debug)]
pub struct Finished {
    /// The statistics, ratios and criteria.
    pub summary: Summary,
    /// summary.md: the markdown report.
    pub markdown: String,
    /// summary.csv: one row per group.
    pub csv: String,
}

impl Finished {
    /// The criteria report printed after a complete run ([`summary::criteria_report`]).
    pub fn criteria_report(&self) -> String {
        summary::criteria_report(&self.summary)
    }

    /// The names of the criteria that failed, in spec order (empty: all passed).
    pub fn failed_criteria(&self) -> Vec<&str> {
        self.summary
            .criteria
            .iter()
            .filter(|c| !c.passed())
            .map(|c| c.name.as_str())
            .collect()
    }
}

/// Parses a complete run list's record `lines` (read from, or written to, `runs_path`, which the
/// messages name) and summarizes them: statistics, criteria, summary.md and summary.csv.
pub fn finish(spec: &Spec, lines: &[String], runs_path: &Path) -> Result<Finished, FinishError> {
    finish_with(spec, lines, runs_path, &SummaryHooks::default())
}

/// [`finish`] with what `hooks` adds to summary.md ([`summary::markdown_with`]: a linear
/// delay-margin column).
pub fn finish_with(
    spec: &Spec,
    lines: &[String],
    runs_path: &Path,
    hooks: &SummaryHooks<'_>,
) -> Result<Finished, FinishError> {
    let records = manifest::parse_lines(lines, runs_path)?;
    let summary = summary::summarize(spec, &records);
    let markdown = summary::markdown_with(&summary, spec, hooks);
    let csv = summary::csv(&summary)?;
    Ok(Finished {
        summary,
        markdown,
        csv,
    })
}
