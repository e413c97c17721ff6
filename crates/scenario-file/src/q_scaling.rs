//! Per-block scalings of the state weights `Q_j` (`[controller.q_scaling]` in a scenario file,
//! and the weight search of `cargo xtask tune`, docs/tuning.md): `q1` for Drone 1, `q2` for every
//! follower, for two drones (the paper's `Q_1`, `Q_2`) as for N. The scalings are part of the
//! scenario file; the design crate (`rollnash-design`, `weights` and `fleet_weights`) applies them.

use rollnash_model::NX;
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
    /// paper's weights is scaled entry by entry by it). The two-drone case of
    /// [`BlockScaling::per_fleet_state`].
    pub fn per_state(&self, own: usize) -> [f64; NX] {
        let f = self.per_fleet_state(2, own.clamp(1, 2));
        std::array::from_fn(|i| f[i])
    }

    /// The factor of every state of N = `drones` drones (the state order of
    /// [`rollnash_model::FleetLayout`], n = 6 + 10N) for drone `own` (1-based): `position` and
    /// `velocity` on Drone 1's position and its rates, `own_attitude` on drone `own`'s attitude
    /// and rates, `cables` on every cable's two angles and rates, `others_attitude` on every other
    /// drone's attitude and rates. For two drones the state order is the paper's, and this is the
    /// block map above. A drone outside 1..=N gets `others_attitude` on every attitude.
    pub fn per_fleet_state(&self, drones: usize, own: usize) -> Vec<f64> {
        let lay = rollnash_model::FleetLayout::new(drones);
        let mut f = vec![1.0; lay.nx()];
        // Coordinate c holds the states 2c (value) and 2c + 1 (rate).
        let mut set = |c: usize, v: f64| {
            f[2 * c] = v;
            f[2 * c + 1] = v;
        };
        for j in 0..drones {
            let a = lay.attitude(j);
            let att = if j + 1 == own {
                self.own_attitude
            } else {
                self.others_attitude
            };
            for c in a..a + 3 {
                set(c, att);
            }
            let k = lay.cable(j);
            set(k, self.cables);
            set(k + 1, self.cables);
        }
        // Drone 1's position (coordinates 0..3) and its rates.
        for c in 0..3 {
            f[2 * c] = self.position;
            f[2 * c + 1] = self.velocity;
        }
        f
    }
}

/// Per-block scalings of the drones' state weights (`[controller.q_scaling]` in a scenario):
/// `q1` scales Drone 1's `Q_1`, `q2` every follower's `Q_j` (`Q_2` for two drones), as `rho_w2`
/// sets every follower's `R_jj`. Default: every factor 1.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QScaling {
    /// Scalings of Drone 1's `Q_1`.
    pub q1: BlockScaling,
    /// Scalings of every follower's `Q_j` (Drone 2's `Q_2` for two drones).
    pub q2: BlockScaling,
}

impl QScaling {
    /// True when every factor is exactly 1 (the paper's weights).
    pub fn is_identity(&self) -> bool {
        self.q1.is_identity() && self.q2.is_identity()
    }

    /// The factor of every state of N = `drones` drones for drone `own`'s `Q_own` (1-based):
    /// `q1`'s block map for Drone 1, `q2`'s for every follower ([`BlockScaling::per_fleet_state`]).
    pub fn fleet_factors(&self, drones: usize, own: usize) -> Vec<f64> {
        let b = if own <= 1 { &self.q1 } else { &self.q2 };
        b.per_fleet_state(drones, own)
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

#[cfg(test)]
mod tests {
    use super::*;
    use rollnash_model::index as idx;

    /// The paper's block map, written out over `rollnash_model::index` (the two-drone state
    /// order), for drone `own` (1 or 2).
    fn paper_map(b: &BlockScaling, own: usize) -> [f64; NX] {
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
        let mut f = [f64::NAN; NX];
        for c in [idx::X1, idx::Y1, idx::Z1] {
            f[idx::pos(c)] = b.position;
            f[idx::vel(c)] = b.velocity;
        }
        let mut both = |coords: &[usize], v: f64| {
            for &c in coords {
                f[idx::pos(c)] = v;
                f[idx::vel(c)] = v;
            }
        };
        both(&own_att, b.own_attitude);
        both(
            &[idx::ALPHA1, idx::BETA1, idx::ALPHA2, idx::BETA2],
            b.cables,
        );
        both(&other_att, b.others_attitude);
        f
    }

    fn distinct() -> BlockScaling {
        BlockScaling {
            position: 2.0,
            velocity: 3.0,
            own_attitude: 5.0,
            cables: 7.0,
            others_attitude: 11.0,
        }
    }

    #[test]
    fn two_drones_give_the_paper_block_map() {
        let b = distinct();
        for own in [1, 2] {
            assert_eq!(b.per_state(own), paper_map(&b, own), "drone {own}");
            assert_eq!(b.per_fleet_state(2, own), paper_map(&b, own).to_vec());
        }
    }

    #[test]
    fn n_drones_scale_every_cable_and_attitude() {
        let b = distinct();
        let lay = rollnash_model::FleetLayout::new(4);
        let f = b.per_fleet_state(4, 3);
        assert_eq!(f.len(), lay.nx());
        assert_eq!(&f[..6], &[2.0, 3.0, 2.0, 3.0, 2.0, 3.0]);
        for j in 0..4 {
            let a = lay.attitude(j);
            let want = if j == 2 { 5.0 } else { 11.0 };
            assert!(
                f[2 * a..2 * (a + 3)].iter().all(|&v| v == want),
                "drone {}",
                j + 1
            );
            let k = lay.cable(j);
            assert!(
                f[2 * k..2 * (k + 2)].iter().all(|&v| v == 7.0),
                "cable {}",
                j + 1
            );
        }
        // q1 for Drone 1, q2 for every follower.
        let q = QScaling {
            q1: BlockScaling::default(),
            q2: b,
        };
        assert!(q.fleet_factors(4, 1).iter().all(|&v| v == 1.0));
        assert_eq!(q.fleet_factors(4, 3), f);
    }
}
