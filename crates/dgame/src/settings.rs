//! The solver's settings: tolerances of the stage-system checks, optional outputs, parallelism and
//! the decoupling switch.

use faer::Par;

use crate::error::DgameError;

/// Typed, validated solver settings.
///
/// `#[non_exhaustive]`: build them from [`SolverSettings::default`] (or [`SolverSettings::new`])
/// and the `with_*` methods, or assign the public fields of a default value.
///
/// ```
/// use dgame::SolverSettings;
/// let s = SolverSettings::default().with_decouple(false).with_rcond_tolerance(1e-10);
/// assert!(!s.decouple && s.rcond_tolerance == 1e-10);
/// assert!(s.validate().is_ok());
/// ```
#[derive(Copy, Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct SolverSettings {
    /// A stage system whose smallest/largest |LU pivot| is at or below this is rejected
    /// ([`DgameError::SingularStage`]). Default 1e-14. Must be in [0, 1).
    pub pivot_tolerance: f64,
    /// A stage system whose reciprocal 1-norm condition number 1 / (||K||_1 ||K^{-1}||_1) is at or
    /// below this is rejected.
    /// Default 1e-12. Must be in [0, 1).
    pub rcond_tolerance: f64,
    /// Also compute psi\[k\] (n x n each, 2 n^3 flops per stage). Default false: the gains, the
    /// equilibrium and the first-stage law do not need it.
    pub compute_psi: bool,
    /// faer parallelism for the dense kernels. Default `Par::Seq` (the matrices are small).
    pub par: Par,
    /// Solve a game that splits exactly into independent sub-games (block-diagonal A, B, Q_i, S_i,
    /// R_ii after a permutation; see [`crate::decouple`]) one sub-game at a time. Same equilibrium
    /// up to rounding, same conditioning checks; default true. [`crate::Solver::blocks`] shows the
    /// split.
    pub decouple: bool,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            pivot_tolerance: 1e-14,
            rcond_tolerance: 1e-12,
            compute_psi: false,
            par: Par::Seq,
            decouple: true,
        }
    }
}

impl SolverSettings {
    /// The defaults (same as [`Default::default`]).
    pub fn new() -> Self {
        Self::default()
    }
    /// With [`SolverSettings::pivot_tolerance`] set.
    pub fn with_pivot_tolerance(mut self, tolerance: f64) -> Self {
        self.pivot_tolerance = tolerance;
        self
    }
    /// With [`SolverSettings::rcond_tolerance`] set.
    pub fn with_rcond_tolerance(mut self, tolerance: f64) -> Self {
        self.rcond_tolerance = tolerance;
        self
    }
    /// With [`SolverSettings::compute_psi`] set.
    pub fn with_compute_psi(mut self, compute_psi: bool) -> Self {
        self.compute_psi = compute_psi;
        self
    }
    /// With [`SolverSettings::par`] set.
    pub fn with_par(mut self, par: Par) -> Self {
        self.par = par;
        self
    }
    /// With [`SolverSettings::decouple`] set.
    pub fn with_decouple(mut self, decouple: bool) -> Self {
        self.decouple = decouple;
        self
    }

    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), DgameError> {
        check_stage_tolerances(self.pivot_tolerance, self.rcond_tolerance)
    }
}

/// The range check of the stage-system tolerances that the open-loop and the feedback settings
/// share: each finite and in [0, 1) ([`DgameError::InvalidSetting`] names the field).
pub(crate) fn check_stage_tolerances(pivot: f64, rcond: f64) -> Result<(), DgameError> {
    for (field, value) in [("pivot_tolerance", pivot), ("rcond_tolerance", rcond)] {
        if !(value.is_finite() && (0.0..1.0).contains(&value)) {
            return Err(DgameError::InvalidSetting {
                field,
                value,
                reason: "must be finite and in [0, 1)",
            });
        }
    }
    Ok(())
}
