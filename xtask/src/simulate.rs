//! `cargo xtask simulate FILE.toml [--controller nash|lqr|nash_feedback[,...]] [--equilibrium open-loop|feedback]
//! [--rho-w1 X] [--rho-w2 Y] [--mode resolve|cached] [--adaptation fixed|frozen|ltv] [--disturbance-csv FILE] --out DIR`:
//! closed-loop runs of one scenario. With one controller (or none: the scenario's own) the run is
//! written to DIR/trajectory.csv and DIR/metrics.json, as always, with the run's report
//! DIR/index.html and its animation DIR/animation.gif (`rollnash_viz::report`). With a list
//! (`--controller nash,lqr`) each run is written to its own subdirectory DIR/{controller}/ and
//! one comparison table (each metric per controller and its ratio to the first) is printed and
//! written as DIR/comparison.md and DIR/comparison.csv, with one manifest for the whole directory.
//! A scenario with `drones = N` runs the N-drone model (`rollnash_scenarios::fleet_scenario`); its
//! files have columns and keys for every drone.
//!
//! Before the runs the set-up is printed (`rollnash_scenarios::output::setup_text`: what absent
//! optional tables mean). After a two-drone run the linear closed loop's spectral radius is
//! printed for the design loop and, under plant mismatch, for the design controller on the plant
//! model linearized at the plant's own trim
//! (`rollnash_scenarios::controllers::plant_loop_spectral_radius`).
//!
//! The runs and their files are `rollnash_scenarios::run_output`'s, the report and the closing
//! lines `rollnash_viz::staging`'s; this module checks the flags, prints and commits.

use crate::outdir;
use anyhow::Context;
use rollnash_scenarios::config::{Adaptation, ControllerMode, DisturbanceSpec};
use rollnash_scenarios::output::{OUTPUT_FILES, setup_text};
use rollnash_scenarios::run_output::run_to_files;
use rollnash_scenarios::{ControllerChoice, Scenario, ScenarioFiles};
use rollnash_viz::staging::{comparison_files, finish_single, stage_comparison, stage_report};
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
    #[arg(long, value_enum)]
    adaptation: Option<AdaptationArg>,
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
        let help = match c {
            ControllerChoice::NASH => {
                "Rolling Nash (the scenario's equilibrium, or --equilibrium's)"
            }
            ControllerChoice::Lqr => "The LQR baseline",
            ControllerChoice::NASH_FEEDBACK => "Rolling feedback Nash",
            // A controller added to the type: listed under its name alone until it has a line.
            _ => "",
        };
        clap::builder::PossibleValue::new(c.name())
            .aliases(c.aliases().iter().copied())
            .help(help)
    });
    clap::builder::PossibleValuesParser::new(values)
        .try_map(|name| name.parse::<ControllerChoice>())
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum AdaptationArg {
    Fixed,
    Frozen,
    Ltv,
}

/// The scenario of each listed controller (the scenario's own without a list), validated, with
/// the overrides of `args` applied.
fn variants(args: &Args) -> anyhow::Result<Vec<Scenario>> {
    let mut base = Scenario::from_path(&args.scenario)
        .with_context(|| format!("loading {}", args.scenario.display()))?;
    if let Some(r) = args.rho_w1 {
        crate::flags::check_rho("--rho-w1", r)?;
        base.controller.rho_w1 = r;
    }
    if let Some(r) = args.rho_w2 {
        crate::flags::check_rho("--rho-w2", r)?;
        base.controller.rho_w2 = r;
    }
    if let Some(m) = args.mode {
        base.controller.mode = m;
    }
    if let Some(a) = args.adaptation {
        base.controller.adaptation = match a {
            AdaptationArg::Fixed => Adaptation::Fixed,
            AdaptationArg::Frozen => Adaptation::Frozen,
            AdaptationArg::Ltv => Adaptation::Ltv,
        };
    }
    if let Some(file) = &args.disturbance_csv {
        base.disturbance = DisturbanceSpec::Csv { file: file.clone() };
    }
    // Without a list, the scenario's own kind: `nash` (its equilibrium, or --equilibrium's) or
    // `lqr`.
    let kinds = if args.controller.is_empty() {
        vec![ControllerChoice::from(base.controller.kind)]
    } else {
        args.controller.clone()
    };
    if let Some(e) = args.equilibrium
        && !kinds.contains(&ControllerChoice::NASH)
    {
        anyhow::bail!(
            "--equilibrium {e} applies to the Nash controller only, the `nash` entries of \
             --controller (the scenario or --controller selects {}; lqr is the one-player game \
             whose equilibria coincide, and nash_feedback is always the feedback equilibrium)",
            kinds.iter().map(|k| k.name()).collect::<Vec<_>>().join(",")
        );
    }
    let mut out: Vec<Scenario> = Vec::with_capacity(kinds.len());
    for k in kinds {
        let mut s = base.clone();
        // A `nash` entry is rolling Nash at --equilibrium's equilibrium, else the scenario's;
        // `nash_feedback` and `lqr` are what they name (the LQR has one equilibrium: a file's
        // `equilibrium = "feedback"` is its Nash controller's, not the LQR's).
        let k = match k {
            ControllerChoice::NASH => ControllerChoice::Nash {
                equilibrium: args.equilibrium.unwrap_or(base.controller.equilibrium),
            },
            other => other,
        };
        k.apply(&mut s.controller);
        let name = s.controller.output_name();
        if out.iter().any(|o| o.controller.output_name() == name) {
            anyhow::bail!(
                "--controller lists {name} twice (each controller's run goes to --out/{name}/); \
                 `nash` is {name} with this scenario's equilibrium"
            );
        }
        s.validate()
            .with_context(|| format!("{} with {name}", args.scenario.display()))?;
        out.push(s);
    }
    Ok(out)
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
    let [csv, json] = OUTPUT_FILES;
    let planned = [
        csv,
        json,
        rollnash_viz::report::INDEX,
        rollnash_viz::report::ANIMATION,
    ];
    let mut out = outdir::prepare(&args.out, &inputs, &planned)?;
    println!("{}", setup_text(first));
    let (csv, json) = (out.stage(csv)?, out.stage(json)?);
    let run = run_to_files(first, &files, &csv, &json)?;
    // A report that cannot be drawn does not lose the run: its files are committed all the same.
    let report = stage_report(&mut out, &csv, &json, run.samples);
    outdir::commit(out, run.fields)?;
    println!("{}", run.summary);
    let end = finish_single(&args.out, &run.what, run.flag, report);
    println!("{}", end.written);
    match end.flag {
        Some(f) => Err(crate::Flagged(f).into()),
        None => Ok(()),
    }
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
    let planned_ref: Vec<&str> = planned.iter().map(String::as_str).collect();
    let mut out = outdir::prepare(dir, inputs, &planned_ref)?;
    if let Some(first) = variants.first() {
        println!("{}", setup_text(first));
    }
    let c = stage_comparison(variants, files, &mut out, &mut |line| println!("{line}"))?;
    outdir::commit(out, c.fields())?;
    println!("\n{}", c.markdown);
    println!(
        "wrote {}/{{{}}}/trajectory.csv and metrics.json, comparison.md, comparison.csv and manifest.json",
        dir.display(),
        c.names.join(",")
    );
    match c.flag(dir) {
        Some(f) => Err(crate::Flagged(f).into()),
        None => Ok(()),
    }
}
