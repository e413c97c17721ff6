//! Named indices: the one definition of the order of q, x, u and w (conventions.md, "Coordinates,
//! state, inputs"). Nothing else in the workspace should use a bare number for these.

use core::ops::Range;

/// x1: Drone 1's centre of mass, ground x (m).
pub const X1: usize = 0;
/// y1: Drone 1's centre of mass, ground y (m).
pub const Y1: usize = 1;
/// z1: Drone 1's centre of mass, ground z, up (m).
pub const Z1: usize = 2;
/// phi1: Drone 1's roll (ZYX Euler angle, rad).
pub const PHI1: usize = 3;
/// theta1: Drone 1's pitch (rad).
pub const THETA1: usize = 4;
/// psi1: Drone 1's yaw (rad).
pub const PSI1: usize = 5;
/// alpha1: cable 1 azimuth in the transitional frame S (rad).
pub const ALPHA1: usize = 6;
/// beta1: cable 1 elevation (rad).
pub const BETA1: usize = 7;
/// alpha2: cable 2 azimuth (rad; rho2 carries a sign flip, see conventions).
pub const ALPHA2: usize = 8;
/// beta2: cable 2 elevation (rad).
pub const BETA2: usize = 9;
/// phi2: Drone 2's roll (rad).
pub const PHI2: usize = 10;
/// theta2: Drone 2's pitch (rad).
pub const THETA2: usize = 11;
/// psi2: Drone 2's yaw (rad).
pub const PSI2: usize = 12;

/// State index of a generalized coordinate: x = [q0, dq0, q1, dq1, ...].
pub const fn pos(coord: usize) -> usize {
    2 * coord
}
/// State index of a generalized coordinate's rate.
pub const fn vel(coord: usize) -> usize {
    2 * coord + 1
}

/// Fz1: Drone 1's thrust along its body z (N).
pub const FZ1: usize = 0;
/// Mx1: Drone 1's body-x moment (N m).
pub const MX1: usize = 1;
/// My1: Drone 1's body-y moment (N m).
pub const MY1: usize = 2;
/// Mz1: Drone 1's body-z moment (N m).
pub const MZ1: usize = 3;
/// Fz2: Drone 2's thrust (N).
pub const FZ2: usize = 4;
/// Mx2: Drone 2's body-x moment (N m).
pub const MX2: usize = 5;
/// My2: Drone 2's body-y moment (N m).
pub const MY2: usize = 6;
/// Mz2: Drone 2's body-z moment (N m).
pub const MZ2: usize = 7;
/// Drone 1's inputs u_1 (the columns of B_u1).
pub const DRONE1_INPUTS: Range<usize> = 0..4;
/// Drone 2's inputs u_2 (the columns of B_u2).
pub const DRONE2_INPUTS: Range<usize> = 4..8;

/// FxP: disturbance force on the payload, ground x (N).
pub const FXP: usize = 0;
/// FyP: ground y (N).
pub const FYP: usize = 1;
/// FzP: ground z (N).
pub const FZP: usize = 2;

/// The generalized coordinates in q's order.
pub const COORD_NAMES: [&str; 13] = [
    "x1", "y1", "z1", "phi1", "theta1", "psi1", "alpha1", "beta1", "alpha2", "beta2", "phi2",
    "theta2", "psi2",
];
/// The states in x's order: each coordinate followed by its rate ("d" + name).
pub const STATE_NAMES: [&str; 26] = [
    "x1", "dx1", "y1", "dy1", "z1", "dz1", "phi1", "dphi1", "theta1", "dtheta1", "psi1", "dpsi1",
    "alpha1", "dalpha1", "beta1", "dbeta1", "alpha2", "dalpha2", "beta2", "dbeta2", "phi2",
    "dphi2", "theta2", "dtheta2", "psi2", "dpsi2",
];
/// The inputs in u's order.
pub const INPUT_NAMES: [&str; 8] = ["Fz1", "Mx1", "My1", "Mz1", "Fz2", "Mx2", "My2", "Mz2"];
/// The disturbance components in w's order.
pub const DISTURBANCE_NAMES: [&str; 3] = ["FxP", "FyP", "FzP"];
/// The four cable angles (the "swing" angles of the Table 2 metric).
pub const CABLE_ANGLES: [usize; 4] = [ALPHA1, BETA1, ALPHA2, BETA2];
/// Drone 1's attitude (phi1, theta1, psi1).
pub const ATTITUDE1: [usize; 3] = [PHI1, THETA1, PSI1];
/// Drone 2's attitude (phi2, theta2, psi2).
pub const ATTITUDE2: [usize; 3] = [PHI2, THETA2, PSI2];
/// The translation/cable block of G: (x1, y1, z1, alpha1, beta1, alpha2, beta2).
pub const TRANSLATION_BLOCK: [usize; 7] = [X1, Y1, Z1, ALPHA1, BETA1, ALPHA2, BETA2];

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn state_names_follow_coordinate_names() {
        for (i, c) in COORD_NAMES.iter().enumerate() {
            assert_eq!(STATE_NAMES[pos(i)], *c);
            assert_eq!(STATE_NAMES[vel(i)], format!("d{c}"));
        }
    }
}
