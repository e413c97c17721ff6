//! The solver's settings, one struct for every equilibrium: the stage-system tolerances, the
//! parallelism and the decoupling switch that every kind shares, which equilibrium
//! ([`InformationStructure`]), and the extras of one kind (`compute_psi` of the open-loop
//! recursion, [`StationarySettings`] of the stationary feedback solve).

use faer::Par;

use crate::error::BuildError;
use crate::information::InformationStructure;
use crate::stage::StageTolerances;

/// Largest [`StationarySettings::max_iterations`].
pub const MAX_ITERATIONS: usize = 100_000_000;

/// Typed, validated solver settings, shared by every equilibrium.
///
/// `#[non_exhaustive]`: build them from [`SolverSettings::default`] (the open-loop equilibrium),
/// [`SolverSettings::feedback`] and the `with_*` methods, or assign the public fields of a default
/// value.
///
/// ```
/// use dgame::{InformationStructure, SolverSettings};
/// let s = SolverSettings::default().with_decouple(false).with_rcond_tolerance(1e-10);
/// assert!(!s.decouple && s.rcond_tolerance == 1e-10);
/// assert_eq!(s.equilibrium, InformationStructure::OpenLoop);
/// assert!(s.validate().is_ok());
/// let f = SolverSettings::feedback().with_tolerance(1e-10).with_max_iterations(500);
/// assert_eq!(f.equilibrium, InformationStructure::Feedback);
/// assert!(f.validate().is_ok());
/// assert!(SolverSettings::feedback().with_compute_psi(true).validate().is_err());
/// ```
#[derive(Copy, Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct SolverSettings {
    /// Which equilibrium [`crate::Solver`] computes. Default [`InformationStructure::OpenLoop`].
    pub equilibrium: InformationStructure,
    /// A stage system whose smallest/largest |LU pivot| is at or below this is rejected
    /// ([`SolveError::SingularStage`](crate::SolveError::SingularStage)). Default 1e-14. Must be in [0, 1).
    pub pivot_tolerance: f64,
    /// A stage system whose reciprocal 1-norm condition number 1 / (||K||_1 ||K^{-1}||_1) is at or
    /// below this is rejected.
    /// Default 1e-12. Must be in [0, 1).
    pub rcond_tolerance: f64,
    /// Open-loop only: also compute psi\[k\] (n x n each, 2 n^3 flops per stage). Default false:
    /// the gains, the equilibrium and the first-stage law do not need it. Refused with
    /// [`InformationStructure::Feedback`] (whose laws need no state transition matrix).
    pub compute_psi: bool,
    /// faer parallelism for the dense kernels. Default `Par::Seq` (the matrices are small).
    pub par: Par,
    /// Solve a game that splits exactly into independent sub-games one sub-game at a time (see
    /// [`crate::decouple`]: block-diagonal A, B, Q_i, S_i, R_ii after a permutation, and for the
    /// feedback equilibrium the cross weights R_ij too). Same equilibrium up to rounding, same
    /// conditioning checks; default true. [`crate::Solver::blocks`] shows the split; the
    /// stationary feedback solve splits the same way.
    pub decouple: bool,
    /// The stationary feedback solve's extras ([`crate::stationary_feedback_nash`],
    /// [`crate::certify_stationary`]); the finite-horizon solvers do not read them.
    pub stationary: StationarySettings,
}

/// The extras of the stationary (infinite-horizon) feedback solve.
///
/// `#[non_exhaustive]`: start from [`StationarySettings::default`] or set them through
/// [`SolverSettings::with_tolerance`], [`SolverSettings::with_max_iterations`] and
/// [`SolverSettings::with_stationary_method`].
#[derive(Copy, Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct StationarySettings {
    /// Stop when max_i ||P_i^(t+1) - P_i^(t)||_max / max(1, ||P_i^(t+1)||_max) is at or below
    /// this. Default 1e-12. Must be finite and in (0, 1).
    pub tolerance: f64,
    /// Most iterations (stages) before [`SolveError::NotConverged`](crate::SolveError::NotConverged). Default 100 000. Must be in
    /// 1..=[`MAX_ITERATIONS`], and the iterations' work at most
    /// [`crate::feedback::MAX_STATIONARY_FLOPS`] for the game ([`SolveError::TooMuchWork`](crate::SolveError::TooMuchWork),
    /// checked before the first iteration).
    pub max_iterations: usize,
    /// How the fixed point is found. Default [`StationaryMethod::Lyapunov`] (with the
    /// fixed-point iteration as its fallback).
    pub method: StationaryMethod,
}

impl Default for StationarySettings {
    fn default() -> Self {
        Self {
            tolerance: 1e-12,
            max_iterations: 100_000,
            method: StationaryMethod::Lyapunov,
        }
    }
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            equilibrium: InformationStructure::OpenLoop,
            pivot_tolerance: 1e-14,
            rcond_tolerance: 1e-12,
            compute_psi: false,
            par: Par::Seq,
            decouple: true,
            stationary: StationarySettings::default(),
        }
    }
}

impl SolverSettings {
    /// The defaults (same as [`Default::default`]: the open-loop equilibrium).
    pub fn new() -> Self {
        Self::default()
    }
    /// The defaults with [`InformationStructure::Feedback`].
    pub fn feedback() -> Self {
        Self::default().with_equilibrium(InformationStructure::Feedback)
    }
    /// With [`SolverSettings::equilibrium`] set.
    pub fn with_equilibrium(mut self, equilibrium: InformationStructure) -> Self {
        self.equilibrium = equilibrium;
        self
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
    /// With [`StationarySettings::tolerance`] set.
    pub fn with_tolerance(mut self, tolerance: f64) -> Self {
        self.stationary.tolerance = tolerance;
        self
    }
    /// With [`StationarySettings::max_iterations`] set.
    pub fn with_max_iterations(mut self, max_iterations: usize) -> Self {
        self.stationary.max_iterations = max_iterations;
        self
    }
    /// With [`StationarySettings::method`] set.
    pub fn with_stationary_method(mut self, method: StationaryMethod) -> Self {
        self.stationary.method = method;
        self
    }

    /// Checks every field's range ([`BuildError::InvalidSetting`] names the field).
    pub fn validate(&self) -> Result<(), BuildError> {
        for (field, value) in [
            ("pivot_tolerance", self.pivot_tolerance),
            ("rcond_tolerance", self.rcond_tolerance),
        ] {
            if !(value.is_finite() && (0.0..1.0).contains(&value)) {
                return Err(BuildError::InvalidSetting {
                    field,
                    value,
                    reason: "must be finite and in [0, 1)",
                });
            }
        }
        if self.compute_psi && self.equilibrium != InformationStructure::OpenLoop {
            return Err(BuildError::InvalidSetting {
                field: "compute_psi",
                value: 1.0,
                reason: "psi exists for the open-loop equilibrium only",
            });
        }
        let st = &self.stationary;
        if !(st.tolerance.is_finite() && st.tolerance > 0.0 && st.tolerance < 1.0) {
            return Err(BuildError::InvalidSetting {
                field: "tolerance",
                value: st.tolerance,
                reason: "must be finite and in (0, 1)",
            });
        }
        if !(1..=MAX_ITERATIONS).contains(&st.max_iterations) {
            return Err(BuildError::InvalidSetting {
                field: "max_iterations",
                value: st.max_iterations as f64,
                reason: "must be in 1..=100000000 (dgame::feedback::MAX_ITERATIONS)",
            });
        }
        Ok(())
    }

    pub(crate) fn stage_tolerances(&self) -> StageTolerances {
        StageTolerances {
            pivot: self.pivot_tolerance,
            rcond: self.rcond_tolerance,
        }
    }
}

/// How [`crate::stationary_feedback_nash`] finds the fixed point (see [`crate::feedback`]).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub enum StationaryMethod {
    /// Lyapunov iterations (a recursion step, then every player's Stein equation for its gains),
    /// with the fixed-point iteration as the fallback.
    #[default]
    Lyapunov,
    /// The coupled Riccati iteration P^(t+1) = T(P^(t)) from S_i.
    FixedPoint,
}

impl StationaryMethod {
    /// The name in outputs: `lyapunov` or `fixed-point`.
    pub fn name(self) -> &'static str {
        match self {
            StationaryMethod::Lyapunov => "lyapunov",
            StationaryMethod::FixedPoint => "fixed-point",
        }
    }
}
