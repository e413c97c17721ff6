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
    // q_scaling shapes the paper's two-drone weights only, which the N-drone loop does not use:
    // refused rather than ignored.
    let text = text.replace(
        "[controller]\n",
        "[controller]\nq_scaling = { q1 = { position = 2.0 } }\n",
    );
    let e = Scenario::from_toml_str(&text, None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("controller.q_scaling") && e.contains("N-drone loop"),
        "{e}"
    );
}
