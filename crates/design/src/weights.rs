//! The paper's cost weights, and the mapping from a scenario's tuning factors to the rolling Nash
//! game and to the LQR baseline's weights (docs/conventions.md, "Controllers"). The weights are
//! the N = 2 case of [`FleetWeights`] ([`PaperWeights::fleet`]), and the game and the LQR weights
//! are built by the one construction every design uses ([`FleetWeights::nash_game`],
//! [`FleetWeights::lqr_weights`]); what is two-drone only stays here: the fixed-size form, the
//! [`QScaling`] of `Q_1` and `Q_2`, and [`PaperWeights::validate`]'s entry-naming checks.
//!
//! - Drone `i`'s cost in the game is
//!   `Gamma_i = 1/2 x[N]^T S_i x[N] + 1/2 sum_k (x^T Q_i x + u_i^T R_ii u_i)` with `S_i = Q_i` and
//!   `R_12 = R_21 = 0` ([`PaperWeights::nash_game`]);
//! - the centralized LQR minimizes `sum_k x^T Q~ x + u^T R~ u` with `Q~ = Q_1 + Q_2` and
//!   `R~ = blkdiag(R_11, R_22)` ([`PaperWeights::lqr_weights`]);
//! - `R_11 = rho_w1 diag(20, 100, 100, 100)` and `R_22 = rho_w2 I_4` ([`PaperWeights::new`]);
//! - optionally, per-block scalings of `Q_1` and `Q_2` ([`QScaling`], [`PaperWeights::scaled`]):
//!   the weight search of `cargo xtask tune` (docs/tuning.md) moves whole blocks of the printed
//!   diagonals. Every factor defaults to 1, and `x * 1.0 == x` exactly, so the default designs
//!   are bit-identical to the unscaled ones.
//!
//! The printed diagonals of `Q_1`, `Q_2` apply entry by entry to the state order of
//! `rollnash_model::index` (each coordinate of `q` followed by its rate); docs/conventions.md says
//! why that order, and not the paper's printed list of `x`, is the one consistent with its text.

use crate::fleet_weights::{FleetWeights, r_diag_unchecked};
use dgame::Game;
use nalgebra::DMatrix;
use rollnash_baselines::DareError;
use rollnash_linearize::DiscreteModel;
use rollnash_model::NX;
use serde::{Deserialize, Serialize};

// The printed diagonals live with the rule that generalizes them to N drones (fleet_weights, which
// this module builds on); their two-drone names stay these.
pub use crate::fleet_weights::NashGameError;
pub use crate::fleet_weights::{INPUTS_PER_DRONE, Q1_DIAG, Q2_DIAG, R11_DIAG, R22_DIAG};
pub use rollnash_scenario_file::q_scaling::{BLOCK_NAMES, BlockScaling, QScaling};

/// A weight that cannot be used: non-finite, negative, or zero where it must be positive.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("weight {matrix}[{index}] = {value} must be {requirement}")]
pub struct WeightError {
    /// `"Q_1"`, `"Q_2"`, `"R_11"` or `"R_22"`.
    pub matrix: &'static str,
    /// Index on the diagonal.
    pub index: usize,
    /// The value found.
    pub value: f64,
    /// `"finite and >= 0"` (state weights) or `"finite and > 0"` (input weights).
    pub requirement: &'static str,
}

/// The diagonal weights of both drones' costs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PaperWeights {
    /// Diagonal of `Q_1` (and `S_1`).
    pub q1: [f64; NX],
    /// Diagonal of `Q_2` (and `S_2`).
    pub q2: [f64; NX],
    /// Diagonal of `R_11`.
    pub r11: [f64; INPUTS_PER_DRONE],
    /// Diagonal of `R_22`.
    pub r22: [f64; INPUTS_PER_DRONE],
}

impl PaperWeights {
    /// The paper's weights with the tuning factors `rho_w1` (scales `R_11`) and `rho_w2` (scales
    /// `R_22`). Not validated here: [`PaperWeights::validate`] is.
    pub fn new(rho_w1: f64, rho_w2: f64) -> Self {
        Self {
            q1: Q1_DIAG,
            q2: Q2_DIAG,
            r11: r_diag_unchecked(1, rho_w1),
            r22: r_diag_unchecked(2, rho_w2),
        }
    }

    /// The same weights as the N = 2 [`FleetWeights`] (drone 1 the leader, drone 2 the
    /// follower), copied entry by entry and not validated: the form the one construction of the
    /// game ([`FleetWeights::nash_game`]) and of the LQR weights ([`FleetWeights::lqr_weights`])
    /// takes. For unscaled weights it equals `FleetWeights::new(&[rho_w1, rho_w2])` bit for bit.
    pub fn fleet(&self) -> FleetWeights {
        FleetWeights {
            q: vec![self.q1.to_vec(), self.q2.to_vec()],
            r: vec![self.r11, self.r22],
        }
    }

    /// These weights with the blocks of `Q_1` and `Q_2` multiplied by `scaling`'s factors
    /// ([`BlockScaling`] names the blocks). With every factor 1 the result equals `self` bit for
    /// bit. Not validated here ([`PaperWeights::validate`] catches a non-finite or negative
    /// product).
    pub fn scaled(&self, scaling: &QScaling) -> Self {
        let f1 = scaling.q1.per_state(1);
        let f2 = scaling.q2.per_state(2);
        Self {
            q1: std::array::from_fn(|i| self.q1[i] * f1[i]),
            q2: std::array::from_fn(|i| self.q2[i] * f2[i]),
            r11: self.r11,
            r22: self.r22,
        }
    }

    /// Checks that every weight is finite, `Q_i` is non-negative and `R_ii` is positive.
    ///
    /// # Errors
    /// The first offending entry, as a [`WeightError`].
    pub fn validate(&self) -> Result<(), WeightError> {
        let check = |matrix, d: &[f64], ok: fn(f64) -> bool, requirement| match d
            .iter()
            .position(|&v| !ok(v))
        {
            Some(index) => Err(WeightError {
                matrix,
                index,
                value: d[index],
                requirement,
            }),
            None => Ok(()),
        };
        let nonneg = |v: f64| v.is_finite() && v >= 0.0;
        let pos = |v: f64| v.is_finite() && v > 0.0;
        check("Q_1", &self.q1, nonneg, "finite and >= 0")?;
        check("Q_2", &self.q2, nonneg, "finite and >= 0")?;
        check("R_11", &self.r11, pos, "finite and > 0")?;
        check("R_22", &self.r22, pos, "finite and > 0")
    }

    /// The rolling Nash game of the two drones over `horizon` steps of the discrete model
    /// `x[k+1] = A_d x[k] + B_u1 u_1[k] + B_u2 u_2[k]` (`B_ud = [B_u1 | B_u2]`, four columns each):
    /// Drone `i` has `Q_i`, `S_i = Q_i` and `R_ii`, and no cross weights. With `preview` both drones
    /// get references (zero here; the rolling controller writes them at every sample). It is
    /// [`FleetWeights::nash_game`] of [`PaperWeights::fleet`], every drone alone.
    ///
    /// Call [`PaperWeights::validate`] first: dgame checks shapes and finiteness, not signs.
    ///
    /// # Errors
    /// [`NashGameError::ModelShape`] for a model that is not the two-drone one (`A_d` 26x26,
    /// `B_ud` 26x8); [`NashGameError::Game`] when dgame refuses the game (a zero horizon, a
    /// non-finite entry).
    pub fn nash_game(
        &self,
        discrete: &DiscreteModel,
        horizon: usize,
        preview: bool,
    ) -> Result<Game, NashGameError> {
        self.fleet()
            .nash_game(&discrete.a_d, &discrete.b_ud, None, horizon, preview)
    }

    /// The centralized LQR weights `(Q~, R~) = (Q_1 + Q_2, blkdiag(R_11, R_22))` (26x26, 8x8):
    /// [`FleetWeights::lqr_weights`] of [`PaperWeights::fleet`].
    ///
    /// # Errors
    /// [`DareError::NonFinite`] for a non-finite weight (the shapes are fixed by the types); call
    /// [`PaperWeights::validate`] first for an error that names the entry and its requirement.
    pub fn lqr_weights(&self) -> Result<(DMatrix<f64>, DMatrix<f64>), DareError> {
        self.fleet().lqr_weights()
    }
}

impl Default for PaperWeights {
    fn default() -> Self {
        Self::new(1.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rollnash_model::NU;
    use rollnash_model::index as idx;

    #[test]
    fn validation_names_the_entry() {
        assert_eq!(PaperWeights::default().validate(), Ok(()));
        let e = PaperWeights::new(-1.0, 1.0).validate().unwrap_err();
        assert_eq!((e.matrix, e.index, e.value), ("R_11", 0, -20.0));
        assert_eq!(e.to_string(), "weight R_11[0] = -20 must be finite and > 0");
        let mut w = PaperWeights::default();
        w.q2[7] = f64::NAN;
        assert_eq!(w.validate().unwrap_err().matrix, "Q_2");
        w = PaperWeights::new(1.0, 0.0);
        assert_eq!(w.validate().unwrap_err().matrix, "R_22");
    }

    #[test]
    fn identity_scaling_is_bit_identical() {
        let w = PaperWeights::new(0.3, 7.0);
        let s = w.scaled(&QScaling::default());
        assert_eq!(s, w);
        for i in 0..NX {
            assert_eq!(s.q1[i].to_bits(), w.q1[i].to_bits());
            assert_eq!(s.q2[i].to_bits(), w.q2[i].to_bits());
        }
        assert!(QScaling::default().is_identity());
        assert_eq!(QScaling::default().first_invalid(), None);
    }

    #[test]
    fn every_block_scales_its_states_only() {
        // Distinct powers of two per block: each state's factor tells which block it fell in,
        // and the products are exact.
        let factors = [2.0, 4.0, 8.0, 16.0, 32.0];
        let block = |f: [f64; 5]| BlockScaling {
            position: f[0],
            velocity: f[1],
            own_attitude: f[2],
            cables: f[3],
            others_attitude: f[4],
        };
        let s = QScaling {
            q1: block(factors),
            q2: block(factors.map(|f| 1.0 / f)),
        };
        let w = PaperWeights::default().scaled(&s);
        let ratio1: Vec<f64> = (0..NX).map(|i| w.q1[i] / Q1_DIAG[i]).collect();
        let ratio2: Vec<f64> = (0..NX).map(|i| Q2_DIAG[i] / w.q2[i]).collect();
        let expect = |own: [usize; 3], other: [usize; 3]| {
            let mut e = [0.0; NX];
            for c in 0..rollnash_model::NQ {
                let (p, v) = if [idx::X1, idx::Y1, idx::Z1].contains(&c) {
                    (2.0, 4.0)
                } else if own.contains(&c) {
                    (8.0, 8.0)
                } else if other.contains(&c) {
                    (32.0, 32.0)
                } else {
                    (16.0, 16.0)
                };
                e[idx::pos(c)] = p;
                e[idx::vel(c)] = v;
            }
            e.to_vec()
        };
        let d1 = [idx::PHI1, idx::THETA1, idx::PSI1];
        let d2 = [idx::PHI2, idx::THETA2, idx::PSI2];
        assert_eq!(ratio1, expect(d1, d2));
        assert_eq!(ratio2, expect(d2, d1));
        assert_eq!(w.r11, PaperWeights::default().r11);
        let mut bad = s;
        bad.q2.cables = 0.0;
        assert_eq!(bad.first_invalid(), Some(("q2.cables".to_string(), 0.0)));
        let mut b = BlockScaling::default();
        assert!(b.set("others_attitude", 3.0) && !b.set("yaw", 1.0));
        assert_eq!(b.others_attitude, 3.0);
    }

    #[test]
    fn lqr_weights_are_the_sum_and_the_block_diagonal() {
        let w = PaperWeights::new(2.0, 3.0);
        let (q, r) = w.lqr_weights().unwrap();
        assert_eq!(q.shape(), (NX, NX));
        assert_eq!(r.shape(), (NU, NU));
        for i in 0..NX {
            assert_eq!(q[(i, i)], Q1_DIAG[i] + Q2_DIAG[i]);
        }
        assert_eq!(q[(0, 1)], 0.0);
        assert_eq!(r[(0, 0)], 40.0);
        assert_eq!(r[(3, 3)], 200.0);
        assert_eq!(r[(4, 4)], 3.0);
        assert_eq!(r[(3, 4)], 0.0);
        let mut bad = PaperWeights::default();
        bad.r22[1] = f64::NAN;
        assert!(matches!(
            bad.lqr_weights(),
            Err(DareError::NonFinite { .. })
        ));
    }
}
