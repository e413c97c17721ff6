//! Energy checks with the crate's own RK4 at 1 kHz over 2 s:
//! - gravity only (thrusts and moments zero, no disturbance): total energy is conserved;
//! - with inputs: E(t) - E(0) equals the work of the generalized forces, integrated as an extra
//!   state whose rate is the power F_1.v_Q1 + F_2.v_Q2 + M_1.Omega_1 + M_2.Omega_2 + w.v_P
//!   (= Q . dq), with body velocities and rates from the independent reference kinematics.

mod common;
use common::*;
use num_dual::Dual64;
use rollnash_model::index::*;
use rollnash_model::{Model, ModelError, NQ, NU, NW, NX, Params, integrate::rk4, join_state};

const DT: f64 = 2.0;
const STEPS: usize = 2000; // 1 kHz

/// A start near the trim configuration with moderate random rates (rad/s, m/s).
fn start(r: &mut rand_chacha::ChaCha8Rng) -> [f64; NX] {
    let mut q = [0.0; NQ];
    q[BETA1] = 0.785 + 0.1 * random_dq(r, 1.0)[0];
    q[BETA2] = 0.785 + 0.1 * random_dq(r, 1.0)[0];
    for i in [PHI1, THETA1, PSI1, PHI2, THETA2, PSI2, ALPHA1, ALPHA2] {
        q[i] = random_dq(r, 0.2)[0];
    }
    let mut dq = random_dq(r, 0.3);
    for i in [X1, Y1, Z1] {
        dq[i] = random_dq(r, 1.0)[0];
    }
    join_state(&q, &dq)
}

#[test]
fn gravity_only_conserves_energy() {
    let mut r = rng(3);
    for case in 0..3 {
        let (p, alpha_f) = if case == 0 {
            (Params::default(), 0.0)
        } else {
            random_params(&mut r)
        };
        let model = Model::new(p, alpha_f).unwrap();
        let mut x = start(&mut r);
        let e0 = model.energy(&x);
        let u = [0.0; NU];
        let w = [0.0; NW];
        // Scale of the energy exchanged: |E(0)| or the largest kinetic energy reached.
        let mut scale = e0.total().abs().max(e0.kinetic);
        let mut worst: f64 = 0.0;
        for _ in 0..STEPS {
            x = rk4(|s| model.dynamics(s, &u, &w), &x, DT / STEPS as f64, 1).unwrap();
            let e = model.energy(&x);
            scale = scale.max(e.kinetic);
            worst = worst.max((e.total() - e0.total()).abs());
        }
        println!("case {case}: max |E - E0| = {worst:e} J, scale {scale:e} J");
        assert!(
            worst < 1e-8 * scale,
            "case {case}: drift {worst:e} vs scale {scale:e}"
        );
    }
}

/// Power of the generalized forces, from the reference kinematics (not the model's J).
fn power(p: &Params, alpha_f: f64, x: &[f64; NX], u: &[f64; NU], w: &[f64; NW]) -> f64 {
    let q: [f64; NQ] = std::array::from_fn(|i| x[pos(i)]);
    let dq: [f64; NQ] = std::array::from_fn(|i| x[vel(i)]);
    let qd: [Dual64; NQ] = std::array::from_fn(|i| Dual64::new(q[i], dq[i]));
    let b = body_positions(p, alpha_f, &qd);
    let v = |k: usize| [b[k][0].eps, b[k][1].eps, b[k][2].eps];
    let mut pw = 0.0;
    for (body, att, fz, mom) in [
        (0usize, ATTITUDE1, FZ1, [MX1, MY1, MZ1]),
        (2usize, ATTITUDE2, FZ2, [MX2, MY2, MZ2]),
    ] {
        let rot = rotation(q[att[0]], q[att[1]], q[att[2]]);
        let f = matvec(&rot, &[0.0, 0.0, u[fz]]);
        let vb = v(body);
        let om = body_rates(pick(&q, att), pick(&dq, att));
        for a in 0..3 {
            pw += f[a] * vb[a] + u[mom[a]] * om[a];
        }
    }
    let vp = v(1);
    pw + w[0] * vp[0] + w[1] * vp[1] + w[2] * vp[2]
}

#[test]
fn energy_change_equals_work_of_inputs() {
    let mut r = rng(11);
    for case in 0..3 {
        let (p, alpha_f) = if case == 0 {
            (Params::default(), 0.3)
        } else {
            random_params(&mut r)
        };
        let model = Model::new(p.clone(), alpha_f).unwrap();
        let x0 = start(&mut r);
        let u = {
            let mut u = random_u(&mut r);
            // Thrusts near hover of the whole system so it neither falls nor flies far away.
            let hover = 0.5 * p.g * (p.m_q1 + p.m_q2 + p.m_p);
            u[FZ1] = hover * (1.0 + 0.1 * random_dq(&mut r, 1.0)[0]);
            u[FZ2] = hover * (1.0 + 0.1 * random_dq(&mut r, 1.0)[0]);
            for i in [MX1, MY1, MZ1, MX2, MY2, MZ2] {
                u[i] *= 0.02; // small moments: keep the attitudes away from gimbal lock over 2 s
            }
            u
        };
        let w = random_w(&mut r);
        let e0 = model.energy(&x0).total();
        let rhs = |s: &[f64; NX + 1]| -> Result<[f64; NX + 1], ModelError> {
            let x: [f64; NX] = std::array::from_fn(|i| s[i]);
            let dx = model.dynamics(&x, &u, &w)?;
            let mut out = [0.0; NX + 1];
            out[..NX].copy_from_slice(&dx);
            out[NX] = power(&p, alpha_f, &x, &u, &w);
            Ok(out)
        };
        // Augmented state [x, work], integrated with `steps` RK4 steps over DT.
        let run = |steps: usize| {
            let mut s = [0.0; NX + 1];
            s[..NX].copy_from_slice(&x0);
            let mut worst: f64 = 0.0;
            let mut scale: f64 = 1.0;
            for _ in 0..steps {
                s = rk4(rhs, &s, DT / steps as f64, 1).unwrap();
                let x: [f64; NX] = std::array::from_fn(|i| s[i]);
                let e = model.energy(&x);
                scale = scale.max(s[NX].abs()).max(e.kinetic);
                worst = worst.max((e.total() - e0 - s[NX]).abs());
            }
            (worst, scale, s[NX])
        };
        let (worst, scale, work) = run(STEPS);
        let (worst_fine, _, _) = run(2 * STEPS);
        println!(
            "case {case}: work {work:.6} J, max |dE - W| = {worst:e} J at 1 kHz, {worst_fine:e} J at 2 kHz, scale {scale:e}"
        );
        // The residual is RK4 truncation error: it must shrink like h^4 (ratio 16 when h halves;
        // > 11 demanded, i.e. order > 3.5), whereas a wrong or missing term in g would leave an
        // h-independent discrepancy (ratio ~ 1) of order 1e-2 .. 1 J. Measured at 1 kHz: a few 1e-10
        // relative; 1e-8 relative bounds it with margin.
        assert!(
            worst < 1e-8 * scale,
            "case {case}: |dE - W| = {worst:e} vs scale {scale:e}"
        );
        assert!(
            worst / worst_fine > 11.0,
            "case {case}: residual not converging as h^4: {worst:e} -> {worst_fine:e}"
        );
        assert!(
            work.abs() > 1e-3,
            "inputs must do work for the test to mean something"
        );
    }
}
