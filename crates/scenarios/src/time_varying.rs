//! The time-varying comparison of docs/time-varying.md (`cargo xtask time-varying`): one N-drone
//! scenario whose plant has a schedule (the payload mass, the formation angle or both), run for
//! every combination of what the design is told (the schedule known, `schedule.design =
//! "plant"`, or unknown, `"none"`), the controller (rolling Nash, LQR) and its adaptation
//! (`fixed`, `frozen`, `ltv`): 12 runs of [`run_fleet_scenario`], in the order of the table.
//!
//! Each [`TimeVaryingRow`] keeps the run's metrics and control-call times and, for the figures of
//! the transient (`rollnash_viz::figures::payload_pickup` and `turning_star`), Drone 1's
//! position error norm, the formation error and the plant's payload mass and formation angle at
//! every sample.
//!
//! What this module does not do: run seeds or spreads (one run per row, the scenario's own noise
//! seed), or draw the figures.

use crate::config::{Adaptation, ControllerKind, Scenario};
use crate::error::ScenarioError;
use crate::fleet_scenario::{FleetResult, FleetRunError, flags_text, run_fleet_scenario};
use crate::fleet_sim::FleetRun;
use crate::schedule::{DesignSchedule, Schedule, ScheduleSet};
use rollnash_model::Fleet;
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
    /// The formation error (m) at each sample: the norm, over the followers j = 2..N together, of
    /// (Drone j's position - Drone 1's) - the reference's offset of Drone j (the design trim's,
    /// or the turned formation's at alpha_F(t_j)); its mean square over the samples and the
    /// N - 1 followers is `formation_rmse_m`'s square.
    pub formation_error_m: Vec<f64>,
    /// The plant's payload mass m_P(t_j) (kg) at each sample: the mass the plant was simulated
    /// with over the period starting at t_j. Empty without a payload schedule.
    pub plant_payload_kg: Vec<f64>,
    /// The plant's formation angle alpha_F(t_j) (deg) at each sample: the formation the reference
    /// asks for. Empty without a formation-angle schedule.
    pub plant_alpha_f_deg: Vec<f64>,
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
    /// The row of `result`, a run of the scenario with the plant's schedules `plant` (None: the
    /// plant does not change), the design told `schedule` of them and the controller's
    /// `adaptation`. `design` is the design model in the run's coordinates (the scenario's
    /// `alpha_f_deg`): the reference's formation offsets are its drone positions at the recorded
    /// reference state.
    ///
    /// # Errors
    /// A trajectory whose drone count or state length is not `design`'s.
    pub fn from_result(
        schedule: Knowledge,
        adaptation: Adaptation,
        plant: Option<&ScheduleSet>,
        design: &Fleet,
        result: FleetResult,
    ) -> Result<Self, FleetRunError> {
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
        // The drones' positions are the recorded ones (payload first, then Drone 1..N); the
        // reference's are the design model's at x_ref[j], as the run's offsets are.
        let n = tr.drones;
        let mut q = vec![0.0; nx / 2];
        let mut reference = vec![[0.0; 3]; n];
        let mut formation_error_m = Vec::with_capacity(tr.len());
        for j in 0..tr.len() {
            for (i, v) in q.iter_mut().enumerate() {
                *v = tr.x_ref[j * nx + 2 * i];
            }
            design.positions_into(&q, &mut reference)?;
            let bodies = &tr.bodies[j * (n + 1) + 1..(j + 1) * (n + 1)];
            let mut s: f64 = 0.0;
            for k in 1..n {
                for i in 0..3 {
                    let d = (bodies[k][i] - bodies[0][i]) - (reference[k][i] - reference[0][i]);
                    s += d * d;
                }
            }
            formation_error_m.push(s.sqrt());
        }
        // The plant samples its schedules at t_j as the run does (`crate::realize`); without one
        // it keeps its parameters' value, which a figure does not mark.
        let sampled = |s: Option<&Schedule>| match s {
            Some(s) => (0..tr.len()).map(|j| s.at(tr.time(j))).collect(),
            None => Vec::new(),
        };
        let transient = Transient {
            f_s: tr.f_s,
            leader_error_m,
            formation_error_m,
            plant_payload_kg: sampled(plant.and_then(|p| p.payload_kg.as_ref())),
            plant_alpha_f_deg: sampled(plant.and_then(|p| p.alpha_f_deg.as_ref())),
        };
        Ok(Self {
            scenario: result.scenario,
            schedule,
            controller: result.controller,
            adaptation,
            players: result.players,
            spectral_radius: result.spectral_radius,
            run: result.run,
            transient,
        })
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

/// Why a time-varying study's scenario file cannot be run ([`load_study`]).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StudyLoadError {
    /// The scenario file or one of its CSV files cannot be read or is invalid.
    #[error("loading {}", path.display())]
    Load {
        /// The scenario file.
        path: std::path::PathBuf,
        /// What is wrong.
        #[source]
        source: ScenarioError,
    },
    /// The scenario is not a time-varying one ([`schedule_variants`]).
    #[error("{}: not a time-varying scenario", path.display())]
    NotTimeVarying {
        /// The scenario file.
        path: std::path::PathBuf,
        /// Why.
        #[source]
        source: Box<FleetRunError>,
    },
}

/// The scenario of the file `path` checked for [`schedule_table`] before any run: it loads, every
/// variant validates ([`schedule_variants`]), and its CSV files load.
///
/// # Errors
/// [`StudyLoadError`], naming the file.
pub fn load_study(path: &std::path::Path) -> Result<Scenario, StudyLoadError> {
    let load = |source| StudyLoadError::Load {
        path: path.to_path_buf(),
        source,
    };
    let scenario = Scenario::from_path(path).map_err(load)?;
    schedule_variants(&scenario).map_err(|source| StudyLoadError::NotTimeVarying {
        path: path.to_path_buf(),
        source: Box::new(source),
    })?;
    scenario.check_files().map_err(load)?;
    Ok(scenario)
}

/// The 12 variants of `scenario` that [`schedule_table`] runs, each validated, with what they
/// are.
///
/// # Errors
/// [`FleetRunError::NotFleet`] for a scenario without `drones` (the two-drone pipeline has no
/// schedules); [`FleetRunError::Scenario`] naming `schedule.plant` when the plant has neither a
/// payload-mass nor a formation-angle schedule, or the field a variant fails on (e.g.
/// `controller.adaptation` with reference preview).
pub fn schedule_variants(
    scenario: &Scenario,
) -> Result<Vec<(Knowledge, Adaptation, Scenario)>, FleetRunError> {
    if scenario.fleet_drone_count().is_none() {
        return Err(FleetRunError::NotFleet {
            scenario: scenario.name.clone(),
        });
    }
    let plant = scenario.schedule.as_ref().map(|s| &s.plant);
    if plant.is_none_or(|p| p.payload_kg.is_none() && p.alpha_f_deg.is_none()) {
        return Err(FleetRunError::Scenario(ScenarioError::InvalidField {
            field: "schedule.plant".into(),
            value: "(no payload_kg or alpha_f_deg)".into(),
            reason: "the time-varying table needs a plant schedule, e.g. payload_kg = [[0.0, \
                     0.2], [5.0, 0.2], [5.0, 0.35]] or alpha_f_deg = [[0.0, 0.0], [5.0, 90.0]] in \
                     [schedule.plant]"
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

/// Runs `scenario` (an N-drone scenario whose plant has a payload-mass or formation-angle
/// schedule) for the schedule known and unknown to the design, rolling Nash and LQR, each with
/// `fixed`, `frozen` and `ltv`: 12 runs, one after the other (so that the control-call times are
/// not measured against each other), in the order of docs/time-varying.md's table. Everything
/// else (horizon, mode, coalitions, weights, disturbance) is the scenario's.
///
/// # Errors
/// What [`schedule_variants`] refuses, the scenario's CSV files and design model, then the first
/// [`run_fleet_scenario`] error. A flagged run (slack cable, divergence) is a row, not an error.
pub fn schedule_table(scenario: &Scenario) -> Result<Vec<TimeVaryingRow>, FleetRunError> {
    let variants = schedule_variants(scenario)?;
    let files = scenario.load_files()?;
    let plant = scenario.schedule.as_ref().map(|s| &s.plant);
    let design = design_model(scenario)?;
    variants
        .into_iter()
        .map(|(knowledge, adaptation, s)| {
            let result = run_fleet_scenario(&s, &files)?;
            TimeVaryingRow::from_result(knowledge, adaptation, plant, &design, result)
        })
        .collect()
}

/// The design model of an N-drone `scenario` in its runs' coordinates (at its `alpha_f_deg`),
/// for [`TimeVaryingRow::from_result`]. Its payload mass is the `[design]` one: the drones'
/// positions do not depend on it.
///
/// # Errors
/// [`FleetRunError::NotFleet`] without `drones`; the design's parameters or model failing.
pub fn design_model(scenario: &Scenario) -> Result<Fleet, FleetRunError> {
    let drones = scenario
        .fleet_drone_count()
        .ok_or_else(|| FleetRunError::NotFleet {
            scenario: scenario.name.clone(),
        })?;
    Ok(Fleet::new(
        scenario.design_fleet(drones)?,
        scenario.alpha_f_rad(),
    )?)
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

/// The one-line flag of a time-varying table (of the scenario file `file`) whose runs went slack,
/// diverged or did not complete (naming each by schedule, controller and adaptation, with its
/// flags), `None` when every run is clean.
pub fn time_varying_flag(rows: &[TimeVaryingRow], file: &std::path::Path) -> Option<String> {
    let flagged: Vec<String> = rows
        .iter()
        .filter(|r| !r.run.metrics.flags.ok())
        .map(|r| {
            format!(
                "{} {} {} ({})",
                r.schedule.name(),
                r.controller,
                r.adaptation.name(),
                row_flags(&r.run).unwrap_or_default()
            )
        })
        .collect();
    (!flagged.is_empty()).then(|| {
        format!(
            "{} of {} runs of {} went slack, diverged or did not complete: {}",
            flagged.len(),
            rows.len(),
            file.display(),
            flagged.join(", ")
        )
    })
}

/// Whether the plant's schedule turns the formation (an alpha_F schedule): the time-varying
/// table's figure is then the turning star's, else the payload pickup's.
pub fn turns_formation(scenario: &Scenario) -> bool {
    (scenario.schedule.as_ref()).is_some_and(|s| s.plant.alpha_f_deg.is_some())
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
                constraints: None,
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
        let e = schedule_variants(&hover("")).unwrap_err().to_string();
        assert!(e.contains("`schedule.plant`"), "{e}");
        let e = schedule_variants(&hover("[schedule]\ndesign = \"plant\"\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("`schedule.plant`"), "{e}");
        let mut two = hover("");
        two.drones = None;
        let e = schedule_variants(&two).unwrap_err().to_string();
        assert!(e.contains("`drones`"), "{e}");
        let own = hover(
            "[schedule]\ndesign = \"own\"\n[schedule.plant]\npayload_kg = [[0.0, 0.2]]\n\
             [schedule.design_own]\npayload_kg = [[0.0, 0.3]]\n",
        );
        let v = schedule_variants(&own).unwrap();
        assert_eq!(v.len(), 12);
        for (k, a, s) in &v {
            let spec = s.schedule.as_ref().unwrap();
            assert_eq!(spec.design, k.design());
            assert!(spec.design_own.is_none());
            assert_eq!(s.controller.adaptation, *a);
        }
        let turn = hover("[schedule.plant]\nalpha_f_deg = [[0.0, 0.0], [1.0, 90.0]]\n");
        assert_eq!(schedule_variants(&turn).unwrap().len(), 12);
    }

    /// sqrt of the mean square of `e` over its samples and `followers`.
    fn rms(e: &[f64], followers: usize) -> f64 {
        (e.iter().map(|e| e * e).sum::<f64>() / (e.len() * followers) as f64).sqrt()
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1e-12)
    }

    #[test]
    fn a_row_keeps_the_leader_error_and_the_plant_mass() {
        let s = hover("[schedule.plant]\npayload_kg = [[0.0, 0.2], [0.1, 0.2], [0.1, 0.25]]\n");
        let rows = schedule_table(&s).unwrap();
        assert_eq!(rows.len(), 12);
        for r in &rows {
            let t = &r.transient;
            assert_eq!(t.leader_error_m.len(), 10);
            assert_eq!(t.plant_payload_kg[..5], [0.2; 5]);
            assert_eq!(t.plant_payload_kg[5..], [0.25; 5]);
            assert!(t.plant_alpha_f_deg.is_empty());
            // The error norms' mean squares are pos_rmse_m's and formation_rmse_m's.
            let m = &r.run.metrics;
            let rmse = rms(&t.leader_error_m, 1);
            assert!(close(rmse, m.pos_rmse_m), "{rmse} {}", m.pos_rmse_m);
            assert_eq!(t.formation_error_m.len(), 10);
            let f = rms(&t.formation_error_m, 1);
            assert!(
                (f - m.formation_rmse_m).abs() <= 1e-9 * m.formation_rmse_m.max(1e-9),
                "{f} {}",
                m.formation_rmse_m
            );
        }
    }

    #[test]
    fn a_row_of_a_turn_keeps_the_formation_error_and_the_angle() {
        // Three drones (two followers), a quick turn while hovering: the reference's offsets
        // turn with alpha_F, so the formation error grows while the drones lag the turn.
        let mut s =
            hover("[schedule.plant]\nalpha_f_deg = [[0.0, 0.0], [0.04, 0.0], [0.16, 30.0]]\n");
        s.drones = Some(3);
        s.validate().unwrap();
        let v = schedule_variants(&s).unwrap();
        let files = s.load_files().unwrap();
        let design = design_model(&s).unwrap();
        let plant = s.schedule.as_ref().map(|p| &p.plant);
        // One row of each controller is enough here (the 12 are the xtask test's).
        for (k, a, variant) in v.into_iter().filter(|(_, a, _)| *a == Adaptation::Ltv) {
            let result = run_fleet_scenario(&variant, &files).unwrap();
            let r = TimeVaryingRow::from_result(k, a, plant, &design, result).unwrap();
            let t = &r.transient;
            assert_eq!(t.formation_error_m.len(), 10);
            assert!(t.plant_payload_kg.is_empty());
            assert_eq!(t.plant_alpha_f_deg[..3], [0.0; 3]);
            assert!((t.plant_alpha_f_deg[5] - 15.0).abs() < 1e-12);
            assert_eq!(t.plant_alpha_f_deg[9], 30.0);
            let m = &r.run.metrics;
            let f = rms(&t.formation_error_m, 2);
            assert!(
                (f - m.formation_rmse_m).abs() <= 1e-9 * m.formation_rmse_m,
                "{k:?} {}: {f} {}",
                r.controller,
                m.formation_rmse_m
            );
            assert!(t.formation_error_m[9] > t.formation_error_m[0]);
        }
    }
}
