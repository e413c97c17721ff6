//! The paper's Table 2: both scenarios with the rolling Nash controller and the LQR baseline, the
//! paper's printed values beside them, and the comparison with a committed golden file that guards
//! the numbers in CI.
//!
//! The paper prints one Table 2 without saying which scenario it summarizes (its text introduces the
//! LQR comparison with scenario 2); we compute the metrics for both scenarios and show the paper's
//! values beside each.

use crate::builtin::{paper_scenario1, paper_scenario2};
use crate::config::{ControllerKind, ControllerMode, InformationStructure, Scenario};
use crate::controllers::{Design, DesignError, run_with};
use crate::metrics::{Metric, Metrics};
use crate::sim::{SimOptions, SimResult, SolveTimeStats};
use serde::{Deserialize, Serialize};

/// One metric of Table 2 as the paper prints it (its row label is [`Metric::description`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PaperValue {
    /// The metric.
    pub metric: Metric,
    /// The paper's rolling Nash value.
    pub nash: f64,
    /// The paper's LQR value.
    pub lqr: f64,
}

/// The paper's Table 2, row by row.
pub const PAPER_TABLE2: [PaperValue; 4] = [
    PaperValue {
        metric: Metric::PosRmse,
        nash: 0.12,
        lqr: 0.25,
    },
    PaperValue {
        metric: Metric::SwingRmse,
        nash: 3.5,
        lqr: 7.2,
    },
    PaperValue {
        metric: Metric::Effort,
        nash: 15.8,
        lqr: 14.5,
    },
    PaperValue {
        metric: Metric::FormationRmse,
        nash: 0.08,
        lqr: 0.18,
    },
];

/// The metrics guarded by the golden file, in table order: all of them.
pub const GUARDED_METRICS: &[Metric] = Metric::ALL;

/// One run of Table 2.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Table2Entry {
    /// Scenario name (`paper-scenario1`, `paper-scenario2`).
    pub scenario: String,
    /// Controller name (`nash`, `lqr`).
    pub controller: String,
    /// Spectral radius of the linear discrete closed loop of the design.
    pub spectral_radius: f64,
    /// The metrics and flags.
    pub metrics: Metrics,
    /// Control-call wall times (absent in the golden file: not deterministic).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solve_time: Option<SolveTimeStats>,
}

/// Table 2 as computed: every (scenario, controller) run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Table2 {
    /// What produced it (command and settings), for the reader of the JSON.
    pub produced_by: String,
    /// The rolling Nash controller's equilibrium (absent in JSON: open-loop, the paper's).
    #[serde(default, skip_serializing_if = "is_open_loop")]
    pub equilibrium: InformationStructure,
    /// The runs, scenario 1 then 2, Nash then LQR.
    pub entries: Vec<Table2Entry>,
}

fn is_open_loop(e: &InformationStructure) -> bool {
    *e == InformationStructure::OpenLoop
}

impl Table2 {
    /// The output name of the table's Nash controller: `nash` or `nash_feedback`.
    pub fn nash_controller(&self) -> &'static str {
        crate::config::nash_output_name(self.equilibrium)
    }

    /// The entry of a scenario and controller.
    pub fn entry(&self, scenario: &str, controller: &str) -> Option<&Table2Entry> {
        self.entries
            .iter()
            .find(|e| e.scenario == scenario && e.controller == controller)
    }

    /// The same table without wall-clock data (what the golden file holds).
    pub fn without_timing(&self) -> Self {
        let mut t = self.clone();
        for e in &mut t.entries {
            e.solve_time = None;
        }
        t
    }
}

/// The two paper scenarios with the given controller and Nash mode.
pub fn paper_scenarios() -> [Scenario; 2] {
    [paper_scenario1(), paper_scenario2()]
}

/// Runs one (scenario, controller) pair of Table 2.
pub fn run_entry(
    scenario: &Scenario,
    kind: ControllerKind,
    mode: ControllerMode,
    equilibrium: InformationStructure,
) -> Result<(Table2Entry, SimResult), DesignError> {
    let mut s = scenario.clone();
    s.controller.kind = kind;
    s.controller.mode = mode;
    if kind == ControllerKind::Nash {
        s.controller.equilibrium = equilibrium;
    }
    let design = Design::for_scenario(&s)?;
    let result = run_with(&s, &design, &SimOptions::default())?;
    let entry = Table2Entry {
        scenario: s.name.clone(),
        controller: result.controller.clone(),
        spectral_radius: design.spectral_radius,
        metrics: result.metrics.clone(),
        solve_time: Some(result.solve_time.clone()),
    };
    Ok((entry, result))
}

/// Relative difference used by the golden comparison: |a - b| / max(|a|, |b|, 1e-12).
pub fn relative_difference(a: f64, b: f64) -> f64 {
    if a == b {
        return 0.0;
    }
    (a - b).abs() / a.abs().max(b.abs()).max(1e-12)
}

/// Compares a computed table with the golden one: every guarded metric within `rel_tol`
/// (relative), the same runs, the same flags. Returns one line per mismatch (empty: equal).
pub fn compare_with_golden(got: &Table2, golden: &Table2, rel_tol: f64) -> Vec<String> {
    let mut out = Vec::new();
    if got.entries.len() != golden.entries.len() {
        out.push(format!(
            "{} runs computed, {} in the golden file",
            got.entries.len(),
            golden.entries.len()
        ));
    }
    for g in &golden.entries {
        let Some(e) = got.entry(&g.scenario, &g.controller) else {
            out.push(format!(
                "{} / {}: missing from the computed table",
                g.scenario, g.controller
            ));
            continue;
        };
        for &name in GUARDED_METRICS {
            let (a, b) = (name.value(&e.metrics), name.value(&g.metrics));
            let d = relative_difference(a, b);
            if d.is_nan() || d > rel_tol {
                out.push(format!(
                    "{} / {}: {name} = {a:.12e}, golden {b:.12e} (relative difference {d:.3e} > {rel_tol:e})",
                    g.scenario, g.controller
                ));
            }
        }
        let d = relative_difference(e.spectral_radius, g.spectral_radius);
        if d.is_nan() || d > rel_tol {
            out.push(format!(
                "{} / {}: spectral radius {:.12e}, golden {:.12e}",
                g.scenario, g.controller, e.spectral_radius, g.spectral_radius
            ));
        }
        if e.metrics.flags != g.metrics.flags {
            out.push(format!(
                "{} / {}: flags {:?}, golden {:?}",
                g.scenario, g.controller, e.metrics.flags, g.metrics.flags
            ));
        }
    }
    out
}

/// Runs the four Table 2 runs (scenario 1 and 2, rolling Nash then LQR) with the Nash solve `mode`;
/// `on_run` is called before each run with its label (for a progress display).
pub fn run_table2(
    mode: ControllerMode,
    equilibrium: InformationStructure,
    mut on_run: impl FnMut(&str),
) -> Result<(Table2, Vec<SimResult>), DesignError> {
    let mut entries = Vec::new();
    let mut results = Vec::new();
    for scenario in paper_scenarios() {
        for kind in [ControllerKind::Nash, ControllerKind::Lqr] {
            on_run(&format!("{} / {kind:?}", scenario.name));
            let (entry, result) = run_entry(&scenario, kind, mode, equilibrium)?;
            entries.push(entry);
            results.push(result);
        }
    }
    let mode_name = match mode {
        ControllerMode::Resolve => "resolve",
        ControllerMode::Cached => "cached",
    };
    Ok((
        Table2 {
            produced_by: format!(
                "cargo xtask reproduce-paper (rolling {}Nash in {mode_name} mode; conventions.md; nonlinear plant, RK4 with 20 sub-steps per period)",
                match equilibrium {
                    InformationStructure::OpenLoop => "",
                    InformationStructure::Feedback => "feedback ",
                }
            ),
            equilibrium,
            entries,
        },
        results,
    ))
}
