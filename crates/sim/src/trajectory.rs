//! What a closed-loop run records: the [`Trajectory`] of its samples and the [`Flags`] that say
//! how it ended (completed, slack cables, divergence, controller failure), each event with its time.
//!
//! Both are plain data: [`crate::sim`] fills them and [`crate::metrics`] reads them, and neither of
//! those two modules depends on the other's internals.

use rollnash_model::{MAX_DRONES, NW};
use serde::{Deserialize, Serialize};

/// The recorded samples of a run (any number of drones N, two for the paper's scenarios), one row
/// per control sample j (t = j / f_s); every per-sample vector is stored row after row in one
/// buffer, in the state and input order of [`rollnash_model::FleetLayout`] (for N = 2 the
/// paper's order of `rollnash_model::index`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trajectory {
    /// Control frequency f_s (Hz).
    pub f_s: f64,
    /// Drones N.
    pub drones: usize,
    /// States x[j] (n = 6 + 10N each).
    pub x: Vec<f64>,
    /// Inputs u[j] (4N each, drone order, trim included).
    pub u: Vec<f64>,
    /// Disturbances w[j].
    pub w: Vec<[f64; NW]>,
    /// References x_ref[j] (n each).
    pub x_ref: Vec<f64>,
    /// Cable tensions T_1..T_N at (x[j], u[j], w[j]) (N each).
    pub tension: Vec<f64>,
    /// Payload, then Drone 1..N positions at x[j] (N + 1 each, plant geometry, ground frame).
    pub bodies: Vec<[f64; 3]>,
    /// Wall time of each control call (s); statistics only.
    pub solve_s: Vec<f64>,
    /// With sensors: the measured (or estimated) state the links carry (n each); else empty.
    pub estimate: Vec<f64>,
    /// With actuator limits: the commanded inputs before the limits (4N each); else empty (the
    /// plant's inputs are `u`).
    pub command: Vec<f64>,
    /// With wind: the air velocity held over the sample (m/s, ground frame); else empty.
    pub air: Vec<[f64; 3]>,
    /// With wind: the drag at x[j] on the payload, then on Drone 1..N (N + 1 each, N, ground
    /// frame); else empty.
    pub drag: Vec<[f64; 3]>,
}

impl Trajectory {
    /// An empty trajectory of `drones` drones with room for `samples` samples of the columns every
    /// run records.
    pub fn with_capacity(f_s: f64, drones: usize, samples: usize) -> Self {
        let mut t = Self {
            f_s,
            drones,
            ..Self::default()
        };
        t.reserve(samples);
        t
    }

    /// Room for `samples` more samples of the columns every run records. Only an optimization: a
    /// size that cannot be reserved (an absurd `drones` or `samples`) reserves nothing, and the
    /// buffers grow as samples are pushed.
    pub(crate) fn reserve(&mut self, samples: usize) {
        let n = self.drones;
        let (nx, nu) = (self.nx(), n.saturating_mul(4));
        let rows = |len: usize| samples.saturating_mul(len);
        // try_reserve, not reserve: a capacity overflow is not worth a panic here.
        let _ = self.x.try_reserve(rows(nx));
        let _ = self.u.try_reserve(rows(nu));
        let _ = self.w.try_reserve(samples);
        let _ = self.x_ref.try_reserve(rows(nx));
        let _ = self.tension.try_reserve(rows(n));
        let _ = self.bodies.try_reserve(rows(n.saturating_add(1)));
        let _ = self.solve_s.try_reserve(samples);
    }

    /// Empties the buffers, keeping their capacity (to reuse one trajectory across runs).
    pub fn clear(&mut self) {
        self.x.clear();
        self.u.clear();
        self.w.clear();
        self.x_ref.clear();
        self.tension.clear();
        self.bodies.clear();
        self.solve_s.clear();
        self.estimate.clear();
        self.command.clear();
        self.air.clear();
        self.drag.clear();
    }

    /// Number of recorded samples.
    pub fn len(&self) -> usize {
        self.w.len()
    }

    /// True when no sample was recorded.
    pub fn is_empty(&self) -> bool {
        self.w.is_empty()
    }

    /// Time of sample j (s), j / f_s.
    pub fn time(&self, j: usize) -> f64 {
        j as f64 / self.f_s
    }

    /// The state length n = 6 + 10N (saturating: a hand-built trajectory with an absurd `drones`
    /// gets empty rows from the accessors and is refused by [`Trajectory::inconsistency`], never an
    /// overflow).
    pub fn nx(&self) -> usize {
        self.drones.saturating_mul(10).saturating_add(6)
    }

    /// Why the buffers do not hold [`Trajectory::len`] samples of `drones` drones (`drones` outside
    /// 2..=[`MAX_DRONES`], or a buffer of another length than its rows need), or `None` when they
    /// do. Writers call it before they write a byte; a run's trajectory always passes.
    pub fn inconsistency(&self) -> Option<String> {
        let (n, len) = (self.drones, self.len());
        if !(2..=MAX_DRONES).contains(&n) {
            return Some(format!(
                "`drones` is {n}, outside 2..={MAX_DRONES} (rollnash_model::MAX_DRONES)"
            ));
        }
        // In range, so none of these products overflows.
        let (nx, nu) = (self.nx(), 4 * n);
        let required = [
            ("x", self.x.len(), len * nx),
            ("u", self.u.len(), len * nu),
            ("x_ref", self.x_ref.len(), len * nx),
            ("tension", self.tension.len(), len * n),
            ("bodies", self.bodies.len(), len * (n + 1)),
        ];
        // An optional group is absent (empty) or complete; the wind group is `air` and `drag`
        // together, present when `air` is.
        let (estimate, command, wind) = (
            !self.estimate.is_empty(),
            !self.command.is_empty(),
            !self.air.is_empty(),
        );
        let optional = [
            (estimate, ("estimate", self.estimate.len(), len * nx)),
            (command, ("command", self.command.len(), len * nu)),
            (wind, ("air", self.air.len(), len)),
            (wind, ("drag", self.drag.len(), len * (n + 1))),
        ];
        let bad = required
            .iter()
            .chain(optional.iter().filter(|(on, _)| *on).map(|(_, g)| g))
            .find(|(_, found, expected)| found != expected)?;
        Some(format!(
            "{len} samples of {n} drones, but `{}` has {} values where {} are expected",
            bad.0, bad.1, bad.2
        ))
    }

    /// The state x[j] (n values; empty past the end).
    pub fn state(&self, j: usize) -> &[f64] {
        row(&self.x, j, self.nx())
    }

    /// The input u[j] (4N values, trim included; empty past the end).
    pub fn input(&self, j: usize) -> &[f64] {
        row(&self.u, j, self.drones.saturating_mul(4))
    }

    /// The reference x_ref[j] (n values; empty past the end).
    pub fn reference(&self, j: usize) -> &[f64] {
        row(&self.x_ref, j, self.nx())
    }

    /// The cable tensions T_1..T_N at sample j (empty past the end).
    pub fn tensions(&self, j: usize) -> &[f64] {
        row(&self.tension, j, self.drones)
    }

    /// The payload's, then Drone 1..N's positions at sample j (N + 1; empty past the end).
    pub fn body_positions(&self, j: usize) -> &[[f64; 3]] {
        row(&self.bodies, j, self.drones.saturating_add(1))
    }
}

/// Row j of a buffer of rows of `len` values (empty past the end, and for a `len` that
/// overflows the index).
fn row<T>(v: &[T], j: usize, len: usize) -> &[T] {
    let start = j.checked_mul(len);
    let end = start.and_then(|s| s.checked_add(len));
    match (start, end) {
        (Some(s), Some(e)) => v.get(s..e).unwrap_or(&[]),
        _ => &[],
    }
}

/// An event that stopped a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EventFlag {
    /// Time of the event (s): the sample time at which it was detected.
    pub t_s: f64,
    /// The sample index j at which it was detected.
    pub sample: usize,
    /// What happened.
    pub reason: String,
}

/// Slack cable: some recorded sample had a tension <= 0 (the taut-cable model no longer holds there;
/// the run continues but is flagged).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SlackFlag {
    /// Time of the first slack sample (s).
    pub first_t_s: f64,
    /// Index of the first slack sample.
    pub first_sample: usize,
    /// The first slack cable at that sample (1-based: cable j holds Drone j).
    pub first_cable: usize,
    /// Number of samples with at least one tension <= 0.
    pub count: usize,
}

/// Failure flags of a run: reported, never hidden.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Flags {
    /// All M samples were recorded (no stop).
    pub completed: bool,
    /// Number of recorded samples.
    pub samples: usize,
    /// Slack cable events (the run continued).
    pub slack: Option<SlackFlag>,
    /// Non-finite or diverging state, or the model could not be evaluated (the run stopped).
    pub diverged: Option<EventFlag>,
    /// The controller failed, e.g. no Nash solution (the run stopped).
    pub controller_error: Option<EventFlag>,
}

impl Flags {
    /// True when the run completed without any flag.
    pub fn ok(&self) -> bool {
        self.completed
            && self.slack.is_none()
            && self.diverged.is_none()
            && self.controller_error.is_none()
    }

    /// One line saying why the run is flagged (divergence, controller failure, slack cable, an
    /// early stop; `; `-separated), or None for a clean run.
    pub fn summary(&self) -> Option<String> {
        let mut parts = Vec::new();
        if let Some(e) = &self.diverged {
            parts.push(format!("diverged at t = {} s ({})", e.t_s, e.reason));
        }
        if let Some(e) = &self.controller_error {
            parts.push(format!(
                "controller failed at t = {} s ({})",
                e.t_s, e.reason
            ));
        }
        if let Some(sl) = &self.slack {
            parts.push(format!(
                "slack cable from t = {} s ({} samples)",
                sl.first_t_s, sl.count
            ));
        }
        if !self.completed && parts.is_empty() {
            parts.push(format!("stopped after {} samples", self.samples));
        }
        (!parts.is_empty()).then(|| parts.join("; "))
    }
}
