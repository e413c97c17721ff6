//! The closed loop end to end: trim hold, divergence, slack, controller failure, determinism,
//! outputs, and the scenario realization (reference window, rotation with alpha_F).

mod common;

use common::{Constant, FailsAt, PositiveFeedback, closed_form_trim};
use rollnash_model::index::{FZ1, FZ2, MX1, PHI1, X1, Y1, Z1, pos, vel};
use rollnash_model::{Model, NX, Params};
use rollnash_scenarios::config::{DisturbanceSpec, Scenario};
use rollnash_scenarios::reference::pentagram_vertex;
use rollnash_scenarios::{
    Realization, SimOptions, paper_scenario1, paper_scenario2, simulate, write_outputs,
};

fn realize(s: &Scenario) -> (Model, Realization) {
    let (x, u) = closed_form_trim(s.design_params().unwrap(), s.alpha_f_rad(), s.beta_rad());
    let plant = s.plant_model().unwrap();
    let real = s.realize(&x, &u, &x).unwrap();
    (plant, real)
}

fn quiet(mut s: Scenario, duration_s: f64) -> Scenario {
    s.duration_s = duration_s;
    s.disturbance = DisturbanceSpec::None;
    s
}

#[test]
fn trim_input_holds_the_trim_state() {
    let s = quiet(paper_scenario1(), 4.0);
    let (plant, real) = realize(&s);
    let u_eq = real.design.u_eq;
    let r = simulate(&plant, &real, &mut Constant(u_eq), &SimOptions::default());
    assert_eq!(r.trajectory.len(), 200);
    assert!(r.metrics.flags.ok(), "{:?}", r.metrics.flags);
    let mut worst: f64 = 0.0;
    for x in r.trajectory.x.chunks_exact(NX) {
        for k in 0..NX {
            worst = worst.max((x[k] - real.x0[k]).abs());
        }
    }
    assert!(worst < 1e-9, "drift from trim {worst}");
    assert!(r.metrics.pos_rmse_m < 1e-9);
    assert!(r.metrics.swing_rmse_deg < 1e-7);
    assert!(r.metrics.formation_rmse_m < 1e-9);
    assert_eq!(r.metrics.effort_delta, 0.0);
    let u_norm = (u_eq.iter().map(|v| v * v).sum::<f64>()).sqrt();
    assert!((r.metrics.effort - u_norm).abs() < 1e-12);
    // Each cable carries half the payload's weight along its direction: 2 T sin(beta) = m_P g.
    let t_expected =
        s.design_params().unwrap().m_p * s.design_params().unwrap().g / (2.0 * s.beta_rad().sin());
    assert!((r.metrics.min_tension_n - t_expected).abs() < 1e-9);
    assert!((r.metrics.max_tension_n - t_expected).abs() < 1e-9);
    assert_eq!(r.solve_time.count, 200);
    assert_eq!(r.controller, "constant");
    assert_eq!(r.scenario, "paper-scenario1");
}

#[test]
fn linearize_trim_agrees_with_the_closed_form_and_prepare_runs() {
    let s = quiet(paper_scenario1(), 2.0);
    let p = s.prepare().unwrap();
    let (x, u) = closed_form_trim(s.design_params().unwrap(), 0.0, s.beta_rad());
    for k in 0..NX {
        assert!((p.design_trim.x[k] - x[k]).abs() < 1e-10, "x[{k}]");
    }
    for k in 0..8 {
        assert!((p.design_trim.u[k] - u[k]).abs() < 1e-10, "u[{k}]");
    }
    let r = simulate(
        &p.plant_model,
        &p.realization,
        &mut Constant(p.design_trim.u),
        &SimOptions::default(),
    );
    assert!(r.metrics.flags.ok());
    assert!(r.metrics.pos_rmse_m < 1e-9);
}

#[test]
fn destabilizing_controller_is_flagged_as_diverged() {
    let s = quiet(paper_scenario1(), 8.0);
    let (plant, real) = realize(&s);
    // Positive feedback on phi1 through Mx1 (growth rate sqrt(k / I_xx) ~ 15 /s) plus a tiny kick.
    let mut c = PositiveFeedback {
        u_eq: real.design.u_eq,
        input: MX1,
        state: pos(PHI1),
        gain: 0.5,
        bias: 1e-4,
    };
    let r = simulate(&plant, &real, &mut c, &SimOptions::default());
    let flags = &r.metrics.flags;
    let d = flags.diverged.as_ref().expect("divergence flagged");
    assert!(!flags.completed);
    assert!(!flags.ok());
    assert!(d.t_s > 0.0 && d.t_s < 2.0, "diverged at {}", d.t_s);
    assert_eq!(d.sample, r.trajectory.len());
    assert!((d.t_s - d.sample as f64 / 50.0).abs() < 1e-12);
    assert!(
        d.reason.contains("phi1") || d.reason.contains("non-finite"),
        "{}",
        d.reason
    );
    assert_eq!(flags.samples, r.trajectory.len());
    // The recorded samples are all finite and within the bound.
    for x in r.trajectory.x.chunks_exact(NX) {
        assert!(x.iter().all(|v| v.is_finite()));
        assert!(x[pos(PHI1)].abs() <= 80f64.to_radians());
    }
}

#[test]
fn negative_thrust_makes_the_cables_slack() {
    let s = quiet(paper_scenario1(), 3.0);
    let (plant, real) = realize(&s);
    let mut u = real.design.u_eq;
    u[FZ1] = -2.0;
    u[FZ2] = -2.0;
    let r = simulate(&plant, &real, &mut Constant(u), &SimOptions::default());
    let slack = r.metrics.flags.slack.as_ref().expect("slack flagged");
    assert_eq!(slack.first_sample, 0);
    assert_eq!(slack.first_t_s, 0.0);
    assert!(slack.count >= 1);
    assert!(r.metrics.min_tension_n <= 0.0);
    // Pushed down harder than gravity, Drone 1 leaves the 10 m bound: also flagged, with its time.
    let d = r.metrics.flags.diverged.as_ref().expect("diverged");
    assert!(d.reason.contains("m from its reference"), "{}", d.reason);
    assert_eq!(slack.count, r.trajectory.len());
}

#[test]
fn controller_error_stops_the_run_with_its_time() {
    let s = quiet(paper_scenario1(), 2.0);
    let (plant, real) = realize(&s);
    let mut c = FailsAt {
        u_eq: real.design.u_eq,
        fail_at: 10,
    };
    let r = simulate(&plant, &real, &mut c, &SimOptions::default());
    let e = r.metrics.flags.controller_error.as_ref().expect("flagged");
    assert_eq!(e.sample, 10);
    assert!((e.t_s - 0.2).abs() < 1e-15);
    assert!(e.reason.contains("no Nash solution"), "{}", e.reason);
    assert_eq!(r.trajectory.len(), 10);
    assert!(!r.metrics.flags.completed);
    assert!(r.metrics.flags.diverged.is_none());
}

#[test]
fn runs_are_deterministic() {
    let s = paper_scenario1();
    let (plant, real) = realize(&s);
    let mut c = PositiveFeedback {
        u_eq: real.design.u_eq,
        input: MX1,
        state: pos(PHI1),
        gain: -0.05,
        bias: 0.0,
    };
    let a = simulate(&plant, &real, &mut c, &SimOptions::default());
    let b = simulate(&plant, &real, &mut c, &SimOptions::default());
    assert_eq!(a.trajectory.x, b.trajectory.x);
    assert_eq!(a.trajectory.tension, b.trajectory.tension);
    assert_eq!(a.metrics, b.metrics);
    // The disturbance did move the system.
    assert!(a.metrics.pos_rmse_m > 1e-3, "{}", a.metrics.pos_rmse_m);
}

#[test]
fn paper_scenario2_realization() {
    let s = paper_scenario2();
    let (_, real) = realize(&s);
    let (xt, _) = closed_form_trim(s.design_params().unwrap(), 0.0, s.beta_rad());
    assert_eq!(real.samples, 1500);
    assert_eq!(real.refs.len(), 1600);
    assert_eq!(real.w.len(), 1500);
    // Start: trim, at rest, Drone 1 at V0 = (0, 1.5, 0).
    assert_eq!(real.x0[pos(X1)], 0.0);
    assert_eq!(real.x0[pos(Y1)], 1.5);
    assert_eq!(real.x0[pos(Z1)], 0.0);
    let v0 = pentagram_vertex(0, 1.5);
    let r0 = &real.refs[0];
    assert!((r0[pos(X1)] - v0[0]).abs() < 1e-15 && (r0[pos(Y1)] - v0[1]).abs() < 1e-15);
    assert!(r0[vel(X1)].hypot(r0[vel(Y1)]) > 0.1, "moving from t = 0");
    // Sample 300 is V2; the padding repeats sample 1499.
    let v2 = pentagram_vertex(2, 1.5);
    assert!((real.refs[300][pos(X1)] - v2[0]).abs() < 1e-14);
    assert!((real.refs[300][pos(Y1)] - v2[1]).abs() < 1e-14);
    for j in 1500..1600 {
        assert_eq!(real.refs[j], real.refs[1499]);
    }
    // Every non-position reference state is the trim.
    for r in &real.refs {
        for k in 6..NX {
            assert_eq!(r[k], xt[k], "state {k}");
        }
    }
    // The disturbance acts along y only: 0.5 N square wave plus noise.
    assert!(real.w.iter().all(|w| w[0] == 0.0 && w[2] == 0.0));
    let on: f64 = real.w[50..150].iter().map(|w| w[1]).sum::<f64>() / 100.0;
    let off: f64 = real.w[150..250].iter().map(|w| w[1]).sum::<f64>() / 100.0;
    assert!(
        (on - 0.5).abs() < 0.05 && off.abs() < 0.05,
        "on {on} off {off}"
    );
}

#[test]
fn scenario_rotates_with_the_formation() {
    let base = paper_scenario2();
    let mut s = base.clone();
    s.alpha_f_deg = 90.0;
    let (_, r0) = realize(&base);
    let (_, r90) = realize(&s);
    let p0 = base.start.position_m;
    for j in [0, 137, 300, 777, 1499] {
        let (a, b) = (&r0.refs[j], &r90.refs[j]);
        // Rz(90 deg) (dx, dy) = (-dy, dx) about the start.
        let (dx, dy) = (a[pos(X1)] - p0[0], a[pos(Y1)] - p0[1]);
        assert!((b[pos(X1)] - p0[0] + dy).abs() < 1e-12, "sample {j}");
        assert!((b[pos(Y1)] - p0[1] - dx).abs() < 1e-12, "sample {j}");
        assert!((b[vel(X1)] + a[vel(Y1)]).abs() < 1e-12);
        assert!((b[vel(Y1)] - a[vel(X1)]).abs() < 1e-12);
        // psi at the rotated trim.
        assert!((b[pos(rollnash_model::index::PSI1)] - 90f64.to_radians()).abs() < 1e-15);
    }
    for j in 0..1500 {
        let (a, b) = (r0.w[j], r90.w[j]);
        assert!(
            (b[0] + a[1]).abs() < 1e-15 && (b[1] - a[0]).abs() < 1e-15,
            "sample {j}"
        );
    }
    // Not rotated when the scenario says so.
    s.rotate_with_formation = false;
    let (_, r) = realize(&s);
    assert_eq!(r.w, r0.w);
    assert_eq!(r.refs[500][pos(X1)], r0.refs[500][pos(X1)]);
}

#[test]
fn plant_mismatch_starts_at_the_plant_trim() {
    let mut s = quiet(paper_scenario1(), 1.0);
    s.plant = Some(rollnash_model::ModelParams::TwoDrone(Params {
        m_p: 0.3,
        ..Params::default()
    }));
    let p = s.prepare().unwrap();
    assert!(
        p.plant_trim.x[pos(rollnash_model::index::THETA1)]
            > p.design_trim.x[pos(rollnash_model::index::THETA1)]
    );
    assert_eq!(p.realization.x0, p.plant_trim.x);
    assert_eq!(p.realization.design.x_trim, p.design_trim.x);
    // Holding the plant's own trim input keeps it at rest.
    let r = simulate(
        &p.plant_model,
        &p.realization,
        &mut Constant(p.plant_trim.u),
        &SimOptions::default(),
    );
    assert!(r.metrics.flags.ok());
    assert!(r.metrics.pos_rmse_m < 1e-9);
}

#[test]
fn outputs_are_written() {
    let s = paper_scenario1();
    let (plant, real) = realize(&s);
    let mut c = Constant(real.design.u_eq);
    let r = simulate(
        &plant,
        &real,
        &mut c,
        &SimOptions {
            max_position_error_m: 1e3,
            ..SimOptions::default()
        },
    );
    let dir = std::env::temp_dir().join(format!("rollnash-scen-out-{}", std::process::id()));
    write_outputs(&dir, &r).unwrap();
    let text = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 1 + 26 + 8 + 3 + 26 + 2 + 6);
    assert_eq!(&header[..3], &["t", "x1", "dx1"]);
    assert_eq!(header[27], "Fz1");
    assert_eq!(&header[35..38], &["FxP", "FyP", "FzP"]);
    assert_eq!(header[38], "ref_x1");
    assert_eq!(&header[64..66], &["T1", "T2"]);
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), r.trajectory.len());
    // Row 100: exact round trip of the state and the disturbance.
    let f: Vec<f64> = rows[100].split(',').map(|v| v.parse().unwrap()).collect();
    assert_eq!(f[0], 2.0);
    assert_eq!(&f[1..27], r.trajectory.state(100));
    assert_eq!(&f[35..38], &r.trajectory.w[100][..]);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap();
    for key in [
        "pos_rmse_m",
        "swing_rmse_deg",
        "effort",
        "effort_delta",
        "formation_rmse_m",
        "min_tension_n",
        "max_tension_n",
        "flags",
        "solve_time",
    ] {
        assert!(json.get(key).is_some(), "{key} missing");
    }
    assert_eq!(json["pos_rmse_m"].as_f64().unwrap(), r.metrics.pos_rmse_m);
    let back: rollnash_scenarios::Metrics = serde_json::from_value(json).unwrap();
    assert_eq!(back, r.metrics);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn run_types_are_send_and_sync() {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<Scenario>();
    send_sync::<Realization>();
    send_sync::<rollnash_scenarios::Prepared>();
    send_sync::<rollnash_scenarios::SimResult>();
    send_sync::<rollnash_scenarios::Metrics>();
    send_sync::<SimOptions>();
    send_sync::<rollnash_scenarios::ScenarioError>();
}
