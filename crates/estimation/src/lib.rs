//! rollnash-estimation: the linear Kalman filter that gives rollnash's controllers a state
//! estimate when the scenario adds sensor noise (`[sensors] estimator = "kalman"`).
//!
//! The filter runs on the design's discrete linear model about its trim,
//!
//! ```text
//! z[k+1] = A z[k] + B v[k] + w[k],   w[k] ~ N(0, Q),
//! y[k]   = C z[k] + e[k],            e[k] ~ N(0, R),
//! ```
//!
//! with `z = x - x_trim`, `v = u - u_trim`, `w` and `e` white and independent (in rollnash
//! `C = I`: every state is measured; any m x n `C` works). Per sample `k`:
//!
//! ```text
//! update:   nu = y[k] - C z-[k],  S = C P- C^T + R,  L = P- C^T S^{-1},
//!           z+[k] = z-[k] + L nu,  P+ = (I - L C) P- (I - L C)^T + L R L^T   (Joseph form)
//! predict:  z-[k+1] = A z+[k] + B v[k],  P-[k+1] = A P+ A^T + Q
//! ```
//!
//! (Kalman, "A new approach to linear filtering and prediction problems", J. Basic Eng. 82,
//! 1960; Anderson and Moore, *Optimal Filtering*, 1979, chapters 3-4; the Joseph form: Bucy and
//! Joseph, *Filtering for Stochastic Processes with Applications to Guidance*, 1968.)
//!
//! Two filters ([`KalmanFilter`]):
//! - [`KalmanFilter::steady`]: the limit of that recursion, `P-` the stabilizing solution of the
//!   filter DARE `P = A P A^T - A P C^T (C P C^T + R)^{-1} C P A^T + Q`, solved by the project's
//!   own DARE solver ([`rollnash_baselines::solve_dare`]) as the dual control problem
//!   `(A^T, C^T, Q, R)`; the gain is fixed and a step costs four matrix-vector products;
//! - [`KalmanFilter::time_varying`]: the recursion itself from a given `P0`, with
//!   [`KalmanFilter::set_model`] to change `A`, `B` between steps (scheduled models).
//!
//! Both allocate nothing after construction (buffers sized at setup; `S` factored by an
//! in-place Cholesky). [`InnovationStats`] reports the normalized innovation squared, whose mean
//! is m for a consistent filter.
//!
//! What it does NOT do: no nonlinear filter (extended, unscented, particle), no smoothing, no
//! estimation of biases, delays or noise covariances; it does not know the quadrotor model, the
//! sensor suite or the scenario (the caller builds `A`, `B`, `C`, `Q`, `R`), and it does not
//! simulate.

#![cfg_attr(not(test), warn(unused_crate_dependencies))]

mod dense;
pub mod error;
pub mod filter;
pub mod settings;

pub use error::EstimationError;
pub use filter::{InnovationStats, KalmanFilter};
pub use settings::{KalmanSettings, MAX_SYMMETRY_TOLERANCE};
