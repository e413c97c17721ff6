//! `cargo xtask simulate FILE.toml [--controller nash|lqr] [--rho-w1 X] [--rho-w2 Y]
//! [--mode resolve|cached] [--disturbance-csv FILE] --out DIR`: one closed-loop run, written to
//! DIR/trajectory.csv and DIR/metrics.json.

use anyhow::Context;
use rollnash_scenarios::config::{ControllerKind, ControllerMode, DisturbanceSpec};
use rollnash_scenarios::controllers;
use rollnash_scenarios::{Scenario, write_outputs};
use std::path::PathBuf;

/// Arguments of `cargo xtask simulate`.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario file (TOML), e.g. scenarios/paper-scenario1.toml.
    scenario: PathBuf,
    /// Override the scenario's controller.
    #[arg(long, value_enum)]
    controller: Option<Kind>,
    /// Override rho_w1 (R_11 = rho_w1 diag(20, 100, 100, 100)).
    #[arg(long)]
    rho_w1: Option<f64>,
    /// Override rho_w2 (R_22 = rho_w2 I_4).
    #[arg(long)]
    rho_w2: Option<f64>,
    /// Override the Nash solve mode.
    #[arg(long, value_enum)]
    mode: Option<Mode>,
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
enum Mode {
    Resolve,
    Cached,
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
        scenario.controller.rho_w1 = r;
    }
    if let Some(r) = args.rho_w2 {
        scenario.controller.rho_w2 = r;
    }
    if let Some(m) = args.mode {
        scenario.controller.mode = match m {
            Mode::Resolve => ControllerMode::Resolve,
            Mode::Cached => ControllerMode::Cached,
        };
    }
    if let Some(file) = args.disturbance_csv {
        scenario.disturbance = DisturbanceSpec::Csv { file };
    }
    scenario.validate()?;
    scenario.check_files()?;
    let (design, result) = controllers::run(&scenario)?;
    write_outputs(&args.out, &result)?;
    let m = &result.metrics;
    println!(
        "{} with {}: {} samples, closed-loop spectral radius {:.6}",
        result.scenario,
        result.controller,
        result.trajectory.len(),
        design.spectral_radius
    );
    println!(
        "pos_rmse_m {:.6}  swing_rmse_deg {:.6}  effort {:.6}  effort_delta {:.6}  formation_rmse_m {:.6}",
        m.pos_rmse_m, m.swing_rmse_deg, m.effort, m.effort_delta, m.formation_rmse_m
    );
    println!(
        "tension min {:.6} N, max {:.6} N; flags: {}",
        m.min_tension_n,
        m.max_tension_n,
        serde_json::to_string(&m.flags)?
    );
    println!(
        "control call: median {:.3} ms, max {:.3} ms, {} over the {:.0} ms budget",
        result.solve_time.median_s * 1e3,
        result.solve_time.max_s * 1e3,
        result.solve_time.over_budget,
        result.solve_time.budget_s * 1e3
    );
    println!(
        "wrote {}/trajectory.csv and metrics.json",
        args.out.display()
    );
    Ok(())
}
