//! N >= 2 quadrotors carrying one point-mass payload (docs/conventions.md, "N drones"; derivation in
//! docs/model.md, "N drones").
//!
//! The same physics as [`crate::Model`], for any number of drones: drone j hangs on its own cable of
//! length L_j at the azimuth gamma_j around the payload,
//!
//! ```text
//! rho_j  = Rz(alpha_F + gamma_j) [cos beta_j cos alpha_j, cos beta_j sin alpha_j, sin beta_j],
//! xi_P   = xi_Q1 - L_1 rho_1,   xi_Qj = xi_P + L_j rho_j  (j >= 2),
//! q      = [x1, y1, z1, phi1, theta1, psi1, alpha1, beta1, (alpha_j, beta_j, phi_j, theta_j, psi_j) for j = 2..N].
//! ```
//!
//! G(q) ddq = g(F, q, dq) + g_w(w) is formed in closed form body by body, as for two drones: every
//! body's position is linear in the translation coordinates s = (xi_Q1, alpha_1, beta_1, ..., alpha_N,
//! beta_N) through its Jacobian J_b (columns e_k, -L_1 d rho_1, +L_j d rho_j), so the translation block
//! of G is sum_b m_b J_b^T J_b and its forcing sum_b J_b^T (F_b - m_b g e_z - m_b c_b), c_b the body's
//! velocity-product acceleration (dJ_b/dt) ds; each drone's attitude adds its own W^T I W block and
//! W^T (M - I dW/dt deta - Omega x I Omega), as in [`crate::Model`]. Attitudes and translation do not
//! share entries of G (cables act at the centres of mass).
//!
//! For N = 2 with the default azimuths (0 and 180 deg) this is the paper's model: the tests compare it
//! with [`crate::Model`]'s closed form at random states. The two-drone pipeline keeps using
//! [`crate::Model`]; [`Fleet`] is the model for any N.
//!
//! Sizes are runtime values; the hot path ([`Fleet::dynamics`] with a [`FleetWork`]) allocates
//! nothing.
//!
//! External forces on the drones (wind drag: ground frame, at each centre of mass) are set on the
//! workspace ([`FleetWork::set_drone_forces`]) and add to each drone's thrust, the generalized
//! force J_Qj^T F_j; the payload's force is w. Without them every result is bit for bit the one
//! of the unloaded model.

use crate::error::{ParamError, fmt_num};
use crate::linalg::{check_pivot, ldl_solve};
use crate::model::{Energy, Model, V3, attitude, dot, k, mat_vec, rot_z};
use crate::params::{Params, check_inertia, positive};
use crate::{Scalar, index};
use serde::{Deserialize, Serialize};

/// The most drones rollnash accepts. The model itself has no limit; this one keeps the design
/// within reach: the N-drone game at the paper's horizon (100 steps) stores about 100 N^3 values
/// (0.4 GB at N = 16; dgame refuses it from N = 29 at its 2^28-value limit) and one solve at
/// N = 8 already takes 50 ms (docs/performance.md, "N drones").
pub const MAX_DRONES: usize = 16;

/// One drone's parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DroneParams {
    /// Mass m_Qj (kg), > 0.
    pub m_q: f64,
    /// Inertia I_Qj in the body frame (kg m^2), symmetric positive definite.
    #[serde(deserialize_with = "rollnash_infile::strict::matrix")]
    pub inertia_q: [[f64; 3]; 3],
    /// Cable length L_j (m), > 0.
    pub l_r: f64,
    /// Formation azimuth gamma_j (degrees, finite): the drone's direction around the payload in
    /// the transitional frame.
    pub azimuth_deg: f64,
}

/// The parameters of N drones and the payload.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FleetParams {
    /// Payload mass m_P (kg), > 0.
    pub m_p: f64,
    /// Gravity g (m/s^2), > 0, along ground -z.
    pub g: f64,
    /// Control frequency f_s (Hz), in the range of [`Params`].
    pub f_s: f64,
    /// The drones, Drone 1 (the leader) first: 2..=[`MAX_DRONES`] of them.
    pub drones: Vec<DroneParams>,
}

impl FleetParams {
    /// `n` drones in a regular polygon (gamma_j = 360 deg (j - 1) / n) with the two-drone
    /// parameters `p`: Drone 1 has `m_q1`, `inertia_q1`; every other drone `m_q2`, `inertia_q2`;
    /// every cable `l_r`. For n = 2 this is exactly the model of `p`.
    pub fn regular(n: usize, p: &Params) -> Self {
        let drones = (0..n)
            .map(|j| DroneParams {
                m_q: if j == 0 { p.m_q1 } else { p.m_q2 },
                inertia_q: if j == 0 { p.inertia_q1 } else { p.inertia_q2 },
                l_r: p.l_r,
                azimuth_deg: 360.0 * j as f64 / n as f64,
            })
            .collect();
        Self {
            m_p: p.m_p,
            g: p.g,
            f_s: p.f_s,
            drones,
        }
    }

    /// Number of drones N.
    pub fn drones(&self) -> usize {
        self.drones.len()
    }

    /// Checks every parameter; the error names the drone (1-based) and the field.
    ///
    /// # Errors
    /// [`FleetError::DroneCount`] outside 2..=[`MAX_DRONES`]; [`FleetError::Param`] for a payload or
    /// drone parameter out of its range.
    pub fn validate(&self) -> Result<(), FleetError> {
        let n = self.drones.len();
        if !(2..=MAX_DRONES).contains(&n) {
            return Err(FleetError::DroneCount { drones: n });
        }
        let common = |e: ParamError| FleetError::Param {
            drone: None,
            error: e,
        };
        Params::check_mass("m_p", self.m_p).map_err(common)?;
        Params::check_g(self.g).map_err(common)?;
        positive("f_s", self.f_s).map_err(common)?;
        if !(Params::F_S_MIN_HZ..=Params::F_S_MAX_HZ).contains(&self.f_s) {
            return Err(common(ParamError::OutOfRange {
                field: "f_s",
                value: self.f_s,
                min: Params::F_S_MIN_HZ,
                max: Params::F_S_MAX_HZ,
                unit: "Hz",
            }));
        }
        for (j, d) in self.drones.iter().enumerate() {
            let drone = |e: ParamError| FleetError::Param {
                drone: Some(j + 1),
                error: e,
            };
            Params::check_mass("m_q", d.m_q).map_err(drone)?;
            Params::check_cable("l_r", d.l_r).map_err(drone)?;
            check_inertia("inertia_q", &d.inertia_q).map_err(drone)?;
            if !d.azimuth_deg.is_finite() {
                return Err(drone(ParamError::NonFinite {
                    field: "azimuth_deg".into(),
                    value: d.azimuth_deg,
                }));
            }
        }
        Ok(())
    }

    /// Whether the formation can hang at rest (checked by the trim, not by [`Self::validate`]: the
    /// dynamics of any formation are defined): the drones must be at distinct places around the
    /// payload and surround it. Two drones with the same azimuth (mod 360 deg) and cable length
    /// would be one point ([`FleetError::SamePlace`]), and azimuths that all lie in an open
    /// half-plane (a gap of more than 180 deg between neighbours) leave the cables' horizontal
    /// pulls unbalanced at a common elevation, so no trim exists ([`FleetError::OneSided`]).
    pub fn check_formation(&self) -> Result<(), FleetError> {
        let az: Vec<f64> = self
            .drones
            .iter()
            .map(|d| d.azimuth_deg.rem_euclid(360.0))
            .collect();
        for j in 0..az.len() {
            for k in j + 1..az.len() {
                let apart = (az[j] - az[k]).abs();
                if apart.min(360.0 - apart) <= AZIMUTH_TOL_DEG
                    && self.drones[j].l_r == self.drones[k].l_r
                {
                    return Err(FleetError::SamePlace {
                        first: j + 1,
                        second: k + 1,
                        azimuth_deg: self.drones[j].azimuth_deg,
                        l_r: self.drones[j].l_r,
                    });
                }
            }
        }
        let mut sorted = az.clone();
        sorted.sort_by(f64::total_cmp);
        let gap = sorted
            .windows(2)
            .map(|w| w[1] - w[0])
            .chain(
                sorted
                    .first()
                    .zip(sorted.last())
                    .map(|(a, b)| a + 360.0 - b),
            )
            .fold(0.0, f64::max);
        if gap > 180.0 + AZIMUTH_TOL_DEG {
            return Err(FleetError::OneSided {
                azimuths_deg: self.drones.iter().map(|d| d.azimuth_deg).collect(),
                gap_deg: gap,
            });
        }
        Ok(())
    }
}

/// Errors of the N-drone model.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FleetError {
    /// The number of drones is outside 2..=[`MAX_DRONES`].
    #[error("{drones} drones: the model needs 2 to {MAX_DRONES}")]
    DroneCount {
        /// The number given.
        drones: usize,
    },
    /// A parameter is out of its range.
    #[error("{}{error}", drone.map(|j| format!("drone {j}: ")).unwrap_or_default())]
    Param {
        /// The drone (1-based), or `None` for a payload/common parameter.
        drone: Option<usize>,
        /// What is wrong, naming the field.
        error: ParamError,
    },
    /// Two drones have the same azimuth and cable length: they would be at one place.
    #[error(
        "drones {first} and {second} are at the same place: azimuth_deg = {} and l_r = {} m for both; give each drone its own azimuth (or cable length)",
        fmt_num(*.azimuth_deg),
        fmt_num(*.l_r)
    )]
    SamePlace {
        /// The first drone (1-based).
        first: usize,
        /// The second drone (1-based).
        second: usize,
        /// Their azimuth (deg, as given for the first).
        azimuth_deg: f64,
        /// Their cable length (m).
        l_r: f64,
    },
    /// The drones' azimuths all lie within an open half-plane (a gap of more than 180 deg between
    /// neighbours): the cables cannot balance the payload horizontally, so there is no trim.
    #[error(
        "drone azimuths (azimuth_deg) {} leave a gap of {} deg between neighbours, more than 180 deg: the drones must surround the payload, or their cables cannot hold it",
        fmt_list(azimuths_deg),
        fmt_num(*.gap_deg)
    )]
    OneSided {
        /// The azimuths as given (deg).
        azimuths_deg: Vec<f64>,
        /// The largest gap between neighbouring azimuths (deg).
        gap_deg: f64,
    },
    /// A vector has the wrong length for this number of drones.
    #[error("{what} has length {found}, expected {expected}")]
    Length {
        /// `"q"`, `"dq"`, `"x"`, `"u"`, `"w"`, `"ddq"`, `"dx"`, `"drones"`, `"tensions"`,
        /// `"workspace"` or `"drone forces"`.
        what: &'static str,
        /// The length N drones need.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// An entry of the state, the input or the disturbance is NaN or infinite.
    #[error("{what} entry `{name}` (index {index}) is not finite")]
    NonFinite {
        /// `"state"`, `"input"`, `"disturbance"` or `"drone force"`.
        what: &'static str,
        /// Index in its vector.
        index: usize,
        /// Its name ([`FleetLayout::state_names`] etc.).
        name: String,
    },
    /// The mass matrix is not (numerically) positive definite at a generalized coordinate: a drone
    /// at pitch +-90 deg (gimbal lock) or a cable at beta = +-90 deg.
    #[error(
        "mass matrix not positive definite at coordinate `{coordinate}` (index {index} of q, pivot {})",
        fmt_num(*.value)
    )]
    MassMatrixNotPositiveDefinite {
        /// Index in q.
        index: usize,
        /// Its name.
        coordinate: String,
        /// The pivot value.
        value: f64,
    },
}

impl FleetError {
    /// `Ok` when a buffer of `what` has the `expected` length, else [`FleetError::Length`] naming
    /// it: the one length check of the N-drone model and of the loops that feed it.
    pub fn check_length(what: &'static str, expected: usize, found: usize) -> Result<(), Self> {
        if expected == found {
            Ok(())
        } else {
            Err(FleetError::Length {
                what,
                expected,
                found,
            })
        }
    }
}

/// Azimuths this close (deg) count as equal, and a gap this much over 180 deg as over it.
const AZIMUTH_TOL_DEG: f64 = 1e-9;

/// `[a, b, c]` with [`fmt_num`] entries.
fn fmt_list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| fmt_num(*x)).collect();
    format!("[{}]", items.join(", "))
}

/// Where each coordinate, state and input of N drones sits (the conventions' order).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FleetLayout {
    n: usize,
}

impl FleetLayout {
    /// The layout of `n` drones.
    pub fn new(n: usize) -> Self {
        Self { n }
    }

    /// Number of drones N.
    pub fn drones(&self) -> usize {
        self.n
    }

    /// Number of generalized coordinates, 3 + 5N.
    pub fn nq(&self) -> usize {
        3 + 5 * self.n
    }

    /// Number of states, 2 (3 + 5N): each coordinate followed by its rate.
    pub fn nx(&self) -> usize {
        2 * self.nq()
    }

    /// Number of inputs, 4N: [Fz_j, Mx_j, My_j, Mz_j] drone by drone.
    pub fn nu(&self) -> usize {
        4 * self.n
    }

    /// Index in q of drone j's cable azimuth alpha_j (j 0-based; beta_j follows it).
    pub fn cable(&self, j: usize) -> usize {
        if j == 0 { 6 } else { 8 + 5 * (j - 1) }
    }

    /// Index in q of drone j's roll phi_j (j 0-based; theta_j and psi_j follow it).
    pub fn attitude(&self, j: usize) -> usize {
        if j == 0 { 3 } else { 10 + 5 * (j - 1) }
    }

    /// Index in q of translation coordinate `t` (0..3 + 2N: x1, y1, z1, then alpha_j, beta_j per
    /// drone).
    fn translation(&self, t: usize) -> usize {
        if t < 3 {
            t
        } else {
            let (j, c) = ((t - 3) / 2, (t - 3) % 2);
            self.cable(j) + c
        }
    }

    /// The coordinates' names: x1, y1, z1, phi1, theta1, psi1, alpha1, beta1, then alpha_j, beta_j,
    /// phi_j, theta_j, psi_j for j = 2..N (for N = 2 exactly [`crate::index::COORD_NAMES`]).
    pub fn coord_names(&self) -> Vec<String> {
        let mut v: Vec<String> = [
            "x1", "y1", "z1", "phi1", "theta1", "psi1", "alpha1", "beta1",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        for j in 2..=self.n {
            for c in ["alpha", "beta", "phi", "theta", "psi"] {
                v.push(format!("{c}{j}"));
            }
        }
        v
    }

    /// The states' names: each coordinate followed by its rate `d<name>` (for N = 2 exactly
    /// [`crate::index::STATE_NAMES`]).
    pub fn state_names(&self) -> Vec<String> {
        self.coord_names()
            .into_iter()
            .flat_map(|c| [c.clone(), format!("d{c}")])
            .collect()
    }

    /// The inputs' names: Fz1, Mx1, My1, Mz1, ..., FzN, MxN, MyN, MzN.
    pub fn input_names(&self) -> Vec<String> {
        (1..=self.n)
            .flat_map(|j| ["Fz", "Mx", "My", "Mz"].map(|c| format!("{c}{j}")))
            .collect()
    }
}

/// A rotation about z by a fixed angle, exact at multiples of 90 degrees (so that the default
/// azimuths of two and four drones add no rounding).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Turn {
    Identity,
    Quarter,
    Half,
    ThreeQuarters,
    General { cos: f64, sin: f64 },
}

impl Turn {
    fn degrees(deg: f64) -> Self {
        let r = deg.rem_euclid(360.0);
        if r == 0.0 {
            Turn::Identity
        } else if r == 90.0 {
            Turn::Quarter
        } else if r == 180.0 {
            Turn::Half
        } else if r == 270.0 {
            Turn::ThreeQuarters
        } else {
            let (sin, cos) = deg.to_radians().sin_cos();
            Turn::General { cos, sin }
        }
    }

    #[inline(always)]
    fn apply<T: Scalar>(self, v: V3<T>) -> V3<T> {
        match self {
            Turn::Identity => v,
            Turn::Quarter => [-v[1], v[0], v[2]],
            Turn::Half => [-v[0], -v[1], v[2]],
            Turn::ThreeQuarters => [v[1], -v[0], v[2]],
            Turn::General { cos, sin } => rot_z(cos, sin, v),
        }
    }
}

/// One cable's unit vector and its partials in the ground frame.
#[derive(Clone, Copy, Debug)]
struct Cable<T> {
    rho: V3<T>,
    ra: V3<T>,
    rb: V3<T>,
    /// Velocity-product second derivative raa da^2 + 2 rab da db + rbb db^2.
    vp: V3<T>,
    cb: T,
}

/// The buffers of [`Fleet::accelerations`] and [`Fleet::dynamics`] for N drones: make one with
/// [`Fleet::workspace`] and reuse it, and the model allocates nothing.
#[derive(Clone, Debug)]
pub struct FleetWork<T> {
    cables: Vec<Cable<T>>,
    /// Translation block of G (row-major, (3 + 2N)^2), overwritten by its LDL^T factors.
    mt: Vec<T>,
    /// Translation right-hand side, then the solution.
    ht: Vec<T>,
    /// f_b - m_b c_b per drone j >= 2 (payload side), and the sum below cable 1.
    f_follow: Vec<V3<T>>,
    /// Each drone's thrust direction R_j e_3 (computed with its attitude, once per evaluation).
    thrust: Vec<V3<T>>,
    q: Vec<T>,
    dq: Vec<T>,
    ddq: Vec<T>,
    /// External force on each drone (ground frame, N), e.g. wind drag; read only when
    /// `drone_forces_set` (so that without forces every operation is the one of an unloaded
    /// model, bit for bit).
    drone_forces: Vec<[f64; 3]>,
    drone_forces_set: bool,
    /// Quadratic air drag (see [`FleetWork::set_air_drag`]), when set.
    air_drag: Option<AirDrag>,
    /// The drag of the last evaluation with `air_drag` set: the payload, then Drone 1..N (N).
    drag: Vec<V3<T>>,
}

/// Quadratic air drag on every body: F = k |v_air - v| (v_air - v), k = 1/2 rho_air C_D A.
#[derive(Clone, Copy, Debug, PartialEq)]
struct AirDrag {
    air: [f64; 3],
    k_payload: f64,
    k_drone: f64,
}

impl<T> FleetWork<T> {
    /// Sets the air velocity `air` (ground frame, m/s) and the drag factors k = 1/2 rho_air C_D A
    /// (kg/m) of the payload and of every drone, used by every later evaluation with this
    /// workspace until [`FleetWork::clear_air_drag`]: each body b feels
    /// F_b = k_b |air - v_b| (air - v_b) at the evaluated state's own velocity v_b, the payload's
    /// added to the payload force w and each drone's to its thrust (and to its tension's Newton
    /// equation), like [`FleetWork::set_drone_forces`]. Computed inside the model from the cable
    /// directions it evaluates anyway, so an RK4 stage costs a few products more.
    ///
    /// # Errors
    /// [`FleetError::NonFinite`] (`"air velocity"` or `"drag factor"`) for a NaN or infinite
    /// entry, or a negative factor; nothing is changed on error.
    pub fn set_air_drag(
        &mut self,
        air: [f64; 3],
        k_payload: f64,
        k_drone: f64,
    ) -> Result<(), FleetError> {
        if let Some(i) = air.iter().position(|v| !v.is_finite()) {
            return Err(FleetError::NonFinite {
                what: "air velocity",
                index: i,
                name: format!("v_air.{}", ["x", "y", "z"][i]),
            });
        }
        for (i, (name, v)) in [("k_payload", k_payload), ("k_drone", k_drone)]
            .into_iter()
            .enumerate()
        {
            if !(v.is_finite() && v >= 0.0) {
                return Err(FleetError::NonFinite {
                    what: "drag factor",
                    index: i,
                    name: name.to_string(),
                });
            }
        }
        self.air_drag = Some(AirDrag {
            air,
            k_payload,
            k_drone,
        });
        Ok(())
    }

    /// Removes the air drag: evaluations are again those without it, bit for bit.
    pub fn clear_air_drag(&mut self) {
        self.air_drag = None;
    }

    /// The drag of the last evaluation (ground frame, N): the payload, then Drone 1..N; `None`
    /// when no air drag is set.
    pub fn drag(&self) -> Option<&[V3<T>]> {
        self.air_drag.map(|_| &self.drag[..])
    }
    /// Sets the external force F_j on every drone (ground frame, N, Drone 1 first), used by every
    /// later evaluation with this workspace until [`FleetWork::clear_drone_forces`]. F_j acts at
    /// drone j's centre of mass, so it enters exactly where its thrust R_j [0, 0, Fz_j] does: the
    /// generalized force J_Qj^T F_j of [`Fleet::accelerations`] and drone j's Newton equation in
    /// [`Fleet::cable_tensions_into`]. Copies into a buffer sized at setup: allocation-free.
    ///
    /// # Errors
    /// [`FleetError::Length`] (`"drone forces"`) unless there is one force per drone of the
    /// workspace; [`FleetError::NonFinite`] (`"drone force"`, index 3 j + axis, named `F<j+1>.x`
    /// etc.) for a NaN or infinite entry. Nothing is changed on error.
    pub fn set_drone_forces(&mut self, forces: &[[f64; 3]]) -> Result<(), FleetError> {
        Fleet::check_len("drone forces", self.drone_forces.len(), forces.len())?;
        for (j, f) in forces.iter().enumerate() {
            if let Some(i) = f.iter().position(|v| !v.is_finite()) {
                return Err(FleetError::NonFinite {
                    what: "drone force",
                    index: 3 * j + i,
                    name: format!("F{}.{}", j + 1, ["x", "y", "z"][i]),
                });
            }
        }
        self.drone_forces.copy_from_slice(forces);
        self.drone_forces_set = true;
        Ok(())
    }

    /// Removes the external drone forces: evaluations are again those of the unloaded model, bit
    /// for bit (the default of a new workspace).
    pub fn clear_drone_forces(&mut self) {
        self.drone_forces_set = false;
        self.drone_forces.iter_mut().for_each(|f| *f = [0.0; 3]);
    }

    /// The external drone forces in use (ground frame, N), or `None` when none are set.
    pub fn drone_forces(&self) -> Option<&[[f64; 3]]> {
        self.drone_forces_set.then_some(&self.drone_forces[..])
    }
}

/// The model of N >= 2 drones and a payload (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Fleet {
    params: FleetParams,
    alpha_f: f64,
    /// cos and sin of alpha_F, rotated as the two-drone model rotates.
    cos_f: f64,
    sin_f: f64,
    turns: Vec<Turn>,
    layout: FleetLayout,
}

impl Fleet {
    /// The model for validated `params` at formation angle `alpha_f` (radians, finite).
    ///
    /// # Errors
    /// As [`FleetParams::validate`]; [`FleetError::Param`] for a non-finite `alpha_f`.
    pub fn new(params: FleetParams, alpha_f: f64) -> Result<Self, FleetError> {
        params.validate()?;
        if !alpha_f.is_finite() {
            return Err(FleetError::Param {
                drone: None,
                error: ParamError::NonFinite {
                    field: "alpha_f".into(),
                    value: alpha_f,
                },
            });
        }
        let (sin_f, cos_f) = alpha_f.sin_cos();
        let turns = params
            .drones
            .iter()
            .map(|d| Turn::degrees(d.azimuth_deg))
            .collect();
        let layout = FleetLayout::new(params.drones.len());
        Ok(Self {
            params,
            alpha_f,
            cos_f,
            sin_f,
            turns,
            layout,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &FleetParams {
        &self.params
    }

    /// Changes the payload mass m_P (kg) in place, allocation-free: a payload picked up or
    /// released during a run. The state is unchanged, so the payload's position and velocity are
    /// continuous across the change (the added mass takes on the payload's velocity).
    ///
    /// # Errors
    /// [`FleetError::Param`] for a mass that is not finite and > 0 (nothing is changed).
    pub fn set_payload_mass(&mut self, m_p: f64) -> Result<(), FleetError> {
        if !(m_p.is_finite() && m_p > 0.0) {
            return Err(FleetError::Param {
                drone: None,
                error: ParamError::NonPositive {
                    field: "m_p",
                    value: m_p,
                },
            });
        }
        self.params.m_p = m_p;
        Ok(())
    }

    /// The formation angle alpha_F (radians).
    pub fn alpha_f(&self) -> f64 {
        self.alpha_f
    }

    /// The layout of coordinates, states and inputs.
    pub fn layout(&self) -> FleetLayout {
        self.layout
    }

    /// Buffers for [`Fleet::accelerations`] and [`Fleet::dynamics`] (the only allocation).
    pub fn workspace<T: Scalar>(&self) -> FleetWork<T> {
        let n = self.layout.drones();
        let nt = 3 + 2 * n;
        let nq = self.layout.nq();
        let z = k::<T>(0.0);
        let zc = Cable {
            rho: [z; 3],
            ra: [z; 3],
            rb: [z; 3],
            vp: [z; 3],
            cb: z,
        };
        FleetWork {
            cables: vec![zc; n],
            mt: vec![z; nt * nt],
            ht: vec![z; nt],
            f_follow: vec![[z; 3]; n],
            thrust: vec![[z; 3]; n],
            q: vec![z; nq],
            dq: vec![z; nq],
            ddq: vec![z; nq],
            drone_forces: vec![[0.0; 3]; n],
            drone_forces_set: false,
            air_drag: None,
            drag: vec![[z; 3]; n + 1],
        }
    }

    #[inline(always)]
    fn rot_f<T: Scalar>(&self, v: V3<T>) -> V3<T> {
        rot_z(self.cos_f, self.sin_f, v)
    }

    /// Cable j's kinematics at (alpha, beta) with rates (da, db).
    #[inline(always)]
    fn cable<T: Scalar>(&self, j: usize, alpha: T, beta: T, da: T, db: T) -> Cable<T> {
        let (sa, ca) = alpha.sin_cos();
        let (sb, cb) = beta.sin_cos();
        let zero = k::<T>(0.0);
        let t = self.turns[j];
        let g = |v: V3<T>| self.rot_f(t.apply(v));
        let h = (da * da + db * db) * cb;
        let dadb2 = da * db * 2.0;
        Cable {
            rho: g([cb * ca, cb * sa, sb]),
            ra: g([-(cb * sa), cb * ca, zero]),
            rb: g([-(sb * ca), -(sb * sa), cb]),
            vp: g([
                -(h * ca) + dadb2 * sb * sa,
                -(h * sa) - dadb2 * sb * ca,
                -(sb * (db * db)),
            ]),
            cb,
        }
    }

    fn check_len(what: &'static str, expected: usize, found: usize) -> Result<(), FleetError> {
        FleetError::check_length(what, expected, found)
    }

    fn check_finite<T: Scalar>(
        &self,
        q: &[T],
        dq: &[T],
        u: &[T],
        w: &[T],
    ) -> Result<(), FleetError> {
        let lay = self.layout;
        for i in 0..lay.nq() {
            for (v, index) in [(q[i], 2 * i), (dq[i], 2 * i + 1)] {
                if !v.re().is_finite() {
                    return Err(FleetError::NonFinite {
                        what: "state",
                        index,
                        name: lay.state_names()[index].clone(),
                    });
                }
            }
        }
        if let Some(index) = u.iter().position(|v| !v.re().is_finite()) {
            return Err(FleetError::NonFinite {
                what: "input",
                index,
                name: lay.input_names()[index].clone(),
            });
        }
        if let Some(index) = w.iter().position(|v| !v.re().is_finite()) {
            return Err(FleetError::NonFinite {
                what: "disturbance",
                index,
                name: index::DISTURBANCE_NAMES[index].to_string(),
            });
        }
        Ok(())
    }

    /// Fills the cables and the translation block of G and its right-hand side into `work`.
    fn translation<T: Scalar>(&self, q: &[T], dq: &[T], u: &[T], w: &[T], work: &mut FleetWork<T>) {
        let n = self.layout.drones();
        let nt = 3 + 2 * n;
        let p = &self.params;
        let zero = k::<T>(0.0);
        for j in 0..n {
            let c = self.layout.cable(j);
            work.cables[j] = self.cable(j, q[c], q[c + 1], dq[c], dq[c + 1]);
        }
        let l1 = p.drones[0].l_r;
        let m_below1: f64 = p.m_p + p.drones[1..].iter().map(|d| d.m_q).sum::<f64>();
        let m_tot = p.drones[0].m_q + m_below1;
        let mt = &mut work.mt;
        mt.iter_mut().for_each(|v| *v = zero);
        let c1 = work.cables[0];
        for i in 0..3 {
            mt[i * nt + i] = k(m_tot);
            mt[i * nt + 3] = c1.ra[i] * (-m_below1 * l1);
            mt[i * nt + 4] = c1.rb[i] * (-m_below1 * l1);
        }
        // |ra| = cos beta, |rb| = 1, ra . rb = 0 for every cable.
        mt[3 * nt + 3] = c1.cb * c1.cb * (m_below1 * l1 * l1);
        mt[4 * nt + 4] = k(m_below1 * l1 * l1);
        for j in 1..n {
            let (d, cj) = (&p.drones[j], work.cables[j]);
            let (a, b) = (3 + 2 * j, 4 + 2 * j);
            for i in 0..3 {
                mt[i * nt + a] = cj.ra[i] * (d.m_q * d.l_r);
                mt[i * nt + b] = cj.rb[i] * (d.m_q * d.l_r);
            }
            let c = -d.m_q * l1 * d.l_r;
            mt[3 * nt + a] = dot(&c1.ra, &cj.ra) * c;
            mt[3 * nt + b] = dot(&c1.ra, &cj.rb) * c;
            mt[4 * nt + a] = dot(&c1.rb, &cj.ra) * c;
            mt[4 * nt + b] = dot(&c1.rb, &cj.rb) * c;
            mt[a * nt + a] = cj.cb * cj.cb * (d.m_q * d.l_r * d.l_r);
            mt[b * nt + b] = k(d.m_q * d.l_r * d.l_r);
        }
        for r in 0..nt {
            for c in (r + 1)..nt {
                mt[c * nt + r] = mt[r * nt + c];
            }
        }
        // Right-hand side: J_b^T (F_b - m_b g e_z - m_b c_b), with c_Q1 = 0,
        // c_P = -L_1 vp_1 and c_Qj = c_P + L_j vp_j. A drone's F_b is its thrust plus, when set,
        // its external force (branching on the flag keeps the unloaded arithmetic bit for bit).
        if let Some(air) = work.air_drag {
            // Body velocities from the cable directions just evaluated: v_Q1 = dq[0..3],
            // v_P = v_Q1 - L_1 (ra_1 dalpha_1 + rb_1 dbeta_1), v_Qj = v_P + L_j (ra_j ... ).
            let rate = |j: usize| {
                let c = self.layout.cable(j);
                let cj = &work.cables[j];
                let l = p.drones[j].l_r;
                core::array::from_fn::<T, 3, _>(|i| (cj.ra[i] * dq[c] + cj.rb[i] * dq[c + 1]) * l)
            };
            let drag = |kb: f64, v: &V3<T>| -> V3<T> {
                let r: V3<T> = core::array::from_fn(|i| -v[i] + air.air[i]);
                let speed = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
                core::array::from_fn(|i| r[i] * speed * kb)
            };
            let v1 = [dq[0], dq[1], dq[2]];
            let r1 = rate(0);
            let vp: V3<T> = core::array::from_fn(|i| v1[i] - r1[i]);
            work.drag[0] = drag(air.k_payload, &vp);
            work.drag[1] = drag(air.k_drone, &v1);
            for j in 1..n {
                let rj = rate(j);
                let vj: V3<T> = core::array::from_fn(|i| vp[i] + rj[i]);
                work.drag[j + 1] = drag(air.k_drone, &vj);
            }
        }
        let forces = work.drone_forces_set.then_some(&work.drone_forces);
        let drag = work.air_drag.map(|_| &work.drag);
        let thrust = |j: usize| {
            let (d, fz) = (work.thrust[j], u[4 * j]);
            let t = [d[0] * fz, d[1] * fz, d[2] * fz];
            let t = match forces {
                Some(f) => [t[0] + f[j][0], t[1] + f[j][1], t[2] + f[j][2]],
                None => t,
            };
            match drag {
                Some(g) => [t[0] + g[j + 1][0], t[1] + g[j + 1][1], t[2] + g[j + 1][2]],
                None => t,
            }
        };
        let mut f_q1 = thrust(0);
        f_q1[2] -= p.drones[0].m_q * p.g;
        let mut below1 = match drag {
            Some(g) => [g[0][0] + w[0], g[0][1] + w[1], g[0][2] + w[2]],
            None => [w[0], w[1], w[2]],
        };
        below1[2] -= p.m_p * p.g;
        for i in 0..3 {
            below1[i] += c1.vp[i] * (p.m_p * l1);
        }
        for j in 1..n {
            let (d, cj) = (&p.drones[j], work.cables[j]);
            let mut f = thrust(j);
            f[2] -= d.m_q * p.g;
            for i in 0..3 {
                f[i] += (c1.vp[i] * l1 - cj.vp[i] * d.l_r) * d.m_q;
                below1[i] += f[i];
            }
            work.f_follow[j] = f;
        }
        let ht = &mut work.ht;
        for i in 0..3 {
            ht[i] = f_q1[i] + below1[i];
        }
        ht[3] = dot(&c1.ra, &below1) * (-l1);
        ht[4] = dot(&c1.rb, &below1) * (-l1);
        for j in 1..n {
            let (l, cj, f) = (p.drones[j].l_r, work.cables[j], work.f_follow[j]);
            ht[3 + 2 * j] = dot(&cj.ra, &f) * l;
            ht[4 + 2 * j] = dot(&cj.rb, &f) * l;
        }
    }

    /// Solves the translation block in place, using its arrowhead structure: the head (Drone 1's
    /// position and cable 1's two angles, 5 coordinates) couples with everything, while the
    /// followers' cable angles couple with the head only (two followers' cables share no term, and
    /// a cable's two angles are orthogonal: `ra . rb = 0`), so their block is diagonal. With
    /// `G = [H C; C^T D]`, the tail is eliminated first (`S = H - C D^-1 C^T`, the head's right-hand
    /// side likewise), the 5 x 5 Schur complement is solved by LDL^T, then the tail: O(N) work
    /// instead of the O(N^3) of a dense factorization. Fails with the translation index of a pivot
    /// (a tail diagonal entry, or a pivot of S) that is not > 1e-14 times the largest diagonal
    /// entry: G is positive definite exactly when D and S are.
    fn translation_solve<T: Scalar>(work: &mut FleetWork<T>) -> Result<(), (usize, f64)> {
        const HEAD: usize = 5;
        let nt = work.ht.len();
        let a = &mut work.mt;
        let b = &mut work.ht;
        let scale = (0..nt).fold(0.0_f64, |m, j| m.max(a[j * nt + j].re().abs()));
        // The tail's diagonal entries are its pivots; each is replaced by its inverse (one
        // division per tail coordinate).
        for t in HEAD..nt {
            check_pivot(t, a[t * nt + t].re(), scale)?;
            a[t * nt + t] = a[t * nt + t].recip();
        }
        // Schur complement into the head block (upper triangle and diagonal), and the head's
        // right-hand side.
        for i in 0..HEAD {
            for t in HEAD..nt {
                let w = a[i * nt + t] * a[t * nt + t];
                for kk in i..HEAD {
                    let v = w * a[kk * nt + t];
                    a[i * nt + kk] -= v;
                }
                let v = w * b[t];
                b[i] -= v;
            }
        }
        // LDL^T of the 5 x 5 complement (its upper triangle holds it; l[i][j] is stored at
        // [i][j] for j < i, d[j] at [j][j]).
        for i in 0..HEAD {
            for kk in (i + 1)..HEAD {
                a[kk * nt + i] = a[i * nt + kk];
            }
        }
        for j in 0..HEAD {
            let mut d = a[j * nt + j];
            for m in 0..j {
                d -= a[j * nt + m] * a[j * nt + m] * a[m * nt + m];
            }
            check_pivot(j, d.re(), scale)?;
            a[j * nt + j] = d;
            let inv = d.recip();
            for i in (j + 1)..HEAD {
                let mut s = a[i * nt + j];
                for m in 0..j {
                    s -= a[i * nt + m] * a[j * nt + m] * a[m * nt + m];
                }
                a[i * nt + j] = s * inv;
            }
        }
        for i in 0..HEAD {
            for m in 0..i {
                let v = a[i * nt + m] * b[m];
                b[i] -= v;
            }
        }
        for i in 0..HEAD {
            b[i] /= a[i * nt + i];
        }
        for i in (0..HEAD).rev() {
            for m in (i + 1)..HEAD {
                let v = a[m * nt + i] * b[m];
                b[i] -= v;
            }
        }
        // The tail: x_t = (b_t - C^T x_head) / D_t (C still in the head rows' tail columns).
        for t in HEAD..nt {
            let mut s = b[t];
            for i in 0..HEAD {
                s -= a[i * nt + t] * b[i];
            }
            b[t] = s * a[t * nt + t];
        }
        Ok(())
    }

    /// ddq = G(q)^-1 (g(F, q, dq) + g_w(w)) into `ddq` (length 3 + 5N). Allocation-free.
    ///
    /// # Errors
    /// [`FleetError::Length`], [`FleetError::NonFinite`] (checked first), and
    /// [`FleetError::MassMatrixNotPositiveDefinite`] naming the coordinate.
    pub fn accelerations<T: Scalar>(
        &self,
        q: &[T],
        dq: &[T],
        u: &[T],
        w: &[T],
        work: &mut FleetWork<T>,
        ddq: &mut [T],
    ) -> Result<(), FleetError> {
        let lay = self.layout;
        Self::check_len("q", lay.nq(), q.len())?;
        Self::check_len("dq", lay.nq(), dq.len())?;
        Self::check_len("u", lay.nu(), u.len())?;
        Self::check_len("w", index::DISTURBANCE_NAMES.len(), w.len())?;
        Self::check_len("ddq", lay.nq(), ddq.len())?;
        Self::check_len("workspace", lay.drones(), work.cables.len())?;
        self.check_finite(q, dq, u, w)?;
        let fail = |index: usize, value: f64| FleetError::MassMatrixNotPositiveDefinite {
            index,
            coordinate: lay.coord_names()[index].clone(),
            value,
        };
        // Attitudes first: each drone's rotation is solved here, and its thrust direction kept for
        // the translation block (one set of sines and cosines per drone).
        for (j, d) in self.params.drones.iter().enumerate() {
            let a = lay.attitude(j);
            let att = attitude([q[a], q[a + 1], q[a + 2]], [dq[a], dq[a + 1], dq[a + 2]]);
            work.thrust[j] = att.thrust_dir;
            let g = Model::attitude_mass(&d.inertia_q, &att);
            let h = Model::attitude_rhs(
                &d.inertia_q,
                &att,
                &[u[4 * j + 1], u[4 * j + 2], u[4 * j + 3]],
            );
            let scale = (0..3).fold(0.0_f64, |m, i| m.max(g[i][i].re().abs()));
            let dd = ldl_solve(&g, &h, scale).map_err(|(i, v)| fail(a + i, v))?;
            ddq[a..a + 3].copy_from_slice(&dd);
        }
        self.translation(q, dq, u, w, work);
        Self::translation_solve(work).map_err(|(t, v)| fail(lay.translation(t), v))?;
        for t in 0..work.ht.len() {
            ddq[lay.translation(t)] = work.ht[t];
        }
        Ok(())
    }

    /// The state-space dynamics dx = f(x, u) + f_w(w) (state order of
    /// [`FleetLayout::state_names`]) into `dx`. Allocation-free.
    ///
    /// # Errors
    /// As [`Fleet::accelerations`].
    pub fn dynamics<T: Scalar>(
        &self,
        x: &[T],
        u: &[T],
        w: &[T],
        work: &mut FleetWork<T>,
        dx: &mut [T],
    ) -> Result<(), FleetError> {
        let nq = self.layout.nq();
        Self::check_len("x", 2 * nq, x.len())?;
        Self::check_len("dx", 2 * nq, dx.len())?;
        Self::check_len("workspace", self.layout.drones(), work.cables.len())?;
        self.with_accelerations(x, u, w, work, |_, q, dq, ddq| {
            for i in 0..q.len() {
                dx[2 * i] = dq[i];
                dx[2 * i + 1] = ddq[i];
            }
        })
    }

    /// Splits `x` into the workspace's q and dq, computes ddq there, and hands all of it to `f`
    /// (the workspace's buffers are moved out for the call and put back, so nothing allocates).
    fn with_accelerations<T: Scalar, R>(
        &self,
        x: &[T],
        u: &[T],
        w: &[T],
        work: &mut FleetWork<T>,
        f: impl FnOnce(&FleetWork<T>, &[T], &[T], &[T]) -> R,
    ) -> Result<R, FleetError> {
        let nq = self.layout.nq();
        let (mut q, mut dq, mut ddq) = (
            std::mem::take(&mut work.q),
            std::mem::take(&mut work.dq),
            std::mem::take(&mut work.ddq),
        );
        for i in 0..nq {
            q[i] = x[2 * i];
            dq[i] = x[2 * i + 1];
        }
        let r = self
            .accelerations(&q, &dq, u, w, work, &mut ddq)
            .map(|()| f(work, &q, &dq, &ddq));
        (work.q, work.dq, work.ddq) = (q, dq, ddq);
        r
    }

    /// The mass matrix G(q) ((3 + 5N) x (3 + 5N), row-major, q's order). Allocates (a diagnostic).
    ///
    /// # Errors
    /// [`FleetError::Length`] for a `q` of the wrong length.
    pub fn mass_matrix<T: Scalar>(&self, q: &[T]) -> Result<Vec<T>, FleetError> {
        let lay = self.layout;
        let nq = lay.nq();
        Self::check_len("q", nq, q.len())?;
        let zero = k::<T>(0.0);
        let mut work = self.workspace::<T>();
        let (dq, u, w) = (vec![zero; nq], vec![zero; lay.nu()], [zero; 3]);
        self.translation(q, &dq, &u, &w, &mut work);
        let nt = work.ht.len();
        let mut g = vec![zero; nq * nq];
        for r in 0..nt {
            for c in 0..nt {
                g[lay.translation(r) * nq + lay.translation(c)] = work.mt[r * nt + c];
            }
        }
        for (j, d) in self.params.drones.iter().enumerate() {
            let a = lay.attitude(j);
            let att = attitude([q[a], q[a + 1], q[a + 2]], [zero; 3]);
            let ga = Model::attitude_mass(&d.inertia_q, &att);
            for r in 0..3 {
                for c in 0..3 {
                    g[(a + r) * nq + a + c] = ga[r][c];
                }
            }
        }
        Ok(g)
    }

    /// The cables' unit vectors rho_j (payload to drone j, ground frame), Drone 1 first.
    ///
    /// # Errors
    /// [`FleetError::Length`] for a `q` of the wrong length.
    pub fn cable_directions(&self, q: &[f64]) -> Result<Vec<[f64; 3]>, FleetError> {
        Self::check_len("q", self.layout.nq(), q.len())?;
        Ok((0..self.layout.drones())
            .map(|j| {
                let c = self.layout.cable(j);
                self.cable(j, q[c], q[c + 1], 0.0, 0.0).rho
            })
            .collect())
    }

    /// Ground-frame positions: the payload and every drone (Drone 1 first).
    ///
    /// # Errors
    /// [`FleetError::Length`] for a `q` of the wrong length.
    pub fn positions(&self, q: &[f64]) -> Result<FleetPositions, FleetError> {
        let mut drones = vec![[0.0; 3]; self.layout.drones()];
        let payload = self.positions_into(q, &mut drones)?;
        Ok(FleetPositions { payload, drones })
    }

    /// The drones' positions into `drones` (length N, Drone 1 first); returns the payload's.
    /// Allocation-free.
    ///
    /// # Errors
    /// [`FleetError::Length`] for a `q` or `drones` of the wrong length.
    pub fn positions_into(
        &self,
        q: &[f64],
        drones: &mut [[f64; 3]],
    ) -> Result<[f64; 3], FleetError> {
        Self::check_len("q", self.layout.nq(), q.len())?;
        Self::check_len("drones", self.layout.drones(), drones.len())?;
        let p = &self.params;
        let d1 = [q[0], q[1], q[2]];
        drones[0] = d1;
        let c1 = self.cable(0, q[6], q[7], 0.0, 0.0);
        let l1 = p.drones[0].l_r;
        let payload = [
            d1[0] - l1 * c1.rho[0],
            d1[1] - l1 * c1.rho[1],
            d1[2] - l1 * c1.rho[2],
        ];
        for (j, d) in p.drones.iter().enumerate().skip(1) {
            let c = self.layout.cable(j);
            let cj = self.cable(j, q[c], q[c + 1], 0.0, 0.0);
            drones[j] = [
                payload[0] + d.l_r * cj.rho[0],
                payload[1] + d.l_r * cj.rho[1],
                payload[2] + d.l_r * cj.rho[2],
            ];
        }
        Ok(payload)
    }

    /// Ground-frame velocities of the payload and every drone at state `x`.
    ///
    /// # Errors
    /// [`FleetError::Length`] for an `x` of the wrong length.
    pub fn velocities(&self, x: &[f64]) -> Result<FleetPositions, FleetError> {
        let mut drones = vec![[0.0; 3]; self.layout.drones()];
        let payload = self.velocities_into(x, &mut drones)?;
        Ok(FleetPositions { payload, drones })
    }

    /// The drones' velocities at state `x` into `drones` (length N, Drone 1 first); returns the
    /// payload's: v_Q1 = dxi_Q1, v_P = v_Q1 - L_1 (d rho_1/dalpha_1 dalpha_1 + d rho_1/dbeta_1
    /// dbeta_1), v_Qj = v_P + L_j (d rho_j/dalpha_j dalpha_j + d rho_j/dbeta_j dbeta_j).
    /// Allocation-free (the twin of [`Fleet::velocities`], as [`Fleet::positions_into`] is of
    /// [`Fleet::positions`]).
    ///
    /// # Errors
    /// [`FleetError::Length`] for an `x` or `drones` of the wrong length.
    pub fn velocities_into(
        &self,
        x: &[f64],
        drones: &mut [[f64; 3]],
    ) -> Result<[f64; 3], FleetError> {
        let lay = self.layout;
        Self::check_len("x", lay.nx(), x.len())?;
        Self::check_len("drones", lay.drones(), drones.len())?;
        let p = &self.params;
        let (q, dq) = (|i: usize| x[2 * i], |i: usize| x[2 * i + 1]);
        let cable = |j: usize| {
            let c = lay.cable(j);
            self.cable(j, q(c), q(c + 1), 0.0, 0.0)
        };
        let rate = |j: usize, cj: &Cable<f64>| {
            let c = lay.cable(j);
            let l = p.drones[j].l_r;
            core::array::from_fn::<f64, 3, _>(|i| l * (cj.ra[i] * dq(c) + cj.rb[i] * dq(c + 1)))
        };
        let v1 = [dq(0), dq(1), dq(2)];
        let r1 = rate(0, &cable(0));
        let payload: [f64; 3] = core::array::from_fn(|i| v1[i] - r1[i]);
        drones[0] = v1;
        for j in 1..lay.drones() {
            let rj = rate(j, &cable(j));
            drones[j] = core::array::from_fn(|i| payload[i] + rj[i]);
        }
        Ok(payload)
    }

    /// Cable tensions T_j (N, > 0 when taut), one per drone, from each drone's own Newton equation
    /// along its cable: T_j = rho_j . (R_j [0, 0, Fz_j] - m_Qj g e_z - m_Qj ddxi_Qj) (the
    /// conventions: for N >= 4 the payload's equation alone does not fix them). Without external
    /// drone forces (a fresh workspace); see [`Fleet::cable_tensions_into`] for them.
    ///
    /// # Errors
    /// As [`Fleet::accelerations`].
    pub fn cable_tensions(&self, x: &[f64], u: &[f64], w: &[f64]) -> Result<Vec<f64>, FleetError> {
        let mut out = vec![0.0; self.layout.drones()];
        self.cable_tensions_into(x, u, w, &mut self.workspace(), &mut out)?;
        Ok(out)
    }

    /// [`Fleet::cable_tensions`] into `out` (length N) with a workspace: allocation-free. With
    /// external drone forces F_j set on the workspace ([`FleetWork::set_drone_forces`]) they act
    /// in the accelerations and in each drone's equation:
    /// T_j = rho_j . (R_j [0, 0, Fz_j] + F_j - m_Qj g e_z - m_Qj ddxi_Qj).
    ///
    /// # Errors
    /// As [`Fleet::accelerations`]; [`FleetError::Length`] for an `out` of the wrong length.
    pub fn cable_tensions_into(
        &self,
        x: &[f64],
        u: &[f64],
        w: &[f64],
        work: &mut FleetWork<f64>,
        out: &mut [f64],
    ) -> Result<(), FleetError> {
        let lay = self.layout;
        Self::check_len("x", lay.nx(), x.len())?;
        Self::check_len("tensions", lay.drones(), out.len())?;
        Self::check_len("workspace", lay.drones(), work.cables.len())?;
        let p = &self.params;
        self.with_accelerations(x, u, w, work, |work, q, _, ddq| {
            let acc = |j: usize| {
                let c = lay.cable(j);
                let cj = &work.cables[j];
                let l = p.drones[j].l_r;
                core::array::from_fn::<f64, 3, _>(|i| {
                    l * (cj.ra[i] * ddq[c] + cj.rb[i] * ddq[c + 1] + cj.vp[i])
                })
            };
            let a1 = [ddq[0], ddq[1], ddq[2]];
            let r1 = acc(0);
            let a_p: [f64; 3] = core::array::from_fn(|i| a1[i] - r1[i]);
            for (j, d) in p.drones.iter().enumerate() {
                let a_j = if j == 0 {
                    a1
                } else {
                    let rj = acc(j);
                    core::array::from_fn(|i| a_p[i] + rj[i])
                };
                let at = lay.attitude(j);
                let att = attitude([q[at], q[at + 1], q[at + 2]], [0.0; 3]);
                let mut f: [f64; 3] = match work.drone_forces() {
                    None => core::array::from_fn(|i| {
                        att.thrust_dir[i] * u[4 * j]
                            - d.m_q * a_j[i]
                            - if i == 2 { d.m_q * p.g } else { 0.0 }
                    }),
                    Some(ext) => core::array::from_fn(|i| {
                        att.thrust_dir[i] * u[4 * j] + ext[j][i]
                            - d.m_q * a_j[i]
                            - if i == 2 { d.m_q * p.g } else { 0.0 }
                    }),
                };
                if let Some(g) = work.drag() {
                    for i in 0..3 {
                        f[i] += g[j + 1][i];
                    }
                }
                out[j] = dot(&work.cables[j].rho, &f);
            }
        })
    }

    /// Kinetic and potential energy, from body velocities and rates (not from G, so that it checks
    /// G).
    ///
    /// # Errors
    /// [`FleetError::Length`] for an `x` of the wrong length.
    pub fn energy(&self, x: &[f64]) -> Result<Energy, FleetError> {
        let lay = self.layout;
        Self::check_len("x", lay.nx(), x.len())?;
        let p = &self.params;
        let q: Vec<f64> = (0..lay.nq()).map(|i| x[2 * i]).collect();
        let pos = self.positions(&q)?;
        let vel = self.velocities(x)?;
        let sq = |v: &[f64; 3]| v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
        let mut kinetic = p.m_p * sq(&vel.payload);
        let mut potential = p.m_p * pos.payload[2];
        for (j, d) in p.drones.iter().enumerate() {
            let a = lay.attitude(j);
            let att = attitude(
                [x[2 * a], x[2 * a + 2], x[2 * a + 4]],
                [x[2 * a + 1], x[2 * a + 3], x[2 * a + 5]],
            );
            kinetic +=
                d.m_q * sq(&vel.drones[j]) + dot(&att.omega, &mat_vec(&d.inertia_q, &att.omega));
            potential += d.m_q * pos.drones[j][2];
        }
        Ok(Energy {
            kinetic: 0.5 * kinetic,
            potential: p.g * potential,
        })
    }
}

/// Ground-frame positions (or velocities) of the payload and every drone.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FleetPositions {
    /// The payload xi_P.
    pub payload: [f64; 3],
    /// The drones xi_Qj, Drone 1 first.
    pub drones: Vec<[f64; 3]>,
}
