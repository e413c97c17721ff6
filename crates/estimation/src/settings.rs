//! The filter's settings.

use crate::error::EstimationError;
use rollnash_baselines::DareSettings;
use serde::{Deserialize, Serialize};

/// Settings of a [`crate::KalmanFilter`]. `Default` gives the DARE solver's defaults and a
/// symmetry tolerance of 1e-10 (the DARE's own).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct KalmanSettings {
    /// The settings of the steady filter's DARE ([`rollnash_baselines::solve_dare`]), which
    /// checks them (a bad one is [`EstimationError::Dare`] naming the field). The time-varying
    /// filter does not use them.
    pub dare: DareSettings,
    /// Relative tolerance of the checks of `Q`, `R`, `P0`: symmetric to
    /// `|M[i, j] - M[j, i]| <= tol * max |M|`, and positive semi-definite when
    /// `M + tol * max |M| I` has a Cholesky factor. In [0, 1e-2]; 0 asks for exact symmetry and a
    /// positive-definite `Q` and `P0` in floating point.
    pub symmetry_tolerance: f64,
}

/// Largest [`KalmanSettings::symmetry_tolerance`]: beyond 1 % the check no longer says anything.
pub const MAX_SYMMETRY_TOLERANCE: f64 = 1e-2;

impl Default for KalmanSettings {
    fn default() -> Self {
        Self {
            dare: DareSettings::default(),
            symmetry_tolerance: 1e-10,
        }
    }
}

impl KalmanSettings {
    /// Checks the filter's own fields (the DARE checks its settings itself).
    ///
    /// # Errors
    /// [`EstimationError::InvalidSettings`] naming the field.
    pub fn validate(&self) -> Result<(), EstimationError> {
        let t = self.symmetry_tolerance;
        if !(t.is_finite() && (0.0..=MAX_SYMMETRY_TOLERANCE).contains(&t)) {
            return Err(EstimationError::InvalidSettings {
                field: "symmetry_tolerance",
                value: t,
                reason: "must be finite and in [0, 1e-2] (rollnash_estimation::MAX_SYMMETRY_TOLERANCE)",
            });
        }
        Ok(())
    }
}
