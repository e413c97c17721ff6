//! The linear delay margin of a fixed-gain closed loop (docs/robustness.md, "Execution"): the
//! spectral radius of the design's discrete model closed by `u - u_eq = -K (x - x_ref)` when the
//! information of the other drones, and a central controller's commands, arrive `d` samples late,
//! and the largest `d` for which every delay up to it is stable.
//!
//! The delays are those the nonlinear closed loop runs (conventions in [`crate::practical`]: each
//! drone owns some states, drone j's inputs are rows 4j..4j+4), without packet loss. With
//! `x[k+1] = A x[k] + B u[k]` (deviations from the trim) and `K_rs` the gain from state s to
//! input r, the applied input is `u_r[k] = -sum_s K_rs x_s[k - L_rs]` with the lag
//!
//! - [`LoopExecution::Distributed`]: drone i = owner of input r uses its own states at once and
//!   every other state `d` samples late: `L_rs = 0` if state s is drone i's, else `d`.
//! - `Central(Station::Drone1)`: the controller on drone 1 sees drone 1's states at once, the
//!   others `d` late; drone 1 applies its rows at once, drone j >= 2 gets its rows `d` late:
//!   `L_rs = [s not drone 1's] d + [r not drone 1's] d`.
//! - `Central(Station::Ground)`: every state reaches the ground `d` late and every command goes
//!   back `d` late: `L_rs = 2 d`.
//!
//! Before the first packet the nonlinear loop holds the sample-0 states and the trim inputs; that
//! fixes the initial condition only, not the spectrum.
//!
//! With `D = max L` (d for distributed, 2d for central) the loop is the linear system of the stack
//! `X[k] = [x[k]; x[k-1]; ...; x[k-D]]` (size n (D + 1)):
//!
//! ```text
//!            [ A + M_0  M_1  ...  M_{D-1}  M_D ]
//!            [ I        0    ...  0        0   ]        M_L = -B (K o [L_rs = L])
//! X[k+1] =   [ 0        I    ...  0        0   ] X[k],  (o: entrywise product)
//!            [ ...                             ]
//!            [ 0        0    ...  I        0   ]
//! ```
//!
//! whose characteristic polynomial is `z^{nD} det(z I - A - sum_L z^{-L} M_L)`. It is stable iff
//! its spectral radius is below 1 (Jury; e.g. K. J. Astrom, B. Wittenmark, "Computer-Controlled
//! Systems", 3rd ed., 1997, section 2.6 on time delays). [`delayed_closed_loop`] returns that
//! matrix. [`delayed_spectral_radius`] computes the same radius from a smaller realization with
//! the delay line on the inputs instead of the states (module-private, documented there): the same
//! determinant times another power of z, so the same nonzero eigenvalues, with n + sum_r L_r
//! states instead of n (D + 1) (266 instead of 1066 for the paper's two drones, central, d = 20).

use crate::practical::Station;
use nalgebra::DMatrix;
use rollnash_linalg::{EigenError, spectral_radius};
use serde::Serialize;

/// The largest delay (samples) [`delay_margin`] and the closed-loop builders accept: 2 s at the
/// paper's 50 Hz. It bounds the matrices: a central loop at d has n (2d + 1) stacked states
/// (5226 for two drones at d = 100, 11256 for five).
pub const MAX_MARGIN_DELAY: usize = 100;

/// Where the fixed-gain controller runs (module docs give the lags of each).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum LoopExecution {
    /// Every drone applies its own rows of the gain to its own information.
    Distributed,
    /// One controller at the station sends every drone its rows.
    Central(Station),
}

impl LoopExecution {
    /// The largest lag D (samples) of a delay `d`: d distributed, 2d central.
    pub fn largest_lag(self, d: usize) -> usize {
        match self {
            LoopExecution::Distributed => d,
            LoopExecution::Central(_) => 2 * d,
        }
    }

    /// The lag of state `s`'s contribution to input `r` (module docs): `state_drone` owns the
    /// state, `input_drone` the input (0-based; drone 0 is drone 1 of the docs).
    pub fn lag(self, state_drone: usize, input_drone: usize, d: usize) -> usize {
        match self {
            LoopExecution::Distributed => {
                if state_drone == input_drone {
                    0
                } else {
                    d
                }
            }
            LoopExecution::Central(Station::Drone1) => {
                usize::from(state_drone != 0) * d + usize::from(input_drone != 0) * d
            }
            LoopExecution::Central(Station::Ground) => 2 * d,
        }
    }
}

/// The spectral radius of the delayed closed loop for every delay and the margin.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DelayMargin {
    /// `radius[d]`: the spectral radius at a delay of d samples, d = 0..=max_delay.
    pub radius: Vec<f64>,
    /// The largest d such that every delay 0..=d is stable (radius < 1); `None` when d = 0 is
    /// unstable. `Some(max_delay)` means "at least max_delay": no larger delay was tried.
    pub margin: Option<usize>,
}

/// Why a delayed closed loop could not be built or its radius computed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DelayMarginError {
    /// The model has no state or no input.
    #[error(
        "delayed closed loop: {matrix} is {rows}x{cols}: the model needs at least one state and one input"
    )]
    Empty {
        /// "A" or "B".
        matrix: &'static str,
        /// Its rows.
        rows: usize,
        /// Its columns.
        cols: usize,
    },
    /// A matrix does not have the shape A (n x n), B (n x m), K (m x n) imply.
    #[error(
        "delayed closed loop: {matrix} is {rows}x{cols}, expected {expected_rows}x{expected_cols}"
    )]
    Shape {
        /// "A", "B" or "K".
        matrix: &'static str,
        /// Its rows.
        rows: usize,
        /// Its columns.
        cols: usize,
        /// The rows it must have.
        expected_rows: usize,
        /// The columns it must have.
        expected_cols: usize,
    },
    /// An ownership list has the wrong length.
    #[error("delayed closed loop: {which} has {len} entries, expected {expected} (one per {per})")]
    OwnerLength {
        /// "owner" or "input_owner".
        which: &'static str,
        /// Its length.
        len: usize,
        /// The length it must have.
        expected: usize,
        /// "state" or "input".
        per: &'static str,
    },
    /// A state is owned by a drone that has no input (the drones are those of `input_owner`).
    #[error(
        "delayed closed loop: owner[{state}] = {drone}, but the drones of input_owner are 0..{drones} (0-based)"
    )]
    OwnerOutOfRange {
        /// The state.
        state: usize,
        /// The drone named.
        drone: usize,
        /// 1 + the largest drone of `input_owner`.
        drones: usize,
    },
    /// An entry of A, B or K is NaN or infinite.
    #[error("delayed closed loop: {matrix}[{row}, {col}] is not finite")]
    NonFinite {
        /// "A", "B" or "K".
        matrix: &'static str,
        /// Row of the first such entry (row-major order).
        row: usize,
        /// Its column.
        col: usize,
    },
    /// The delay is above [`MAX_MARGIN_DELAY`].
    #[error(
        "delayed closed loop: delay {delay} samples is above the limit {max} (rollnash_scenarios::delay_margin::MAX_MARGIN_DELAY)"
    )]
    DelayTooLarge {
        /// The delay asked for.
        delay: usize,
        /// [`MAX_MARGIN_DELAY`].
        max: usize,
    },
    /// The eigenvalues of the augmented matrix failed.
    #[error("delayed closed loop at d = {delay}: {error}")]
    Eigen {
        /// The delay (samples).
        delay: usize,
        /// The cause.
        error: EigenError,
    },
}

fn check_shape(
    matrix: &'static str,
    m: &DMatrix<f64>,
    expected_rows: usize,
    expected_cols: usize,
) -> Result<(), DelayMarginError> {
    let (rows, cols) = m.shape();
    if (rows, cols) != (expected_rows, expected_cols) {
        return Err(DelayMarginError::Shape {
            matrix,
            rows,
            cols,
            expected_rows,
            expected_cols,
        });
    }
    for row in 0..rows {
        for col in 0..cols {
            if !m[(row, col)].is_finite() {
                return Err(DelayMarginError::NonFinite { matrix, row, col });
            }
        }
    }
    Ok(())
}

/// Checks every argument; returns (n, m).
fn validate(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    k: &DMatrix<f64>,
    owner: &[usize],
    input_owner: &[usize],
    d: usize,
) -> Result<(usize, usize), DelayMarginError> {
    let (n, m) = b.shape();
    if n == 0 || m == 0 {
        return Err(DelayMarginError::Empty {
            matrix: "B",
            rows: n,
            cols: m,
        });
    }
    check_shape("A", a, n, n)?;
    check_shape("B", b, n, m)?;
    check_shape("K", k, m, n)?;
    if owner.len() != n {
        return Err(DelayMarginError::OwnerLength {
            which: "owner",
            len: owner.len(),
            expected: n,
            per: "state",
        });
    }
    if input_owner.len() != m {
        return Err(DelayMarginError::OwnerLength {
            which: "input_owner",
            len: input_owner.len(),
            expected: m,
            per: "input",
        });
    }
    let drones = input_owner.iter().max().map_or(0, |&j| j + 1);
    if let Some((state, &drone)) = owner.iter().enumerate().find(|&(_, &o)| o >= drones) {
        return Err(DelayMarginError::OwnerOutOfRange {
            state,
            drone,
            drones,
        });
    }
    if d > MAX_MARGIN_DELAY {
        return Err(DelayMarginError::DelayTooLarge {
            delay: d,
            max: MAX_MARGIN_DELAY,
        });
    }
    Ok((n, m))
}

/// The delay-augmented closed loop of `x[k+1] = a x[k] + b u[k]`, `u = -k xhat` under `exec` with
/// a delay of `d` samples (module docs): the n (D + 1) square matrix on the stack
/// `[x[k]; ...; x[k-D]]`, D = `exec.largest_lag(d)`. `owner[s]` is the drone (0-based) that owns
/// state s ([`crate::practical::state_owner`]), `input_owner[r]` the drone of input r. At d = 0 it
/// is `a - b k`.
///
/// # Errors
/// [`DelayMarginError`]: empty model, shapes, owner lengths or an owner with no input, a
/// non-finite entry, d above [`MAX_MARGIN_DELAY`].
pub fn delayed_closed_loop(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    k: &DMatrix<f64>,
    owner: &[usize],
    input_owner: &[usize],
    exec: LoopExecution,
    d: usize,
) -> Result<DMatrix<f64>, DelayMarginError> {
    let (n, m) = validate(a, b, k, owner, input_owner, d)?;
    let big_d = exec.largest_lag(d);
    let size = n * (big_d + 1);
    let mut out = DMatrix::zeros(size, size);
    out.view_mut((0, 0), (n, n)).copy_from(a);
    for r in 0..m {
        for s in 0..n {
            let g = k[(r, s)];
            if g == 0.0 {
                continue;
            }
            let col = exec.lag(owner[s], input_owner[r], d) * n + s;
            for i in 0..n {
                out[(i, col)] -= b[(i, r)] * g;
            }
        }
    }
    // The shift x[k-l] -> x[k-l-1].
    for i in n..size {
        out[(i, i - n)] = 1.0;
    }
    Ok(out)
}

/// The same loop as [`delayed_closed_loop`] with the delay line on the inputs: the state is x[k]
/// and, per input r with largest lag L_r (over its nonzero gains), the registers
/// `z_{r,1..L_r}` with
///
/// ```text
/// u_r[k] = y_{r,0}[k] + z_{r,1}[k],  z_{r,i}[k+1] = z_{r,i+1}[k] + y_{r,i}[k],  z_{r,L_r}[k+1] = y_{r,L_r}[k],
/// y_{r,L}[k] = -sum_{s: L_rs = L} K_rs x_s[k],
/// ```
///
/// so `z_{r,1}[k] = sum_{i >= 1} y_{r,i}[k - i]` and `u_r[k] = -sum_s K_rs x_s[k - L_rs]`, the
/// same input as the stack's. Both realize `x[k+1] = A x[k] - sum_L B K_L x[k-L]`; their
/// characteristic polynomials differ by a power of z only, so their nonzero eigenvalues (and the
/// spectral radius) agree. Size n + sum_r L_r. Arguments validated by the caller.
fn compact_closed_loop(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    k: &DMatrix<f64>,
    owner: &[usize],
    input_owner: &[usize],
    exec: LoopExecution,
    d: usize,
) -> DMatrix<f64> {
    let (n, m) = b.shape();
    let lag = |r: usize, s: usize| exec.lag(owner[s], input_owner[r], d);
    // Per input, its largest lag among its nonzero gains, and where its registers start.
    let lags: Vec<usize> = (0..m)
        .map(|r| {
            (0..n)
                .filter(|&s| k[(r, s)] != 0.0)
                .map(|s| lag(r, s))
                .max()
                .unwrap_or(0)
        })
        .collect();
    let mut start = Vec::with_capacity(m);
    let mut size = n;
    for &l in &lags {
        start.push(size);
        size += l;
    }
    let mut out = DMatrix::zeros(size, size);
    out.view_mut((0, 0), (n, n)).copy_from(a);
    for r in 0..m {
        // z_{r,i} sits at start[r] + i - 1.
        if lags[r] >= 1 {
            for i in 0..n {
                out[(i, start[r])] += b[(i, r)];
            }
            for i in 1..lags[r] {
                out[(start[r] + i - 1, start[r] + i)] = 1.0;
            }
        }
        for s in 0..n {
            let g = k[(r, s)];
            if g == 0.0 {
                continue;
            }
            match lag(r, s) {
                0 => {
                    for i in 0..n {
                        out[(i, s)] -= b[(i, r)] * g;
                    }
                }
                l => out[(start[r] + l - 1, s)] -= g,
            }
        }
    }
    out
}

/// The spectral radius of [`delayed_closed_loop`] (computed on the smaller input-side realization
/// of the same loop, which has the same nonzero eigenvalues).
///
/// # Errors
/// As [`delayed_closed_loop`], and [`DelayMarginError::Eigen`].
pub fn delayed_spectral_radius(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    k: &DMatrix<f64>,
    owner: &[usize],
    input_owner: &[usize],
    exec: LoopExecution,
    d: usize,
) -> Result<f64, DelayMarginError> {
    validate(a, b, k, owner, input_owner, d)?;
    radius_unchecked(a, b, k, owner, input_owner, exec, d)
}

/// [`delayed_spectral_radius`] on arguments already validated (for the largest delay, which
/// covers every smaller one).
fn radius_unchecked(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    k: &DMatrix<f64>,
    owner: &[usize],
    input_owner: &[usize],
    exec: LoopExecution,
    d: usize,
) -> Result<f64, DelayMarginError> {
    let m = compact_closed_loop(a, b, k, owner, input_owner, exec, d);
    spectral_radius("the delay-augmented closed loop", &m)
        .map_err(|error| DelayMarginError::Eigen { delay: d, error })
}

/// The spectral radius at every delay 0..=`max_delay` and the delay margin (see [`DelayMargin`]).
///
/// # Errors
/// As [`delayed_spectral_radius`]; [`DelayMarginError::DelayTooLarge`] when `max_delay` is above
/// [`MAX_MARGIN_DELAY`].
pub fn delay_margin(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    k: &DMatrix<f64>,
    owner: &[usize],
    input_owner: &[usize],
    exec: LoopExecution,
    max_delay: usize,
) -> Result<DelayMargin, DelayMarginError> {
    validate(a, b, k, owner, input_owner, max_delay)?;
    let radius = (0..=max_delay)
        .map(|d| radius_unchecked(a, b, k, owner, input_owner, exec, d))
        .collect::<Result<Vec<f64>, _>>()?;
    let stable = radius.iter().take_while(|&&r| r < 1.0).count();
    Ok(DelayMargin {
        margin: stable.checked_sub(1),
        radius,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random(rows: usize, cols: usize, scale: f64, rng: &mut ChaCha8Rng) -> DMatrix<f64> {
        DMatrix::from_fn(rows, cols, |_, _| scale * (2.0 * rng.random::<f64>() - 1.0))
    }

    /// The stack and the input-side realization have the same spectral radius, on a random
    /// 2-drone toy for every execution and a few delays.
    #[test]
    fn both_realizations_agree() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let (n, m) = (6, 4);
        let a = random(n, n, 0.5, &mut rng) + DMatrix::identity(n, n) * 0.5;
        let b = random(n, m, 0.3, &mut rng);
        let k = random(m, n, 0.8, &mut rng);
        let owner = [0, 0, 0, 1, 1, 1];
        let input_owner = [0, 0, 1, 1];
        let mut worst = 0.0_f64;
        for exec in [
            LoopExecution::Distributed,
            LoopExecution::Central(Station::Drone1),
            LoopExecution::Central(Station::Ground),
        ] {
            for d in 0..=4 {
                let stack = delayed_closed_loop(&a, &b, &k, &owner, &input_owner, exec, d).unwrap();
                assert_eq!(stack.nrows(), n * (exec.largest_lag(d) + 1));
                let r_stack = spectral_radius("stack", &stack).unwrap();
                let r = delayed_spectral_radius(&a, &b, &k, &owner, &input_owner, exec, d).unwrap();
                worst = worst.max((r - r_stack).abs());
            }
        }
        println!("stack vs input-side realization: largest radius difference {worst:.1e}");
        // Both are eigenvalues of well-conditioned matrices of size <= 54 computed to round-off;
        // 1e-10 leaves room for the (simple) dominant eigenvalue's condition number.
        assert!(worst < 1e-10, "{worst:e}");
    }
}
