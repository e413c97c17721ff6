//! The files of `cargo xtask reproduce-paper` staged into its output set: each of the four runs'
//! trajectory.csv and metrics.json under its run directory (`rollnash_validate::paper::run_dir`),
//! table2.json and table2.md ([`stage_runs`]), then Figures 3-6 (SVG and PNG, drawn in a scratch
//! directory beside the outputs) and the report page with the star flight's animation
//! ([`stage_figures_and_report`]). The caller prepares the output directory and commits it.
//!
//! Also the golden files of Table 2 ([`golden_file`]) and the comparison with them
//! ([`golden_check`]).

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
