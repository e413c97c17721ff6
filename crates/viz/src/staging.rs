//! The report of one simulated run staged beside its files (`index.html`, `animation.gif`,
//! [`crate::report::stage_run_report`]), and what is said when the run's set is committed: the
//! files written and, for a flagged run or a report that could not be drawn, the one-line flag
//! (`cargo xtask simulate`). A report that cannot be drawn does not lose the run: its files are
//! committed all the same. Also several controllers' runs of one scenario staged with their
//! comparison table ([`stage_comparison`]); figures drawn beside an output set and joined to it
//! ([`stage_figures`]), with a study's table and rows ([`StudySet`]).

use crate::{PlotError, VizError};
use rollnash_outdir::{OutDir, OutDirError};
use rollnash_scenarios::output::{ComparisonRun, comparison_csv, comparison_markdown};
use rollnash_scenarios::run_output::{RunOutputError, RunPaths, run_to_files};
use rollnash_scenarios::setup::Said;
use rollnash_scenarios::{Scenario, ScenarioFiles};
use std::path::{Path, PathBuf};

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

/// Stages the run's report (index.html, animation.gif, with the set-up lines of its
/// scenario.json) beside its files `paths` in `out`; a run of `samples` = 0 has nothing to draw.
///
/// # Errors
/// [`NotDrawn`]: why the report could not be drawn.
pub fn stage_report(out: &mut OutDir, paths: &RunPaths, samples: usize) -> Result<(), NotDrawn> {
    if samples == 0 {
        return Err(NotDrawn::NoSample);
    }
    Ok(crate::report::stage_run_report(
        out,
        &paths.trajectory,
        &paths.metrics,
        Some(&paths.scenario),
    )?)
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
            "wrote {}/trajectory.csv, metrics.json, scenario.json, datapackage.json, index.html, \
             animation.gif and manifest.json",
            dir.display()
        ),
        Err(e) => {
            problems.push(format!(
                "the run's report (index.html, animation.gif) could not be drawn: {e}"
            ));
            format!(
                "wrote {}/trajectory.csv, metrics.json, scenario.json, datapackage.json and manifest.json \
                 (no report)",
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

/// Why drawn figures could not be staged.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FiguresError {
    /// A file could not be staged or written, or the scratch directory not made.
    #[error(transparent)]
    OutDir(#[from] OutDirError),
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A run's plots could not be drawn.
    #[error(transparent)]
    Viz(#[from] VizError),
    /// A study's rows could not be written as JSON.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// A drawn figure has no file name.
    #[error("figure without a file name")]
    FigureName,
    /// A drawn figure could not be moved into the staged set.
    #[error("cannot move {} to {}", from.display(), to.display())]
    Move {
        /// The drawn file.
        from: PathBuf,
        /// Its staged name.
        to: PathBuf,
        /// The IO error.
        #[source]
        source: std::io::Error,
    },
}

/// Draws figures with `draw` into a scratch directory beside the outputs in `dir` (removed
/// afterwards) and stages each file it returns into `out` under `prefix` (`""` or
/// `"figures"`), so that a failed drawing leaves nothing half-written. Returns each figure's
/// file name and staged path, in `draw`'s order.
///
/// # Errors
/// [`FiguresError`]: the scratch directory, the drawing, a file that cannot be staged or moved.
pub fn stage_figures<E>(
    out: &mut OutDir,
    dir: &Path,
    prefix: &str,
    draw: impl FnOnce(&Path) -> Result<Vec<PathBuf>, E>,
) -> Result<Vec<(String, PathBuf)>, FiguresError>
where
    FiguresError: From<E>,
{
    let tmp = rollnash_outdir::scratch_dir(dir)?;
    let mut staged = Vec::new();
    for f in draw(tmp.path())? {
        let name = f.file_name().ok_or(FiguresError::FigureName)?;
        let to = out.stage(Path::new(prefix).join(name))?;
        std::fs::rename(&f, &to).map_err(|source| FiguresError::Move {
            from: f.clone(),
            to: to.clone(),
            source,
        })?;
        staged.push((name.to_string_lossy().into_owned(), to));
    }
    Ok(staged)
}

/// The output set of a study (`cargo xtask robustness`, `time-varying`, `multi-drone`): its table
/// (`names[0]`, Markdown), its rows (`names[1]`, JSON) and its figures, planned and checked in
/// [`StudySet::prepare`] before any run and staged with [`StudySet::stage`].
pub struct StudySet {
    out: OutDir,
    dir: PathBuf,
    names: [&'static str; 2],
}

impl StudySet {
    /// Prepares the output directory `dir` (`--out`) of a study reading `inputs`, for the table and
    /// rows `names` and the figure files `figures`.
    ///
    /// # Errors
    /// [`OutDirError`]: `dir` cannot hold the set (rollnash_outdir's checks).
    pub fn prepare(
        dir: &Path,
        inputs: &[&Path],
        names: [&'static str; 2],
        figures: &[&str],
    ) -> Result<Self, OutDirError> {
        let mut planned = names.to_vec();
        planned.extend_from_slice(figures);
        Ok(Self {
            out: OutDir::prepare("--out", dir, inputs, &planned)?,
            dir: dir.to_path_buf(),
            names,
        })
    }

    /// Stages the table `markdown`, the `rows` (pretty JSON) and the figures `draw` makes in a
    /// scratch directory ([`stage_figures`]); returns the set to commit.
    ///
    /// # Errors
    /// [`FiguresError`]: a file that cannot be staged, a figure that cannot be drawn.
    pub fn stage<T: serde::Serialize, E>(
        mut self,
        markdown: &str,
        rows: &T,
        draw: impl FnOnce(&Path) -> Result<Vec<PathBuf>, E>,
    ) -> Result<OutDir, FiguresError>
    where
        FiguresError: From<E>,
    {
        self.out.write(self.names[0], markdown)?;
        self.out
            .write(self.names[1], serde_json::to_string_pretty(rows)? + "\n")?;
        stage_figures(&mut self.out, &self.dir, "", draw)?;
        Ok(self.out)
    }
}

/// The comparison's files in the output directory (with a list of controllers).
pub const COMPARISON_FILES: [&str; 2] = ["comparison.md", "comparison.csv"];

/// Why a comparison's runs or files could not be staged.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ComparisonError {
    /// A file could not be staged or written.
    #[error(transparent)]
    OutDir(#[from] OutDirError),
    /// A run failed or its files could not be written.
    #[error(transparent)]
    Run(#[from] RunOutputError),
    /// A run's metrics.json could not be read back.
    #[error("reading back {}", path.display())]
    ReadBack {
        /// The file.
        path: PathBuf,
        /// The IO error.
        #[source]
        source: std::io::Error,
    },
    /// A run's metrics.json read back is not JSON.
    #[error("parsing {}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// serde_json's error.
        #[source]
        source: serde_json::Error,
    },
}

/// Every file a comparison of `variants` writes besides its manifest: the comparison table's
/// files, then each controller's run files ([`RunPaths::NAMES`]) in its subdirectory.
pub fn comparison_files(variants: &[Scenario]) -> Vec<String> {
    let mut planned: Vec<String> = COMPARISON_FILES.map(String::from).to_vec();
    for v in variants {
        let n = v.controller.output_name();
        planned.extend(RunPaths::NAMES.iter().map(|f| format!("{n}/{f}")));
    }
    planned
}

/// Several controllers' runs of one scenario, staged.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// The scenario's name.
    pub scenario: String,
    /// Each run's controller output name (its subdirectory), in order.
    pub names: Vec<String>,
    /// comparison.md's text.
    pub markdown: String,
    /// Each flagged run's problem, `controller: problem`.
    pub problems: Vec<String>,
}

impl Comparison {
    /// The manifest fields of the set: the scenario and the controllers.
    pub fn fields(&self) -> serde_json::Value {
        serde_json::json!({"scenario": self.scenario, "controllers": self.names})
    }

    /// The line said after the set is committed to `dir`: what was written where.
    pub fn written(&self, dir: &Path) -> String {
        format!(
            "wrote {}/{{{}}}/trajectory.csv, metrics.json, scenario.json and datapackage.json, \
             comparison.md, comparison.csv and manifest.json",
            dir.display(),
            self.names.join(",")
        )
    }

    /// The one-line flag of the flagged runs (`None`: every run clean), naming `dir`.
    pub fn flag(&self, dir: &Path) -> Option<String> {
        (!self.problems.is_empty()).then(|| {
            format!(
                "{}: {} (files written to {})",
                self.scenario,
                self.problems.join("; "),
                dir.display()
            )
        })
    }
}

/// Runs each of `variants` (one scenario, one controller each, with `said[i]` what was said
/// before variant i's run) into `out/{controller}/` and stages the comparison table (each metric
/// per controller and its ratio to the baseline) as comparison.md and comparison.csv. `note` receives each run's summary line as the run ends.
/// The table reads back each metrics.json just written, so it shows exactly the file's numbers.
///
/// # Errors
/// [`ComparisonError`]: a run that fails, a file that cannot be staged or read back.
pub fn stage_comparison(
    variants: &[Scenario],
    said: &[Said],
    files: &ScenarioFiles,
    out: &mut OutDir,
    note: &mut dyn FnMut(&str),
) -> Result<Comparison, ComparisonError> {
    let mut runs: Vec<ComparisonRun> = Vec::with_capacity(variants.len());
    let mut problems: Vec<String> = Vec::new();
    let mut names = Vec::with_capacity(variants.len());
    for (scenario, said) in variants.iter().zip(said) {
        let name = scenario.controller.output_name();
        let paths = RunPaths::stage(out, &format!("{name}/"))?;
        let metrics_path = paths.metrics.clone();
        let run = run_to_files(scenario, files, &paths, said)?;
        note(&run.summary);
        problems.extend(run.flag.map(|s| format!("{name}: {s}")));
        let text =
            std::fs::read_to_string(&metrics_path).map_err(|source| ComparisonError::ReadBack {
                path: metrics_path.clone(),
                source,
            })?;
        let metrics = serde_json::from_str(&text).map_err(|source| ComparisonError::Parse {
            path: metrics_path.clone(),
            source,
        })?;
        runs.push(ComparisonRun {
            controller: name.to_string(),
            metrics,
            planned_samples: scenario.samples(),
        });
        names.push(name.to_string());
    }
    let scenario = variants.first().map_or("", |v| v.name.as_str()).to_string();
    let markdown = comparison_markdown(&scenario, &runs);
    out.write(COMPARISON_FILES[0], &markdown)?;
    out.write(COMPARISON_FILES[1], comparison_csv(&runs))?;
    Ok(Comparison {
        scenario,
        names,
        markdown,
        problems,
    })
}

/// Every file of a single run's output set besides its manifest: the run's files
/// ([`RunPaths::NAMES`]: trajectory.csv, metrics.json, scenario.json, datapackage.json), the report
/// page and its animation.
pub fn single_run_files() -> [&'static str; 6] {
    let [csv, json, scenario, package] = RunPaths::NAMES;
    [
        csv,
        json,
        scenario,
        package,
        crate::report::INDEX,
        crate::report::ANIMATION,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_comparison_is_flagged_by_its_flagged_runs() {
        let mut c = Comparison {
            scenario: "s".into(),
            names: vec!["nash".into(), "lqr".into()],
            markdown: String::new(),
            problems: Vec::new(),
        };
        assert_eq!(c.flag(Path::new("out")), None);
        assert_eq!(
            c.fields(),
            serde_json::json!({"scenario": "s", "controllers": ["nash", "lqr"]})
        );
        c.problems.push("lqr: diverged".into());
        assert_eq!(
            c.flag(Path::new("out")).as_deref(),
            Some("s: lqr: diverged (files written to out)")
        );
    }

    #[test]
    fn a_clean_run_is_not_flagged_and_a_missing_report_is() {
        let dir = Path::new("out");
        let e = finish_single(dir, "s with nash", None, Ok(()));
        assert_eq!(
            e.written,
            "wrote out/trajectory.csv, metrics.json, scenario.json, datapackage.json, index.html, animation.gif and manifest.json"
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
            "wrote out/trajectory.csv, metrics.json, scenario.json, datapackage.json and manifest.json (no report)"
        );
        assert_eq!(
            e.flag.as_deref(),
            Some(
                "s with nash: diverged; the run's report (index.html, animation.gif) could not be drawn: the run stopped before its first sample, so there is nothing to draw (files written to out)"
            )
        );
    }
}
