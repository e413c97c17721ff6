//! The N-drone closed loop (`rollnash_scenarios::fleet_sim`): with two drones it reproduces the
//! paper pipeline's Table 2 runs (cached Nash and LQR) on both scenarios; with three and four drones
//! the runs complete, and their numbers are printed for docs/multi-drone.md.

use rollnash_model::{FleetParams, Params};
use rollnash_scenarios::builtin::{paper_scenario1, paper_scenario2};
use rollnash_scenarios::config::{ControllerKind, ControllerMode};
use rollnash_scenarios::controllers::Design;
use rollnash_scenarios::fleet_design::{FleetDesignSpec, fleet_gains};
use rollnash_scenarios::fleet_sim::{FleetControl, run_fleet};
use rollnash_scenarios::run::run_with;
use rollnash_scenarios::sim::SimOptions;

#[test]
fn two_drones_reproduce_the_paper_runs() {
    for s0 in [paper_scenario1(), paper_scenario2()] {
        let leader = s0.leader_samples(&s0.load_files().unwrap()).unwrap();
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
            let mut control = FleetControl::Feedback { gain };
            let run = run_fleet(fleet, &g.trim, &g, &mut control, &leader, 20, None).unwrap();
            let mut s = s0.clone();
            s.controller.kind = kind;
            s.controller.mode = ControllerMode::Cached;
            let r = run_with(
                &s,
                &Design::for_scenario(&s).unwrap(),
                &SimOptions::default(),
            )
            .unwrap();
            let (m, f) = (&r.metrics, &run.metrics);
            let pairs = [
                (f.pos_rmse_m, m.pos_rmse_m),
                (f.swing_rmse_deg, m.swing_rmse_deg),
                (f.effort, m.effort),
                (f.effort_delta, m.effort_delta),
                (f.formation_rmse_m, m.formation_rmse_m),
                (f.min_tension_n, m.min_tension_n),
                (f.max_tension_n, m.max_tension_n),
            ];
            let worst = pairs
                .iter()
                .fold(0.0_f64, |w, (a, b)| w.max((a - b).abs() / b.abs()));
            println!(
                "{} / {kind:?}: N-drone loop vs the paper pipeline, max relative metric difference {worst:.1e}",
                s0.name
            );
            assert!(f.flags.completed && f.flags.samples == leader.samples);
            assert!(f.flags.ok() && m.flags.ok());
            assert!(worst < 1e-9, "{worst:e}: {pairs:?}");
        }
    }
}

#[test]
fn three_and_four_drones_complete_the_star() {
    let s = paper_scenario2();
    let leader = s.leader_samples(&s.load_files().unwrap()).unwrap();
    for n in [3, 4] {
        let fp = FleetParams::regular(n, &Params::default());
        let spec = FleetDesignSpec::paper(n);
        let g = fleet_gains(&fp, &spec).unwrap();
        let fleet = &g.fleet;
        for (name, gain) in [("nash", g.nash_drone_order.clone()), ("lqr", g.lqr.clone())] {
            let mut control = FleetControl::Feedback { gain };
            let run = run_fleet(fleet, &g.trim, &g, &mut control, &leader, 20, None).unwrap();
            println!("N = {n} {name}: {:?}", run.metrics);
            assert!(run.metrics.flags.completed, "{:?}", run.metrics);
        }
    }
}

/// The four-drone star: at the paper's 30 s lap the rolling Nash run drives a cable slack; at a
/// 120 s lap (the variant `cargo xtask multi-drone` adds) it stays taut; the LQR stays taut at both.
/// (60 s and 90 s laps still go slack, for 23 and 3 samples: docs/multi-drone.md.)
#[test]
fn four_drone_star_goes_slack_at_30_s_and_stays_taut_at_120_s() {
    use rollnash_scenarios::config::ReferenceSpec;
    use rollnash_scenarios::fleet_scenario::run_scenario_with_drones;
    for lap in [30.0, 120.0] {
        let mut s = paper_scenario2();
        if let ReferenceSpec::Pentagram { lap_s, .. } = &mut s.reference {
            *lap_s = lap;
        }
        s.duration_s = lap;
        let r = run_scenario_with_drones(&s, 4, &[], true).unwrap();
        let (nash, lqr) = (&r.nash.metrics, r.lqr.expect("asked for").metrics);
        println!(
            "lap {lap} s: nash min tension {:.3} N, slack {:?}, pos {:.4}; lqr min tension {:.3} N, pos {:.4}",
            nash.min_tension_n,
            nash.flags.slack,
            nash.pos_rmse_m,
            lqr.min_tension_n,
            lqr.pos_rmse_m
        );
        assert!(nash.flags.completed && lqr.flags.completed);
        assert_eq!(
            nash.flags.slack.is_some(),
            lap < 100.0,
            "lap {lap}: {nash:?}"
        );
        if let Some(sl) = &nash.flags.slack {
            // The first slack sample really has cable `first_cable` at or below zero tension.
            assert!((1..=4).contains(&sl.first_cable) && sl.count >= 1, "{sl:?}");
        }
        assert!(lqr.flags.slack.is_none());
    }
}
