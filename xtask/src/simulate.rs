//! `cargo xtask simulate FILE.toml [--controller nash|lqr] [--equilibrium open-loop|feedback]
//! [--rho-w1 X] [--rho-w2 Y] [--mode resolve|cached] [--adaptation fixed|frozen|ltv] [--disturbance-csv FILE] --out DIR`: one closed-loop run, written to
//! DIR/trajectory.csv and DIR/metrics.json, with the run's report DIR/index.html and its
//! animation DIR/animation.gif (`rollnash_viz::report`). A scenario with `drones = N` runs the N-drone model
//! (`rollnash_scenarios::fleet_scenario`); its files have columns and keys for every drone.

use crate::outdir;
use anyhow::Context;
use rollnash_scenarios::ScenarioFiles;
use rollnash_scenarios::config::{Adaptation, ControllerKind, ControllerMode, DisturbanceSpec};
use rollnash_scenarios::fleet_scenario::{flags_text, run_fleet_scenario};
use rollnash_scenarios::output::{
    OUTPUT_FILES, fleet_run_summary, run_summary, write_fleet_metrics_json,
    write_fleet_trajectory_csv,
};
use rollnash_scenarios::{Scenario, controllers, write_metrics_json, write_trajectory_csv};
use std::path::{Path, PathBuf};

/// Arguments of `cargo xtask simulate`.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario file (TOML), e.g. scenarios/paper-scenario1.toml.
    scenario: PathBuf,
    /// Override the scenario's controller.
    #[arg(long, value_enum)]
    controller: Option<Kind>,
    /// Override rho_w1 (R_11 = rho_w1 diag(20, 100, 100, 100)), finite and > 0.
    #[arg(long, allow_negative_numbers = true)]
    rho_w1: Option<f64>,
    /// Override rho_w2 (R_22 = rho_w2 I_4), finite and > 0.
    #[arg(long, allow_negative_numbers = true)]
    rho_w2: Option<f64>,
    /// Override the rolling Nash controller's equilibrium (`controller.equilibrium`): open-loop
    /// (the paper) or feedback. Nash only.
    #[arg(long, value_parser = crate::equilibrium_parser())]
    equilibrium: Option<rollnash_rhc::InformationStructure>,
    /// Override the Nash solve mode.
    #[arg(long, value_parser = crate::solve_mode_parser())]
    mode: Option<ControllerMode>,
    /// Override how the controller follows the scenario's schedule (N-drone scenarios): fixed
    /// (designed at t = 0), frozen (the design at the current scheduled point) or ltv (the rolling
    /// game, or finite-horizon LQR, over the scheduled models of the horizon).
    #[arg(long, value_enum)]
    adaptation: Option<AdaptationArg>,
    /// Replace the generated disturbance by a recorded one (header t,Fx,Fy,Fz; one row per sample).
    #[arg(long)]
    disturbance_csv: Option<PathBuf>,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Kind {
    Nash,
    Lqr,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum AdaptationArg {
    Fixed,
    Frozen,
    Ltv,
}

/// Runs `cargo xtask simulate`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let mut scenario = Scenario::from_path(&args.scenario)
        .with_context(|| format!("loading {}", args.scenario.display()))?;
    if let Some(k) = args.controller {
        scenario.controller.kind = match k {
            Kind::Nash => ControllerKind::Nash,
            Kind::Lqr => ControllerKind::Lqr,
        };
    }
    if let Some(r) = args.rho_w1 {
        crate::flags::check_rho("--rho-w1", r)?;
        scenario.controller.rho_w1 = r;
    }
    if let Some(r) = args.rho_w2 {
        crate::flags::check_rho("--rho-w2", r)?;
        scenario.controller.rho_w2 = r;
    }
    if let Some(m) = args.mode {
        scenario.controller.mode = m;
    }
    if let Some(e) = args.equilibrium {
        if scenario.controller.kind == ControllerKind::Lqr {
            anyhow::bail!(
                "--equilibrium {e} applies to the Nash controller only (the scenario or \
                 --controller selects lqr, the one-player game whose equilibria coincide)"
            );
        }
        scenario.controller.equilibrium = e;
    }
    if let Some(a) = args.adaptation {
        scenario.controller.adaptation = match a {
            AdaptationArg::Fixed => Adaptation::Fixed,
            AdaptationArg::Frozen => Adaptation::Frozen,
            AdaptationArg::Ltv => Adaptation::Ltv,
        };
    }
    if let Some(file) = &args.disturbance_csv {
        scenario.disturbance = DisturbanceSpec::Csv { file: file.clone() };
    }
    scenario.validate()?;
    let files = scenario
        .load_files()
        .with_context(|| match &args.disturbance_csv {
            Some(f) => format!("checking --disturbance-csv {}", f.display()),
            None => format!("loading {}", args.scenario.display()),
        })?;
    let mut inputs: Vec<&Path> = vec![args.scenario.as_path()];
    inputs.extend(scenario.file_paths());
    let [csv, json] = OUTPUT_FILES;
    let planned = [
        csv,
        json,
        rollnash_viz::report::INDEX,
        rollnash_viz::report::ANIMATION,
    ];
    let mut out = outdir::prepare(&args.out, &inputs, &planned)?;
    if rollnash_scenarios::fleet_scenario::fleet_drones(&scenario).is_some() {
        return fleet(&scenario, &files, out, &args.out);
    }
    let (design, result) = controllers::run_designed(&scenario, &files)?;
    let (csv, json) = (out.stage(OUTPUT_FILES[0])?, out.stage(OUTPUT_FILES[1])?);
    write_trajectory_csv(&csv, &result.trajectory)?;
    write_metrics_json(&json, &result)?;
    rollnash_viz::report::stage_run_report(&mut out, &csv, &json)?;
    let fields = serde_json::json!({"scenario": result.scenario, "controller": result.controller});
    outdir::commit(out, fields)?;
    println!("{}", run_summary(&result, design.spectral_radius));
    println!(
        "wrote {}/trajectory.csv, metrics.json, index.html, animation.gif and manifest.json",
        args.out.display()
    );
    match result.metrics.flags.summary() {
        Some(s) => Err(crate::Flagged(format!(
            "{} with {}: {s} (files written to {})",
            result.scenario,
            result.controller,
            args.out.display()
        ))
        .into()),
        None => Ok(()),
    }
}

/// The N-drone run of a scenario with `drones`.
fn fleet(
    scenario: &Scenario,
    files: &ScenarioFiles,
    mut out: crate::outdir::OutDir,
    dir: &Path,
) -> anyhow::Result<()> {
    let result = run_fleet_scenario(scenario, files)?;
    let (csv, json) = (out.stage(OUTPUT_FILES[0])?, out.stage(OUTPUT_FILES[1])?);
    write_fleet_trajectory_csv(&csv, &result.trajectory)?;
    write_fleet_metrics_json(&json, &result)?;
    rollnash_viz::report::stage_run_report(&mut out, &csv, &json)?;
    let fields = serde_json::json!({
        "scenario": result.scenario,
        "controller": result.controller,
        "drones": result.run.drones,
        "players": result.players,
    });
    outdir::commit(out, fields)?;
    println!("{}", fleet_run_summary(&result));
    println!(
        "wrote {}/trajectory.csv, metrics.json, index.html, animation.gif and manifest.json",
        dir.display()
    );
    match flags_text(&result.run.metrics.flags) {
        Some(s) => Err(crate::Flagged(format!(
            "{} with {} ({} drones): {s} (files written to {})",
            result.scenario,
            result.controller,
            result.run.drones,
            dir.display()
        ))
        .into()),
        None if !result.run.metrics.flags.completed => Err(crate::Flagged(format!(
            "{} with {}: stopped after {} samples (files written to {})",
            result.scenario,
            result.controller,
            result.run.metrics.flags.samples,
            dir.display()
        ))
        .into()),
        None => Ok(()),
    }
}
