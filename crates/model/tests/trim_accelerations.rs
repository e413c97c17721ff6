//! At the closed-form trim of conventions.md ("Equilibrium") the accelerations vanish and the
//! two cable tensions are positive and equal.

use rollnash_model::index::*;
use rollnash_model::{Model, NQ, NW, NX, Params};

/// The conventions' closed form for equal drone masses: returns (x, u).
fn closed_form_trim(p: &Params, alpha_f: f64, beta: f64) -> ([f64; NX], [f64; 8]) {
    assert_eq!(p.m_q1, p.m_q2, "closed form holds for equal drone masses");
    let m_q = p.m_q1;
    let horiz = p.m_p / (2.0 * beta.tan());
    let vert = m_q + p.m_p / 2.0;
    let theta = (horiz / vert).atan();
    let fz = p.g * (vert * vert + horiz * horiz).sqrt();
    let mut q = [0.0; NQ];
    q[BETA1] = beta;
    q[BETA2] = beta;
    q[THETA1] = theta;
    q[THETA2] = -theta;
    q[PSI1] = alpha_f;
    q[PSI2] = alpha_f;
    let mut x = [0.0; NX];
    for i in 0..NQ {
        x[pos(i)] = q[i];
    }
    let mut u = [0.0; 8];
    u[FZ1] = fz;
    u[FZ2] = fz;
    (x, u)
}

#[test]
fn table1_trim_values_match_the_conventions() {
    let p = Params::default();
    let (x, u) = closed_form_trim(&p, 0.0, 45f64.to_radians());
    assert!((x[pos(THETA1)].to_degrees() - 8.746162).abs() < 5e-7);
    assert!((u[FZ1] - 6.451520).abs() < 5e-7);
}

#[test]
fn accelerations_vanish_at_trim() {
    for &alpha_f_deg in &[0.0, 35.0, -60.0, 180.0] {
        let alpha_f = f64::to_radians(alpha_f_deg);
        let p = Params::default();
        let model = Model::new(p.clone(), alpha_f).unwrap();
        let (x, u) = closed_form_trim(&p, alpha_f, 45f64.to_radians());
        let dx = model.dynamics(&x, &u, &[0.0; NW]).unwrap();
        let worst = dx.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        assert!(
            worst < 1e-12,
            "alpha_F = {alpha_f_deg} deg: max |dx| = {worst:e}"
        );
        let t = model.cable_tensions(&x, &u, &[0.0; NW]).unwrap();
        let expected = p.m_p * p.g / (2.0 * 45f64.to_radians().sin());
        assert!(t[0] > 0.0 && t[1] > 0.0);
        assert!((t[0] - t[1]).abs() < 1e-12, "{t:?}");
        assert!((t[0] - expected).abs() < 1e-12, "{t:?} vs {expected}");
    }
}

#[test]
fn drone1_is_on_the_plus_x_side_at_alpha_f_zero() {
    let p = Params::default();
    let model = Model::new(p.clone(), 0.0).unwrap();
    let (x, _) = closed_form_trim(&p, 0.0, 45f64.to_radians());
    let q: [f64; NQ] = std::array::from_fn(|i| x[pos(i)]);
    let b = model.positions(&q);
    let s = 45f64.to_radians().cos();
    assert!((b.payload[0] + s).abs() < 1e-15 && (b.payload[2] + s).abs() < 1e-15);
    assert!((b.drone2[0] + 2.0 * s).abs() < 1e-15 && b.drone2[2].abs() < 1e-15);
}

#[test]
fn other_beta_and_payload_mass() {
    let p = Params {
        m_p: 0.35,
        ..Params::default()
    };
    let beta = 40f64.to_radians();
    let model = Model::new(p.clone(), 1.0).unwrap();
    let (x, u) = closed_form_trim(&p, 1.0, beta);
    let dx = model.dynamics(&x, &u, &[0.0; NW]).unwrap();
    let worst = dx.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    assert!(worst < 1e-12, "max |dx| = {worst:e}");
}
