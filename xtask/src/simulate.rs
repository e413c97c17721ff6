//! `cargo xtask simulate`: closed-loop runs of one scenario, one controller or several compared
//! (README, "What else you can run"). After a two-drone run the linear closed loop's spectral
//! radius is printed, and under plant mismatch that of the design controller on the plant
//! linearized at the plant's own trim. The overrides and the controller list are
//! `rollnash_scenarios::overrides`'s, the runs and their files `rollnash_scenarios::run_output`'s,
//! the report, the comparison and the closing lines `rollnash_viz::staging`'s; this module checks
//! the flags, prints and commits.

use crate::outdir;
use anyhow::Context;
use rollnash_scenarios::config::{Adaptation, ControllerMode};
use rollnash_scenarios::overrides::ScenarioOverrides;
use rollnash_scenarios::run_output::{RunPaths, run_to_files};
use rollnash_scenarios::setup::{Said, setup_report};
use rollnash_scenarios::{ControllerChoice, Scenario, ScenarioFiles};
use rollnash_viz::staging::{
    comparison_files, finish_single, single_run_files, stage_comparison, stage_report,
};
use std::path::{Path, PathBuf};

/// Arguments of `cargo xtask simulate`.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario file (TOML), e.g. scenarios/paper-scenario1.toml.
    scenario: PathBuf,
    /// The controller, or a comma-separated list to compare (`nash,lqr`, `nash,nash_feedback,lqr`):
    /// nash (rolling Nash, the scenario's or --equilibrium's equilibrium), nash_feedback (rolling
    /// feedback Nash), lqr. One controller writes its files in --out; a list writes each run in
    /// --out/{controller}/ and the comparison table as comparison.md and comparison.csv. Default:
    /// the scenario's controller.
    #[arg(long, value_parser = controller_parser(), value_delimiter = ',', num_args = 1)]
    controller: Vec<ControllerChoice>,
    /// Override rho_w1 (R_11 = rho_w1 diag(20, 100, 100, 100)), in [1e-6, 1e6].
    #[arg(long, allow_negative_numbers = true)]
    rho_w1: Option<f64>,
    /// Override rho_w2 (R_22 = rho_w2 I_4), in [1e-6, 1e6].
    #[arg(long, allow_negative_numbers = true)]
    rho_w2: Option<f64>,
    /// Override the rolling Nash controller's equilibrium (`controller.equilibrium`): open-loop
    /// (the paper) or feedback. Applies to the `nash` entries of --controller (an error without
    /// one).
    #[arg(long, value_parser = crate::equilibrium_parser())]
    equilibrium: Option<rollnash_rhc::InformationStructure>,
    /// Override the Nash solve mode.
    #[arg(long, value_parser = crate::solve_mode_parser())]
    mode: Option<ControllerMode>,
    /// Override how the controller follows the scenario's schedule (N-drone scenarios): fixed
    /// (designed at t = 0), frozen (the design at the current scheduled point) or ltv (the rolling
    /// game, or finite-horizon LQR, over the scheduled models of the horizon).
    #[arg(long, value_parser = adaptation_parser())]
    adaptation: Option<Adaptation>,
    /// Replace the generated disturbance by a recorded one (header t,Fx,Fy,Fz; one row per sample).
    #[arg(long)]
    disturbance_csv: Option<PathBuf>,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
}

/// The `--controller` entries' parser: the names and aliases of [`ControllerChoice`] (listed in
/// `--help`, with what each means here, and in the usage error of a wrong name). A `nash` entry
/// parses as [`ControllerChoice::NASH`] and stands for rolling Nash at the scenario's (or
/// --equilibrium's) equilibrium ([`variants`]).
fn controller_parser() -> impl clap::builder::TypedValueParser<Value = ControllerChoice> {
    use clap::builder::TypedValueParser as _;
    let values = ControllerChoice::ALL.map(|c| {
        clap::builder::PossibleValue::new(c.name())
            .aliases(c.aliases().iter().copied())
            .help(c.description())
    });
    clap::builder::PossibleValuesParser::new(values)
        .try_map(|name| name.parse::<ControllerChoice>())
}

/// The `--adaptation` parser: the names of [`Adaptation`].
fn adaptation_parser() -> impl clap::builder::TypedValueParser<Value = Adaptation> {
    use clap::builder::TypedValueParser as _;
    clap::builder::PossibleValuesParser::new(Adaptation::ALL.map(Adaptation::name)).map(|name| {
        Adaptation::ALL
            .into_iter()
            .find(|a| a.name() == name)
            .unwrap_or_default()
    })
}

/// The scenario of each listed controller (the scenario's own without a list), validated, with
/// the overrides of `args` applied.
fn variants(args: &Args) -> anyhow::Result<Vec<Scenario>> {
    let base = Scenario::from_path(&args.scenario)
        .with_context(|| format!("loading {}", args.scenario.display()))?;
    let overrides = ScenarioOverrides {
        rho_w1: args.rho_w1,
        rho_w2: args.rho_w2,
        mode: args.mode,
        adaptation: args.adaptation,
        disturbance_csv: args.disturbance_csv.clone(),
        equilibrium: args.equilibrium,
    };
    let origin = args.scenario.display().to_string();
    Ok(overrides.variants(base, &args.controller, &origin)?)
}

/// Runs `cargo xtask simulate`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let variants = variants(&args)?;
    let Some(first) = variants.first() else {
        anyhow::bail!("--controller lists no controller");
    };
    let files = first
        .load_files()
        .with_context(|| match &args.disturbance_csv {
            Some(f) => format!("checking --disturbance-csv {}", f.display()),
            None => format!("loading {}", args.scenario.display()),
        })?;
    let mut inputs: Vec<&Path> = vec![args.scenario.as_path()];
    inputs.extend(first.file_paths());
    if variants.len() > 1 {
        return compare(&variants, &files, &inputs, &args.out);
    }
    let mut out = outdir::prepare(&args.out, &inputs, &single_run_files())?;
    let said = Said::of(first);
    println!("{}", setup_report(std::slice::from_ref(&said)));
    let paths = RunPaths::stage(&mut out, "")?;
    let run = run_to_files(first, &files, &paths, &said)?;
    // A report that cannot be drawn does not lose the run: its files are committed all the same.
    let report = stage_report(&mut out, &paths, run.samples);
    outdir::commit(out, run.fields)?;
    println!("{}", run.summary);
    let end = finish_single(&args.out, &run.what, run.flag, report);
    println!("{}", end.written);
    crate::flagged(end.flag)
}

/// Several controllers' runs of one scenario: each in `dir/{controller}/`, then the comparison
/// ([`stage_comparison`]).
fn compare(
    variants: &[Scenario],
    files: &ScenarioFiles,
    inputs: &[&Path],
    dir: &Path,
) -> anyhow::Result<()> {
    let planned = comparison_files(variants);
    let mut out = outdir::prepare(dir, inputs, &planned)?;
    let said: Vec<Said> = variants.iter().map(Said::of).collect();
    println!("{}", setup_report(&said));
    let c = stage_comparison(variants, &said, files, &mut out, &mut |line| {
        println!("{line}")
    })?;
    outdir::commit(out, c.fields())?;
    println!("\n{}", c.markdown);
    println!("{}", c.written(dir));
    crate::flagged(c.flag(dir))
}
