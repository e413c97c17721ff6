//! One closed-loop run of a scenario written to its files (`trajectory.csv`, `metrics.json` and
//! the two that describe them, `scenario.json` and `datapackage.json`, [`crate::describe`]) with
//! what is said about it afterwards (`cargo xtask simulate`): the two-drone loop
//! ([`crate::run::run_designed`]) or, for a scenario with `drones` (or practical
//! constraints), the N-drone loop ([`crate::fleet_scenario::run_fleet_scenario`]).

use crate::controllers::{self, DesignError};
use crate::describe::{DESCRIPTION_FILES, data_package, resolved_scenario};
use crate::fleet_scenario::{FleetRunError, flags_text, fleet_drones, run_fleet_scenario};
use crate::output::{Extras, MetricsFile, OUTPUT_FILES, fleet_run_summary, run_summary};
use crate::setup::Said;
use crate::{OutputError, Scenario, ScenarioFiles, write_metrics_json, write_trajectory_csv};
use rollnash_outdir::{OutDir, OutDirError};
use std::path::{Path, PathBuf};

/// Where one run's four files go: paths staged in an [`OutDir`].
#[derive(Clone, Debug)]
pub struct RunPaths {
    /// trajectory.csv.
    pub trajectory: PathBuf,
    /// metrics.json.
    pub metrics: PathBuf,
    /// scenario.json (the scenario as run).
    pub scenario: PathBuf,
    /// datapackage.json (the descriptor).
    pub package: PathBuf,
}

impl RunPaths {
    /// The four files' names, in the fields' order.
    pub const NAMES: [&'static str; 4] = [
        OUTPUT_FILES[0],
        OUTPUT_FILES[1],
        DESCRIPTION_FILES[0],
        DESCRIPTION_FILES[1],
    ];

    /// Stages the four files as `{prefix}{name}` in `out` (`prefix` is `""` or a subdirectory
    /// with its slash, `"nash/"`).
    ///
    /// # Errors
    /// [`OutDirError`] from [`OutDir::stage`].
    pub fn stage(out: &mut OutDir, prefix: &str) -> Result<Self, OutDirError> {
        let [t, m, s, p] = Self::NAMES.map(|n| format!("{prefix}{n}"));
        Ok(Self {
            trajectory: out.stage(t)?,
            metrics: out.stage(m)?,
            scenario: out.stage(s)?,
            package: out.stage(p)?,
        })
    }
}

/// Writes the two description files of a run.
fn write_description(
    paths: &RunPaths,
    scenario: &Scenario,
    said: &Said,
    controller: &str,
    drones: usize,
    extras: Extras,
) -> Result<(), OutputError> {
    crate::output::write_json(&paths.scenario, &resolved_scenario(scenario, said))?;
    crate::output::write_json(
        &paths.package,
        &data_package(&scenario.name, controller, drones, extras),
    )
}

/// A run written to its files.
#[derive(Clone, Debug)]
pub struct WrittenRun {
    /// The summary printed after the run ([`run_summary`] with the design loop's and, under plant
    /// mismatch, the plant loop's spectral radius; [`fleet_run_summary`]).
    pub summary: String,
    /// Why the run is flagged (a slack cable, divergence, a controller failure, a run that did not
    /// complete), `None` for a clean run.
    pub flag: Option<String>,
    /// The samples the run recorded (0: nothing to draw).
    pub samples: usize,
    /// The manifest's fields of the run: scenario and controller (and for N drones `drones` and
    /// `players`).
    pub fields: serde_json::Value,
    /// The run named in a message: `{scenario} with {controller}` (and ` ({N} drones)`).
    pub what: String,
}

/// Why a run could not be made or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunOutputError {
    /// The two-drone design or run failed.
    #[error(transparent)]
    Design(#[from] DesignError),
    /// The N-drone run failed.
    #[error(transparent)]
    Fleet(#[from] FleetRunError),
    /// A file could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The design controller's linear loop on the plant model (plant mismatch) has no spectral
    /// radius.
    #[error("the design controller's linear loop on the plant model")]
    PlantLoop(#[source] DesignError),
}

/// The plant loop's spectral radius when the plant differs from the design (`None` otherwise).
fn plant_rho(
    scenario: &Scenario,
    design: &controllers::Design,
) -> Result<Option<f64>, RunOutputError> {
    match &scenario.plant {
        Some(p) if *p != scenario.design => Ok(Some(
            controllers::plant_loop_spectral_radius(scenario, design)
                .map_err(RunOutputError::PlantLoop)?,
        )),
        _ => Ok(None),
    }
}

/// Runs `scenario` (validated, with its `files`) on its loop and writes its four files to
/// `paths`: the trajectory, the metrics, the scenario as run (with `said`, what was said before
/// the run, [`Said::of`]) and the data package descriptor.
///
/// # Errors
/// [`RunOutputError`]: the design or run, a file that cannot be written, the plant loop.
pub fn run_to_files(
    scenario: &Scenario,
    files: &ScenarioFiles,
    paths: &RunPaths,
    said: &Said,
) -> Result<WrittenRun, RunOutputError> {
    let (csv, json): (&Path, &Path) = (&paths.trajectory, &paths.metrics);
    if fleet_drones(scenario).is_some() {
        let result = run_fleet_scenario(scenario, files)?;
        write_trajectory_csv(csv, &result.trajectory)?;
        write_metrics_json(json, &MetricsFile::of_fleet(&result))?;
        write_description(
            paths,
            scenario,
            said,
            result.controller,
            result.run.drones,
            Extras::of(&result.trajectory),
        )?;
        let flags = &result.run.metrics.flags;
        let flag = flags_text(flags).or_else(|| {
            (!flags.completed).then(|| format!("stopped after {} samples", flags.samples))
        });
        return Ok(WrittenRun {
            summary: fleet_run_summary(&result),
            flag,
            samples: flags.samples,
            fields: serde_json::json!({
                "scenario": result.scenario,
                "controller": result.controller,
                "drones": result.run.drones,
                "players": result.players,
            }),
            what: format!(
                "{} with {} ({} drones)",
                result.scenario, result.controller, result.run.drones
            ),
        });
    }
    let (design, result) = crate::run::run_designed(scenario, files)?;
    write_trajectory_csv(csv, &result.trajectory)?;
    write_metrics_json(json, &MetricsFile::of_run(&result))?;
    write_description(
        paths,
        scenario,
        said,
        &result.controller,
        result.trajectory.drones,
        Extras::of(&result.trajectory),
    )?;
    let plant = plant_rho(scenario, &design)?;
    Ok(WrittenRun {
        summary: run_summary(&result, design.spectral_radius(), plant),
        flag: result.metrics.flags.summary(),
        samples: result.trajectory.len(),
        fields: serde_json::json!({"scenario": result.scenario, "controller": result.controller}),
        what: format!("{} with {}", result.scenario, result.controller),
    })
}
