//! What a closed-loop run records: the [`Trajectory`] of its samples and the [`Flags`] that say
//! how it ended (completed, slack cables, divergence, controller failure), each event with its time.
//!
//! Both are plain data: [`crate::sim`] fills them and [`crate::metrics`] reads them, and neither of
//! those two modules depends on the other's internals.

use rollnash_model::{BodyPositions, NU, NW, NX};
use serde::{Deserialize, Serialize};

/// The recorded samples of a run, one entry per control sample j (t = j / f_s).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trajectory {
    /// Control frequency f_s (Hz).
    pub f_s: f64,
    /// States x[j].
    pub x: Vec<[f64; NX]>,
    /// Inputs u[j] (absolute, trim included).
    pub u: Vec<[f64; NU]>,
    /// Disturbances w[j].
    pub w: Vec<[f64; NW]>,
    /// References x_ref[j].
    pub x_ref: Vec<[f64; NX]>,
    /// Cable tensions [T_1, T_2] at (x[j], u[j], w[j]) (N).
    pub tension: Vec<[f64; 2]>,
    /// Drone 1, payload and Drone 2 positions at x[j] (plant geometry, ground frame).
    pub bodies: Vec<BodyPositions>,
    /// Wall time of each control call (s); statistics only.
    pub solve_s: Vec<f64>,
}

impl Trajectory {
    /// An empty trajectory with room for `samples` samples.
    pub fn with_capacity(f_s: f64, samples: usize) -> Self {
        let mut t = Self {
            f_s,
            ..Self::default()
        };
        t.reserve(samples);
        t
    }

    pub(crate) fn reserve(&mut self, samples: usize) {
        self.x.reserve(samples);
        self.u.reserve(samples);
        self.w.reserve(samples);
        self.x_ref.reserve(samples);
        self.tension.reserve(samples);
        self.bodies.reserve(samples);
        self.solve_s.reserve(samples);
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
    }

    /// Number of recorded samples.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True when no sample was recorded.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Time of sample j (s), j / f_s.
    pub fn time(&self, j: usize) -> f64 {
        j as f64 / self.f_s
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
