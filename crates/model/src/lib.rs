//! # rollnash-model
//!
//! The nonlinear model of the paper *Rolling Nash control of two quadrotor drones carrying a
//! cable-suspended payload* (its "mathematical model" section): two quadrotors and a point-mass payload on two massless, taut cables of length L_r, with 13 generalized coordinates
//! q = [x1, y1, z1, phi1, theta1, psi1, alpha1, beta1, alpha2, beta2, phi2, theta2, psi2],
//! 26 states, 8 inputs u = [Fz1, Mx1, My1, Mz1, Fz2, Mx2, My2, Mz2] and a 3-component disturbance
//! force w on the payload. All conventions (frames, ZYX Euler angles, the sign flip of rho2,
//! the formation angle alpha_F) are those of docs/conventions.md.
//!
//! What it does:
//! - [`Params`]: Table 1 defaults, TOML/JSON, validation naming the failing field.
//! - [`Model`]: the Euler-Lagrange equations G(q) ddq = g(F, q, dq) + g_w(w) in closed form
//!   (derivation step by step in docs/model.md), generic over [`Scalar`] so that
//!   `num_dual::Dual64` (forward-mode automatic differentiation) can be pushed through
//!   [`Model::dynamics`] to get the exact Jacobians A, B_u, B_w; the solve uses a square-root-free
//!   LDL^T factorization of each diagonal block of G (no allocation).
//! - Derived quantities: body positions and velocities, cable tensions T_1, T_2 (slack detection),
//!   energy.
//! - [`integrate::rk4`]: fixed-step RK4 with sub-stepping for any state length.
//! - [`index`]: the named indices of q, x, u and w, the one definition of their order.
//! - [`fleet`]: the same physics for N >= 2 drones ([`Fleet`], [`FleetParams`]): per-drone masses,
//!   inertias, cable lengths and formation azimuths, runtime sizes, closed form body by body
//!   (the translation block solved through its arrowhead structure, O(N)), cable tensions from
//!   each drone's own equation; equal to [`Model`] for N = 2 to round-off. Its workspace
//!   [`FleetWork`] also carries what the practical constraints put on the bodies: the quadratic
//!   air drag `F_b = k_b |v_air - v_b| (v_air - v_b)` on the payload and every drone
//!   ([`FleetWork::set_air_drag`], computed from the cable directions the model evaluates anyway)
//!   and external forces on the drones ([`FleetWork::set_drone_forces`]).
//! - [`Plant`]: the one interface the closed loop integrates (state derivative, tensions, body
//!   positions over slices), implemented by both models; [`two_drone_params`] says when an
//!   N-drone parameter set is exactly the closed-form two-drone model.
//! - [`ModelParams`]: a parameter file of either model (the two-drone keys, or `m_p`, `g`, `f_s`
//!   and a `drones` array with per-drone defaults), TOML/JSON, validation naming drone and field.
//!
//! What it does NOT do: no control, no trim computation and no linearization (those live in
//! `rollnash-linearize`, which differentiates this crate's [`Model::dynamics`]), no scenarios and
//! no wind field (the air velocity comes from `rollnash_scenarios::wind`).
//! It assumes taut cables; [`Model::cable_tensions`] reports when that assumption breaks
//! (a tension <= 0), it does not switch to a slack-cable model.

#![cfg_attr(not(test), warn(unused_crate_dependencies))]

mod error;
pub mod fleet;
pub mod index;
pub mod integrate;
mod linalg;
mod model;
mod params;
mod params_file;
pub mod plant;

pub use error::{ModelError, ParamError, fmt_num};
pub use fleet::{
    DroneParams, Fleet, FleetError, FleetLayout, FleetParams, FleetPositions, FleetWork, MAX_DRONES,
};
pub use model::{BodyPositions, BodyVelocities, Energy, Model};
pub use num_dual;
pub use params::{Params, toml_error_message};
pub use params_file::{ModelParams, ModelParamsError};
pub use plant::{Plant, two_drone_params};

/// Number of generalized coordinates (q).
pub const NQ: usize = 13;
/// Number of states (x = q interleaved with dq).
pub const NX: usize = 26;
/// Number of inputs (u).
pub const NU: usize = 8;
/// Number of disturbance components (w).
pub const NW: usize = 3;

/// The scalar type the model is generic over: `f64` and num-dual's dual numbers (e.g.
/// `num_dual::Dual64`, nested duals) over f64.
///
/// num-dual 0.15's `DualNum` has no type parameter; its primitive is the associated type
/// `Primitive`, fixed here to f64.
pub trait Scalar: num_dual::DualNum<Primitive = f64> + Copy {}
impl<T: num_dual::DualNum<Primitive = f64> + Copy> Scalar for T {}

/// Splits a state x = [q0, dq0, q1, dq1, ...] into (q, dq).
pub fn split_state<T: Copy>(x: &[T; NX]) -> ([T; NQ], [T; NQ]) {
    let q = core::array::from_fn(|i| x[index::pos(i)]);
    let dq = core::array::from_fn(|i| x[index::vel(i)]);
    (q, dq)
}

/// Joins (q, dq) into the state x = [q0, dq0, q1, dq1, ...].
pub fn join_state<T: Copy>(q: &[T; NQ], dq: &[T; NQ]) -> [T; NX] {
    core::array::from_fn(|i| if i % 2 == 0 { q[i / 2] } else { dq[i / 2] })
}
