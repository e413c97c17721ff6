//! Reference paths: the pentagram's vertices, timing and constant speed; waypoints.

use rollnash_scenarios::inputs::read_waypoints_csv;
use rollnash_scenarios::reference::{
    PENTAGRAM_ORDER, Waypoints, pentagram_at, pentagram_sample, pentagram_vertex,
};
use std::f64::consts::PI;

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[test]
fn pentagram_vertices_and_times() {
    let r = 1.5;
    let v0 = pentagram_vertex(0, r);
    assert!(dist(v0, [0.0, 1.5, 0.0]) < 1e-15);
    for k in 0..5 {
        let v = pentagram_vertex(k, r);
        assert!((v[0].hypot(v[1]) - r).abs() < 1e-14);
        let a = PI / 2.0 + 2.0 * PI * k as f64 / 5.0;
        assert!(dist(v, [r * a.cos(), r * a.sin(), 0.0]) < 1e-15);
    }
    // Sample 300 k is exactly vertex order[k] (6 s segments at 50 Hz).
    for (seg, &k) in PENTAGRAM_ORDER.iter().enumerate() {
        let (p, _) = pentagram_sample(300 * seg, 50.0, r, 30.0);
        assert!(dist(p, pentagram_vertex(k, r)) < 1e-14, "segment {seg}");
        let (p, _) = pentagram_at(6.0 * seg as f64, r, 30.0);
        assert!(dist(p, pentagram_vertex(k, r)) < 1e-14, "segment {seg}");
    }
    // Midpoint of the first segment.
    let (p, _) = pentagram_sample(150, 50.0, r, 30.0);
    let (a, b) = (pentagram_vertex(0, r), pentagram_vertex(2, r));
    assert!(dist(p, [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0, 0.0]) < 1e-14);
}

#[test]
fn pentagram_constant_speed_and_velocity_is_the_derivative() {
    let r = 1.5;
    let chord = 2.0 * r * (2.0 * PI / 5.0).sin(); // V_k to V_{k+2}
    let speed = chord / 6.0;
    for j in 0..1500 {
        let (p, v) = pentagram_sample(j, 50.0, r, 30.0);
        let s = v[0].hypot(v[1]);
        assert!((s - speed).abs() < 1e-12, "sample {j}: speed {s}");
        assert_eq!(v[2], 0.0);
        assert_eq!(p[2], 0.0);
        // Velocity vs a forward difference inside a segment (cross-check only).
        if j % 300 != 299 {
            let (p2, _) = pentagram_sample(j + 1, 50.0, r, 30.0);
            for i in 0..2 {
                let fd = (p2[i] - p[i]) * 50.0;
                assert!(
                    (fd - v[i]).abs() < 1e-9,
                    "sample {j} axis {i}: {fd} vs {}",
                    v[i]
                );
            }
        }
    }
    // Non-zero velocity from t = 0, pointing from V0 to V2.
    let (_, v) = pentagram_sample(0, 50.0, r, 30.0);
    let d = {
        let (a, b) = (pentagram_vertex(0, r), pentagram_vertex(2, r));
        [(b[0] - a[0]) / 6.0, (b[1] - a[1]) / 6.0]
    };
    assert!((v[0] - d[0]).abs() < 1e-15 && (v[1] - d[1]).abs() < 1e-15);
    // Periodic after one lap.
    let (p, _) = pentagram_sample(1500, 50.0, r, 30.0);
    assert!(dist(p, pentagram_vertex(0, r)) < 1e-14);
    let (p1, v1) = pentagram_sample(1777, 50.0, r, 30.0);
    let (p2, v2) = pentagram_sample(277, 50.0, r, 30.0);
    assert!(dist(p1, p2) < 1e-12 && dist(v1, v2) < 1e-12);
}

#[test]
fn waypoints_interpolate_and_hold() {
    let wp = Waypoints::new(
        vec![0.0, 2.0, 3.0],
        vec![[0.0, 0.0, 0.0], [2.0, 4.0, 0.0], [2.0, 4.0, 1.0]],
    )
    .unwrap();
    let (p, v) = wp.at(1.0);
    assert_eq!(p, [1.0, 2.0, 0.0]);
    assert_eq!(v, [1.0, 2.0, 0.0]);
    let (p, v) = wp.at(2.0);
    assert_eq!(p, [2.0, 4.0, 0.0]);
    assert_eq!(v, [0.0, 0.0, 1.0]);
    let (p, v) = wp.at(5.0);
    assert_eq!(p, [2.0, 4.0, 1.0]);
    assert_eq!(v, [0.0; 3]);
    let (p, v) = wp.at(-1.0);
    assert_eq!(p, [0.0; 3]);
    assert_eq!(v, [0.0; 3]);
    assert!(Waypoints::new(vec![0.0, 0.0], vec![[0.0; 3]; 2]).is_err());
    assert!(Waypoints::new(vec![], vec![]).is_err());
}

#[test]
fn waypoint_csv_errors() {
    let dir = std::env::temp_dir();
    let p = dir.join(format!("rollnash-wp-{}.csv", std::process::id()));
    std::fs::write(&p, "t,x,y,z\n0,0,0,0\n1,1,1,1\n").unwrap();
    let wp = read_waypoints_csv(&p).unwrap();
    assert_eq!(wp.times(), &[0.0, 1.0]);
    std::fs::write(&p, "t,x,y,z\n0,0,0,0\n0,1,1,1\n").unwrap();
    let e = read_waypoints_csv(&p).unwrap_err().to_string();
    assert!(e.contains("row 2"), "{e}");
    std::fs::write(&p, "time,x,y,z\n0,0,0,0\n").unwrap();
    let e = read_waypoints_csv(&p).unwrap_err().to_string();
    assert!(e.contains("header"), "{e}");
    std::fs::remove_file(&p).ok();
}
