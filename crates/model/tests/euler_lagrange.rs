//! The closed-form forcing g(F, q, dq) + g_w(w) (and G) agree with the Euler-Lagrange equations
//! evaluated by automatic differentiation of the independently written Lagrangian L = T - U:
//!   d/dt dL/ddq - dL/dq = Q,  d/dt dL/ddq = (d2L/ddq dq) dq + (d2L/ddq ddq) ddq,
//! with Q from AD Jacobians of the thrust application points and W^T M.

mod common;
use common::*;
use num_dual::{Dual64, HyperDual64};
use rollnash_model::{Model, NQ, NW, Params};

/// (d2L/ddq2, (d2L/ddq dq) dq - dL/dq): the inertia matrix and the non-acceleration part of the
/// left-hand side of the Euler-Lagrange equations.
fn lagrange_terms(
    p: &Params,
    alpha_f: f64,
    q: &[f64; NQ],
    dq: &[f64; NQ],
) -> ([[f64; NQ]; NQ], [f64; NQ]) {
    let mut m = [[0.0; NQ]; NQ];
    for i in 0..NQ {
        for j in i..NQ {
            let qh: [HyperDual64; NQ] = std::array::from_fn(|k| HyperDual64::from(q[k]));
            let dqh: [HyperDual64; NQ] = std::array::from_fn(|k| {
                let e1 = if k == i { 1.0 } else { 0.0 };
                let e2 = if k == j { 1.0 } else { 0.0 };
                HyperDual64::new(dq[k], e1, e2, 0.0)
            });
            let v = lagrangian(p, alpha_f, &qh, &dqh).eps1eps2;
            m[i][j] = v;
            m[j][i] = v;
        }
    }
    let mut c = [0.0; NQ];
    for i in 0..NQ {
        // eps1 on dq_i, eps2 along the direction dq in q: eps1eps2 = sum_j d2L/(ddq_i dq_j) dq_j.
        let qh: [HyperDual64; NQ] =
            std::array::from_fn(|k| HyperDual64::new(q[k], 0.0, dq[k], 0.0));
        let dqh: [HyperDual64; NQ] = std::array::from_fn(|k| {
            HyperDual64::new(dq[k], if k == i { 1.0 } else { 0.0 }, 0.0, 0.0)
        });
        let mixed = lagrangian(p, alpha_f, &qh, &dqh).eps1eps2;
        let qd: [Dual64; NQ] =
            std::array::from_fn(|k| Dual64::new(q[k], if k == i { 1.0 } else { 0.0 }));
        let dqd: [Dual64; NQ] = std::array::from_fn(|k| Dual64::from(dq[k]));
        let dl_dq = lagrangian(p, alpha_f, &qd, &dqd).eps;
        c[i] = mixed - dl_dq;
    }
    (m, c)
}

#[test]
fn forcing_matches_euler_lagrange_by_ad() {
    let mut r = rng(20261213);
    let mut worst_rel: f64 = 0.0;
    for case in 0..60 {
        let (p, alpha_f) = if case == 0 {
            (Params::default(), 0.0)
        } else {
            random_params(&mut r)
        };
        let model = Model::new(p.clone(), alpha_f).unwrap();
        let q = random_q(&mut r);
        let dq = random_dq(&mut r, 2.0);
        let u = random_u(&mut r);
        let w = random_w(&mut r);
        let (m_ad, c_ad) = lagrange_terms(&p, alpha_f, &q, &dq);
        let q_gen = generalized_forces(&p, alpha_f, &q, &u, &w);
        let expected: [f64; NQ] = std::array::from_fn(|i| q_gen[i] - c_ad[i]);
        let g = model.forcing(&q, &dq, &u);
        let gw = model.disturbance_forcing(&q, &w);
        let got: [f64; NQ] = std::array::from_fn(|i| g[i] + gw[i]);
        let scale = max_abs(&expected).max(1.0);
        let err = max_abs(&std::array::from_fn::<f64, NQ, _>(|i| got[i] - expected[i]));
        assert!(
            err <= 1e-10 * scale,
            "case {case}: |g + g_w - EL| = {err:e} (scale {scale:e})\n got {got:?}\n exp {expected:?}"
        );
        worst_rel = worst_rel.max(err / scale);
        // The Lagrangian's Hessian in dq is G.
        let gm = model.mass_matrix(&q);
        let gscale = (0..NQ).fold(0.0_f64, |a, i| a.max(m_ad[i][i]));
        for i in 0..NQ {
            for j in 0..NQ {
                assert!(
                    (gm[i][j] - m_ad[i][j]).abs() <= 1e-12 * gscale,
                    "case {case}: G[{i}][{j}] {} vs {}",
                    gm[i][j],
                    m_ad[i][j]
                );
            }
        }
        // And the accelerations solve the AD Euler-Lagrange equations.
        let ddq = model.accelerations(&q, &dq, &u, &w).unwrap();
        for i in 0..NQ {
            let lhs: f64 = (0..NQ).map(|j| m_ad[i][j] * ddq[j]).sum::<f64>();
            assert!(
                (lhs - expected[i]).abs() <= 1e-9 * scale,
                "case {case}: EL residual {i}: {}",
                lhs - expected[i]
            );
        }
    }
    println!("worst relative forcing error: {worst_rel:e}");
}

#[test]
fn disturbance_forcing_is_linear_in_w() {
    let mut r = rng(7);
    let (p, alpha_f) = random_params(&mut r);
    let model = Model::new(p, alpha_f).unwrap();
    let q = random_q(&mut r);
    let w = random_w(&mut r);
    let g1 = model.disturbance_forcing(&q, &w);
    let w2: [f64; NW] = std::array::from_fn(|i| 2.0 * w[i]);
    let g2 = model.disturbance_forcing(&q, &w2);
    for i in 0..NQ {
        assert!((g2[i] - 2.0 * g1[i]).abs() < 1e-15);
    }
}
