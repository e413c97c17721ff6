//! Per-block scalings of the paper's state weights `Q_1`, `Q_2` (`[controller.q_scaling]` in a
//! scenario file, and the weight search of `cargo xtask tune`, docs/tuning.md). The scalings are
//! part of the scenario file; the design crate (`rollnash-design`, `weights`) applies them.

use rollnash_model::NX;
use rollnash_model::index as idx;
use serde::{Deserialize, Serialize};

/// Scalings of the blocks of one drone's state weight `Q_j` (every factor multiplies the printed
/// entries of its block; 1 leaves them). The blocks partition the 26 states of
/// `rollnash_model::index`:
///
/// - `position`: Drone 1's `x1, y1, z1` (the states `pos(X1..=Z1)`);
/// - `velocity`: their rates;
/// - `own_attitude`: the drone's own `phi, theta, psi` and their rates;
/// - `cables`: `alpha1, beta1, alpha2, beta2` and their rates;
/// - `others_attitude`: the other drone's `phi, theta, psi` and their rates.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BlockScaling {
    /// Factor on the position weights.
    pub position: f64,
    /// Factor on the velocity weights.
    pub velocity: f64,
    /// Factor on the drone's own attitude (and attitude-rate) weights.
    pub own_attitude: f64,
    /// Factor on the cable-angle (and rate) weights.
    pub cables: f64,
    /// Factor on the other drone's attitude (and rate) weights.
    pub others_attitude: f64,
}

impl Default for BlockScaling {
    fn default() -> Self {
        Self {
            position: 1.0,
            velocity: 1.0,
            own_attitude: 1.0,
            cables: 1.0,
            others_attitude: 1.0,
        }
    }
}

/// The names of [`BlockScaling`]'s fields, in declaration order (scenario TOML and tuning specs).
pub const BLOCK_NAMES: [&str; 5] = [
    "position",
    "velocity",
    "own_attitude",
    "cables",
    "others_attitude",
];

impl BlockScaling {
    /// The factors in the order of [`BLOCK_NAMES`].
    pub fn factors(&self) -> [f64; 5] {
        [
            self.position,
            self.velocity,
            self.own_attitude,
            self.cables,
            self.others_attitude,
        ]
    }

    /// Sets the factor named `name` (one of [`BLOCK_NAMES`]); `false` for an unknown name.
    pub fn set(&mut self, name: &str, value: f64) -> bool {
        let slot = match name {
            "position" => &mut self.position,
            "velocity" => &mut self.velocity,
            "own_attitude" => &mut self.own_attitude,
            "cables" => &mut self.cables,
            "others_attitude" => &mut self.others_attitude,
            _ => return false,
        };
        *slot = value;
        true
    }

    /// True when every factor is exactly 1.
    pub fn is_identity(&self) -> bool {
        self.factors().iter().all(|&f| f == 1.0)
    }

    /// The factor of every state for drone `own` (1 or 2): the block map above (`Q_own` of the
    /// paper's weights is scaled entry by entry by it).
    pub fn per_state(&self, own: usize) -> [f64; NX] {
        let (own_att, other_att) = if own == 1 {
            (
                [idx::PHI1, idx::THETA1, idx::PSI1],
                [idx::PHI2, idx::THETA2, idx::PSI2],
            )
        } else {
            (
                [idx::PHI2, idx::THETA2, idx::PSI2],
                [idx::PHI1, idx::THETA1, idx::PSI1],
            )
        };
        let mut f = [1.0; NX];
        for c in [idx::X1, idx::Y1, idx::Z1] {
            f[idx::pos(c)] = self.position;
            f[idx::vel(c)] = self.velocity;
        }
        let mut both = |coords: &[usize], v: f64| {
            for &c in coords {
                f[idx::pos(c)] = v;
                f[idx::vel(c)] = v;
            }
        };
        both(&own_att, self.own_attitude);
        both(
            &[idx::ALPHA1, idx::BETA1, idx::ALPHA2, idx::BETA2],
            self.cables,
        );
        both(&other_att, self.others_attitude);
        f
    }
}

/// Per-block scalings of both drones' state weights (`[controller.q_scaling]` in a scenario):
/// `q1` scales `Q_1`, `q2` scales `Q_2`. Default: every factor 1.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QScaling {
    /// Scalings of Drone 1's `Q_1`.
    pub q1: BlockScaling,
    /// Scalings of Drone 2's `Q_2`.
    pub q2: BlockScaling,
}

impl QScaling {
    /// True when every factor is exactly 1 (the paper's weights).
    pub fn is_identity(&self) -> bool {
        self.q1.is_identity() && self.q2.is_identity()
    }

    /// The first factor that is not finite and in [`crate::limits::WEIGHT_FACTOR_MIN`],
    /// [`crate::limits::WEIGHT_FACTOR_MAX`]], as `(field, value)` with the field named as in a
    /// scenario file (`"q1.position"`).
    pub fn first_invalid(&self) -> Option<(String, f64)> {
        use crate::limits::{WEIGHT_FACTOR_MAX, WEIGHT_FACTOR_MIN};
        for (drone, b) in [("q1", &self.q1), ("q2", &self.q2)] {
            for (name, v) in BLOCK_NAMES.iter().zip(b.factors()) {
                if !(v.is_finite() && (WEIGHT_FACTOR_MIN..=WEIGHT_FACTOR_MAX).contains(&v)) {
                    return Some((format!("{drone}.{name}"), v));
                }
            }
        }
        None
    }
}
