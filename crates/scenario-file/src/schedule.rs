//! Schedules: parameters that change with time along a run (issue 13, docs/time-varying.md).
//!
//! A [`Schedule`] is a piecewise-linear function of time given by breakpoints `[t_s, value]` in
//! non-decreasing time: linear between consecutive breakpoints, the first value before the first
//! breakpoint and the last value after the last. A step is two breakpoints at the same time: the
//! function is right-continuous there (the later breakpoint's value holds from that time on), so
//! `[[0, 0.2], [5, 0.2], [5, 0.35]]` is 0.2 kg up to t = 5 s and 0.35 kg from t = 5 s.
//!
//! A scenario's `[schedule]` has the schedules of the plant (`[schedule.plant]`: what happens) and
//! what the controller's design is told (`schedule.design`: `"plant"`, the same schedule, known to
//! the design; `"none"`, the design stays at its `[design]` parameters, an unknown change; or
//! `"own"`, the schedules of `[schedule.design_own]`).
//!
//! What this module does not do: evaluate the model at a scheduled point (the run does that, once
//! per distinct point) or decide how a controller adapts (`[controller] adaptation`).

use serde::{Deserialize, Serialize};

/// A piecewise-linear function of time, right-continuous at steps (module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Schedule {
    points: Vec<[f64; 2]>,
}

/// Why a list of breakpoints is not a schedule; each variant names the breakpoint (0-based).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ScheduleError {
    /// No breakpoint at all.
    #[error("needs at least one breakpoint [t_s, value]")]
    Empty,
    /// A time or value is not finite, or a time is negative.
    #[error("breakpoint {index}: [{t}, {value}] must have a finite time >= 0 and a finite value")]
    NotFinite {
        /// The breakpoint.
        index: usize,
        /// Its time (s).
        t: f64,
        /// Its value.
        value: f64,
    },
    /// Times decrease.
    #[error(
        "breakpoint {index}: time {t} s is before the previous breakpoint's {previous} s (times must not decrease)"
    )]
    Decreasing {
        /// The breakpoint.
        index: usize,
        /// Its time (s).
        t: f64,
        /// The previous breakpoint's time (s).
        previous: f64,
    },
    /// Three or more breakpoints at one time (a step is exactly two).
    #[error(
        "breakpoints {first} to {index} share the time {t} s (a step is exactly two breakpoints at one time)"
    )]
    TripleStep {
        /// The first breakpoint at that time.
        first: usize,
        /// The third one.
        index: usize,
        /// The time (s).
        t: f64,
    },
}

impl Schedule {
    /// A schedule from breakpoints `[t_s, value]`.
    ///
    /// # Errors
    /// [`ScheduleError`] naming the first bad breakpoint.
    pub fn new(points: Vec<[f64; 2]>) -> Result<Self, ScheduleError> {
        let s = Self { points };
        s.check()?;
        Ok(s)
    }

    /// A constant schedule.
    pub fn constant(value: f64) -> Self {
        Self {
            points: vec![[0.0, value]],
        }
    }

    /// Checks the breakpoints (what [`Schedule::new`] checks; a deserialized schedule is checked
    /// by the scenario's validation).
    ///
    /// # Errors
    /// [`ScheduleError`] naming the first bad breakpoint.
    pub fn check(&self) -> Result<(), ScheduleError> {
        if self.points.is_empty() {
            return Err(ScheduleError::Empty);
        }
        for (index, &[t, value]) in self.points.iter().enumerate() {
            if !(t.is_finite() && t >= 0.0 && value.is_finite()) {
                return Err(ScheduleError::NotFinite { index, t, value });
            }
            if index > 0 {
                let previous = self.points[index - 1][0];
                if t < previous {
                    return Err(ScheduleError::Decreasing { index, t, previous });
                }
                if index > 1 && t == previous && self.points[index - 2][0] == t {
                    return Err(ScheduleError::TripleStep {
                        first: index - 2,
                        index,
                        t,
                    });
                }
            }
        }
        Ok(())
    }

    /// The breakpoints.
    pub fn points(&self) -> &[[f64; 2]] {
        &self.points
    }

    /// The value at time `t` (s): linear between breakpoints, right-continuous at a step, held
    /// before the first and after the last breakpoint. A schedule without breakpoints (only
    /// possible unchecked) is NaN everywhere.
    pub fn at(&self, t: f64) -> f64 {
        let p = &self.points;
        let (Some(first), Some(last)) = (p.first(), p.last()) else {
            return f64::NAN;
        };
        if t < first[0] {
            return first[1];
        }
        if t >= last[0] {
            return last[1];
        }
        // The last breakpoint at or before t, i with t_i <= t < t_{i+1} (t_{i+1} > t_i: at a step
        // the later of the two breakpoints is the one at or before t).
        let i = p.partition_point(|b| b[0] <= t) - 1;
        let (a, b) = (p[i], p[i + 1]);
        a[1] + (t - a[0]) / (b[0] - a[0]) * (b[1] - a[1])
    }

    /// True when every breakpoint has the same value.
    pub fn is_constant(&self) -> bool {
        self.points.windows(2).all(|w| w[0][1] == w[1][1])
    }
}

/// The schedules of one side (the plant, or the design): absent entries do not change.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScheduleSet {
    /// Payload mass m_P(t) (kg), > 0 at every breakpoint.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub payload_kg: Option<Schedule>,
    /// Formation angle alpha_F(t) (degrees); its value at t = 0 must be the scenario's
    /// `alpha_f_deg`. The plant's is the formation the reference asks for (followers rotate about
    /// Drone 1, every yaw psi_j = alpha_F); the design's is the model the controller assumes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha_f_deg: Option<Schedule>,
}

/// What the design is told about the plant's schedule (`schedule.design`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DesignSchedule {
    /// The plant's schedule, known to the design (default).
    #[default]
    Plant,
    /// No schedule: the design stays at its `[design]` parameters (the change is unknown to it).
    None,
    /// Its own schedules, `[schedule.design_own]`.
    Own,
}

/// A scenario's `[schedule]` table.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScheduleSpec {
    /// What happens to the plant.
    #[serde(default)]
    pub plant: ScheduleSet,
    /// What the design is told (default `"plant"`).
    #[serde(default)]
    pub design: DesignSchedule,
    /// The design's own schedules (with `design = "own"` only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub design_own: Option<ScheduleSet>,
}

impl ScheduleSpec {
    /// The design's schedules: the plant's, none, or its own.
    pub fn design_set(&self) -> ScheduleSet {
        match self.design {
            DesignSchedule::Plant => self.plant.clone(),
            DesignSchedule::None => ScheduleSet::default(),
            DesignSchedule::Own => self.design_own.clone().unwrap_or_default(),
        }
    }
}
