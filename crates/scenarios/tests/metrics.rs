//! Metrics on hand-made trajectories with known values.

use rollnash_model::index::{ALPHA1, BETA2, pos};
use rollnash_model::{NU, NX};
use rollnash_scenarios::{
    DesignReference, Flags, Metrics, SolveTimeStats, Trajectory, compute_metrics,
};

fn design() -> DesignReference {
    let mut x_trim = [0.0; NX];
    x_trim[pos(rollnash_model::index::BETA1)] = 0.7;
    x_trim[pos(BETA2)] = 0.7;
    let mut u_eq = [0.0; NU];
    u_eq[0] = 6.0;
    u_eq[4] = 6.0;
    DesignReference {
        x_trim,
        u_eq,
        payload_offset: [-0.7, 0.0, -0.7],
        drone2_offset: [-1.4, 0.0, 0.0],
    }
}

/// Two samples. Sample 0: Drone 1 off by (0.3, 0.4, 0) from the reference, alpha1 +2 deg, Drone 2
/// off its formation slot by (0, 0.1, 0), u = u_eq except Mx1 = 3, tensions (1, 2). Sample 1: on
/// the reference, beta2 -2 deg from the trim, Drone 2 off by (0, 0, -0.3), u = u_eq, tensions (0.5, 3).
fn two_samples() -> Trajectory {
    let d = design();
    let mut t = Trajectory::with_capacity(50.0, 2, 2);
    let r = [1.0, 2.0, 3.0];
    for j in 0..2 {
        let mut x = d.x_trim;
        let mut xr = d.x_trim;
        for i in 0..3 {
            xr[pos(i)] = r[i];
            x[pos(i)] = r[i];
        }
        let mut u = d.u_eq;
        let d2 = if j == 0 {
            x[pos(0)] += 0.3;
            x[pos(1)] += 0.4;
            x[pos(ALPHA1)] += 2f64.to_radians();
            u[1] = 3.0;
            [0.0, 0.1, 0.0]
        } else {
            x[pos(BETA2)] -= 2f64.to_radians();
            [0.0, 0.0, -0.3]
        };
        let drone1 = [x[pos(0)], x[pos(1)], x[pos(2)]];
        let drone2 = [
            drone1[0] + d.drone2_offset[0] + d2[0],
            drone1[1] + d.drone2_offset[1] + d2[1],
            drone1[2] + d.drone2_offset[2] + d2[2],
        ];
        t.x.extend(x);
        t.x_ref.extend(xr);
        t.u.extend(u);
        t.w.push([0.0; 3]);
        t.tension
            .extend(if j == 0 { [1.0, 2.0] } else { [0.5, 3.0] });
        // Payload, Drone 1, Drone 2.
        t.bodies.extend([[0.0; 3], drone1, drone2]);
        t.solve_s.push(1e-4);
    }
    t
}

#[test]
fn known_values() {
    let t = two_samples();
    let d = design();
    let m = compute_metrics(&t, &d.u_eq, &[[0.0; 3], d.drone2_offset], Flags::default());
    // |e|^2 = 0.25 then 0: sqrt(0.25 / 2).
    assert!(
        (m.pos_rmse_m - 0.125f64.sqrt()).abs() < 1e-15,
        "{}",
        m.pos_rmse_m
    );
    // (2^2 + 2^2) deg^2 over 2 samples x 4 angles: 1 deg.
    assert!(
        (m.swing_rmse_deg - 1.0).abs() < 1e-12,
        "{}",
        m.swing_rmse_deg
    );
    // |u|^2 = 72 + 9 then 72.
    assert!((m.effort - ((81.0 + 72.0) / 2.0f64).sqrt()).abs() < 1e-14);
    assert!((m.effort_delta - 4.5f64.sqrt()).abs() < 1e-15);
    // 0.01 then 0.09: sqrt(0.05).
    assert!(
        (m.formation_rmse_m - 0.05f64.sqrt()).abs() < 1e-12,
        "{}",
        m.formation_rmse_m
    );
    assert_eq!(m.min_tension_n, 0.5);
    assert_eq!(m.max_tension_n, 3.0);
}

#[test]
fn empty_trajectory_gives_nan_that_survives_json() {
    let t = Trajectory::with_capacity(50.0, 2, 0);
    let d = design();
    let m = compute_metrics(&t, &d.u_eq, &[[0.0; 3], d.drone2_offset], Flags::default());
    assert!(m.pos_rmse_m.is_nan() && m.min_tension_n.is_nan() && m.effort.is_nan());
    let json = serde_json::to_string(&m).unwrap();
    assert!(json.contains("\"pos_rmse_m\":null"), "{json}");
    let back: Metrics = serde_json::from_str(&json).unwrap();
    assert!(back.pos_rmse_m.is_nan() && back.max_tension_n.is_nan());
}

#[test]
fn solve_time_statistics() {
    let times: Vec<f64> = (1..=100).map(|k| k as f64 * 1e-3).collect();
    let s = SolveTimeStats::from_times(&times, 0.02);
    assert_eq!(s.count, 100);
    assert!((s.median_s - 0.0505).abs() < 1e-15);
    assert_eq!(s.p99_s, 0.099);
    assert_eq!(s.max_s, 0.1);
    assert_eq!(s.over_budget, 80);
    let s = SolveTimeStats::from_times(&[0.003, 0.001, 0.002], 0.02);
    assert_eq!(s.median_s, 0.002);
    assert_eq!(s.p99_s, 0.003);
    assert_eq!(s.over_budget, 0);
    let s = SolveTimeStats::from_times(&[], 0.02);
    assert_eq!(s.count, 0);
}

/// A trajectory built by hand with an absurd drone count: the accessors give empty rows (no
/// overflow), the metrics cost the recorded buffers' length (not N), and the writer refuses it,
/// naming the field and the limit, before it creates the file.
#[test]
fn absurd_drone_count_is_refused_not_looped_over() {
    let mut t = two_samples();
    t.drones = usize::MAX;
    assert_eq!(t.nx(), usize::MAX);
    assert!(t.state(1).is_empty() && t.input(1).is_empty() && t.tensions(1).is_empty());
    assert!(t.body_positions(1).is_empty() && t.reference(0).is_empty());
    let d = design();
    let m = compute_metrics(&t, &d.u_eq, &[[0.0; 3], d.drone2_offset], Flags::default());
    // No tension row was readable: no tension entered the extrema.
    assert!(
        m.min_tension_n.is_infinite() && m.max_tension_n.is_infinite(),
        "{m:?}"
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("trajectory.csv");
    let e = rollnash_scenarios::output::write_trajectory_csv(&path, &t).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("`drones` is 18446744073709551615, outside 2..=16"),
        "{text}"
    );
    assert!(!path.exists());
}

/// A wind group with its air velocities but not its drag: the writer names the missing buffer.
#[test]
fn incomplete_optional_group_is_named() {
    let mut t = two_samples();
    t.air = vec![[0.0; 3]; 2];
    assert_eq!(
        t.inconsistency().as_deref(),
        Some("2 samples of 2 drones, but `drag` has 0 values where 6 are expected")
    );
    t.drag = vec![[0.0; 3]; 6];
    assert_eq!(t.inconsistency(), None);
    t.tension.pop();
    assert_eq!(
        t.inconsistency().as_deref(),
        Some("2 samples of 2 drones, but `tension` has 3 values where 4 are expected")
    );
}

/// Reserving room for an absurd drone or sample count reserves nothing instead of panicking.
#[test]
fn absurd_capacity_reserves_nothing() {
    let t = Trajectory::with_capacity(50.0, usize::MAX, usize::MAX);
    assert!(t.is_empty() && t.x.capacity() == 0);
    let t = Trajectory::with_capacity(50.0, 2, usize::MAX / 2);
    assert!(t.is_empty());
}
