//! Drone 1's reference path: position and velocity at each sample.
//!
//! - Pentagram (conventions, scenario 2): vertices V_k = R [cos(pi/2 + 2 pi k/5), sin(pi/2 + 2 pi k/5)]
//!   visited V0, V2, V4, V1, V3, V0 at constant speed once per lap (five straight segments of lap/5
//!   each, speed = 2 R sin(72 deg) / (lap/5)); the velocity is the path's derivative, constant on each
//!   segment and non-zero from t = 0 (at a vertex the outgoing segment's velocity is used). The path
//!   repeats after each lap.
//! - Circle: p(t) = R [cos(pi/2 + 2 pi t/lap), sin(pi/2 + 2 pi t/lap)] (centred at the origin,
//!   starting at its top point, counter-clockwise), velocity its derivative, speed 2 pi R / lap.
//! - Waypoints: piecewise-linear interpolation of (t, x, y, z) rows; the velocity is the segment's
//!   slope (the outgoing one at a waypoint), zero before the first and after the last time.

use crate::error::fmt_num;
use std::f64::consts::PI;

/// Order in which the pentagram's vertices are visited (one lap).
pub const PENTAGRAM_ORDER: [usize; 6] = [0, 2, 4, 1, 3, 0];

/// Rotation about the ground z axis by `angle` (rad): Rz(angle) v.
pub fn rz(angle: f64, v: [f64; 3]) -> [f64; 3] {
    let (s, c) = angle.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]]
}

/// Vertex V_k = R [cos(pi/2 + 2 pi k/5), sin(pi/2 + 2 pi k/5), 0] of the pentagram centred at the origin.
pub fn pentagram_vertex(k: usize, circumradius: f64) -> [f64; 3] {
    let a = PI / 2.0 + 2.0 * PI * (k % 5) as f64 / 5.0;
    [circumradius * a.cos(), circumradius * a.sin(), 0.0]
}

/// Position and velocity on the pentagram (centred at the origin, z = 0) at `phase` = 5 t / lap,
/// i.e. measured in segments.
fn pentagram_from_phase(phase: f64, circumradius: f64, lap_s: f64) -> ([f64; 3], [f64; 3]) {
    let u = phase.rem_euclid(5.0);
    let seg = (u.floor() as usize).min(4);
    let frac = u - seg as f64;
    let a = pentagram_vertex(PENTAGRAM_ORDER[seg], circumradius);
    let b = pentagram_vertex(PENTAGRAM_ORDER[seg + 1], circumradius);
    let seg_s = lap_s / 5.0;
    let mut p = [0.0; 3];
    let mut v = [0.0; 3];
    for i in 0..3 {
        p[i] = a[i] + frac * (b[i] - a[i]);
        v[i] = (b[i] - a[i]) / seg_s;
    }
    (p, v)
}

/// Position (m) and velocity (m/s) on the pentagram centred at the origin at time t (s).
pub fn pentagram_at(t: f64, circumradius: f64, lap_s: f64) -> ([f64; 3], [f64; 3]) {
    pentagram_from_phase(5.0 * t / lap_s, circumradius, lap_s)
}

/// Pentagram at control sample j (t = j / f_s); the phase 5 j / (f_s lap) is formed from the exact
/// integer 5 j so that vertex samples (j = 300, 600, ... for the paper) land exactly on a vertex.
pub fn pentagram_sample(j: usize, f_s: f64, circumradius: f64, lap_s: f64) -> ([f64; 3], [f64; 3]) {
    pentagram_from_phase((5 * j) as f64 / (f_s * lap_s), circumradius, lap_s)
}

/// Circle of radius `radius` centred at the origin (z = 0) at control sample j (t = j / f_s): the
/// angle pi/2 + 2 pi j / (f_s lap), position and velocity (its derivative). The phase is formed
/// from the integer j, so that every lap's first sample is exactly the top point when f_s lap is
/// an integer.
pub fn circle_sample(j: usize, f_s: f64, radius: f64, lap_s: f64) -> ([f64; 3], [f64; 3]) {
    let turns = (j as f64 / (f_s * lap_s)).fract();
    let a = PI / 2.0 + 2.0 * PI * turns;
    let (s, c) = a.sin_cos();
    let w = 2.0 * PI / lap_s;
    (
        [radius * c, radius * s, 0.0],
        [-radius * w * s, radius * w * c, 0.0],
    )
}

/// Piecewise-linear waypoints (times strictly increasing, at least one row).
#[derive(Clone, Debug, PartialEq)]
pub struct Waypoints {
    t: Vec<f64>,
    p: Vec<[f64; 3]>,
}

impl Waypoints {
    /// Builds from times (strictly increasing, finite) and positions (finite); the error names the
    /// row (1-based) and the column.
    pub fn new(t: Vec<f64>, p: Vec<[f64; 3]>) -> Result<Self, String> {
        Self::build(t, p).map_err(|(row, reason)| {
            if row == 0 {
                reason
            } else {
                format!("row {row}: {reason}")
            }
        })
    }

    /// [`Waypoints::new`] with the failing row (1-based; 0: the set as a whole) apart.
    pub(crate) fn build(t: Vec<f64>, p: Vec<[f64; 3]>) -> Result<Self, (usize, String)> {
        if t.is_empty() || t.len() != p.len() {
            return Err((
                0,
                format!(
                    "need at least one waypoint and as many times ({}) as positions ({})",
                    t.len(),
                    p.len()
                ),
            ));
        }
        for i in 0..t.len() {
            if !t[i].is_finite() {
                return Err((i + 1, format!("column t: {} is not finite", fmt_num(t[i]))));
            }
            if let Some(k) = p[i].iter().position(|v| !v.is_finite()) {
                return Err((
                    i + 1,
                    format!(
                        "column {}: {} is not finite",
                        ["x", "y", "z"][k],
                        fmt_num(p[i][k])
                    ),
                ));
            }
            if i > 0 && t[i] <= t[i - 1] {
                return Err((
                    i + 1,
                    format!(
                        "column t: t = {} is not after the previous row's t = {} (times must increase strictly)",
                        fmt_num(t[i]),
                        fmt_num(t[i - 1])
                    ),
                ));
            }
        }
        Ok(Self { t, p })
    }

    /// The waypoint times (s).
    pub fn times(&self) -> &[f64] {
        &self.t
    }

    /// The waypoint positions (m).
    pub fn positions(&self) -> &[[f64; 3]] {
        &self.p
    }

    /// Position and velocity at time t.
    pub fn at(&self, t: f64) -> ([f64; 3], [f64; 3]) {
        let n = self.t.len();
        if t < self.t[0] {
            return (self.p[0], [0.0; 3]);
        }
        if t >= self.t[n - 1] {
            return (self.p[n - 1], [0.0; 3]);
        }
        // Segment i with t_i <= t < t_{i+1}.
        let i = self.t.partition_point(|&ti| ti <= t) - 1;
        let dt = self.t[i + 1] - self.t[i];
        let frac = (t - self.t[i]) / dt;
        let mut p = [0.0; 3];
        let mut v = [0.0; 3];
        for k in 0..3 {
            let d = self.p[i + 1][k] - self.p[i][k];
            p[k] = self.p[i][k] + frac * d;
            v[k] = d / dt;
        }
        (p, v)
    }
}
