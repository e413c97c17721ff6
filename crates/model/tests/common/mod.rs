//! Independent reference kinematics for the model tests, written directly from conventions.md
//! (not from the crate's closed form): positions as the chain xi_P = xi_Q1 - L rho1,
//! xi_Q2 = xi_P + L rho2; rotation matrices as the product Rz Ry Rx; body rates from the printed
//! formula; the Lagrangian L = T - U. Everything is generic over num-dual numbers so the tests can
//! differentiate it automatically.
#![allow(dead_code)]

use num_dual::DualNum;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rollnash_model::index::*;
use rollnash_model::{NQ, NU, NW, Params};

pub trait D: DualNum<Primitive = f64> + Copy {}
impl<T: DualNum<Primitive = f64> + Copy> D for T {}

fn c<T: D>(v: f64) -> T {
    T::from(v)
}

pub fn rz<T: D>(a: T) -> [[T; 3]; 3] {
    let (s, co) = a.sin_cos();
    let (z, o) = (c::<T>(0.0), c::<T>(1.0));
    [[co, -s, z], [s, co, z], [z, z, o]]
}
pub fn ry<T: D>(a: T) -> [[T; 3]; 3] {
    let (s, co) = a.sin_cos();
    let (z, o) = (c::<T>(0.0), c::<T>(1.0));
    [[co, z, s], [z, o, z], [-s, z, co]]
}
pub fn rx<T: D>(a: T) -> [[T; 3]; 3] {
    let (s, co) = a.sin_cos();
    let (z, o) = (c::<T>(0.0), c::<T>(1.0));
    [[o, z, z], [z, co, -s], [z, s, co]]
}
pub fn matmul<T: D>(a: &[[T; 3]; 3], b: &[[T; 3]; 3]) -> [[T; 3]; 3] {
    let mut r = [[c::<T>(0.0); 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            for k in 0..3 {
                r[i][j] += a[i][k] * b[k][j];
            }
        }
    }
    r
}
pub fn matvec<T: D>(a: &[[T; 3]; 3], v: &[T; 3]) -> [T; 3] {
    let mut r = [c::<T>(0.0); 3];
    for i in 0..3 {
        for k in 0..3 {
            r[i] += a[i][k] * v[k];
        }
    }
    r
}
/// Body-to-ground rotation R = Rz(psi) Ry(theta) Rx(phi).
pub fn rotation<T: D>(phi: T, theta: T, psi: T) -> [[T; 3]; 3] {
    matmul(&rz(psi), &matmul(&ry(theta), &rx(phi)))
}

/// rho1, rho2 straight from the conventions.
pub fn rhos<T: D>(alpha_f: f64, q: &[T; NQ]) -> ([T; 3], [T; 3]) {
    let s = rz(c::<T>(alpha_f));
    let (a1, b1, a2, b2) = (q[ALPHA1], q[BETA1], q[ALPHA2], q[BETA2]);
    let r1 = [b1.cos() * a1.cos(), b1.cos() * a1.sin(), b1.sin()];
    let r2 = [-(b2.cos() * a2.cos()), -(b2.cos() * a2.sin()), b2.sin()];
    (matvec(&s, &r1), matvec(&s, &r2))
}

/// (xi_Q1, xi_P, xi_Q2).
pub fn body_positions<T: D>(p: &Params, alpha_f: f64, q: &[T; NQ]) -> [[T; 3]; 3] {
    let (r1, r2) = rhos(alpha_f, q);
    let q1 = [q[X1], q[Y1], q[Z1]];
    let pp: [T; 3] = std::array::from_fn(|i| q1[i] - r1[i] * p.l_r);
    let q2: [T; 3] = std::array::from_fn(|i| pp[i] + r2[i] * p.l_r);
    [q1, pp, q2]
}

/// Omega_i from the conventions' printed formula, for attitude (phi, theta, psi) and rates.
pub fn body_rates<T: D>(eta: [T; 3], deta: [T; 3]) -> [T; 3] {
    let (phi, th) = (eta[0], eta[1]);
    let (dphi, dth, dpsi) = (deta[0], deta[1], deta[2]);
    [
        dphi - dpsi * th.sin(),
        dth * phi.cos() + dpsi * phi.sin() * th.cos(),
        -(dth * phi.sin()) + dpsi * phi.cos() * th.cos(),
    ]
}

pub fn pick<T: Copy>(v: &[T; NQ], idx: [usize; 3]) -> [T; 3] {
    [v[idx[0]], v[idx[1]], v[idx[2]]]
}

fn quad<T: D>(i: &[[f64; 3]; 3], w: &[T; 3]) -> T {
    let mut s = c::<T>(0.0);
    for r in 0..3 {
        for k in 0..3 {
            s += w[r] * w[k] * i[r][k];
        }
    }
    s
}

/// Lagrangian L = T - U with T, U exactly as printed in conventions.md. Velocities are obtained
/// here by the chain rule written out for the given q, dq (dual numbers carry derivatives in
/// both q and dq, so T is written through positions differentiated along dq with an inner dual).
pub fn lagrangian<T: D>(p: &Params, alpha_f: f64, q: &[T; NQ], dq: &[T; NQ]) -> T {
    // Body velocities: d/ds positions(q + s dq) at s = 0, with an inner Dual over T.
    let qs: [num_dual::Dual<T>; NQ] = std::array::from_fn(|i| num_dual::Dual::new(q[i], dq[i]));
    let pos = body_positions(p, alpha_f, &qs);
    let masses = [p.m_q1, p.m_p, p.m_q2];
    let mut kin = c::<T>(0.0);
    let mut pot = c::<T>(0.0);
    for b in 0..3 {
        let v = [pos[b][0].eps, pos[b][1].eps, pos[b][2].eps];
        kin += (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) * (0.5 * masses[b]);
        pot += pos[b][2].re * (masses[b] * p.g);
    }
    let om1 = body_rates(pick(q, ATTITUDE1), pick(dq, ATTITUDE1));
    let om2 = body_rates(pick(q, ATTITUDE2), pick(dq, ATTITUDE2));
    kin += quad(&p.inertia_q1, &om1) * 0.5 + quad(&p.inertia_q2, &om2) * 0.5;
    kin - pot
}

/// Position Jacobians d xi_b / dq (b = Q1, P, Q2) by forward-mode AD of [`body_positions`].
pub fn position_jacobians(p: &Params, alpha_f: f64, q: &[f64; NQ]) -> [[[f64; NQ]; 3]; 3] {
    let mut j = [[[0.0; NQ]; 3]; 3];
    for k in 0..NQ {
        let qd: [num_dual::Dual64; NQ] =
            std::array::from_fn(|i| num_dual::Dual64::new(q[i], if i == k { 1.0 } else { 0.0 }));
        let pos = body_positions(p, alpha_f, &qd);
        for b in 0..3 {
            for r in 0..3 {
                j[b][r][k] = pos[b][r].eps;
            }
        }
    }
    j
}

/// W(phi, theta) by AD of the body-rate formula with respect to the rates (Omega is linear in them).
pub fn rate_matrix(eta: [f64; 3]) -> [[f64; 3]; 3] {
    let mut w = [[0.0; 3]; 3];
    for k in 0..3 {
        let e: [num_dual::Dual64; 3] = std::array::from_fn(|i| num_dual::Dual64::from(eta[i]));
        let de: [num_dual::Dual64; 3] =
            std::array::from_fn(|i| num_dual::Dual64::new(0.0, if i == k { 1.0 } else { 0.0 }));
        let om = body_rates(e, de);
        for r in 0..3 {
            w[r][k] = om[r].eps;
        }
    }
    w
}

/// Generalized forces Q = sum_i J_Qi^T R_i [0,0,Fz_i] + W_i^T M_i + J_P^T w, from AD Jacobians.
pub fn generalized_forces(
    p: &Params,
    alpha_f: f64,
    q: &[f64; NQ],
    u: &[f64; NU],
    w: &[f64; NW],
) -> [f64; NQ] {
    let j = position_jacobians(p, alpha_f, q);
    let mut out = [0.0; NQ];
    let drones = [
        (0usize, ATTITUDE1, FZ1, [MX1, MY1, MZ1]),
        (2usize, ATTITUDE2, FZ2, [MX2, MY2, MZ2]),
    ];
    for (body, att, fz, mom) in drones {
        let r = rotation(q[att[0]], q[att[1]], q[att[2]]);
        let f = matvec(&r, &[0.0, 0.0, u[fz]]);
        for k in 0..NQ {
            for a in 0..3 {
                out[k] += j[body][a][k] * f[a];
            }
        }
        let wm = rate_matrix(pick(q, att));
        for c in 0..3 {
            for a in 0..3 {
                out[att[c]] += wm[a][c] * u[mom[a]];
            }
        }
    }
    for k in 0..NQ {
        for a in 0..3 {
            out[k] += j[1][a][k] * w[a];
        }
    }
    out
}

/// Random parameters around Table 1 (unequal masses, full SPD inertias) and a random alpha_F.
pub fn random_params(rng: &mut ChaCha8Rng) -> (Params, f64) {
    let mut inertia = || {
        // I = A A^T + diag, SPD with off-diagonal coupling.
        let a: [[f64; 3]; 3] =
            std::array::from_fn(|_| std::array::from_fn(|_| rng.random_range(-0.03..0.03)));
        let mut m = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                for k in 0..3 {
                    m[i][j] += a[i][k] * a[j][k];
                }
            }
            m[i][i] += 0.002;
        }
        m
    };
    let i1 = inertia();
    let i2 = inertia();
    let p = Params {
        m_q1: rng.random_range(0.3..1.0),
        m_q2: rng.random_range(0.3..1.0),
        m_p: rng.random_range(0.05..0.6),
        l_r: rng.random_range(0.5..2.0),
        inertia_q1: i1,
        inertia_q2: i2,
        g: 9.81,
        f_s: 50.0,
    };
    (p, rng.random_range(-3.1..3.1))
}

/// A random state away from the singularities (|theta_i|, |beta_i| < 1.2 rad).
pub fn random_q(rng: &mut ChaCha8Rng) -> [f64; NQ] {
    let mut q = [0.0; NQ];
    for i in [X1, Y1, Z1] {
        q[i] = rng.random_range(-3.0..3.0);
    }
    for i in [PHI1, PHI2, PSI1, PSI2, ALPHA1, ALPHA2] {
        q[i] = rng.random_range(-3.0..3.0);
    }
    for i in [THETA1, THETA2, BETA1, BETA2] {
        q[i] = rng.random_range(-1.2..1.2);
    }
    q
}

pub fn random_dq(rng: &mut ChaCha8Rng, scale: f64) -> [f64; NQ] {
    std::array::from_fn(|_| rng.random_range(-scale..scale))
}

pub fn random_u(rng: &mut ChaCha8Rng) -> [f64; NU] {
    let mut u = [0.0; NU];
    u[FZ1] = rng.random_range(2.0..12.0);
    u[FZ2] = rng.random_range(2.0..12.0);
    for i in [MX1, MY1, MZ1, MX2, MY2, MZ2] {
        u[i] = rng.random_range(-0.05..0.05);
    }
    u
}

pub fn random_w(rng: &mut ChaCha8Rng) -> [f64; NW] {
    std::array::from_fn(|_| rng.random_range(-1.0..1.0))
}

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

pub fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0_f64, |m, x| m.max(x.abs()))
}
