//! The documented size limits of a scenario (docs/scenarios.md, "Limits"), checked by
//! [`crate::Scenario::validate`] before anything is allocated; an error gives the value and the limit.
//!
//! They are far above real use (the paper: f_s = 50 Hz, 30 s = 1500 samples, horizon 100) and low
//! enough that an accepted scenario cannot exhaust memory: a run keeps about 0.9 KiB per control
//! sample (trajectory and realization: x, u, w, x_ref, tensions, body positions, solve time) and the
//! rolling Nash game about 30 KiB per horizon step (per-stage gains, cost-to-go and closed-loop
//! matrices of the 26-state, 2 x 4-input game), so the largest accepted run needs about
//! 0.9 GiB + 0.3 GiB.
//!
//! The command line checks the flags that set such values with the same limits
//! ([`check_drones`], [`check_weight_flag`], [`check_finite_flag`]; a [`FlagError`] names the flag).

use rollnash_model::fmt_num;

/// Largest number of control samples M = round(duration_s * f_s) of a run (e.g. 5.5 h at 50 Hz).
pub const MAX_SAMPLES: usize = 1_000_000;

/// Largest `controller.horizon_steps` N (100 times the paper's 100).
pub const MAX_HORIZON_STEPS: usize = 10_000;

/// Largest number of distinct scheduled points of a run (`[schedule]`): the design points an
/// adaptive controller (`frozen`, `ltv`) designs, and the turned formations of a plant's
/// alpha_F schedule, each counted over the samples j = 0..M-1+N. Each design point is a full
/// design (about 3 ms and 8 n x n matrices at two drones; docs/performance.md), so a ramp over
/// many samples is what this bounds: 1000 points of the turning star's 442 fit.
pub const MAX_SCHEDULE_POINTS: usize = 1000;

/// Largest number of data rows of a waypoint CSV (`reference.file`).
pub const MAX_WAYPOINTS: usize = 1_000_000;

/// Largest square-wave time in samples: round(start_s * f_s) and round(period_s * f_s) (a start or a
/// period longer than any accepted run is allowed up to this, 231 days at 50 Hz).
pub const MAX_WAVE_SAMPLES: usize = 1_000_000_000;

/// Smallest control frequency f_s (Hz), `design.f_s` and `plant.f_s` ([`rollnash_model::Params::F_S_MIN_HZ`]).
pub const F_S_MIN_HZ: f64 = rollnash_model::Params::F_S_MIN_HZ;

/// Largest control frequency f_s (Hz) ([`rollnash_model::Params::F_S_MAX_HZ`]).
pub const F_S_MAX_HZ: f64 = rollnash_model::Params::F_S_MAX_HZ;

/// Smallest weight factor: `controller.rho_w1`, `controller.rho_w2` and every
/// `controller.q_scaling` factor (and a tuning spec's parameter ranges, `--rho-w`).
pub const WEIGHT_FACTOR_MIN: f64 = 1e-6;

/// Largest weight factor. Far beyond it a stage system of the game is singular in double
/// precision (rho_w1 = 1e300 gives "no Nash solution at stage 99"); 1e8 still designs, so the
/// range leaves a margin of 100 either side of 1e-6..=1e6.
pub const WEIGHT_FACTOR_MAX: f64 = 1e6;

/// Smallest `sensors.process_noise_floor` (a standard deviation per sample, state units): its
/// square, the filter's variance, stays far above f64's smallest normal number.
pub const PROCESS_NOISE_FLOOR_MIN: f64 = 1e-12;

/// Largest `sensors.process_noise_floor`: 1 km (or rad) per sample, a filter that trusts nothing;
/// its square (1e6) keeps the filter's covariance finite (1e300 overflowed it to inf).
pub const PROCESS_NOISE_FLOOR_MAX: f64 = 1e3;

/// `round(v)` as a sample count or index when it is finite, >= 0 and <= `max`; None otherwise.
/// The one float-to-integer conversion of the crate (no unchecked `as usize`).
pub fn checked_samples(v: f64, max: usize) -> Option<usize> {
    let r = v.round();
    // max as f64 is exact for every limit above (< 2^53).
    if r.is_finite() && r >= 0.0 && r <= max as f64 {
        Some(r as usize)
    } else {
        None
    }
}

/// A value given for a command-line flag that is outside one of these limits (or the model's);
/// the message names the flag as given, not the scenario field it overrides.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FlagError {
    /// `--drones N` outside 2..=[`rollnash_model::MAX_DRONES`].
    #[error("--drones = {0}: must be in 2..={max} (rollnash_model::MAX_DRONES)", max = rollnash_model::MAX_DRONES)]
    Drones(usize),
    /// A weight factor outside [[`WEIGHT_FACTOR_MIN`], [`WEIGHT_FACTOR_MAX`]] (or not finite).
    #[error(
        "{flag} = {value}: must be in [{min}, {max}] (it scales a control weight R_ii; WEIGHT_FACTOR_MIN, WEIGHT_FACTOR_MAX)",
        value = fmt_num(*value),
        min = fmt_num(WEIGHT_FACTOR_MIN),
        max = fmt_num(WEIGHT_FACTOR_MAX)
    )]
    Weight {
        /// The flag as the message names it (`--rho-w1`, `rho_w3 (--rho-w 3=x)`).
        flag: String,
        /// The value given.
        value: f64,
    },
    /// An angle (degrees) that is not finite.
    #[error("{flag} = {value}: must be finite", value = fmt_num(*value))]
    NotFinite {
        /// The flag (`--alpha-f`).
        flag: String,
        /// The value given.
        value: f64,
    },
    /// `--beta` outside (0, 90) degrees.
    #[error("--beta = {value}: must be in (0, 90) degrees", value = fmt_num(*.0))]
    Beta(f64),
    /// `--fs` outside [[`F_S_MIN_HZ`], [`F_S_MAX_HZ`]].
    #[error(
        "--fs = {value}: must be in [{min}, {max}] Hz (rollnash_model::Params::F_S_MIN_HZ, F_S_MAX_HZ)",
        value = fmt_num(*.0),
        min = fmt_num(F_S_MIN_HZ),
        max = fmt_num(F_S_MAX_HZ)
    )]
    SampleRate(f64),
    /// An entry of a drone-count list (`--drones 2,3,4`) that is not a number (a usage error).
    #[error("--drones {list}: `{entry}` is not a drone count")]
    NotADroneCount {
        /// The whole list as given.
        list: String,
        /// The entry that is not a number.
        entry: String,
    },
    /// An entry of a drone-count list outside 2..=[`rollnash_model::MAX_DRONES`].
    #[error("--drones {list}: {n} must be in 2..={max} (rollnash_model::MAX_DRONES)", max = rollnash_model::MAX_DRONES)]
    DroneCountRange {
        /// The whole list as given.
        list: String,
        /// The count out of range.
        n: usize,
    },
    /// A number of samples that is not a whole number (a usage error).
    #[error("{flag} {shown}: not a whole number of samples (0 to {limit}, {constant})")]
    NotSamples {
        /// The flag (`--max-delay`).
        flag: String,
        /// The value as shown: itself, or its length when it is long.
        shown: String,
        /// The largest value.
        limit: usize,
        /// The name of the limit's constant.
        constant: &'static str,
    },
    /// A number of samples over its limit (also one too large for an integer).
    #[error("{flag} {shown}: at most {limit} samples ({constant})")]
    SamplesOverLimit {
        /// The flag (`--max-delay`).
        flag: String,
        /// The value as shown: itself, or its length when it is long.
        shown: String,
        /// The largest value.
        limit: usize,
        /// The name of the limit's constant.
        constant: &'static str,
    },
}

impl FlagError {
    /// Whether this is a malformed value (a usage error, exit status 2, as clap's own) rather
    /// than a value out of its range.
    pub fn is_usage(&self) -> bool {
        matches!(self, Self::NotADroneCount { .. } | Self::NotSamples { .. })
    }
}

/// Checks a drone count given as `--drones N` against 2..=[`rollnash_model::MAX_DRONES`].
///
/// # Errors
/// [`FlagError::Drones`] outside the range.
pub fn check_drones(n: usize) -> Result<(), FlagError> {
    if (2..=rollnash_model::MAX_DRONES).contains(&n) {
        Ok(())
    } else {
        Err(FlagError::Drones(n))
    }
}

/// Checks a weight factor given by the flag `flag` (`--rho-w1`, also used by `simulate`): finite
/// and in [[`WEIGHT_FACTOR_MIN`], [`WEIGHT_FACTOR_MAX`]].
///
/// # Errors
/// [`FlagError::Weight`] otherwise.
pub fn check_weight_flag(flag: &str, v: f64) -> Result<(), FlagError> {
    if v.is_finite() && (WEIGHT_FACTOR_MIN..=WEIGHT_FACTOR_MAX).contains(&v) {
        Ok(())
    } else {
        Err(FlagError::Weight {
            flag: flag.to_string(),
            value: v,
        })
    }
}

/// Checks an angle (degrees) given by the flag `flag`: finite.
///
/// # Errors
/// [`FlagError::NotFinite`] otherwise.
pub fn check_finite_flag(flag: &str, v: f64) -> Result<(), FlagError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(FlagError::NotFinite {
            flag: flag.to_string(),
            value: v,
        })
    }
}

/// Checks a cable elevation `--beta` (degrees): in (0, 90).
///
/// # Errors
/// [`FlagError::Beta`] otherwise.
pub fn check_beta_flag(beta: f64) -> Result<(), FlagError> {
    if beta.is_finite() && beta > 0.0 && beta < 90.0 {
        Ok(())
    } else {
        Err(FlagError::Beta(beta))
    }
}

/// Checks a sampling frequency `--fs` (Hz): in [[`F_S_MIN_HZ`], [`F_S_MAX_HZ`]].
///
/// # Errors
/// [`FlagError::SampleRate`] otherwise.
pub fn check_fs_flag(fs: f64) -> Result<(), FlagError> {
    if (F_S_MIN_HZ..=F_S_MAX_HZ).contains(&fs) {
        Ok(())
    } else {
        Err(FlagError::SampleRate(fs))
    }
}

/// The drone counts of a comma-separated list (`--drones 2,3,4`), each in
/// 2..=[`rollnash_model::MAX_DRONES`].
///
/// # Errors
/// The first bad entry: [`FlagError::NotADroneCount`] or [`FlagError::DroneCountRange`].
pub fn parse_drone_counts(list: &str) -> Result<Vec<usize>, FlagError> {
    list.split(',')
        .map(|d| {
            let Ok(n) = d.trim().parse::<usize>() else {
                return Err(FlagError::NotADroneCount {
                    list: list.to_string(),
                    entry: d.to_string(),
                });
            };
            if !(2..=rollnash_model::MAX_DRONES).contains(&n) {
                return Err(FlagError::DroneCountRange {
                    list: list.to_string(),
                    n,
                });
            }
            Ok(n)
        })
        .collect()
}

/// A number of samples given as text by the flag `flag`: a whole number, at most `limit` (named
/// `constant` in the message). Checked as text so that a malformed value
/// ([`FlagError::NotSamples`]) and one over the limit, also one that overflows an integer
/// ([`FlagError::SamplesOverLimit`]), are told apart; a value longer than 24 characters is named
/// by its length, not echoed.
///
/// # Errors
/// [`FlagError::NotSamples`] or [`FlagError::SamplesOverLimit`].
pub fn parse_samples_flag(
    flag: &str,
    text: &str,
    limit: usize,
    constant: &'static str,
) -> Result<usize, FlagError> {
    let shown = if text.chars().count() > 24 {
        format!("(a value of {} characters)", text.chars().count())
    } else {
        text.to_string()
    };
    if text.is_empty() || !text.bytes().all(|b| b.is_ascii_digit()) {
        return Err(FlagError::NotSamples {
            flag: flag.to_string(),
            shown,
            limit,
            constant,
        });
    }
    match text.parse::<usize>() {
        Ok(d) if d <= limit => Ok(d),
        _ => Err(FlagError::SamplesOverLimit {
            flag: flag.to_string(),
            shown,
            limit,
            constant,
        }),
    }
}
