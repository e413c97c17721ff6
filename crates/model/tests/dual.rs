//! `dynamics` is differentiable by num-dual forward mode (as rollnash-linearize uses it): the
//! Dual64 directional derivative matches a central finite difference (test-only cross-check), and
//! the real part equals the f64 evaluation bit for bit.

mod common;
use common::*;
use num_dual::Dual64;
use rollnash_model::{Model, NU, NW, NX, join_state};

#[test]
fn dual_directional_derivative_matches_central_difference() {
    let mut r = rng(99);
    for case in 0..20 {
        let (p, alpha_f) = random_params(&mut r);
        let model = Model::new(p, alpha_f).unwrap();
        let x = join_state(&random_q(&mut r), &random_dq(&mut r, 1.0));
        let u = random_u(&mut r);
        let w = random_w(&mut r);
        let dir_x: [f64; NX] = std::array::from_fn(|_| random_dq(&mut r, 1.0)[0]);
        let dir_u: [f64; NU] = std::array::from_fn(|_| random_dq(&mut r, 1.0)[0]);
        let dir_w: [f64; NW] = std::array::from_fn(|_| random_dq(&mut r, 1.0)[0]);
        let xd: [Dual64; NX] = std::array::from_fn(|i| Dual64::new(x[i], dir_x[i]));
        let ud: [Dual64; NU] = std::array::from_fn(|i| Dual64::new(u[i], dir_u[i]));
        let wd: [Dual64; NW] = std::array::from_fn(|i| Dual64::new(w[i], dir_w[i]));
        let fd = model.dynamics(&xd, &ud, &wd).unwrap();
        let f0 = model.dynamics(&x, &u, &w).unwrap();
        let h = 1e-6;
        let shifted = |s: f64| {
            let xs: [f64; NX] = std::array::from_fn(|i| x[i] + s * dir_x[i]);
            let us: [f64; NU] = std::array::from_fn(|i| u[i] + s * dir_u[i]);
            let ws: [f64; NW] = std::array::from_fn(|i| w[i] + s * dir_w[i]);
            model.dynamics(&xs, &us, &ws).unwrap()
        };
        let (fp, fm) = (shifted(h), shifted(-h));
        for i in 0..NX {
            assert_eq!(fd[i].re, f0[i], "case {case}: real part differs at {i}");
            let central = (fp[i] - fm[i]) / (2.0 * h);
            assert!(
                (fd[i].eps - central).abs() <= 1e-6 * central.abs().max(1.0),
                "case {case}, dx[{i}]: AD {} vs FD {central}",
                fd[i].eps
            );
        }
    }
}
