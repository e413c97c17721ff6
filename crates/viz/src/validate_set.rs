//! The files of a complete validation run staged into its output set (`cargo xtask validate`,
//! docs/validate.md): the summaries with the linear delay margins
//! (`rollnash_validate::outputs::finish_with_linear_margins`), the summary's plots
//! ([`crate::matrix::plot_files`]) and the report page ([`crate::report::stage_validate_report`]);
//! and a merge of shard directories staged as one run list with its manifest. The caller prepares
//! the output directory and commits it.

use crate::VizError;
use rollnash_outdir::{OutDir, OutDirError};
use rollnash_validate::manifest::{self, RUNS_FILE, SUMMARY_FILES};
use rollnash_validate::outputs::{self, FinishError, Finished, MERGE_BASE_FILES};
use rollnash_validate::{Manifest, MergeError, Merged, Shard, Spec};
use std::path::{Path, PathBuf};

/// Why a validation run's files could not be staged.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ValidateSetError {
    /// A file could not be staged or written.
    #[error(transparent)]
    OutDir(#[from] OutDirError),
    /// The record lines could not be summarized.
    #[error(transparent)]
    Finish(#[from] FinishError),
    /// The shard directories could not be merged.
    #[error(transparent)]
    Merge(#[from] MergeError),
    /// The report page could not be drawn.
    #[error(transparent)]
    Report(#[from] VizError),
}

/// An error and its causes on one line, `error: cause: cause` (what is printed of a plot that
/// could not be drawn).
fn one_line(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        s += &format!(": {c}");
        cause = c.source();
    }
    s
}

/// Stages the summaries of the complete run list `lines` (summary.md, summary.csv), with `plots`
/// the summary's plots, and the report page (index.html) into `dir`, the output set of `out`.
/// A plot that fails leaves the plots out of the set; `note` receives the stderr line saying how
/// many plot files were staged, or why none was.
///
/// # Errors
/// [`ValidateSetError`]: records that do not summarize, a file that cannot be staged, a report
/// that cannot be drawn.
pub fn stage_summary(
    spec: &Spec,
    lines: &[String],
    dir: &mut OutDir,
    out: &Path,
    plots: bool,
    note: &mut dyn FnMut(&str),
) -> Result<Finished, ValidateSetError> {
    let done = outputs::finish_with_linear_margins(spec, lines, &out.join(RUNS_FILE))?;
    dir.write(SUMMARY_FILES[0], &done.markdown)?;
    dir.write(SUMMARY_FILES[1], &done.csv)?;
    let mut svgs = Vec::new();
    if plots {
        match crate::matrix::plot_files(&done.summary, spec) {
            Ok(files) => {
                let n = files.len();
                for (name, bytes) in files {
                    if name.extension().is_some_and(|e| e == "svg") {
                        let svg = String::from_utf8_lossy(&bytes).into_owned();
                        svgs.push((name.to_string_lossy().into_owned(), svg));
                    }
                    dir.write(name, bytes)?;
                }
                note(&format!("validate: {n} plot files in {}", out.display()));
            }
            Err(e) => note(&format!("validate: plots not drawn: {}", one_line(&e))),
        }
    }
    // index.html: the summary and the plots in one page.
    let listed = [RUNS_FILE, SUMMARY_FILES[0], SUMMARY_FILES[1]];
    let failed = done.failed_criteria();
    crate::report::stage_validate_report(dir, &done.markdown, &svgs, &failed, &listed)?;
    Ok(done)
}

/// Merges the shard directories `dirs` (same spec) into `dir`: checks that none of the planned
/// files (the plots' too, with `plots`) is a directory there, stages the merged runs.jsonl and
/// returns the merge and the whole matrix's manifest (`merged_from` the directories).
///
/// # Errors
/// [`ValidateSetError::Merge`] (shards that do not belong together), a file that cannot be
/// staged.
pub fn stage_merge(
    dirs: &[PathBuf],
    dir: &mut OutDir,
    plots: bool,
) -> Result<(Merged, Manifest), ValidateSetError> {
    let merged = manifest::merge_dirs(dirs)?;
    let (spec, lines) = (&merged.spec, &merged.lines);
    for name in manifest::output_files(spec, true, plots) {
        if !MERGE_BASE_FILES.contains(&name.as_str()) {
            // The plots' names are known once the spec is: none may be a directory either.
            dir.check_not_directory(&name)?;
        }
    }
    let n = lines.len();
    let mut m = Manifest::new(spec, &merged.spec_toml, n, Shard::ALL, n);
    m.merged_from = dirs.iter().map(|d| d.display().to_string()).collect();
    dir.write(RUNS_FILE, manifest::jsonl(lines))?;
    Ok((merged, m))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, thiserror::Error)]
    #[error("outer")]
    struct Outer(#[source] std::io::Error);

    #[test]
    fn an_error_is_printed_with_its_causes_on_one_line() {
        let e = Outer(std::io::Error::other("inner"));
        assert_eq!(one_line(&e), "outer: inner");
    }
}
