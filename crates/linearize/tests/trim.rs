//! Trim tests: residual, the closed form of conventions.md for Table 1, a second case with unequal
//! drone masses / another payload / beta = 40 deg / alpha_F = -60 deg against the closed form derived
//! from each drone's force balance, and the error cases.

use rollnash_linearize::trim::{TrimSettings, trim_with};
use rollnash_linearize::{TrimError, trim};
use rollnash_model::index::{self, pos, vel};
use rollnash_model::{Model, NQ, Params};

/// Hand-derived closed form: payload balance `T_1 rho_1 + T_2 rho_2 = m_P g e_z` with
/// `rho_{1,2} = Rz(alpha_F)[+-cos beta, 0, sin beta]` gives `T_1 = T_2 = T = m_P g / (2 sin beta)`;
/// Drone i: `Fz_i R_i e_z = m_Qi g e_z + T rho_i`, whose horizontal part is `T cos beta = m_P g / (2 tan beta)`
/// (towards the payload side for the cable pull, so the thrust leans outward) and vertical part
/// `(m_Qi + m_P / 2) g`. Hence `theta_1 = +atan(h / v_1)`, `theta_2 = -atan(h / v_2)`,
/// `Fz_i = sqrt(h^2 + v_i^2)`. Returns `(theta_1, theta_2, Fz_1, Fz_2)`.
fn closed_form(p: &Params, beta: f64) -> (f64, f64, f64, f64) {
    let h = p.m_p * p.g / (2.0 * beta.tan());
    let v1 = (p.m_q1 + 0.5 * p.m_p) * p.g;
    let v2 = (p.m_q2 + 0.5 * p.m_p) * p.g;
    ((h / v1).atan(), -(h / v2).atan(), h.hypot(v1), h.hypot(v2))
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

#[test]
fn table1_trim_matches_the_closed_form() {
    let model = Model::new(Params::default(), 0.0).expect("valid");
    let t = trim(&model, 45f64.to_radians()).expect("trim exists");
    let f = model.dynamics(&t.x, &t.u, &[0.0; 3]).expect("evaluates");
    let res = max_abs(&f);
    println!(
        "Table 1 trim: theta1 = {:.9} deg, theta2 = {:.9} deg, Fz1 = {:.9} N, Fz2 = {:.9} N, residual {res:e}, {} iterations",
        t.theta1().to_degrees(),
        t.theta2().to_degrees(),
        t.fz1(),
        t.fz2(),
        t.iterations
    );
    assert!(res < 1e-12, "residual {res:e}");
    // The figures of the issue and conventions (6 decimals).
    assert!((t.theta1().to_degrees() - 8.746162).abs() < 5e-7);
    assert!((t.theta2().to_degrees() + 8.746162).abs() < 5e-7);
    assert!((t.fz1() - 6.451520).abs() < 5e-7);
    assert!((t.fz2() - 6.451520).abs() < 5e-7);
    // And the conventions' formula to rounding.
    let (th1, th2, f1, f2) = closed_form(model.params(), 45f64.to_radians());
    assert!((t.theta1() - th1).abs() < 1e-13 && (t.theta2() - th2).abs() < 1e-13);
    assert!((t.fz1() - f1).abs() < 1e-12 && (t.fz2() - f2).abs() < 1e-12);
    // The fixed part of the trim.
    let x = &t.x;
    for c in [
        index::X1,
        index::Y1,
        index::Z1,
        index::PHI1,
        index::PHI2,
        index::ALPHA1,
        index::ALPHA2,
        index::PSI1,
        index::PSI2,
    ] {
        assert_eq!(x[pos(c)], 0.0, "{}", index::COORD_NAMES[c]);
    }
    assert_eq!(x[pos(index::BETA1)], 45f64.to_radians());
    assert_eq!(x[pos(index::BETA2)], 45f64.to_radians());
    for c in 0..NQ {
        assert_eq!(x[vel(c)], 0.0);
    }
    for i in [
        index::MX1,
        index::MY1,
        index::MZ1,
        index::MX2,
        index::MY2,
        index::MZ2,
    ] {
        assert_eq!(t.u[i], 0.0);
    }
    // Tensions from the model's payload equation agree with m_P g / (2 sin beta).
    let tens = model
        .cable_tensions(&t.x, &t.u, &[0.0; 3])
        .expect("tensions");
    let expected = 0.2 * 9.81 / (2.0 * 45f64.to_radians().sin());
    assert!(
        (tens[0] - expected).abs() < 1e-12 && (tens[1] - expected).abs() < 1e-12,
        "{tens:?}"
    );
}

#[test]
fn unequal_masses_beta_40_alpha_f_minus_60() {
    let params = Params {
        m_q1: 0.62,
        m_q2: 0.47,
        m_p: 0.33,
        inertia_q2: [[0.0031, 0.0, 0.0], [0.0, 0.0025, 0.0], [0.0, 0.0, 0.0051]],
        ..Params::default()
    };
    let alpha_f = (-60f64).to_radians();
    let beta = 40f64.to_radians();
    let model = Model::new(params.clone(), alpha_f).expect("valid");
    let t = trim(&model, beta).expect("trim exists");
    let f = model.dynamics(&t.x, &t.u, &[0.0; 3]).expect("evaluates");
    let res = max_abs(&f);
    println!(
        "case 2 trim: theta1 = {:.9} deg, theta2 = {:.9} deg, Fz1 = {:.9} N, Fz2 = {:.9} N, residual {res:e}",
        t.theta1().to_degrees(),
        t.theta2().to_degrees(),
        t.fz1(),
        t.fz2()
    );
    assert!(res < 1e-12, "residual {res:e}");
    let (th1, th2, f1, f2) = closed_form(&params, beta);
    assert!((t.theta1() - th1).abs() < 1e-12, "{} vs {th1}", t.theta1());
    assert!((t.theta2() - th2).abs() < 1e-12, "{} vs {th2}", t.theta2());
    assert!((t.fz1() - f1).abs() < 1e-11 && (t.fz2() - f2).abs() < 1e-11);
    // Unequal masses really give unequal tilts.
    assert!((t.theta1() + t.theta2()).abs() > 1e-3);
    assert_eq!(t.x[pos(index::PSI1)], alpha_f);
    assert_eq!(t.x[pos(index::PSI2)], alpha_f);
    assert_eq!(t.x[pos(index::BETA1)], beta);
    let tens = model
        .cable_tensions(&t.x, &t.u, &[0.0; 3])
        .expect("tensions");
    let expected = params.m_p * params.g / (2.0 * beta.sin());
    assert!(
        (tens[0] - expected).abs() < 1e-11 && (tens[1] - expected).abs() < 1e-11,
        "{tens:?}"
    );
}

#[test]
fn no_trim_outside_the_open_beta_interval() {
    let model = Model::new(Params::default(), 0.0).expect("valid");
    for beta_deg in [0.0, -10.0, 90.0, 120.0, f64::NAN, f64::INFINITY] {
        match trim(&model, f64::to_radians(beta_deg)) {
            Err(TrimError::InvalidBeta { .. }) => {}
            other => panic!("beta = {beta_deg}: expected InvalidBeta, got {other:?}"),
        }
    }
}

#[test]
fn non_convergence_and_bad_settings_are_errors() {
    let model = Model::new(Params::default(), 0.0).expect("valid");
    let one_step = TrimSettings {
        max_iterations: 1,
        ..TrimSettings::default()
    };
    match trim_with(&model, 45f64.to_radians(), &one_step) {
        Err(TrimError::ResidualTooLarge {
            iterations: 1,
            residual,
            ..
        }) => assert!(residual > 1e-12),
        other => panic!("expected ResidualTooLarge, got {other:?}"),
    }
    let bad = TrimSettings {
        residual_tolerance: -1.0,
        ..TrimSettings::default()
    };
    assert!(matches!(
        trim_with(&model, 0.7, &bad),
        Err(TrimError::InvalidSettings {
            field: "residual_tolerance"
        })
    ));
    let bad = TrimSettings {
        max_iterations: 0,
        ..TrimSettings::default()
    };
    assert!(matches!(
        trim_with(&model, 0.7, &bad),
        Err(TrimError::InvalidSettings {
            field: "max_iterations"
        })
    ));
}

#[test]
fn trim_for_several_formation_angles_and_elevations() {
    for &(alpha_deg, beta_deg) in &[
        (0.0, 10.0),
        (30.0, 45.0),
        (135.0, 60.0),
        (-170.0, 85.0),
        (90.0, 20.0),
    ] {
        let model = Model::new(Params::default(), f64::to_radians(alpha_deg)).expect("valid");
        let beta = f64::to_radians(beta_deg);
        let t = trim(&model, beta)
            .unwrap_or_else(|e| panic!("alpha {alpha_deg}, beta {beta_deg}: {e}"));
        let res = max_abs(&model.dynamics(&t.x, &t.u, &[0.0; 3]).expect("evaluates"));
        assert!(
            res < 1e-12,
            "alpha {alpha_deg}, beta {beta_deg}: residual {res:e}"
        );
        let (th1, th2, f1, f2) = closed_form(model.params(), beta);
        assert!((t.theta1() - th1).abs() < 1e-12 && (t.theta2() - th2).abs() < 1e-12);
        assert!((t.fz1() - f1).abs() < 1e-11 && (t.fz2() - f2).abs() < 1e-11);
    }
}
