//! The tables and runs of docs/robustness.md that are not a validation matrix (`cargo xtask
//! robustness`): the linear delay margins of each controller and execution, and the gust response.
//!
//! - [`linear_margins`]: for a scenario's design with N drones, the spectral radius of the
//!   delay-augmented linear closed loop ([`crate::delay_margin`]) at every delay 0..=max, and the
//!   margin, for rolling Nash (its first-stage gain, which `cached` applies and `resolve` gives to
//!   round-off) and the LQR, each executed distributed, centrally on drone 1 and on the ground.
//! - [`gust_runs`]: a scenario with a `[wind.gust]` flown by each controller and execution, with
//!   and without a delay, recording every sample.

use crate::config::{ControllerKind, ControllerMode, Scenario};
use crate::delay_margin::{
    DelayMargin, DelayMarginError, LoopExecution, delay_margin, delayed_spectral_radius,
};
use crate::fleet_scenario::{FleetResult, FleetRunError, prepare_fleet, run_fleet_scenario};
use crate::practical::{CommSpec, Execution, Station, state_owner};
use serde::Serialize;

/// A controller and where it runs: one row of the robustness tables.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Variant {
    /// nash or lqr.
    pub kind: ControllerKind,
    /// Distributed or central.
    pub execution: Execution,
    /// The station of a central controller.
    pub station: Station,
}

impl Variant {
    /// The five variants of the tables: rolling Nash distributed (its default) and central on
    /// drone 1; the LQR central on drone 1 (its default), on the ground, and distributed.
    pub const ALL: [Variant; 5] = [
        Variant::new(
            ControllerKind::Nash,
            Execution::Distributed,
            Station::Drone1,
        ),
        Variant::new(ControllerKind::Nash, Execution::Central, Station::Drone1),
        Variant::new(ControllerKind::Lqr, Execution::Central, Station::Drone1),
        Variant::new(ControllerKind::Lqr, Execution::Central, Station::Ground),
        Variant::new(ControllerKind::Lqr, Execution::Distributed, Station::Drone1),
    ];

    const fn new(kind: ControllerKind, execution: Execution, station: Station) -> Self {
        Self {
            kind,
            execution,
            station,
        }
    }

    /// E.g. "nash distributed", "lqr central (ground)".
    pub fn label(&self) -> String {
        let kind = match self.kind {
            ControllerKind::Nash => "nash",
            ControllerKind::Lqr => "lqr",
        };
        match self.execution {
            Execution::Distributed => format!("{kind} distributed"),
            Execution::Central => format!("{kind} central ({})", self.station.name()),
        }
    }

    fn loop_execution(&self) -> LoopExecution {
        match self.execution {
            Execution::Distributed => LoopExecution::Distributed,
            Execution::Central => LoopExecution::Central(self.station),
        }
    }

    /// `scenario` with this controller and execution.
    pub fn apply(&self, scenario: &Scenario) -> Scenario {
        let mut s = scenario.clone();
        s.controller.kind = self.kind;
        s.controller.execution = Some(self.execution);
        s.controller.station = self.station;
        s
    }
}

/// The linear delay margin of one variant.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LinearMarginRow {
    /// The scenario's name (its design).
    pub scenario: String,
    /// Drones N.
    pub drones: usize,
    /// The variant.
    pub variant: Variant,
    /// Its label.
    pub label: String,
    /// Spectral radii and the margin.
    pub margin: DelayMargin,
}

/// Why a robustness table could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RobustnessError {
    /// The scenario or its design failed.
    #[error(transparent)]
    Run(#[from] FleetRunError),
    /// The delay-augmented loop failed.
    #[error("linear delay margin of {label}: {error}")]
    Margin {
        /// The variant.
        label: String,
        /// The error.
        error: DelayMarginError,
    },
}

/// The loop of `v` on the design `d`: its gain, the state and input owners.
fn loop_of(
    d: &crate::fleet_design::FleetGains,
    v: Variant,
) -> (&nalgebra::DMatrix<f64>, Vec<usize>, Vec<usize>) {
    let layout = d.fleet.layout();
    let gain = match v.kind {
        ControllerKind::Nash => &d.nash_drone_order,
        ControllerKind::Lqr => &d.lqr,
    };
    let input_owner: Vec<usize> = (0..layout.nu()).map(|r| r / 4).collect();
    (gain, state_owner(&layout), input_owner)
}

/// The linear delay margin of `v` on the design `d` for delays 0..=`max_delay`.
fn margin_on(
    d: &crate::fleet_design::FleetGains,
    v: Variant,
    max_delay: usize,
) -> Result<DelayMargin, RobustnessError> {
    let (gain, owner, input_owner) = loop_of(d, v);
    delay_margin(
        &d.discrete.a_d,
        &d.discrete.b_ud,
        gain,
        &owner,
        &input_owner,
        v.loop_execution(),
        max_delay,
    )
    .map_err(|error| RobustnessError::Margin {
        label: v.label(),
        error,
    })
}

/// The linear delay margins of every [`Variant`] of `scenario`'s design with `drones` drones, for
/// delays 0..=`max_delay` samples (at most [`crate::delay_margin::MAX_MARGIN_DELAY`]).
///
/// # Errors
/// [`RobustnessError`].
pub fn linear_margins(
    scenario: &Scenario,
    drones: usize,
    max_delay: usize,
) -> Result<Vec<LinearMarginRow>, RobustnessError> {
    let files = scenario.load_files().map_err(FleetRunError::from)?;
    let setup = prepare_fleet(scenario, &files, drones, &[])?;
    Variant::ALL
        .iter()
        .map(|&v| {
            Ok(LinearMarginRow {
                scenario: scenario.name.clone(),
                drones,
                variant: v,
                label: v.label(),
                margin: margin_on(&setup.design, v, max_delay)?,
            })
        })
        .collect()
}

/// The design `scenario`'s own run makes: its drone count (2 for a two-drone scenario) and
/// coalitions.
fn own_design(scenario: &Scenario) -> Result<crate::fleet_design::FleetGains, RobustnessError> {
    let drones = crate::fleet_scenario::fleet_drones(scenario).unwrap_or(2);
    let files = scenario.load_files().map_err(FleetRunError::from)?;
    Ok(prepare_fleet(scenario, &files, drones, &scenario.controller.coalitions)?.design)
}

/// `scenario`'s own controller and station, executed as `execution`.
fn own_variant(scenario: &Scenario, execution: Execution) -> Variant {
    let c = &scenario.controller;
    Variant::new(c.kind, execution, c.station)
}

/// The linear delay margin of `scenario`'s own controller and execution (`controller.kind`,
/// `controller.execution`, `controller.station`) on its design, with its drone count (2 for a
/// two-drone scenario), for delays 0..=`max_delay` samples and no loss.
///
/// # Errors
/// [`RobustnessError`].
pub fn linear_margin_of(
    scenario: &Scenario,
    max_delay: usize,
) -> Result<DelayMargin, RobustnessError> {
    let v = own_variant(scenario, scenario.controller.execution());
    margin_on(&own_design(scenario)?, v, max_delay)
}

/// For each of `executions`, the first delay in 0..=`max_delay` (at most
/// [`crate::delay_margin::MAX_MARGIN_DELAY`]) at which the delay-augmented linear closed loop of
/// `scenario`'s own controller and station so executed is unstable (spectral radius >= 1), with
/// that radius; `None` when it is stable at every one. One design for all of them; unlike
/// [`linear_margin_of`] each stops at its first unstable delay, so a large `max_delay` costs only
/// the delays up to the failure.
///
/// # Errors
/// [`RobustnessError`].
pub fn first_unstable_delays(
    scenario: &Scenario,
    executions: &[Execution],
    max_delay: usize,
) -> Result<Vec<Option<(usize, f64)>>, RobustnessError> {
    let design = own_design(scenario)?;
    let d = &design.discrete;
    let first = |v: Variant| -> Result<Option<(usize, f64)>, RobustnessError> {
        let (gain, owner, input_owner) = loop_of(&design, v);
        for delay in 0..=max_delay.min(crate::delay_margin::MAX_MARGIN_DELAY) {
            let radius = delayed_spectral_radius(
                &d.a_d,
                &d.b_ud,
                gain,
                &owner,
                &input_owner,
                v.loop_execution(),
                delay,
            )
            .map_err(|error| RobustnessError::Margin {
                label: v.label(),
                error,
            })?;
            if radius >= 1.0 || radius.is_nan() {
                return Ok(Some((delay, radius)));
            }
        }
        Ok(None)
    };
    executions
        .iter()
        .map(|&e| first(own_variant(scenario, e)))
        .collect()
}

/// The margins as Markdown: one line per row, the margin and the radius at a few delays.
pub fn linear_margins_markdown(rows: &[LinearMarginRow], at: &[usize]) -> String {
    use std::fmt::Write as _;
    let mut s = String::from("| N | controller, execution | linear delay margin (samples) |");
    for d in at {
        let _ = write!(s, " rho at d = {d} |");
    }
    s.push_str("\n|---|---|---|");
    for _ in at {
        s.push_str("---|");
    }
    s.push('\n');
    for r in rows {
        let max = r.margin.radius.len().saturating_sub(1);
        let margin = match r.margin.margin {
            None => "unstable at d = 0".to_string(),
            Some(m) if m == max => format!(">= {m}"),
            Some(m) => format!("{m} (unstable at d = {})", m + 1),
        };
        let _ = write!(s, "| {} | {} | {margin} |", r.drones, r.label);
        for &d in at {
            match r.margin.radius.get(d) {
                Some(rho) => {
                    let _ = write!(s, " {rho:.5} |");
                }
                None => s.push_str(" |"),
            }
        }
        s.push('\n');
    }
    s
}

/// One gust run.
#[derive(Clone, Debug)]
pub struct GustRun {
    /// E.g. "nash distributed, d = 0".
    pub label: String,
    /// The delay (samples).
    pub delay: usize,
    /// The run, every sample recorded.
    pub result: FleetResult,
}

/// `scenario` (which should have a `[wind.gust]`) flown in `cached` mode by rolling Nash
/// (distributed) and the LQR (central on drone 1, and distributed) at each delay of `delays`.
///
/// # Errors
/// [`RobustnessError`].
pub fn gust_runs(scenario: &Scenario, delays: &[usize]) -> Result<Vec<GustRun>, RobustnessError> {
    let files = scenario.load_files().map_err(FleetRunError::from)?;
    let mut out = Vec::new();
    for &delay in delays {
        for v in [Variant::ALL[0], Variant::ALL[2], Variant::ALL[4]] {
            let mut s = v.apply(scenario);
            s.controller.mode = ControllerMode::Cached;
            s.communication = Some(CommSpec {
                delay_samples: delay,
                ..s.communication.clone().unwrap_or_default()
            });
            let result = run_fleet_scenario(&s, &files)?;
            out.push(GustRun {
                label: format!("{}, d = {delay}", v.label()),
                delay,
                result,
            });
        }
    }
    Ok(out)
}

/// The linear delay margins of `paper`'s design with each drone count of `fleets` and every
/// [`Variant`] (in that order, the rows of [`linear_margins`]), one variant at a time: `step`
/// is called with a description after each (for progress lines).
///
/// # Errors
/// [`RobustnessError`].
pub fn linear_margin_table(
    paper: &Scenario,
    fleets: &[usize],
    max_delay: usize,
    mut step: impl FnMut(String),
) -> Result<Vec<LinearMarginRow>, RobustnessError> {
    let mut rows = Vec::new();
    for &drones in fleets {
        let mut fleet = paper.clone();
        fleet.drones = Some(drones);
        for v in Variant::ALL {
            let margin = linear_margin_of(&v.apply(&fleet), max_delay)?;
            step(format!(
                "linear delay margin of {drones} drones, {}, delays 0..={max_delay},",
                v.label()
            ));
            rows.push(LinearMarginRow {
                scenario: paper.name.clone(),
                drones,
                variant: v,
                label: v.label(),
                margin,
            });
        }
    }
    Ok(rows)
}

/// The gust runs' metrics, one line ended by a newline each: label, position, swing and
/// formation RMSE, minimum tension and the run's flags (`ok` for a clean run).
pub fn gust_response_text(runs: &[GustRun]) -> String {
    let mut out = String::new();
    for r in runs {
        let m = &r.result.run.metrics;
        let flags = crate::fleet_scenario::flags_text(&m.flags).unwrap_or_else(|| "ok".into());
        out += &format!(
            "  {:<32} pos_rmse_m {:.4}  swing_rmse_deg {:.3}  formation_rmse_m {:.4}  min tension {:.3} N  {flags}\n",
            r.label, m.pos_rmse_m, m.swing_rmse_deg, m.formation_rmse_m, m.min_tension_n
        );
    }
    out
}
