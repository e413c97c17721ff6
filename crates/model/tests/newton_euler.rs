//! Newton-Euler consistency per body: with ddq from the model and the tensions from
//! `cable_tensions`, every body's own equation of motion holds (accelerations of the bodies from
//! AD of independently written positions, body rates from the conventions' formula):
//!   m_Q1 a_Q1 = R_1 Fz_1 e3 - m_Q1 g e3 - T_1 rho1
//!   m_Q2 a_Q2 = R_2 Fz_2 e3 - m_Q2 g e3 - T_2 rho2
//!   m_P  a_P  = T_1 rho1 + T_2 rho2 - m_P g e3 + w
//!   I_i dOmega_i + Omega_i x I_i Omega_i = M_i   (cables attached at the centre of mass: no torque)

mod common;
use common::*;
use num_dual::{Dual64, HyperDual64};
use rollnash_model::index::*;
use rollnash_model::{Model, NQ, join_state};

/// Body accelerations d2 xi / dt2 = J ddq + dq^T H dq via a hyperdual along (dq, dq, ddq).
fn body_accelerations(
    p: &rollnash_model::Params,
    alpha_f: f64,
    q: &[f64; NQ],
    dq: &[f64; NQ],
    ddq: &[f64; NQ],
) -> [[f64; 3]; 3] {
    let qh: [HyperDual64; NQ] =
        std::array::from_fn(|k| HyperDual64::new(q[k], dq[k], dq[k], ddq[k]));
    let pos = body_positions(p, alpha_f, &qh);
    std::array::from_fn(|b| std::array::from_fn(|a| pos[b][a].eps1eps2))
}

/// dOmega/dt via a dual along (dq, ddq).
fn body_rate_derivative(eta: [f64; 3], deta: [f64; 3], ddeta: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let e: [Dual64; 3] = std::array::from_fn(|i| Dual64::new(eta[i], deta[i]));
    let de: [Dual64; 3] = std::array::from_fn(|i| Dual64::new(deta[i], ddeta[i]));
    let om = body_rates(e, de);
    (
        std::array::from_fn(|i| om[i].re),
        std::array::from_fn(|i| om[i].eps),
    )
}

#[test]
fn every_body_obeys_newton_euler() {
    let mut r = rng(42);
    for case in 0..200 {
        let (p, alpha_f) = random_params(&mut r);
        let model = Model::new(p.clone(), alpha_f).unwrap();
        let q = random_q(&mut r);
        let dq = random_dq(&mut r, 2.0);
        let u = random_u(&mut r);
        let w = random_w(&mut r);
        let x = join_state(&q, &dq);
        let ddq = model.accelerations(&q, &dq, &u, &w).unwrap();
        let t = model.cable_tensions(&x, &u, &w).unwrap();
        let acc = body_accelerations(&p, alpha_f, &q, &dq, &ddq);
        let (r1, r2) = rhos(alpha_f, &q);
        let g = p.g;
        let tol = 1e-9;
        for (b, att, fz, m, rho, tension) in [
            (0usize, ATTITUDE1, FZ1, p.m_q1, r1, t[0]),
            (2usize, ATTITUDE2, FZ2, p.m_q2, r2, t[1]),
        ] {
            let rot = rotation(q[att[0]], q[att[1]], q[att[2]]);
            let thrust = matvec(&rot, &[0.0, 0.0, u[fz]]);
            for a in 0..3 {
                let force = thrust[a] - if a == 2 { m * g } else { 0.0 } - tension * rho[a];
                let res = m * acc[b][a] - force;
                assert!(
                    res.abs() < tol * force.abs().max(1.0),
                    "case {case}: drone body {b} axis {a}: residual {res:e}"
                );
            }
        }
        for a in 0..3 {
            let force = t[0] * r1[a] + t[1] * r2[a] - if a == 2 { p.m_p * g } else { 0.0 } + w[a];
            let res = p.m_p * acc[1][a] - force;
            assert!(
                res.abs() < tol * force.abs().max(1.0),
                "case {case}: payload axis {a}: residual {res:e}"
            );
        }
        for (att, inertia, mom) in [
            (ATTITUDE1, &p.inertia_q1, [MX1, MY1, MZ1]),
            (ATTITUDE2, &p.inertia_q2, [MX2, MY2, MZ2]),
        ] {
            let (om, dom) = body_rate_derivative(pick(&q, att), pick(&dq, att), pick(&ddq, att));
            let i_dom = matvec(inertia, &dom);
            let i_om = matvec(inertia, &om);
            let gyro = [
                om[1] * i_om[2] - om[2] * i_om[1],
                om[2] * i_om[0] - om[0] * i_om[2],
                om[0] * i_om[1] - om[1] * i_om[0],
            ];
            for a in 0..3 {
                let res = i_dom[a] + gyro[a] - u[mom[a]];
                assert!(
                    res.abs() < tol * 0.05,
                    "case {case}: rotation axis {a}: residual {res:e}"
                );
            }
        }
    }
}

#[test]
fn tensions_report_parallel_cables() {
    let model = Model::new(rollnash_model::Params::default(), 0.0).unwrap();
    // beta1 = beta2 = 0 with alpha1 = 0, alpha2 = pi: rho1 = rho2 = e_x, parallel cables.
    let mut q = [0.0; NQ];
    q[ALPHA2] = std::f64::consts::PI;
    let x = join_state(&q, &[0.0; NQ]);
    let e = model.cable_tensions(&x, &[5.0, 0.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0], &[0.0; 3]);
    assert!(
        matches!(e, Err(rollnash_model::ModelError::CablesParallel { .. })),
        "{e:?}"
    );
}
