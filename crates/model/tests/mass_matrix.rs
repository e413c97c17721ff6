//! G(q) is symmetric positive definite and equals sum_k m_k J_k^T J_k + sum_i W_i^T I_i W_i built
//! from position Jacobians obtained by AD of independently written position functions.

mod common;
use common::*;
use proptest::prelude::*;
use rollnash_model::index::*;
use rollnash_model::{Model, NQ, Params};

fn reference_mass_matrix(p: &Params, alpha_f: f64, q: &[f64; NQ]) -> [[f64; NQ]; NQ] {
    let j = position_jacobians(p, alpha_f, q);
    let masses = [p.m_q1, p.m_p, p.m_q2];
    let mut g = [[0.0; NQ]; NQ];
    for b in 0..3 {
        for r in 0..NQ {
            for c in 0..NQ {
                for a in 0..3 {
                    g[r][c] += masses[b] * j[b][a][r] * j[b][a][c];
                }
            }
        }
    }
    for (att, inertia) in [(ATTITUDE1, &p.inertia_q1), (ATTITUDE2, &p.inertia_q2)] {
        let w = rate_matrix(pick(q, att));
        for r in 0..3 {
            for c in 0..3 {
                let mut s = 0.0;
                for a in 0..3 {
                    for b in 0..3 {
                        s += w[a][r] * inertia[a][b] * w[b][c];
                    }
                }
                g[att[r]][att[c]] += s;
            }
        }
    }
    g
}

/// Smallest Cholesky pivot relative to the largest diagonal entry (> 0 iff SPD).
fn min_relative_pivot(g: &[[f64; NQ]; NQ]) -> f64 {
    let mut l = [[0.0; NQ]; NQ];
    let scale = (0..NQ).fold(0.0_f64, |m, i| m.max(g[i][i]));
    let mut worst = f64::INFINITY;
    for j in 0..NQ {
        let mut d = g[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        worst = worst.min(d / scale);
        if d <= 0.0 {
            return worst;
        }
        l[j][j] = d.sqrt();
        for i in (j + 1)..NQ {
            let mut s = g[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s / l[j][j];
        }
    }
    worst
}

fn q_strategy() -> impl Strategy<Value = [f64; NQ]> {
    prop::array::uniform13(-3.0..3.0f64).prop_map(|mut q| {
        // Stay away from gimbal lock and from vertical cables, where G is singular.
        for i in [THETA1, THETA2, BETA1, BETA2] {
            q[i] *= 0.4;
        }
        q
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn mass_matrix_is_spd_and_matches_ad_jacobians(
        q in q_strategy(),
        seed in 0u64..1000,
    ) {
        let (p, alpha_f) = random_params(&mut rng(seed));
        let model = Model::new(p.clone(), alpha_f).unwrap();
        let g = model.mass_matrix(&q);
        for r in 0..NQ {
            for c in 0..NQ {
                prop_assert_eq!(g[r][c], g[c][r], "G not symmetric at ({}, {})", r, c);
            }
        }
        prop_assert!(min_relative_pivot(&g) > 0.0, "G not positive definite");
        let reference = reference_mass_matrix(&p, alpha_f, &q);
        let scale = (0..NQ).fold(0.0_f64, |m, i| m.max(reference[i][i]));
        for r in 0..NQ {
            for c in 0..NQ {
                prop_assert!(
                    (g[r][c] - reference[r][c]).abs() <= 1e-13 * scale,
                    "G[{}][{}] = {} vs reference {}", r, c, g[r][c], reference[r][c]
                );
            }
        }
    }
}

#[test]
fn mass_matrix_is_singular_at_gimbal_lock_and_reported() {
    let model = Model::new(Params::default(), 0.0).unwrap();
    let mut x = [0.0; rollnash_model::NX];
    x[pos(BETA1)] = 0.7;
    x[pos(BETA2)] = 0.7;
    x[pos(THETA2)] = std::f64::consts::FRAC_PI_2;
    let err = model.dynamics(&x, &[0.0; 8], &[0.0; 3]).unwrap_err();
    match err {
        rollnash_model::ModelError::MassMatrixNotPositiveDefinite { pivot, .. } => {
            assert!(ATTITUDE2.contains(&pivot), "pivot {pivot}")
        }
        e => panic!("unexpected error {e}"),
    }
}
