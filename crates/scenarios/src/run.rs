//! Runs of a two-drone scenario on the paper's pipeline: the scenario's plant and realization, a
//! controller from its [`Design`], the closed loop ([`crate::sim::simulate`]) and the metrics against the
//! plant's own trim.

use crate::config::Scenario;
use crate::controllers::{Design, DesignError};
use crate::error::ScenarioError;
use crate::inputs::ScenarioFiles;
use crate::metrics::compute_plant_trim_metrics;
use crate::realize::{DesignReference, Prepared};
use crate::sim::{SimOptions, SimResult, simulate};
use rollnash_model::split_state;

/// Runs a scenario with a design: plant model and trim, realization ([`Scenario::prepare`]), closed
/// loop. The design must be the scenario's ([`Design::for_scenario`], or one with the same
/// [`DesignKey`](crate::controllers::DesignKey)).
pub fn run_with(
    scenario: &Scenario,
    design: &Design,
    opts: &SimOptions,
) -> Result<SimResult, DesignError> {
    scenario.validate()?;
    run_loaded(scenario, &scenario.load_files()?, design, opts)
}

/// [`run_with`] on a scenario whose files are already loaded ([`Scenario::load_files`]), so that a
/// caller that checked them before any work does not read them again.
pub fn run_loaded(
    scenario: &Scenario,
    files: &ScenarioFiles,
    design: &Design,
    opts: &SimOptions,
) -> Result<SimResult, DesignError> {
    let prepared = scenario.prepare_with(files)?;
    let mut controller = design.controller()?;
    let mut result = simulate(
        &prepared.plant_model,
        &prepared.realization,
        controller.as_mut(),
        opts,
    );
    let plant = plant_reference(&prepared);
    result.plant_trim = Some(compute_plant_trim_metrics(
        &result.trajectory,
        &plant.x_trim,
        &[[0.0; 3], plant.drone2_offset],
    ));
    Ok(result)
}

/// The plant's trim as the metrics use it (x_eq, u_eq, payload and Drone 2 relative to Drone 1):
/// what [`crate::realize::DesignReference`] is for the design, here of the plant model at its own
/// trim. Equal to `prepared.realization.design` when the plant is the design.
pub fn plant_reference(prepared: &Prepared) -> DesignReference {
    let (q, _) = split_state(&prepared.plant_trim.x);
    let bodies = prepared.plant_model.positions(&q);
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    DesignReference {
        x_trim: prepared.plant_trim.x,
        u_eq: prepared.plant_trim.u,
        payload_offset: sub(bodies.payload, bodies.drone1),
        drone2_offset: sub(bodies.drone2, bodies.drone1),
    }
}

/// Designs the scenario's controller and runs it with the default [`SimOptions`].
pub fn run(scenario: &Scenario) -> Result<(Design, SimResult), DesignError> {
    scenario.validate()?;
    run_designed(scenario, &scenario.load_files()?)
}

/// [`run`] on a scenario whose files are already loaded.
///
/// # Errors
/// [`DesignError::Scenario`] also for a scenario with practical constraints (`[sensors]`,
/// `[communication]`, `[actuators]`, `[wind]`): the paper's two-drone pipeline does not model them;
/// `crate::fleet_scenario::run_fleet_scenario` runs such a scenario on the N-drone closed loop.
pub fn run_designed(
    scenario: &Scenario,
    files: &ScenarioFiles,
) -> Result<(Design, SimResult), DesignError> {
    if scenario.has_practical() {
        let field = [
            ("sensors", scenario.sensors.is_some()),
            ("communication", scenario.communication.is_some()),
            ("actuators", scenario.actuators.is_some()),
            ("wind", scenario.wind.is_some()),
        ]
        .into_iter()
        .find_map(|(f, on)| on.then_some(f))
        .unwrap_or("sensors");
        return Err(DesignError::Scenario(ScenarioError::InvalidField {
            field: field.into(),
            value: "(a table)".into(),
            reason: "practical constraints run on the N-drone closed loop (rollnash_scenarios::fleet_scenario::run_fleet_scenario), not on the paper's two-drone pipeline".into(),
        }));
    }
    let design = Design::for_scenario(scenario)?;
    let result = run_loaded(scenario, files, &design, &SimOptions::default())?;
    Ok((design, result))
}
