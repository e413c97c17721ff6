//! The payload-pickup comparison of docs/time-varying.md (`cargo xtask time-varying`): one N-drone
//! scenario with a payload-mass schedule, run for every combination of what the design is told
//! (the schedule known, `schedule.design = "plant"`, or unknown, `"none"`), the controller
//! (rolling Nash, LQR) and its adaptation (`fixed`, `frozen`, `ltv`): 12 runs of
//! [`run_fleet_scenario`], in the order of the table.
//!
//! Each [`TimeVaryingRow`] keeps the run's metrics and control-call times and, for the figure of
//! the transient (`rollnash_validate::figures::payload_pickup`), Drone 1's position error norm
//! and the plant's payload mass at every sample.
//!
//! What this module does not do: run seeds or spreads (one run per row, the scenario's own noise
//! seed), or draw the figure.

use crate::config::{Adaptation, ControllerKind, Scenario};
use crate::error::ScenarioError;
use crate::fleet_scenario::{FleetResult, FleetRunError, flags_text, run_fleet_scenario};
use crate::fleet_sim::FleetRun;
use crate::schedule::{DesignSchedule, Schedule};
use serde::Serialize;

/// What the design is told of the plant's schedule in a row.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Knowledge {
    /// `schedule.design = "plant"`: the design knows the plant's schedule.
    Known,
    /// `schedule.design = "none"`: the design stays at its `[design]` parameters.
    Unknown,
}

impl Knowledge {
    /// `"known"` or `"unknown"`, as in the table.
    pub fn name(self) -> &'static str {
        match self {
            Knowledge::Known => "known",
            Knowledge::Unknown => "unknown",
        }
    }

    fn design(self) -> DesignSchedule {
        match self {
            Knowledge::Known => DesignSchedule::Plant,
            Knowledge::Unknown => DesignSchedule::None,
        }
    }
}

/// The samples a figure of the transient needs, one entry per recorded control sample
/// j (t = j / f_s).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Transient {
    /// Control frequency f_s (Hz).
    pub f_s: f64,
    /// |Drone 1's position - its reference| (m) at each sample (x, y and z, as `pos_rmse_m`).
    pub leader_error_m: Vec<f64>,
    /// The plant's payload mass m_P(t_j) (kg) at each sample: the mass the plant was simulated
    /// with over the period starting at t_j.
    pub plant_payload_kg: Vec<f64>,
}

impl Transient {
    /// Time of sample j (s), j / f_s.
    pub fn time(&self, j: usize) -> f64 {
        j as f64 / self.f_s
    }
}

/// One run of the table: the schedule's knowledge, the controller and its adaptation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TimeVaryingRow {
    /// The scenario's name.
    pub scenario: String,
    /// Whether the design knows the plant's schedule.
    pub schedule: Knowledge,
    /// `"nash"` or `"lqr"`.
    pub controller: &'static str,
    /// How the controller follows the design's schedule.
    pub adaptation: Adaptation,
    /// The rolling Nash players (1-based drone lists); for the LQR the one centralized player.
    pub players: Vec<Vec<usize>>,
    /// Spectral radius of the linear closed loop designed at t = 0.
    pub spectral_radius: f64,
    /// The metrics, flags and control-call times.
    pub run: FleetRun,
    /// The samples of the figure (not in rows.json: `cargo xtask simulate` writes a run's
    /// trajectory).
    #[serde(skip)]
    pub transient: Transient,
}

impl TimeVaryingRow {
    /// The row of `result`, a run of the scenario with the plant's payload schedule
    /// `plant_payload` (None: the plant's mass does not change), the design told `schedule` of it
    /// and the controller's `adaptation`.
    pub fn from_result(
        schedule: Knowledge,
        adaptation: Adaptation,
        plant_payload: Option<&Schedule>,
        result: FleetResult,
    ) -> Self {
        let tr = &result.trajectory;
        // Every sample's state has the same length (n = 6 + 10N).
        let nx = if tr.is_empty() {
            0
        } else {
            tr.x.len() / tr.len()
        };
        let leader_error_m = (0..tr.len())
            .map(|j| {
                let (x, r) = (&tr.x[j * nx..], &tr.x_ref[j * nx..]);
                // Drone 1's position is the first three generalized coordinates, at even indices.
                [0, 2, 4]
                    .iter()
                    .map(|&i| (x[i] - r[i]) * (x[i] - r[i]))
                    .sum::<f64>()
                    .sqrt()
            })
            .collect();
        // The plant samples its schedule at t_j as the run does (`crate::realize`); without one it
        // keeps its parameters' mass, which a figure does not mark.
        let plant_payload_kg = match plant_payload {
            Some(s) => (0..tr.len()).map(|j| s.at(tr.time(j))).collect(),
            None => Vec::new(),
        };
        let transient = Transient {
            f_s: tr.f_s,
            leader_error_m,
            plant_payload_kg,
        };
        Self {
            scenario: result.scenario,
            schedule,
            controller: result.controller,
            adaptation,
            players: result.players,
            spectral_radius: result.spectral_radius,
            run: result.run,
            transient,
        }
    }
}

/// The schedules' knowledge, controllers and adaptations of the table, in its order.
fn cases() -> Vec<(Knowledge, ControllerKind, Adaptation)> {
    let mut cases = Vec::new();
    for knowledge in [Knowledge::Known, Knowledge::Unknown] {
        for kind in [ControllerKind::Nash, ControllerKind::Lqr] {
            for adaptation in [Adaptation::Fixed, Adaptation::Frozen, Adaptation::Ltv] {
                cases.push((knowledge, kind, adaptation));
            }
        }
    }
    cases
}

/// The 12 variants of `scenario` that [`pickup_table`] runs, each validated, with what they are.
///
/// # Errors
/// [`FleetRunError::NotFleet`] for a scenario without `drones` (the two-drone pipeline has no
/// schedules); [`FleetRunError::Scenario`] naming `schedule.plant.payload_kg` when the plant has
/// no payload-mass schedule, or the field a variant fails on (e.g. `controller.adaptation` with
/// reference preview).
pub fn pickup_variants(
    scenario: &Scenario,
) -> Result<Vec<(Knowledge, Adaptation, Scenario)>, FleetRunError> {
    if scenario.drone_count().is_none() {
        return Err(FleetRunError::NotFleet {
            scenario: scenario.name.clone(),
        });
    }
    if scenario
        .schedule
        .as_ref()
        .and_then(|s| s.plant.payload_kg.as_ref())
        .is_none()
    {
        return Err(FleetRunError::Scenario(ScenarioError::InvalidField {
            field: "schedule.plant.payload_kg".into(),
            value: "(absent)".into(),
            reason: "the time-varying table needs the plant's payload-mass schedule, e.g. \
                     payload_kg = [[0.0, 0.2], [5.0, 0.2], [5.0, 0.35]] in [schedule.plant]"
                .into(),
        }));
    }
    cases()
        .into_iter()
        .map(|(knowledge, kind, adaptation)| {
            let mut s = scenario.clone();
            s.controller.kind = kind;
            s.controller.adaptation = adaptation;
            if let Some(spec) = s.schedule.as_mut() {
                spec.design = knowledge.design();
                // Read only with design = "own", which no row uses: the file's own design schedule
                // is replaced by the plant's (known) or by none (unknown).
                spec.design_own = None;
            }
            s.validate()?;
            Ok((knowledge, adaptation, s))
        })
        .collect()
}

/// Runs `scenario` (an N-drone scenario whose plant has a payload-mass schedule) for the schedule
/// known and unknown to the design, rolling Nash and LQR, each with `fixed`, `frozen` and `ltv`:
/// 12 runs, one after the other (so that the control-call times are not measured against each
/// other), in the order of docs/time-varying.md's table. Everything else (horizon, mode,
/// coalitions, weights, disturbance) is the scenario's.
///
/// # Errors
/// What [`pickup_variants`] refuses, the scenario's CSV files, then the first
/// [`run_fleet_scenario`] error. A flagged run (slack cable, divergence) is a row, not an error.
pub fn pickup_table(scenario: &Scenario) -> Result<Vec<TimeVaryingRow>, FleetRunError> {
    let variants = pickup_variants(scenario)?;
    let files = scenario.load_files()?;
    let plant_payload = scenario
        .schedule
        .as_ref()
        .and_then(|s| s.plant.payload_kg.as_ref());
    variants
        .into_iter()
        .map(|(knowledge, adaptation, s)| {
            let result = run_fleet_scenario(&s, &files)?;
            Ok(TimeVaryingRow::from_result(
                knowledge,
                adaptation,
                plant_payload,
                result,
            ))
        })
        .collect()
}

/// What the flags column of a row says: the slack, divergence and controller flags, or the
/// early stop, or None for a clean run.
pub fn row_flags(run: &FleetRun) -> Option<String> {
    let f = &run.metrics.flags;
    flags_text(f).or_else(|| (!f.completed).then(|| format!("stopped after {} samples", f.samples)))
}

/// The table of docs/time-varying.md: one line per row with its metrics, flags and the
/// control call's p99 wall time (ms).
pub fn time_varying_markdown(rows: &[TimeVaryingRow]) -> String {
    use std::fmt::Write as _;
    let mut s = String::from(
        "| schedule | controller | adaptation | pos_rmse_m | swing_rmse_deg | formation_rmse_m | effort_delta | min tension (N) | flags | control p99 (ms) |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let m = &r.run.metrics;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.4} | {:.3} | {:.4} | {:.4} | {:.3} | {} | {:.2} |",
            r.schedule.name(),
            r.controller,
            r.adaptation.name(),
            m.pos_rmse_m,
            m.swing_rmse_deg,
            m.formation_rmse_m,
            m.effort_delta,
            m.min_tension_n,
            row_flags(&r.run).unwrap_or_else(|| "ok".to_string()),
            r.run.solve_time.p99_s * 1e3,
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::Metrics;
    use crate::sim::SolveTimeStats;
    use crate::trajectory::{Flags, SlackFlag};

    fn row(
        schedule: Knowledge,
        controller: &'static str,
        adaptation: Adaptation,
    ) -> TimeVaryingRow {
        TimeVaryingRow {
            scenario: "t".into(),
            schedule,
            controller,
            adaptation,
            players: vec![vec![1], vec![2]],
            spectral_radius: 0.9,
            run: FleetRun {
                drones: 2,
                metrics: Metrics {
                    pos_rmse_m: 0.18654,
                    swing_rmse_deg: 10.1066,
                    effort: 20.0,
                    effort_delta: 1.06384,
                    formation_rmse_m: 0.25271,
                    min_tension_n: 1.2594,
                    max_tension_n: 3.0,
                    flags: Flags {
                        completed: true,
                        samples: 1750,
                        ..Flags::default()
                    },
                },
                solve_time: SolveTimeStats {
                    count: 1750,
                    median_s: 1e-4,
                    p99_s: 1.0234e-3,
                    max_s: 2e-3,
                    budget_s: 0.02,
                    over_budget: 0,
                },
                leader_path: vec![],
                reference_path: vec![],
            },
            transient: Transient::default(),
        }
    }

    #[test]
    fn markdown_has_the_documented_layout() {
        let mut slack = row(Knowledge::Unknown, "lqr", Adaptation::Ltv);
        slack.run.metrics.flags.slack = Some(SlackFlag {
            first_t_s: 5.5,
            first_sample: 275,
            first_cable: 2,
            count: 3,
        });
        let mut stopped = row(Knowledge::Known, "nash", Adaptation::Frozen);
        stopped.run.metrics.flags.completed = false;
        stopped.run.metrics.flags.samples = 12;
        let md = time_varying_markdown(&[
            row(Knowledge::Known, "nash", Adaptation::Fixed),
            slack,
            stopped,
        ]);
        let lines: Vec<&str> = md.lines().collect();
        assert_eq!(
            lines,
            [
                "| schedule | controller | adaptation | pos_rmse_m | swing_rmse_deg | formation_rmse_m | effort_delta | min tension (N) | flags | control p99 (ms) |",
                "|---|---|---|---|---|---|---|---|---|---|",
                "| known | nash | fixed | 0.1865 | 10.107 | 0.2527 | 1.0638 | 1.259 | ok | 1.02 |",
                "| unknown | lqr | ltv | 0.1865 | 10.107 | 0.2527 | 1.0638 | 1.259 | slack: cable 2 first at t = 5.50 s, 3 samples | 1.02 |",
                "| known | nash | frozen | 0.1865 | 10.107 | 0.2527 | 1.0638 | 1.259 | stopped after 12 samples | 1.02 |",
            ]
        );
        assert!(md.ends_with('\n'));
        assert_eq!(
            time_varying_markdown(&[]).lines().count(),
            2,
            "no rows: the header only"
        );
    }

    #[test]
    fn the_cases_are_the_table_order() {
        let names: Vec<String> = cases()
            .iter()
            .map(|(k, c, a)| format!("{} {:?} {}", k.name(), c, a.name()))
            .collect();
        assert_eq!(names.len(), 12);
        assert_eq!(names[0], "known Nash fixed");
        assert_eq!(names[5], "known Lqr ltv");
        assert_eq!(names[6], "unknown Nash fixed");
        assert_eq!(names[11], "unknown Lqr ltv");
    }

    fn hover(schedule: &str) -> Scenario {
        let text = format!(
            "name = \"t\"\ndrones = 2\nduration_s = 0.2\n[reference]\nkind = \"hover\"\n\
             [disturbance]\nkind = \"none\"\n{schedule}"
        );
        Scenario::from_toml_str(&text, None).unwrap()
    }

    #[test]
    fn variants_refuse_what_the_table_cannot_run() {
        let e = pickup_variants(&hover("")).unwrap_err().to_string();
        assert!(e.contains("`schedule.plant.payload_kg`"), "{e}");
        let mut two = hover("");
        two.drones = None;
        let e = pickup_variants(&two).unwrap_err().to_string();
        assert!(e.contains("`drones`"), "{e}");
        let own = hover(
            "[schedule]\ndesign = \"own\"\n[schedule.plant]\npayload_kg = [[0.0, 0.2]]\n\
             [schedule.design_own]\npayload_kg = [[0.0, 0.3]]\n",
        );
        let v = pickup_variants(&own).unwrap();
        assert_eq!(v.len(), 12);
        for (k, a, s) in &v {
            let spec = s.schedule.as_ref().unwrap();
            assert_eq!(spec.design, k.design());
            assert!(spec.design_own.is_none());
            assert_eq!(s.controller.adaptation, *a);
        }
    }

    #[test]
    fn a_row_keeps_the_leader_error_and_the_plant_mass() {
        let s = hover("[schedule.plant]\npayload_kg = [[0.0, 0.2], [0.1, 0.2], [0.1, 0.25]]\n");
        let rows = pickup_table(&s).unwrap();
        assert_eq!(rows.len(), 12);
        for r in &rows {
            let t = &r.transient;
            assert_eq!(t.leader_error_m.len(), 10);
            assert_eq!(t.plant_payload_kg[..5], [0.2; 5]);
            assert_eq!(t.plant_payload_kg[5..], [0.25; 5]);
            // The error norm's mean square is pos_rmse_m's.
            let ms = t.leader_error_m.iter().map(|e| e * e).sum::<f64>() / 10.0;
            let rmse = r.run.metrics.pos_rmse_m;
            assert!(
                (ms.sqrt() - rmse).abs() <= 1e-12 * rmse.max(1e-12),
                "{ms} {rmse}"
            );
        }
    }
}
