//! The files of a run directory as the library computes them, for the caller to stage: the inputs
//! a run or a merge reads (which its output directory must not overwrite), and the summaries and
//! criteria of a complete run list (`rollnash_viz::matrix::plot_files` draws its plots).
//!
//! An unsharded run and a merge of its shards hold the same record lines, so [`finish`] gives them
//! the same summary. Also the spec read from its file with every scenario checked
//! ([`read_spec`], [`check_scenarios`]), a run of the matrix planned before any work
//! ([`MatrixPlan`]) and summary.md's linear delay margins ([`finish_with_linear_margins`]).

use crate::backend;
use crate::manifest::{self, MANIFEST_FILE, MergeError, RUNS_FILE, SUMMARY_FILES};
use crate::spec::{PlannedRun, RunConfig, Shard, Spec, SpecError};
use crate::summary::{self, LinearMargin, ReportError, Summary, SummaryHooks};
use std::path::{Path, PathBuf};

/// A run of the matrix (or of a shard of it) as planned before any work: the spec of its file,
/// the whole run list and the shard's runs.
#[derive(Clone, Debug)]
pub struct MatrixPlan {
    /// The spec file.
    pub path: PathBuf,
    /// The spec ([`read_spec`]).
    pub spec: Spec,
    /// The spec file's text (recorded in the manifest).
    pub text: String,
    /// Every run of the matrix (bounded by the spec's checks: at most `MAX_RUNS`).
    pub all: Vec<PlannedRun>,
    /// The shard run ([`Shard::ALL`]: the whole matrix).
    pub shard: Shard,
    /// The shard's runs.
    pub runs: Vec<PlannedRun>,
}

impl MatrixPlan {
    /// Reads the spec at `path` and expands its runs for `shard`.
    ///
    /// # Errors
    /// [`SpecError`]: the spec file ([`read_spec`]).
    pub fn read(path: &Path, shard: Shard) -> Result<Self, SpecError> {
        let (spec, text) = read_spec(path)?;
        let all = spec.expand();
        let runs = shard.runs(&all);
        Ok(Self {
            path: path.to_path_buf(),
            spec,
            text,
            all,
            shard,
            runs,
        })
    }

    /// The spec file as the messages name it.
    pub fn origin(&self) -> String {
        self.path.display().to_string()
    }

    /// Whether the plan is the whole matrix (not one shard of several).
    pub fn whole(&self) -> bool {
        self.shard == Shard::ALL
    }

    /// The line said before the work: the spec, its file and the run counts.
    pub fn header_line(&self) -> String {
        format!(
            "validate: spec `{}` ({}), {} runs in the matrix, {} in shard {}",
            self.spec.name,
            self.path.display(),
            self.all.len(),
            self.runs.len(),
            self.shard
        )
    }

    /// `--dry-run`'s listing: one line per run, `id<TAB>blocks<TAB>key`.
    pub fn dry_run_lines(&self) -> impl Iterator<Item = String> + '_ {
        (self.runs.iter()).map(|p| format!("{}\t{}\t{}", p.id, p.blocks.join("+"), p.key))
    }

    /// The manifest of the plan's `records` record lines.
    pub fn manifest(&self, records: usize) -> manifest::Manifest {
        manifest::Manifest::new(&self.spec, &self.text, self.all.len(), self.shard, records)
    }

    /// The line said when a shard's records are written to `out`.
    pub fn shard_written_line(&self, out: &Path) -> String {
        format!(
            "validate: shard {} written to {}; merge all {} shards with `cargo xtask validate merge DIR... --out DIR` for the summary and the criteria",
            self.shard,
            out.display(),
            self.shard.n
        )
    }
}

/// The spec of the file `path` (its messages name the file as given) with its `base_dir` (the
/// file's directory, against which its scenario paths resolve), and the file's text.
///
/// # Errors
/// [`SpecError`]: the file cannot be read, does not parse or does not validate.
pub fn read_spec(path: &Path) -> Result<(Spec, String), SpecError> {
    let text = crate::spec::read_file(path)?;
    let mut spec = Spec::from_toml_str(&text, &path.display().to_string())?;
    spec.base_dir = path.parent().map(Path::to_path_buf);
    Ok((spec, text))
}

/// Checks, before anything else happens, that every `[scenarios]` entry loads (used or not) and
/// that every block's drone counts, coalitions, adaptations and schedule values fit its
/// scenarios; the error names `origin` (the spec file).
///
/// # Errors
/// [`SpecError`] of [`backend::load_scenarios`] or [`backend::check_blocks`].
pub fn check_scenarios(spec: &Spec, origin: &str) -> Result<(), SpecError> {
    let bases = backend::load_scenarios(spec).map_err(|e| e.in_origin(origin))?;
    backend::check_blocks(spec, &bases).map_err(|e| e.in_origin(origin))
}

/// The largest delay (samples) the linear margins of summary.md check.
pub const LINEAR_MARGIN_MAX_DELAY: usize = 20;

/// A linear delay margin as summary.md shows it: `None` unstable without delay, the largest
/// stable delay, or at least `max_delay` when every delay checked is stable.
pub fn linear_margin_cell(margin: Option<usize>, max_delay: usize) -> LinearMargin {
    match margin {
        None => LinearMargin::None,
        Some(d) if d == max_delay => LinearMargin::AtLeast(d),
        Some(d) => LinearMargin::Samples(d),
    }
}

/// [`finish`] with summary.md's linear column of the delay-margin table: the delay-augmented
/// linear loop of each group's design, controller and execution (docs/robustness.md), up to
/// [`LINEAR_MARGIN_MAX_DELAY`] samples; a group whose scenario or design cannot be built has no
/// entry.
///
/// # Errors
/// As [`finish`].
pub fn finish_with_linear_margins(
    spec: &Spec,
    lines: &[String],
    runs_path: &Path,
) -> Result<Finished, FinishError> {
    let bases = backend::load_scenarios(spec).ok();
    let linear = |c: &RunConfig| {
        let s = backend::scenario_for(spec, bases.as_ref()?, c).ok()?;
        let m =
            rollnash_scenarios::robustness::linear_margin_of(&s, LINEAR_MARGIN_MAX_DELAY).ok()?;
        Some(linear_margin_cell(m.margin, LINEAR_MARGIN_MAX_DELAY))
    };
    let hooks = SummaryHooks {
        linear_delay_margin: Some(&linear),
    };
    finish_with(spec, lines, runs_path, &hooks)
}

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

    /// The one-line flag of failed criteria (`None`: all passed), pointing at `summary_md` for
    /// the failing runs.
    pub fn criteria_flag(&self, summary_md: &Path) -> Option<String> {
        let failed = self.failed_criteria();
        (!failed.is_empty()).then(|| {
            format!(
                "validation criteria failed: {} (every file written; failing runs in {})",
                failed.join(", "),
                summary_md.display()
            )
        })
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_margin_at_the_largest_delay_checked_is_a_lower_bound() {
        assert_eq!(linear_margin_cell(None, 20), LinearMargin::None);
        assert_eq!(linear_margin_cell(Some(3), 20), LinearMargin::Samples(3));
        assert_eq!(linear_margin_cell(Some(20), 20), LinearMargin::AtLeast(20));
    }

    #[test]
    fn a_plan_lists_its_shard_and_names_its_file() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let path = root.join("validation/quick.toml");
        let whole = MatrixPlan::read(&path, Shard::ALL).unwrap();
        assert!(whole.whole());
        assert_eq!(whole.runs.len(), whole.all.len());
        assert_eq!(whole.dry_run_lines().count(), whole.runs.len());
        let half = MatrixPlan::read(&path, Shard { k: 2, n: 2 }).unwrap();
        assert!(!half.whole());
        assert_eq!(half.runs.len(), whole.all.len() / 2);
        assert!(half.runs.iter().all(|r| r.id % 2 == 1));
        let line = half.dry_run_lines().next().unwrap();
        assert_eq!(line.split('\t').next(), Some("1"));
        assert!(half.header_line().contains(&format!(
            "{} runs in the matrix, {} in shard 2/2",
            whole.all.len(),
            half.runs.len()
        )));
        assert!(
            half.shard_written_line(Path::new("out"))
                .contains("merge all 2 shards")
        );
        let e = MatrixPlan::read(&root.join("validation/none.toml"), Shard::ALL).unwrap_err();
        assert!(e.to_string().contains("none.toml"), "{e}");
    }
}
