//! Scheduled N-drone runs (issue 13): adaptations `fixed`, `frozen`, `ltv` on the payload-mass
//! schedule of the plant and of the design.

use rollnash_scenarios::config::{Adaptation, ControllerKind, ControllerMode};
use rollnash_scenarios::fleet_scenario::{FleetResult, prepare_fleet, run_fleet_scenario};
use rollnash_scenarios::fleet_schedule::{FleetSchedule, LtvNash};
use rollnash_scenarios::schedule::{DesignSchedule, Schedule, ScheduleSet, ScheduleSpec};
use rollnash_scenarios::{Scenario, paper_scenario1, paper_scenario2};
use std::sync::Arc;

fn run(s: &Scenario) -> FleetResult {
    run_fleet_scenario(s, &s.load_files().unwrap()).unwrap()
}

fn with(s: &Scenario, kind: ControllerKind, adaptation: Adaptation) -> Scenario {
    let mut s = s.clone();
    s.controller.kind = kind;
    s.controller.adaptation = adaptation;
    s
}

fn max_rel(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / y.abs().max(1.0))
        .fold(0.0, f64::max)
}

fn pickup(known: bool) -> Scenario {
    let mut s = paper_scenario1();
    s.drones = Some(3);
    s.duration_s = 6.0;
    s.controller.mode = ControllerMode::Cached;
    s.schedule = Some(ScheduleSpec {
        plant: ScheduleSet {
            payload_kg: Some(Schedule::new(vec![[0.0, 0.2], [2.0, 0.2], [2.0, 0.35]]).unwrap()),
            alpha_f_deg: None,
        },
        design: if known {
            DesignSchedule::Plant
        } else {
            DesignSchedule::None
        },
        design_own: None,
    });
    s
}

/// A constant schedule: `frozen` and `ltv` give the `fixed` controls (1e-12), for two and three
/// drones; `ltv` in `resolve` mode too.
#[test]
fn constant_schedule_gives_the_fixed_controls() {
    for n in [2, 3] {
        let mut s = paper_scenario2();
        s.drones = Some(n);
        s.duration_s = 3.0;
        s.controller.mode = ControllerMode::Cached;
        for kind in [ControllerKind::Nash, ControllerKind::Lqr] {
            let fixed = run(&with(&s, kind, Adaptation::Fixed));
            let mut cases = vec![Adaptation::Frozen];
            if kind == ControllerKind::Nash {
                cases.push(Adaptation::Ltv);
            }
            for a in cases {
                let r = run(&with(&s, kind, a));
                let d = max_rel(&r.trajectory.u, &fixed.trajectory.u);
                println!("N = {n} {kind:?} {a:?} vs fixed: max relative input difference {d:.1e}");
                assert!(d <= 1e-12, "{d:e}");
                assert_eq!(r.run.metrics.flags, fixed.run.metrics.flags);
            }
        }
        let mut resolve = with(&s, ControllerKind::Nash, Adaptation::Ltv);
        resolve.controller.mode = ControllerMode::Resolve;
        resolve.duration_s = 1.0;
        let mut fixed = with(&s, ControllerKind::Nash, Adaptation::Fixed);
        fixed.duration_s = 1.0;
        let d = max_rel(&run(&resolve).trajectory.u, &run(&fixed).trajectory.u);
        assert!(d <= 1e-12, "resolve ltv: {d:e}");
    }
}

/// Each distinct scheduled point is designed once, and its model is the linearization at it.
#[test]
fn scheduled_points_are_designed_once_at_their_parameters() {
    let s = pickup(true);
    let mut sa = s.clone();
    sa.controller.adaptation = Adaptation::Frozen;
    let setup = prepare_fleet(&sa, &sa.load_files().unwrap(), 3, &[]).unwrap();
    let sched = setup.schedule.expect("frozen builds the schedule");
    assert_eq!(sched.payload_kg, vec![0.2, 0.35]);
    assert_eq!(sched.point.len(), s.samples() + s.controller.horizon_steps);
    // The step at t = 2 s is sample 100 at 50 Hz.
    assert!(sched.point[..100].iter().all(|&p| p == 0));
    assert!(sched.point[100..].iter().all(|&p| p == 1));
    // The point's model is the one of its parameters.
    let mut params = s.design_fleet(3).unwrap();
    params.m_p = 0.35;
    let fleet = rollnash_model::Fleet::new(params, 0.0).unwrap();
    let trim = rollnash_linearize::fleet_trim(&fleet, s.beta_rad()).unwrap();
    let d = rollnash_linearize::fleet_linearize(&fleet, &trim)
        .unwrap()
        .discretize(50.0)
        .unwrap();
    assert_eq!(sched.designs[1].discrete.a_d, d.a_d);
    assert_eq!(sched.designs[1].discrete.b_ud, d.b_ud);
    assert_eq!(sched.designs[1].trim.u, trim.u);
}

/// The time-varying game of a window that straddles the step (stages on both points, with the
/// drift between them) is a Nash equilibrium by dgame's independent best-response certificate.
#[test]
fn ltv_game_across_the_step_is_certified() {
    let mut s = pickup(true);
    s.controller.adaptation = Adaptation::Ltv;
    let setup = prepare_fleet(&s, &s.load_files().unwrap(), 3, &[]).unwrap();
    let sched: Arc<FleetSchedule> = setup.schedule.unwrap();
    let mut ltv = LtvNash::new(sched, false).unwrap();
    // Window starting 40 samples before the step: 40 stages at 0.2 kg, 60 at 0.35 kg.
    ltv.advance(60).unwrap();
    let x0: Vec<f64> = (0..36).map(|i| 0.01 * ((i % 7) as f64 - 3.0)).collect();
    let cert = ltv.certificate(&x0).unwrap().into_open_loop().unwrap();
    println!(
        "ltv window across the step: max input gap {:.1e}, max cost improvement {:.1e}",
        cert.max_input_gap_rel(),
        cert.max_cost_improvement_rel()
    );
    assert!(cert.max_input_gap_rel() < 1e-9);
    assert!(cert.max_cost_improvement_rel() < 1e-9);
}

/// The payload pickup with three drones: every adaptation completes with taut cables, whether
/// the design knows the schedule or not; with an unknown schedule the adaptations equal the fixed
/// design (they have nothing to follow, 1e-12); with a known one they track better than it.
#[test]
fn payload_pickup_runs_for_every_adaptation() {
    for known in [true, false] {
        let s = pickup(known);
        let fixed = run(&with(&s, ControllerKind::Nash, Adaptation::Fixed));
        let fixed_lqr = run(&with(&s, ControllerKind::Lqr, Adaptation::Fixed));
        for (kind, a) in [
            (ControllerKind::Nash, Adaptation::Fixed),
            (ControllerKind::Nash, Adaptation::Frozen),
            (ControllerKind::Nash, Adaptation::Ltv),
            (ControllerKind::Lqr, Adaptation::Fixed),
            (ControllerKind::Lqr, Adaptation::Frozen),
            (ControllerKind::Lqr, Adaptation::Ltv),
        ] {
            let r = run(&with(&s, kind, a));
            let m = &r.run.metrics;
            println!(
                "pickup known={known} {kind:?} {a:?}: pos {:.5} m, swing {:.4} deg, min tension {:.3} N",
                m.pos_rmse_m, m.swing_rmse_deg, m.min_tension_n
            );
            assert!(m.flags.ok(), "{:?}", m.flags);
            let base = if kind == ControllerKind::Nash {
                &fixed
            } else {
                &fixed_lqr
            };
            if known && a != Adaptation::Fixed {
                assert!(
                    m.pos_rmse_m < base.run.metrics.pos_rmse_m,
                    "{kind:?} {a:?} does not track better than fixed"
                );
            }
            if !known && kind == ControllerKind::Nash {
                let d = max_rel(&r.trajectory.u, &fixed.trajectory.u);
                assert!(d <= 1e-12, "unknown schedule, {a:?} vs fixed: {d:e}");
            }
        }
    }
}

/// `ltv` with the LQR is the grand coalition's problem: on the pickup (time-varying models and
/// drifts across the step) the Riccati recursion of `rollnash_baselines::tvlqr` and the game
/// recursion of dgame with every drone in one coalition give the same inputs.
#[test]
fn ltv_lqr_equals_the_grand_coalition_ltv_game() {
    let s = pickup(true);
    let lqr = run(&with(&s, ControllerKind::Lqr, Adaptation::Ltv));
    let mut grand = with(&s, ControllerKind::Nash, Adaptation::Ltv);
    grand.controller.coalitions = vec![vec![1, 2, 3]];
    let game = run(&grand);
    let d = max_rel(&lqr.trajectory.u, &game.trajectory.u);
    println!(
        "pickup, ltv: time-varying LQR vs grand-coalition game, max relative input difference {d:.1e}"
    );
    assert!(d < 1e-9, "{d:e}");
}

/// The shipped `scenarios/payload-pickup.toml` runs for every adaptation of both controllers with
/// taut cables, known and unknown to the design (cached mode keeps the test quick: the controls
/// differ from `resolve` only by when an unchanged game is solved again).
#[test]
fn shipped_payload_pickup_runs_taut_for_every_adaptation() {
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/payload-pickup.toml");
    let s0 = Scenario::from_path(&path).unwrap();
    assert_eq!(s0.controller.adaptation, Adaptation::Ltv);
    for design in [DesignSchedule::Plant, DesignSchedule::None] {
        let mut s = s0.clone();
        s.controller.mode = ControllerMode::Cached;
        if let Some(sc) = &mut s.schedule {
            sc.design = design;
        }
        for kind in [ControllerKind::Nash, ControllerKind::Lqr] {
            for a in [Adaptation::Fixed, Adaptation::Frozen, Adaptation::Ltv] {
                let r = run(&with(&s, kind, a));
                let m = &r.run.metrics;
                println!(
                    "payload-pickup {design:?} {kind:?} {a:?}: pos {:.4} m, min tension {:.3} N",
                    m.pos_rmse_m, m.min_tension_n
                );
                assert!(m.flags.ok(), "{design:?} {kind:?} {a:?}: {:?}", m.flags);
                assert_eq!(m.flags.samples, 1750);
            }
        }
    }
}

/// The coordinates of a turned formation: the N-drone model at alpha_F with cable azimuths
/// alpha_j is the model at 0 with alpha_j + alpha_F. So the trim at 90 deg, shifted into the
/// 0-deg model's coordinates, is an equilibrium of that model with the same Jacobians.
#[test]
fn a_turned_trim_in_the_runs_coordinates_is_an_equilibrium_with_the_same_jacobians() {
    use rollnash_linearize::{FleetTrim, fleet_linearize, fleet_trim};
    use rollnash_model::{Fleet, FleetLayout, FleetParams, Params};
    let p = FleetParams::regular(3, &Params::default());
    let beta = 45f64.to_radians();
    let turned = Fleet::new(p.clone(), 90f64.to_radians()).unwrap();
    let base = Fleet::new(p, 0.0).unwrap();
    let t90 = fleet_trim(&turned, beta).unwrap();
    let mut x = t90.x.clone();
    let lay = FleetLayout::new(3);
    for j in 0..3 {
        x[2 * lay.cable(j)] += 90f64.to_radians();
    }
    let mut dx = vec![0.0; x.len()];
    let mut work = base.workspace::<f64>();
    base.dynamics(&x, &t90.u, &[0.0; 3], &mut work, &mut dx)
        .unwrap();
    let residual = dx.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let shifted = FleetTrim { x, ..t90.clone() };
    let (l90, l0) = (
        fleet_linearize(&turned, &t90).unwrap(),
        fleet_linearize(&base, &shifted).unwrap(),
    );
    let rel = |a: &nalgebra::DMatrix<f64>, b: &nalgebra::DMatrix<f64>| (a - b).amax() / b.amax();
    let (ea, eb) = (rel(&l0.a, &l90.a), rel(&l0.b_u, &l90.b_u));
    println!("turned trim in 0-deg coordinates: residual {residual:.1e}, A {ea:.1e}, B_u {eb:.1e}");
    assert!(residual < 1e-12);
    assert!(ea < 1e-12 && eb < 1e-12, "{ea:e} {eb:e}");
}

/// A constant formation-angle schedule changes nothing, for every adaptation.
#[test]
fn constant_alpha_schedule_changes_nothing() {
    let mut s = paper_scenario2();
    s.drones = Some(2);
    s.duration_s = 2.0;
    s.controller.mode = ControllerMode::Cached;
    for a in [Adaptation::Fixed, Adaptation::Frozen, Adaptation::Ltv] {
        let plain = run(&with(&s, ControllerKind::Nash, a));
        let mut sc = with(&s, ControllerKind::Nash, a);
        sc.schedule = Some(ScheduleSpec {
            plant: ScheduleSet {
                payload_kg: None,
                alpha_f_deg: Some(Schedule::constant(0.0)),
            },
            design: DesignSchedule::Plant,
            design_own: None,
        });
        let r = run(&sc);
        let d = max_rel(&r.trajectory.u, &plain.trajectory.u);
        assert!(d <= 1e-12, "{a:?}: {d:e}");
        assert_eq!(r.run.metrics.pos_rmse_m, plain.run.metrics.pos_rmse_m);
    }
}

/// The shipped turning star (the formation turns by 90 deg and back during scenario 2): the fixed
/// designs diverge, flagged with the time and the angle; `frozen` and `ltv` complete with taut
/// cables, and `ltv`, which sees the turn coming over its horizon, keeps the formation better.
#[test]
fn shipped_turning_star() {
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/turning-formation-star.toml");
    let mut s = Scenario::from_path(&path).unwrap();
    s.controller.mode = ControllerMode::Cached;
    for kind in [ControllerKind::Nash, ControllerKind::Lqr] {
        let fixed = run(&with(&s, kind, Adaptation::Fixed));
        let d = fixed
            .run
            .metrics
            .flags
            .diverged
            .clone()
            .expect("the fixed design diverges");
        println!(
            "turning star {kind:?} fixed: diverged at t = {} s: {}",
            d.t_s, d.reason
        );
        assert!(
            d.t_s > 5.0 && d.reason.contains("deg from its reference (bound 80 deg)"),
            "{d:?}"
        );
        let frozen = run(&with(&s, kind, Adaptation::Frozen));
        let ltv = run(&with(&s, kind, Adaptation::Ltv));
        for (a, r) in [("frozen", &frozen), ("ltv", &ltv)] {
            let m = &r.run.metrics;
            println!(
                "turning star {kind:?} {a}: pos {:.4} m, formation {:.4} m, swing {:.3} deg, min tension {:.3} N",
                m.pos_rmse_m, m.formation_rmse_m, m.swing_rmse_deg, m.min_tension_n
            );
            assert!(m.flags.ok(), "{kind:?} {a}: {:?}", m.flags);
        }
        assert!(ltv.run.metrics.formation_rmse_m < frozen.run.metrics.formation_rmse_m);
    }
}

/// The rolling controller in `resolve` mode regulates to the turned formation too: the `fixed`
/// design's controls in `resolve` equal its `cached` ones through the turn, until it diverges.
#[test]
fn turning_star_fixed_resolve_equals_cached() {
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/turning-formation-star.toml");
    let mut s = Scenario::from_path(&path).unwrap();
    s.duration_s = 11.0;
    s.controller.adaptation = Adaptation::Fixed;
    s.controller.mode = ControllerMode::Resolve;
    let resolve = run(&s);
    s.controller.mode = ControllerMode::Cached;
    let cached = run(&s);
    let d = max_rel(&resolve.trajectory.u, &cached.trajectory.u);
    println!(
        "turning star, fixed: resolve vs cached over 11 s, max relative input difference {d:.1e}"
    );
    assert!(d < 1e-9, "{d:e}");
}

/// Combinations the runs do not support are refused, and so is a schedule with more distinct
/// points than the limit.
#[test]
fn unsupported_schedules_are_refused() {
    let base = paper_scenario2().to_toml_string().unwrap();
    let refused = |extra: &str, adaptation: &str, preview: bool| {
        let text = format!("drones = 2\n{base}\n{extra}")
            .replace(
                "adaptation = \"fixed\"",
                &format!("adaptation = \"{adaptation}\""),
            )
            .replace(
                "reference_preview = false",
                &format!("reference_preview = {preview}"),
            );
        Scenario::from_toml_str(&text, None)
            .unwrap_err()
            .to_string()
    };
    let e = refused("", "frozen", true);
    assert!(
        e.contains("controller.adaptation") && e.contains("reference_preview"),
        "{e}"
    );
    let e = refused(
        "[schedule.plant]\npayload_kg = [[0.0, 0.2]]\nalpha_f_deg = [[0.0, 0.0]]\n",
        "fixed",
        false,
    );
    assert!(
        e.contains("`schedule.plant`") && e.contains("together"),
        "{e}"
    );
    // A 30 s ramp at 50 Hz: 1500 + 100 distinct angles.
    let e = refused(
        "[schedule.plant]\nalpha_f_deg = [[0.0, 0.0], [40.0, 90.0]]\n",
        "fixed",
        false,
    );
    assert!(e.contains("MAX_SCHEDULE_POINTS"), "{e}");
}

#[test]
fn a_study_file_is_checked_before_any_run_and_named() {
    use rollnash_scenarios::time_varying::{StudyLoadError, load_study};
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let ok = load_study(&root.join("scenarios/payload-pickup.toml")).unwrap();
    assert!(ok.schedule.is_some());
    let paper = root.join("scenarios/paper-scenario1.toml");
    let e = load_study(&paper).unwrap_err();
    assert!(matches!(e, StudyLoadError::NotTimeVarying { .. }), "{e}");
    assert!(
        e.to_string()
            .ends_with("paper-scenario1.toml: not a time-varying scenario")
    );
    let missing = root.join("scenarios/no-such-file.toml");
    let e = load_study(&missing).unwrap_err();
    assert!(matches!(e, StudyLoadError::Load { .. }), "{e}");
    assert!(e.to_string().starts_with("loading ") && std::error::Error::source(&e).is_some());
}
