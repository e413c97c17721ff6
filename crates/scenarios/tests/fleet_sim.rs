//! The N-drone closed loop (`rollnash_scenarios::fleet_sim`): with two drones it reproduces the
//! paper pipeline's Table 2 runs (cached Nash and LQR) on both scenarios; with three and four drones
//! the runs complete, and their numbers are printed for docs/multi-drone.md.

use rollnash_model::{FleetParams, Params};
use rollnash_scenarios::builtin::{paper_scenario1, paper_scenario2};
use rollnash_scenarios::config::{ControllerKind, ControllerMode};
use rollnash_scenarios::controllers::{Design, run_with};
use rollnash_scenarios::fleet_design::{FleetDesignSpec, fleet_gains};
use rollnash_scenarios::fleet_sim::run_fleet;
use rollnash_scenarios::sim::SimOptions;

#[test]
fn two_drones_reproduce_the_paper_runs() {
    for s0 in [paper_scenario1(), paper_scenario2()] {
        let realization = s0.prepare().unwrap().realization;
        let fp = FleetParams::regular(2, &Params::default());
        let spec = FleetDesignSpec::paper(2);
        let g = fleet_gains(&fp, &spec).unwrap();
        let fleet = &g.fleet;
        let mut h = nalgebra::DMatrix::zeros(8, 26);
        h.rows_mut(0, 4).copy_from(&g.nash[0]);
        h.rows_mut(4, 4).copy_from(&g.nash[1]);
        for (kind, gain) in [
            (ControllerKind::Nash, h),
            (ControllerKind::Lqr, g.lqr.clone()),
        ] {
            let run = run_fleet(fleet, &g.trim, &gain, &realization, 20).unwrap();
            let mut s = s0.clone();
            s.controller.kind = kind;
            s.controller.mode = ControllerMode::Cached;
            let r = run_with(
                &s,
                &Design::for_scenario(&s).unwrap(),
                &SimOptions::default(),
            )
            .unwrap();
            let m = &r.metrics;
            let pairs = [
                (run.pos_rmse_m, m.pos_rmse_m),
                (run.swing_rmse_deg, m.swing_rmse_deg),
                (run.effort, m.effort),
                (run.effort_delta, m.effort_delta),
                (run.formation_rmse_m, m.formation_rmse_m),
                (run.min_tension_n, m.min_tension_n),
                (run.max_tension_n, m.max_tension_n),
            ];
            let worst = pairs
                .iter()
                .fold(0.0_f64, |w, (a, b)| w.max((a - b).abs() / b.abs()));
            println!(
                "{} / {kind:?}: N-drone loop vs the paper pipeline, max relative metric difference {worst:.1e}",
                s0.name
            );
            assert!(run.completed && run.samples == realization.samples);
            assert!(worst < 1e-9, "{worst:e}: {pairs:?}");
        }
    }
}

#[test]
fn three_and_four_drones_complete_the_star() {
    let realization = paper_scenario2().prepare().unwrap().realization;
    for n in [3, 4] {
        let fp = FleetParams::regular(n, &Params::default());
        let spec = FleetDesignSpec::paper(n);
        let g = fleet_gains(&fp, &spec).unwrap();
        let fleet = &g.fleet;
        for (name, gain) in [("nash", g.nash_drone_order.clone()), ("lqr", g.lqr.clone())] {
            let run = run_fleet(fleet, &g.trim, &gain, &realization, 20).unwrap();
            println!("N = {n} {name}: {run:?}");
            assert!(run.completed, "{run:?}");
        }
    }
}

/// The four-drone star: at the paper's 30 s lap the rolling Nash run drives a cable slack; at a
/// 120 s lap (the variant `cargo xtask multi-drone` adds) it stays taut; the LQR stays taut at both.
/// (60 s and 90 s laps still go slack, for 23 and 3 samples: docs/multi-drone.md.)
#[test]
fn four_drone_star_goes_slack_at_30_s_and_stays_taut_at_120_s() {
    use rollnash_scenarios::config::ReferenceSpec;
    use rollnash_scenarios::fleet_sim::run_scenario_with_drones;
    for lap in [30.0, 120.0] {
        let mut s = paper_scenario2();
        if let ReferenceSpec::Pentagram { lap_s, .. } = &mut s.reference {
            *lap_s = lap;
        }
        s.duration_s = lap;
        let r = run_scenario_with_drones(&s, 4, &[], true).unwrap();
        let lqr = r.lqr.expect("asked for");
        println!(
            "lap {lap} s: nash min tension {:.3} N, slack {:?} ({} samples), pos {:.4}; lqr min tension {:.3} N, pos {:.4}",
            r.nash.min_tension_n,
            r.nash.first_slack,
            r.nash.slack_samples,
            r.nash.pos_rmse_m,
            lqr.min_tension_n,
            lqr.pos_rmse_m
        );
        assert!(r.nash.completed && lqr.completed);
        assert_eq!(
            r.nash.first_slack.is_some(),
            lap < 100.0,
            "lap {lap}: {:?}",
            r.nash
        );
        assert!(lqr.first_slack.is_none());
    }
}

/// What the N-drone runs would ignore is refused: reference preview, a plant unlike the design.
#[test]
fn unsupported_scenarios_are_refused() {
    use rollnash_scenarios::fleet_sim::{FleetRunError, run_scenario_with_drones};
    let mut s = paper_scenario1();
    s.controller.reference_preview = true;
    let e = run_scenario_with_drones(&s, 3, &[], true).unwrap_err();
    assert!(
        matches!(
            e,
            FleetRunError::Unsupported {
                what: "controller.reference_preview",
                ..
            }
        ),
        "{e}"
    );
    assert_eq!(
        e.to_string(),
        "scenario paper-scenario1: controller.reference_preview is not supported with N drones yet"
    );
}
