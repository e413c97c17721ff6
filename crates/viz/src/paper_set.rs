//! The files of `cargo xtask reproduce-paper` staged into its output set: each of the four runs'
//! trajectory.csv and metrics.json under its run directory (`rollnash_validate::paper::run_dir`),
//! table2.json and table2.md ([`stage_runs`]), then Figures 3-6 (SVG and PNG, drawn in a scratch
//! directory beside the outputs) and the report page with the star flight's animation
//! ([`stage_figures_and_report`]). The caller prepares the output directory and commits it.
//!
//! Also the golden files of Table 2 ([`golden_file`]), the comparison with them
//! ([`golden_check`]) and what a run does with its golden file ([`GoldenPlan`]: check, bless or
//! say why not).

use crate::VizError;
use rollnash_outdir::{OutDir, OutDirError};
use rollnash_scenarios::OutputError;
use rollnash_scenarios::SimResult;
use rollnash_scenarios::output::OUTPUT_FILES;
use rollnash_scenarios::paper::Table2;
use rollnash_scenarios::{write_metrics_json, write_trajectory_csv};
use rollnash_validate::paper;
use std::path::{Path, PathBuf};

/// Why a file of the paper's set could not be staged.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PaperSetError {
    /// A file could not be staged or written.
    #[error(transparent)]
    OutDir(#[from] OutDirError),
    /// A run's trajectory.csv or metrics.json could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// table2.json could not be built.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// A figure could not be drawn or staged.
    #[error(transparent)]
    Figures(#[from] crate::staging::FiguresError),
    /// The report page could not be drawn.
    #[error(transparent)]
    Report(#[from] VizError),
    /// `--bless` with the feedback equilibrium: the golden files hold the open-loop Table 2.
    #[error("--bless rewrites the golden open-loop Table 2: not with --equilibrium feedback")]
    BlessFeedback,
    /// `--bless` with a design set that has no golden file.
    #[error("--bless: --design {design} has no golden file (only paper and tuned have one)")]
    BlessWithoutGolden {
        /// The design set as given.
        design: String,
    },
    /// The golden file is not a Table 2.
    #[error("parsing {}", path.display())]
    GoldenParse {
        /// The golden file.
        path: PathBuf,
        /// serde's message.
        #[source]
        source: serde_json::Error,
    },
}

/// One run's staged files.
#[derive(Clone, Debug)]
pub struct StagedFiles {
    /// The run's directory in the set (`paper-scenario2-nash`).
    pub dir: String,
    /// Its staged trajectory.csv.
    pub csv: PathBuf,
    /// Its staged metrics.json.
    pub json: PathBuf,
}

/// Stages each result's trajectory.csv and metrics.json under its run directory, then table2.md
/// (the report text, [`paper::report`]) and table2.json (`table`, pretty-printed) into `out`.
///
/// # Errors
/// [`PaperSetError`]: a file that cannot be staged or written.
pub fn stage_runs(
    out: &mut OutDir,
    table: &Table2,
    results: &[SimResult],
) -> Result<Vec<StagedFiles>, PaperSetError> {
    let mut staged = Vec::new();
    for r in results {
        let dir = paper::run_dir(&r.scenario, &r.controller);
        let csv = out.stage(format!("{dir}/{}", OUTPUT_FILES[0]))?;
        write_trajectory_csv(&csv, &r.trajectory)?;
        let json = out.stage(format!("{dir}/{}", OUTPUT_FILES[1]))?;
        write_metrics_json(&json, &rollnash_scenarios::output::MetricsFile::of_run(r))?;
        staged.push(StagedFiles { dir, csv, json });
    }
    let [json_file, md_file] = paper::TABLE_FILES;
    out.write(md_file, paper::report(table))?;
    out.write(json_file, serde_json::to_string_pretty(table)? + "\n")?;
    Ok(staged)
}

/// With `figures`, draws Figures 3-6 of `results` in a scratch directory of `out_dir` (so that a
/// failed drawing leaves the previous figures in place) and stages them under `figures/`, then
/// `note` receives the stdout line counting them; then stages the report page of `table` and the
/// staged `runs` (with `figures` also the star flight's animation,
/// [`crate::report::stage_paper_report`]).
///
/// # Errors
/// [`PaperSetError`]: a figure that cannot be drawn or moved, a report that cannot be drawn.
pub fn stage_figures_and_report(
    out: &mut OutDir,
    out_dir: &Path,
    table: &Table2,
    results: &[SimResult],
    runs: &[StagedFiles],
    figures: bool,
    note: &mut dyn FnMut(&str),
) -> Result<(), PaperSetError> {
    let mut svgs = Vec::new();
    if figures {
        let files = crate::staging::stage_figures(out, out_dir, "figures", |tmp| {
            crate::figures::paper_figures(tmp, results)
        })?;
        note(&format!(
            "figures: {} files in {}",
            files.len(),
            out_dir.join("figures").display()
        ));
        svgs.extend(
            (files.into_iter())
                .filter(|(name, _)| Path::new(name).extension().is_some_and(|e| e == "svg"))
                .map(|(name, path)| (format!("figures/{name}"), path)),
        );
    }
    let staged: Vec<_> = (runs.iter())
        .map(|r| crate::report::StagedRun {
            dir: &r.dir,
            csv: &r.csv,
            json: &r.json,
        })
        .collect();
    let svg_refs: Vec<_> = svgs.iter().map(|(n, p)| (n.clone(), p.as_path())).collect();
    let md = paper::report(table);
    crate::report::stage_paper_report(out, &md, &svg_refs, &staged, figures)?;
    Ok(())
}

/// The manifest's fields of a `reproduce-paper` set: the table, the Nash solve `mode`, the
/// equilibrium and the design set's name.
pub fn manifest_fields(
    mode: rollnash_scenarios::config::ControllerMode,
    equilibrium: rollnash_scenarios::config::InformationStructure,
    design: &str,
) -> serde_json::Value {
    serde_json::json!({
        "table": "paper Table 2",
        "mode": format!("{mode:?}"),
        "equilibrium": equilibrium.name(),
        "design": design,
    })
}

/// Where the golden Table 2 lives, relative to the workspace root.
pub const GOLDEN: &str = "tests/golden/table2.json";

/// The golden Table 2 of `--design tuned`, relative to the workspace root.
pub const GOLDEN_TUNED: &str = "tests/golden/table2-tuned.json";

/// Relative tolerance of the golden comparison.
pub const GOLDEN_REL_TOL: f64 = 1e-6;

/// The golden file of a design set (`--design`): [`GOLDEN`] for `paper`, [`GOLDEN_TUNED`] for
/// `tuned`, none for any other.
pub fn golden_file(design: &str) -> Option<&'static str> {
    match design {
        rollnash_scenarios::paper::PAPER_DESIGN => Some(GOLDEN),
        "tuned" => Some(GOLDEN_TUNED),
        _ => None,
    }
}

/// The comparison of a computed Table 2 with its golden file.
#[derive(Clone, Debug)]
pub struct GoldenCheck {
    /// The golden file as the messages name it (relative to the workspace root).
    pub golden: String,
    /// One line per metric that differs by more than [`GOLDEN_REL_TOL`] (empty: none).
    pub mismatches: Vec<String>,
}

impl GoldenCheck {
    /// The line printed when every metric agrees.
    pub fn agreed(&self) -> String {
        format!(
            "golden check: all metrics within {GOLDEN_REL_TOL:e} relative of {}",
            self.golden
        )
    }

    /// The flag when some metrics differ, `None` when all agree.
    pub fn problem(&self) -> Option<String> {
        (!self.mismatches.is_empty()).then(|| {
            format!(
                "{} metric(s) differ from {}; if the change is intended, rerun with --bless",
                self.mismatches.len(),
                self.golden
            )
        })
    }
}

/// Compares `table` with the golden file at `path` (named `golden` in the messages), each metric
/// to [`GOLDEN_REL_TOL`] relative (`rollnash_scenarios::paper::compare_with_golden`); `None` when
/// the file cannot be read (there is nothing to compare with).
///
/// # Errors
/// [`PaperSetError::GoldenParse`]: the file is not a Table 2.
pub fn golden_check(
    table: &Table2,
    path: &Path,
    golden: &str,
) -> Result<Option<GoldenCheck>, PaperSetError> {
    let Ok(text) = rollnash_infile::read_text(path, rollnash_infile::TEXT_LIMIT) else {
        return Ok(None);
    };
    let parsed: Table2 =
        serde_json::from_str(&text).map_err(|source| PaperSetError::GoldenParse {
            path: path.to_path_buf(),
            source,
        })?;
    let mismatches = rollnash_scenarios::paper::compare_with_golden(table, &parsed, GOLDEN_REL_TOL);
    Ok(Some(GoldenCheck {
        golden: golden.to_string(),
        mismatches,
    }))
}

/// What `reproduce-paper` does with the golden Table 2 of its design set, decided before any run
/// ([`GoldenPlan::new`]) and carried out on the computed table ([`GoldenPlan::finish`]).
#[derive(Clone, Debug)]
pub struct GoldenPlan {
    /// The design set as given (`--design`).
    design: String,
    /// Its golden file relative to the workspace root, `None` when it has none.
    golden: Option<&'static str>,
    /// The golden file's path (that of [`GOLDEN`] for a design set without one: an input that
    /// no output may overwrite).
    pub path: PathBuf,
    /// Rewrite the golden file instead of comparing.
    bless: bool,
    /// The runs are feedback Nash: the open-loop golden table is not compared.
    feedback: bool,
}

/// The golden step's outcome: lines for stdout and stderr, and the flag of a failed check.
#[derive(Clone, Debug, Default)]
pub struct GoldenOutcome {
    /// Lines for stdout (what was checked or blessed, or why nothing was).
    pub stdout: Vec<String>,
    /// Lines for stderr (one per mismatched metric).
    pub stderr: Vec<String>,
    /// Why the run is flagged (metrics differ from the golden file), `None` otherwise.
    pub problem: Option<String>,
}

impl GoldenPlan {
    /// The plan of `design` (`--design`) run at `feedback` (or open-loop) with or without
    /// `bless`, the golden files under the workspace `root`.
    ///
    /// # Errors
    /// [`PaperSetError::BlessFeedback`], [`PaperSetError::BlessWithoutGolden`].
    pub fn new(
        design: &str,
        feedback: bool,
        bless: bool,
        root: &Path,
    ) -> Result<Self, PaperSetError> {
        let golden = golden_file(design);
        if bless && feedback {
            return Err(PaperSetError::BlessFeedback);
        }
        if bless && golden.is_none() {
            return Err(PaperSetError::BlessWithoutGolden {
                design: design.to_string(),
            });
        }
        Ok(Self {
            design: design.to_string(),
            golden,
            path: root.join(golden.unwrap_or(GOLDEN)),
            bless,
            feedback,
        })
    }

    /// Blesses (rewrites the golden file with `table` without its timing) or compares `table`
    /// with it ([`golden_check`]), or says why there is nothing to compare.
    ///
    /// # Errors
    /// [`PaperSetError::OutDir`] when the golden file cannot be written,
    /// [`PaperSetError::GoldenParse`] when it is not a Table 2.
    pub fn finish(&self, table: &Table2) -> Result<GoldenOutcome, PaperSetError> {
        let mut out = GoldenOutcome::default();
        let rel = self.golden.unwrap_or(GOLDEN);
        let Some(golden) = self.golden.filter(|_| !self.feedback) else {
            out.stdout.push(if self.feedback {
                format!("golden check: not run ({rel} holds the open-loop table)")
            } else {
                format!(
                    "golden check: not run (no golden file for --design {})",
                    self.design
                )
            });
            return Ok(out);
        };
        if self.bless {
            rollnash_outdir::check_file("--bless", &self.path)?;
            let text = serde_json::to_string_pretty(&table.without_timing())? + "\n";
            rollnash_outdir::write_file(&self.path, text)?;
            out.stdout.push(format!("blessed {}", self.path.display()));
            return Ok(out);
        }
        match golden_check(table, &self.path, golden)? {
            Some(check) => {
                out.stderr = check
                    .mismatches
                    .iter()
                    .map(|d| format!("golden mismatch: {d}"))
                    .collect();
                out.problem = check.problem();
                if out.problem.is_none() {
                    out.stdout.push(check.agreed());
                }
            }
            // Said, not skipped silently: a missing golden file is not a passed check.
            None => out.stdout.push(format!(
                "golden check: not run (cannot read {})",
                self.path.display()
            )),
        }
        Ok(out)
    }
}

/// The line naming a design set that is not the paper's and its files (`design NAME: FILE,
/// ...`), `None` for the paper's.
pub fn design_line(designs: &rollnash_scenarios::paper::DesignSet) -> Option<String> {
    (designs.name != rollnash_scenarios::paper::PAPER_DESIGN).then(|| {
        let files: Vec<String> = designs
            .files
            .iter()
            .map(|f| f.display().to_string())
            .collect();
        format!("design {}: {}", designs.name, files.join(", "))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn repo() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
    }

    fn golden_table() -> Table2 {
        let text = std::fs::read_to_string(repo().join(GOLDEN)).unwrap();
        serde_json::from_str(&text).unwrap()
    }

    #[test]
    fn bless_is_refused_where_it_cannot_apply() {
        let root = repo();
        assert!(matches!(
            GoldenPlan::new("paper", true, true, &root),
            Err(PaperSetError::BlessFeedback)
        ));
        let e = GoldenPlan::new("results/tune/bayes", false, true, &root).unwrap_err();
        assert!(matches!(e, PaperSetError::BlessWithoutGolden { .. }));
        assert!(
            e.to_string()
                .contains("--design results/tune/bayes has no golden file")
        );
    }

    #[test]
    fn the_golden_table_agrees_with_itself_and_a_changed_one_is_flagged() {
        let plan = GoldenPlan::new("paper", false, false, &repo()).unwrap();
        let table = golden_table();
        let ok = plan.finish(&table).unwrap();
        assert!(ok.problem.is_none() && ok.stderr.is_empty());
        assert_eq!(ok.stdout.len(), 1);
        assert!(ok.stdout[0].starts_with("golden check: all metrics within"));
        let mut changed = table;
        changed.entries[0].metrics.pos_rmse_m *= 1.0 + 1e-5;
        let bad = plan.finish(&changed).unwrap();
        assert_eq!(bad.stderr.len(), 1, "{:?}", bad.stderr);
        assert!(bad.stderr[0].starts_with("golden mismatch: "));
        assert!(bad.problem.unwrap().contains("--bless"));
        assert!(bad.stdout.is_empty());
    }

    #[test]
    fn no_comparison_is_said_not_passed() {
        let table = golden_table();
        let empty = tempfile::tempdir().unwrap();
        let missing = GoldenPlan::new("paper", false, false, empty.path()).unwrap();
        let out = missing.finish(&table).unwrap();
        assert!(out.problem.is_none());
        assert!(
            out.stdout[0].starts_with("golden check: not run (cannot read "),
            "{:?}",
            out.stdout
        );
        let feedback = GoldenPlan::new("paper", true, false, &repo()).unwrap();
        let out = feedback.finish(&table).unwrap();
        assert_eq!(
            out.stdout,
            [format!(
                "golden check: not run ({GOLDEN} holds the open-loop table)"
            )]
        );
        let other = GoldenPlan::new("dir/prefix", false, false, &repo()).unwrap();
        let out = other.finish(&table).unwrap();
        assert_eq!(
            out.stdout,
            ["golden check: not run (no golden file for --design dir/prefix)"]
        );
    }

    #[test]
    fn bless_writes_the_table_without_its_timing() {
        let root = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(root.path().join("tests/golden")).unwrap();
        let plan = GoldenPlan::new("paper", false, true, root.path()).unwrap();
        let table = golden_table();
        let out = plan.finish(&table).unwrap();
        assert!(out.stdout[0].starts_with("blessed "));
        let written: Table2 =
            serde_json::from_str(&std::fs::read_to_string(&plan.path).unwrap()).unwrap();
        assert_eq!(written, table.without_timing());
        let check = GoldenPlan::new("paper", false, false, root.path()).unwrap();
        assert!(check.finish(&table).unwrap().problem.is_none());
    }
}
