//! Turning a [`Scenario`] into the sampled arrays a closed-loop run reads.
//!
//! - Start state x[0]: the **plant's** trim (at rest), with Drone 1 placed at `start.position_m`.
//! - Reference x_ref[j], j = 0..M-1+N: the **design** trim (what the controller regulates to) with
//!   Drone 1's position and velocity replaced by the reference path; entries j >= M repeat x_ref[M-1]
//!   so that a preview controller can read a full horizon window at every sample.
//! - Disturbance w[j], j = 0..M-1.
//!
//! With `rotate_with_formation` (default) and alpha_F != 0, the path and the disturbance direction
//! are rotated by Rz(alpha_F) about Drone 1's start position p0: r(t) = p0 + Rz(alpha_F)(r_S(t) - p0)
//! and w = Rz(alpha_F) w_S, where r_S and w_S are the scenario as written (the pentagram is written
//! so that r_S(0) = p0). A CSV disturbance is rotated the same way.

use crate::config::{DisturbanceSpec, ReferenceSpec, Scenario};
use crate::disturbance::generated_scalar;
use crate::error::ScenarioError;
use crate::inputs::ScenarioFiles;
use crate::reference::{circle_sample, pentagram_sample, pentagram_vertex, rz};
use rollnash_linearize::{Trim, trim};
use rollnash_model::index::{X1, Y1, Z1, pos, vel};
use rollnash_model::{Model, NU, NW, NX, split_state};
use serde::{Deserialize, Serialize};

/// The design-side quantities the metrics and figures compare against.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DesignReference {
    /// Design trim state x_eq (Drone 1 at the origin).
    pub x_trim: [f64; NX],
    /// Design trim input u_eq.
    pub u_eq: [f64; NU],
    /// Payload position relative to Drone 1 at the design trim, xi_P - xi_Q1 (m).
    pub payload_offset: [f64; 3],
    /// Drone 2 relative to Drone 1 at the design trim, d_trim = xi_Q2 - xi_Q1 (m).
    pub drone2_offset: [f64; 3],
}

/// Drone 1's reference at one sample: position (m) and velocity (m/s), ground frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LeaderReference {
    /// Position (m).
    pub position_m: [f64; 3],
    /// Velocity (m/s).
    pub velocity_m_s: [f64; 3],
}

/// What a scenario says independently of any model: Drone 1's start position, its reference at
/// every sample j = 0..M-1+N (entries j >= M repeat sample M-1), and the disturbance w[j],
/// j = 0..M-1, all rotated with the formation as the module docs say. Both the two-drone
/// [`Realization`] and the N-drone runs are built from it.
#[derive(Clone, Debug, PartialEq)]
pub struct LeaderSamples {
    /// Control frequency f_s (Hz).
    pub f_s: f64,
    /// Number of control samples M.
    pub samples: usize,
    /// Horizon N the reference is padded by.
    pub horizon: usize,
    /// Drone 1's start position (m).
    pub start_m: [f64; 3],
    /// Drone 1's reference, j = 0..M-1+N.
    pub refs: Vec<LeaderReference>,
    /// Disturbance w[j] = [FxP, FyP, FzP] (N), j = 0..M-1.
    pub w: Vec<[f64; NW]>,
    /// The plant's payload mass m_P(t_j) (kg), j = 0..M-1, when the scenario schedules it.
    pub plant_payload_kg: Option<Vec<f64>>,
    /// The formation the reference asks for at every sample, when the scenario schedules alpha_F
    /// (built from the design model by `fleet_scenario::prepare_fleet`; None from
    /// [`Scenario::leader_samples`]).
    pub formation: Option<std::sync::Arc<FormationReference>>,
}

/// A scenario sampled at f_s: everything a closed-loop run needs besides the plant and the controller.
#[derive(Clone, Debug, PartialEq)]
pub struct Realization {
    /// The scenario's name.
    pub name: String,
    /// Control frequency f_s (Hz).
    pub f_s: f64,
    /// Number of control samples M.
    pub samples: usize,
    /// Horizon N the reference is padded by.
    pub horizon: usize,
    /// Start state x[0].
    pub x0: [f64; NX],
    /// Reference states x_ref[j], j = 0..M-1+N.
    pub refs: Vec<[f64; NX]>,
    /// Disturbance w[j] = [FxP, FyP, FzP] (N), j = 0..M-1.
    pub w: Vec<[f64; NW]>,
    /// Design trim data for the metrics.
    pub design: DesignReference,
}

/// A scenario ready to run: its models, both trims and its realization.
///
/// The controller adapters design on `design_model` at `design_trim`; the closed loop simulates
/// `plant_model`.
#[derive(Clone, Debug)]
pub struct Prepared {
    /// The scenario.
    pub scenario: crate::config::Scenario,
    /// The model the controller is designed on (design parameters, alpha_F).
    pub design_model: Model,
    /// The simulated plant (plant parameters, alpha_F).
    pub plant_model: Model,
    /// Trim of the design model at the scenario's beta (x_eq, u_eq of the controller).
    pub design_trim: Trim,
    /// Trim of the plant model (the start state before Drone 1 is moved to the start position).
    pub plant_trim: Trim,
    /// The sampled start state, reference and disturbance.
    pub realization: Realization,
}

fn check_finite(which: &'static str, v: &[f64]) -> Result<(), ScenarioError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(ScenarioError::NonFiniteTrim {
            which,
            index,
            value: v[index],
        }),
        None => Ok(()),
    }
}

impl Scenario {
    /// Loads the scenario's files ([`Scenario::load_files`]) and prepares it
    /// ([`Scenario::prepare_with`]).
    pub fn prepare(&self) -> Result<Prepared, ScenarioError> {
        self.validate()?;
        self.prepare_with(&self.load_files()?)
    }

    /// Builds both models, trims them at the scenario's beta (`rollnash_linearize::trim`) and samples
    /// the scenario with its loaded `files` ([`Scenario::realize_with`]). The plant is trimmed
    /// separately only when it differs from the design.
    pub fn prepare_with(&self, files: &ScenarioFiles) -> Result<Prepared, ScenarioError> {
        self.validate()?;
        let design_model = self.design_model()?;
        let plant_model = self.plant_model()?;
        let design_trim =
            trim(&design_model, self.beta_rad()).map_err(|error| ScenarioError::Trim {
                field: "design",
                error,
            })?;
        let plant_trim = if self.plant.is_none() || self.plant.as_ref() == Some(&self.design) {
            design_trim.clone()
        } else {
            trim(&plant_model, self.beta_rad()).map_err(|error| ScenarioError::Trim {
                field: "plant",
                error,
            })?
        };
        let realization =
            self.realize_with(files, &design_trim.x, &design_trim.u, &plant_trim.x)?;
        Ok(Prepared {
            scenario: self.clone(),
            design_model,
            plant_model,
            design_trim,
            plant_trim,
            realization,
        })
    }

    /// Samples the scenario. `design_x`, `design_u` are the design trim (x_eq, u_eq) for the scenario's
    /// alpha_F and beta (Drone 1 at the origin), `plant_x` the plant's trim state (the start state
    /// before Drone 1 is moved to `start.position_m`).
    pub fn realize(
        &self,
        design_x: &[f64; NX],
        design_u: &[f64; NU],
        plant_x: &[f64; NX],
    ) -> Result<Realization, ScenarioError> {
        self.validate()?;
        self.realize_with(&self.load_files()?, design_x, design_u, plant_x)
    }

    /// [`Scenario::realize`] with the scenario's files already loaded ([`Scenario::load_files`]);
    /// `files` must be this scenario's (a missing waypoint or disturbance file is an error).
    pub fn realize_with(
        &self,
        files: &ScenarioFiles,
        design_x: &[f64; NX],
        design_u: &[f64; NU],
        plant_x: &[f64; NX],
    ) -> Result<Realization, ScenarioError> {
        // The sizes below (M, N, M + N) are within the limits only for a valid scenario.
        self.validate()?;
        check_finite("design state", design_x)?;
        check_finite("design input", design_u)?;
        check_finite("plant state", plant_x)?;
        let f_s = self.f_s();
        let m = self.samples();
        let n = self.controller.horizon_steps;
        let design_model = self.design_model()?;
        let (q_trim, _) = split_state(design_x);
        let bodies = design_model.positions(&q_trim);
        let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let design = DesignReference {
            x_trim: *design_x,
            u_eq: *design_u,
            payload_offset: sub(bodies.payload, bodies.drone1),
            drone2_offset: sub(bodies.drone2, bodies.drone1),
        };

        let leader = self.leader_samples(files)?;
        let mut x0 = *plant_x;
        for (i, c) in [X1, Y1, Z1].into_iter().enumerate() {
            x0[pos(c)] = leader.start_m[i];
            x0[vel(c)] = 0.0;
        }
        let refs = leader
            .refs
            .iter()
            .map(|r| {
                let mut xr = *design_x;
                for (i, c) in [X1, Y1, Z1].into_iter().enumerate() {
                    xr[pos(c)] = r.position_m[i];
                    xr[vel(c)] = r.velocity_m_s[i];
                }
                xr
            })
            .collect();
        let w = leader.w;
        Ok(Realization {
            name: self.name.clone(),
            f_s,
            samples: m,
            horizon: n,
            x0,
            refs,
            w,
            design,
        })
    }
}

impl Scenario {
    /// Samples what the scenario says independently of any model ([`LeaderSamples`]) with its
    /// loaded `files`.
    ///
    /// # Errors
    /// An invalid scenario, or `files` without the waypoints or disturbance it names.
    pub fn leader_samples(&self, files: &ScenarioFiles) -> Result<LeaderSamples, ScenarioError> {
        // The sizes below (M, N, M + N) are within the limits only for a valid scenario.
        self.validate()?;
        let f_s = self.f_s();
        let m = self.samples();
        let n = self.controller.horizon_steps;
        let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let p0 = self.start.position_m;
        let angle = if self.rotate_with_formation {
            self.alpha_f_rad()
        } else {
            0.0
        };
        let not_loaded = |field: &str| ScenarioError::InvalidField {
            field: field.to_string(),
            value: "(not loaded)".to_string(),
            reason: "the file's content was not loaded (Scenario::load_files)".to_string(),
        };
        let waypoints = match &self.reference {
            ReferenceSpec::Waypoints { .. } => Some(
                files
                    .waypoints
                    .as_ref()
                    .ok_or_else(|| not_loaded("reference.file"))?,
            ),
            _ => None,
        };
        // validate() bounds m and n (crate::limits), so m + n cannot overflow; checked anyway.
        let len = m
            .checked_add(n)
            .ok_or_else(|| ScenarioError::InvalidField {
                field: "controller.horizon_steps".to_string(),
                value: n.to_string(),
                reason: "M + N overflows".to_string(),
            })?;
        let mut refs = Vec::with_capacity(len);
        for j in 0..len {
            // Padding: samples past the run repeat the last sample's reference.
            let jj = j.min(m.saturating_sub(1));
            let (p_s, v_s) = match &self.reference {
                ReferenceSpec::Hover => (p0, [0.0; 3]),
                ReferenceSpec::Pentagram {
                    circumradius_m,
                    lap_s,
                } => {
                    let (p, v) = pentagram_sample(jj, f_s, *circumradius_m, *lap_s);
                    let v0 = pentagram_vertex(0, *circumradius_m);
                    // Translate so that the path starts at V0 = p0.
                    (
                        [
                            p0[0] + p[0] - v0[0],
                            p0[1] + p[1] - v0[1],
                            p0[2] + p[2] - v0[2],
                        ],
                        v,
                    )
                }
                ReferenceSpec::Circle { radius_m, lap_s } => {
                    let (p, v) = circle_sample(jj, f_s, *radius_m, *lap_s);
                    // Translate so that the path starts at its top point = p0: the computed top
                    // point, so that sample 0 is p0 exactly (cos(pi/2) is not 0 in f64).
                    let (top, _) = circle_sample(0, f_s, *radius_m, *lap_s);
                    (
                        [
                            p0[0] + (p[0] - top[0]),
                            p0[1] + (p[1] - top[1]),
                            p0[2] + (p[2] - top[2]),
                        ],
                        v,
                    )
                }
                ReferenceSpec::Waypoints { .. } => match waypoints {
                    Some(wp) => wp.at(jj as f64 / f_s),
                    None => (p0, [0.0; 3]),
                },
            };
            let d = rz(angle, sub(p_s, p0));
            refs.push(LeaderReference {
                position_m: [p0[0] + d[0], p0[1] + d[1], p0[2] + d[2]],
                velocity_m_s: rz(angle, v_s),
            });
        }

        let w: Vec<[f64; NW]> = match &self.disturbance {
            DisturbanceSpec::None => vec![[0.0; NW]; m],
            DisturbanceSpec::Generated {
                axis,
                square,
                noise,
            } => {
                let d = generated_scalar(square.as_ref(), noise.as_ref(), f_s, m)?;
                let e = rz(angle, axis.unit());
                d.iter()
                    .map(|&dj| [dj * e[0], dj * e[1], dj * e[2]])
                    .collect()
            }
            DisturbanceSpec::Csv { .. } => {
                let w = files
                    .disturbance
                    .as_ref()
                    .ok_or_else(|| not_loaded("disturbance.file"))?;
                if w.len() != m {
                    return Err(ScenarioError::InvalidField {
                        field: "disturbance.file".to_string(),
                        value: format!("{} rows", w.len()),
                        reason: format!(
                            "the loaded disturbance has not the scenario's {m} samples"
                        ),
                    });
                }
                w.iter().map(|&f| rz(angle, f)).collect()
            }
        };
        let plant_payload_kg = self
            .schedule
            .as_ref()
            .and_then(|s| s.plant.payload_kg.as_ref())
            .map(|s| (0..m).map(|j| s.at(j as f64 / f_s)).collect());
        Ok(LeaderSamples {
            f_s,
            samples: m,
            horizon: n,
            start_m: p0,
            refs,
            w,
            plant_payload_kg,
            formation: None,
        })
    }
}

/// The formation a scheduled alpha_F(t) asks for (the plant's schedule), in the coordinates of the
/// run's model (at the scenario's alpha_F): per distinct angle the design model's trim and the
/// followers' positions relative to Drone 1 there.
/// Built by the design crate (`rollnash_design::fleet_schedule::formation_reference`).
#[derive(Clone, Debug, PartialEq)]
pub struct FormationReference {
    /// The distinct angles (deg).
    pub alpha_f_deg: Vec<f64>,
    /// The trim state at each angle, cable azimuths shifted into the run's coordinates.
    pub x: Vec<Vec<f64>>,
    /// Each drone's position relative to Drone 1 at that trim (m), Drone 1 first (zero).
    pub offsets: Vec<Vec<[f64; 3]>>,
    /// `point[j]`: the angle of sample j, j = 0..M-1+N.
    pub point: Vec<usize>,
}

impl FormationReference {
    /// The angle index of sample `j` (the last one past the end).
    pub fn point_at(&self, j: usize) -> usize {
        self.point[j.min(self.point.len() - 1)]
    }
}
