//! Schedules (`rollnash_scenarios::schedule`): piecewise-linear values, right-continuous steps,
//! named errors; and a scenario with a schedule is refused until the closed loop follows one.

use rollnash_scenarios::Scenario;
use rollnash_scenarios::schedule::{Schedule, ScheduleError};

#[test]
fn piecewise_linear_with_right_continuous_steps() {
    let s = Schedule::new(vec![
        [1.0, 0.2],
        [3.0, 0.4],
        [5.0, 0.4],
        [5.0, 0.35],
        [6.0, 0.3],
    ])
    .unwrap();
    for (t, v) in [
        (0.0, 0.2),
        (1.0, 0.2),
        (2.0, 0.30000000000000004),
        (3.0, 0.4),
        (4.999, 0.4),
        (5.0, 0.35),
        (5.5, 0.32499999999999996),
        (6.0, 0.3),
        (100.0, 0.3),
    ] {
        assert_eq!(s.at(t), v, "t = {t}");
    }
    assert!(!s.is_constant());
    assert!(Schedule::constant(0.2).is_constant());
    assert_eq!(Schedule::constant(0.2).at(7.0), 0.2);
}

#[test]
fn bad_breakpoints_are_named() {
    assert_eq!(Schedule::new(vec![]).unwrap_err(), ScheduleError::Empty);
    assert!(matches!(
        Schedule::new(vec![[0.0, 1.0], [-1.0, 1.0]]).unwrap_err(),
        ScheduleError::NotFinite { index: 1, .. }
    ));
    assert!(matches!(
        Schedule::new(vec![[0.0, 1.0], [2.0, f64::NAN]]).unwrap_err(),
        ScheduleError::NotFinite { index: 1, .. }
    ));
    assert!(matches!(
        Schedule::new(vec![[2.0, 1.0], [1.0, 1.0]]).unwrap_err(),
        ScheduleError::Decreasing { index: 1, .. }
    ));
    let e = Schedule::new(vec![[1.0, 1.0], [1.0, 2.0], [1.0, 3.0]]).unwrap_err();
    assert!(matches!(
        e,
        ScheduleError::TripleStep {
            first: 0,
            index: 2,
            ..
        }
    ));
    assert!(e.to_string().contains("a step is exactly two"), "{e}");
}

/// Schedules and adaptations run on the N-drone loop: a two-drone scenario with either needs no
/// `drones` field, it runs with two drones (on the closed-form two-drone model).
#[test]
fn schedules_run_without_a_drones_field() {
    let base = rollnash_scenarios::paper_scenario1()
        .to_toml_string()
        .unwrap();
    assert_eq!(
        Scenario::from_toml_str(&base, None)
            .unwrap()
            .fleet_drone_count(),
        None
    );
    let text =
        format!("{base}\n[schedule.plant]\npayload_kg = [[0.0, 0.2], [5.0, 0.2], [5.0, 0.35]]\n");
    let s = Scenario::from_toml_str(&text, None).unwrap();
    assert_eq!(s.fleet_drone_count(), Some(2));
    let text = base.replace("adaptation = \"fixed\"", "adaptation = \"ltv\"");
    let s = Scenario::from_toml_str(&text, None).unwrap();
    assert_eq!(s.fleet_drone_count(), Some(2));
    // q_scaling shapes the weights of the N-drone loop's design too (q1 Drone 1's, q2 every
    // follower's): the scheduled run's design changes with it.
    let scaled = text.replace(
        "[controller]\n",
        "[controller]\nq_scaling = { q1 = { position = 2.0 } }\n",
    );
    let plain = Scenario::from_toml_str(&text, None).unwrap();
    let s2 = Scenario::from_toml_str(&scaled, None).unwrap();
    assert_eq!(s2.controller.q_scaling.q1.position, 2.0);
    let files = plain.load_files().unwrap();
    let design = |s: &Scenario| {
        rollnash_scenarios::fleet_scenario::prepare_fleet(s, &files, 2, &[])
            .unwrap()
            .design
    };
    let (d0, d1) = (design(&plain), design(&s2));
    let diff = (&d0.lqr - &d1.lqr).abs().max();
    assert!(
        diff > 1e-6,
        "q_scaling changed the LQR gain by {diff:e} only"
    );
}
