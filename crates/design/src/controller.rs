//! The controller interface the closed loop samples at f_s.
//!
//! Controllers live in other crates (`rollnash-rhc`, `rollnash-baselines`); the adapters that implement
//! this trait for them are in [`crate::controllers`].

use faer::MatRef;
use rollnash_model::{NU, NX};

/// The fixed linear law `u = u_trim - gain (x - x_ref)`, written into `u` (its length is the
/// gain's rows; `x`, `x_ref` and `gain`'s columns have the state's length): the one kernel of
/// every fixed-gain controller, the two-drone [`crate::controllers::LinearFeedback`] and the
/// N-drone loop's. Each row is summed from zero in column order, so both give the same bits.
/// Allocation-free.
///
/// # Panics
/// When `gain` has fewer rows than `u`; the callers check the sizes before a run (the loop's
/// `check_sizes`, the fixed 8 x 26 arrays of the two-drone controller). A row is summed over the
/// shortest of the gain's columns, `x` and `x_ref`, and `u` is written as far as `u_trim` reaches.
pub fn linear_law(gain: MatRef<'_, f64>, u_trim: &[f64], x: &[f64], x_ref: &[f64], u: &mut [f64]) {
    for ((r, ur), &trim) in u.iter_mut().enumerate().zip(u_trim) {
        let mut acc = 0.0;
        // The row's entries in column order, zipped with the state (no index checks per entry).
        for ((&g, &xc), &rc) in gain.row(r).iter().zip(x).zip(x_ref) {
            acc += g * (xc - rc);
        }
        *ur = trim - acc;
    }
}

/// A discrete-time state-feedback controller sampled once per control period.
pub trait Controller {
    /// Short name used in outputs ("nash", "lqr").
    fn name(&self) -> &str;

    /// Computes the absolute input `u[j]` (trim included) from the measured state `x[j]`.
    ///
    /// `refs` is the reference window `x_ref[j], x_ref[j+1], ...`: it holds at least one entry; a
    /// controller with preview reads up to its horizon and repeats the last entry past the end.
    fn control(
        &mut self,
        j: usize,
        x: &[f64; NX],
        refs: &[[f64; NX]],
    ) -> Result<[f64; NU], ControllerError>;
}

/// Why a controller could not produce an input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControllerError {
    /// The open-loop Nash game has no (well-conditioned) solution at this stage of the horizon.
    #[error("no Nash solution at stage {stage} of the horizon: {reason}")]
    NoNashSolution {
        /// Stage k of the horizon whose stacked system was singular or ill-conditioned.
        stage: usize,
        /// The solver's description of the failure.
        reason: String,
    },
    /// The reference window was empty or the state had the wrong content.
    #[error("invalid controller input: {0}")]
    InvalidInput(String),
    /// Any other failure, described by the controller.
    #[error("controller failure: {0}")]
    Other(String),
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The kernel gives the formula's bits on a row-major and on a column-major view of the same
    /// gain (the two-drone array and the N-drone loop's matrix).
    #[test]
    fn linear_law_is_the_formula_on_either_layout() {
        let (rows, cols) = (3, 5);
        let g: Vec<f64> = (0..rows * cols).map(|k| (k as f64 * 0.37).sin()).collect();
        let x: Vec<f64> = (0..cols).map(|c| 1.0 + c as f64 / 7.0).collect();
        let x_ref: Vec<f64> = (0..cols).map(|c| (c as f64).cos()).collect();
        let u_trim = [6.0, -1.5, 0.25];
        let mut expected = [0.0; 3];
        for r in 0..rows {
            let mut acc = 0.0;
            for c in 0..cols {
                acc += g[r * cols + c] * (x[c] - x_ref[c]);
            }
            expected[r] = u_trim[r] - acc;
        }
        let mut by_rows = [0.0; 3];
        linear_law(
            MatRef::from_row_major_slice(&g, rows, cols),
            &u_trim,
            &x,
            &x_ref,
            &mut by_rows,
        );
        let col_major: Vec<f64> = (0..cols)
            .flat_map(|c| (0..rows).map(move |r| (r, c)))
            .map(|(r, c)| g[r * cols + c])
            .collect();
        let mut by_cols = [0.0; 3];
        linear_law(
            MatRef::from_column_major_slice(&col_major, rows, cols),
            &u_trim,
            &x,
            &x_ref,
            &mut by_cols,
        );
        let bits = |v: &[f64; 3]| v.map(f64::to_bits);
        assert_eq!(bits(&by_rows), bits(&expected));
        assert_eq!(bits(&by_cols), bits(&expected));
    }
}
