//! The study of docs/robustness.md (`cargo xtask robustness`): the linear delay margins of the
//! paper's design for each drone count of [`FLEETS`] and each controller and execution
//! ([`crate::robustness::linear_margin_table`]), then the gust runs of a `[wind.gust]` scenario
//! without delay and with one delay ([`crate::robustness::gust_runs`]), one step reported at a
//! time so the caller can say how far it is.

use crate::Scenario;
use crate::error::ScenarioError;
use crate::robustness::{
    GustRun, LinearMarginRow, RobustnessError, Variant, gust_runs, linear_margin_table,
    linear_margins_markdown,
};
use std::path::{Path, PathBuf};

/// The drone counts of the linear margins.
pub const FLEETS: [usize; 2] = [2, 3];

/// Runs per delay of [`gust_runs`] (rolling Nash distributed, the LQR central on drone 1 and
/// distributed).
pub const GUST_VARIANTS: usize = 3;

/// The delays at which the margins table shows the spectral radius (those up to the largest
/// delay checked).
pub const SHOWN: [usize; 4] = [0, 1, 5, 10];

/// Why the gust scenario cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GustScenarioError {
    /// The file does not load, or a file it names does not.
    #[error("loading {}", file.display())]
    Load {
        /// The scenario file.
        file: PathBuf,
        /// Why.
        #[source]
        source: ScenarioError,
    },
    /// The scenario has no `[wind.gust]` table.
    #[error("{}: no [wind.gust] table: not a gust scenario", file.display())]
    NoGust {
        /// The scenario file.
        file: PathBuf,
    },
}

/// The gust scenario of `file`, checked before any work: it loads, has a `[wind.gust]` table,
/// and every file it names loads.
///
/// # Errors
/// [`GustScenarioError`].
pub fn load_gust_scenario(file: &Path) -> Result<Scenario, GustScenarioError> {
    let load = |source| GustScenarioError::Load {
        file: file.to_path_buf(),
        source,
    };
    let gust = Scenario::from_path(file).map_err(load)?;
    if gust.wind.as_ref().and_then(|w| w.gust.as_ref()).is_none() {
        return Err(GustScenarioError::NoGust {
            file: file.to_path_buf(),
        });
    }
    gust.check_files().map_err(load)?;
    Ok(gust)
}

/// How much the study does: its margins up to `max_delay` samples and its gust runs at delays 0
/// and `gust_delay`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StudyPlan {
    /// Largest delay (samples) of the linear margins.
    pub max_delay: usize,
    /// The delay (samples) of the delayed gust runs.
    pub gust_delay: usize,
}

impl StudyPlan {
    /// The plan of `cargo xtask robustness --max-delay D --gust-delay D`, each given as text:
    /// `max_delay` at most [`crate::delay_margin::MAX_MARGIN_DELAY`], `gust_delay` at most
    /// [`crate::practical::MAX_DELAY_SAMPLES`] ([`crate::limits::parse_samples_flag`]).
    ///
    /// # Errors
    /// [`crate::limits::FlagError`]: the first malformed value or one over its limit.
    pub fn from_flags(max_delay: &str, gust_delay: &str) -> Result<Self, crate::limits::FlagError> {
        use crate::limits::parse_samples_flag;
        Ok(Self {
            max_delay: parse_samples_flag(
                "--max-delay",
                max_delay,
                crate::delay_margin::MAX_MARGIN_DELAY,
                "rollnash_scenarios::delay_margin::MAX_MARGIN_DELAY",
            )?,
            gust_delay: parse_samples_flag(
                "--gust-delay",
                gust_delay,
                crate::practical::MAX_DELAY_SAMPLES,
                "MAX_DELAY_SAMPLES",
            )?,
        })
    }

    /// The steps reported: one per drone count and variant, one per gust delay.
    pub fn steps(&self) -> usize {
        FLEETS.len() * Variant::ALL.len() + 2
    }

    /// The line that says the work before it starts: the spectral radii (one per drone count,
    /// variant and delay 0..=max_delay), then the gust runs of `gust` (each a full closed-loop
    /// run).
    pub fn line(&self, gust: &Scenario) -> String {
        let (max_delay, gust_delay) = (self.max_delay, self.gust_delay);
        let radii = FLEETS.len() * Variant::ALL.len() * (max_delay + 1);
        format!(
            "robustness: {radii} spectral radii ({} drone counts x {} controllers and executions x \
             delays 0..={max_delay}), then {} gust runs of {} samples ({}, d = 0 and \
             d = {gust_delay})",
            FLEETS.len(),
            Variant::ALL.len(),
            2 * GUST_VARIANTS,
            gust.samples(),
            gust.name
        )
    }
}

/// The study's results.
#[derive(Debug)]
pub struct Study {
    /// The linear margins, one row per drone count and variant.
    pub rows: Vec<LinearMarginRow>,
    /// Their Markdown table (the spectral radius at the delays of [`SHOWN`] checked).
    pub table: String,
    /// The gust runs, delay 0 then `gust_delay`.
    pub runs: Vec<GustRun>,
}

/// Runs the study of `plan`: the margins of the design of `paper`, then the gust runs of `gust`;
/// `step` receives what each finished step was (`plan.steps()` in all).
///
/// # Errors
/// [`RobustnessError`]: a design or a run that fails.
pub fn run_study(
    plan: StudyPlan,
    paper: &Scenario,
    gust: &Scenario,
    step: &mut dyn FnMut(&str),
) -> Result<Study, RobustnessError> {
    // One variant at a time (the rows of `linear_margins`, in its order) for the progress lines.
    let rows = linear_margin_table(paper, &FLEETS, plan.max_delay, |what| step(&what))?;
    let shown: Vec<usize> = SHOWN.into_iter().filter(|&d| d <= plan.max_delay).collect();
    let table = linear_margins_markdown(&rows, &shown);
    let mut runs = Vec::new();
    for d in [0, plan.gust_delay] {
        runs.extend(gust_runs(gust, &[d])?);
        step(&format!("gust runs at d = {d}"));
    }
    Ok(Study { rows, table, runs })
}

/// The progress of a study: one line per finished step (the margins of one drone count and
/// variant, the gust runs of one delay) with the steps done and the time since the start.
#[derive(Clone, Debug)]
pub struct StudyProgress {
    start: std::time::Instant,
    done: usize,
    total: usize,
}

impl StudyProgress {
    /// The progress of `plan`'s [`StudyPlan::steps`], started now.
    pub fn new(plan: &StudyPlan) -> Self {
        Self {
            start: std::time::Instant::now(),
            done: 0,
            total: plan.steps(),
        }
    }

    /// Counts the step `what` as done and returns its line
    /// (`robustness: [k/n] WHAT done; T s elapsed`).
    pub fn step(&mut self, what: &str) -> String {
        self.done += 1;
        format!(
            "robustness: [{}/{}] {what} done; {:.1} s elapsed",
            self.done,
            self.total,
            self.start.elapsed().as_secs_f64()
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plan_counts_every_spectral_radius_and_gust_run() {
        let plan = StudyPlan {
            max_delay: 20,
            gust_delay: 3,
        };
        assert_eq!(plan.steps(), FLEETS.len() * Variant::ALL.len() + 2);
        let line = plan.line(&crate::paper_scenario1());
        let radii = FLEETS.len() * Variant::ALL.len() * 21;
        assert!(
            line.starts_with(&format!("robustness: {radii} spectral radii")),
            "{line}"
        );
        assert!(line.contains("then 6 gust runs of"), "{line}");
        assert!(line.ends_with("d = 0 and d = 3)"), "{line}");
    }

    #[test]
    fn a_scenario_without_a_gust_is_refused() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        let e = load_gust_scenario(&dir.join("paper-scenario1.toml")).unwrap_err();
        assert!(matches!(e, GustScenarioError::NoGust { .. }), "{e}");
        assert!(load_gust_scenario(&dir.join("gust-hover.toml")).is_ok());
        let e = load_gust_scenario(&dir.join("no-such-file.toml")).unwrap_err();
        assert!(e.to_string().starts_with("loading "), "{e}");
    }
}
