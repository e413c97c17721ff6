//! The report of one simulated run staged beside its files (`index.html`, `animation.gif`,
//! [`crate::report::stage_run_report`]), and what is said when the run's set is committed: the
//! files written and, for a flagged run or a report that could not be drawn, the one-line flag
//! (`cargo xtask simulate`). A report that cannot be drawn does not lose the run: its files are
//! committed all the same.

use crate::VizError;
use rollnash_outdir::OutDir;
use std::path::Path;

/// Why a run's report could not be drawn.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum NotDrawn {
    /// The run recorded no sample.
    #[error("the run stopped before its first sample, so there is nothing to draw")]
    NoSample,
    /// Reading the run back or drawing it failed.
    #[error(transparent)]
    Viz(#[from] VizError),
}

/// Stages the run's report (index.html, animation.gif) beside its files `csv` and `json` in
/// `out`; a run of `samples` = 0 has nothing to draw.
///
/// # Errors
/// [`NotDrawn`]: why the report could not be drawn.
pub fn stage_report(
    out: &mut OutDir,
    csv: &Path,
    json: &Path,
    samples: usize,
) -> Result<(), NotDrawn> {
    if samples == 0 {
        return Err(NotDrawn::NoSample);
    }
    Ok(crate::report::stage_run_report(out, csv, json)?)
}

/// What is said at the end of a single run committed to `dir`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Ending {
    /// The stdout line naming the files written.
    pub written: String,
    /// The one-line flag (the run `what`'s problems and where its files are), `None` when the run
    /// is clean and its report drawn.
    pub flag: Option<String>,
}

/// The end of a single run named `what`, committed to `dir`: flagged when the run is (`flag`) or
/// its report could not be drawn (`report`).
pub fn finish_single(
    dir: &Path,
    what: &str,
    flag: Option<String>,
    report: Result<(), NotDrawn>,
) -> Ending {
    let mut problems: Vec<String> = flag.into_iter().collect();
    let written = match report {
        Ok(()) => format!(
            "wrote {}/trajectory.csv, metrics.json, index.html, animation.gif and manifest.json",
            dir.display()
        ),
        Err(e) => {
            problems.push(format!(
                "the run's report (index.html, animation.gif) could not be drawn: {e}"
            ));
            format!(
                "wrote {}/trajectory.csv, metrics.json and manifest.json (no report)",
                dir.display()
            )
        }
    };
    let flag = (!problems.is_empty()).then(|| {
        format!(
            "{what}: {} (files written to {})",
            problems.join("; "),
            dir.display()
        )
    });
    Ending { written, flag }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_clean_run_is_not_flagged_and_a_missing_report_is() {
        let dir = Path::new("out");
        let e = finish_single(dir, "s with nash", None, Ok(()));
        assert_eq!(
            e.written,
            "wrote out/trajectory.csv, metrics.json, index.html, animation.gif and manifest.json"
        );
        assert_eq!(e.flag, None);
        let e = finish_single(
            dir,
            "s with nash",
            Some("diverged".into()),
            Err(NotDrawn::NoSample),
        );
        assert_eq!(
            e.written,
            "wrote out/trajectory.csv, metrics.json and manifest.json (no report)"
        );
        assert_eq!(
            e.flag.as_deref(),
            Some(
                "s with nash: diverged; the run's report (index.html, animation.gif) could not be drawn: the run stopped before its first sample, so there is nothing to draw (files written to out)"
            )
        );
    }
}
