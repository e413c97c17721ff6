//! The size limits of `cargo xtask validate` (docs/validate.md, "Limits"), all in one place, and the
//! number format of its messages.
//!
//! Every limit is checked before anything of that size is allocated or started, and the error gives
//! the value and the limit.

/// Largest run list a spec may expand to (the product of a block's axis sizes, summed over the
/// blocks, computed with checked arithmetic before the list is built). A typo such as a
/// `1..1e9` seed range fails at once instead of exhausting memory.
pub const MAX_RUNS: usize = 1_000_000;

/// Fewest bootstrap resamples (`summary.bootstrap_resamples`) for a usable interval.
pub const MIN_BOOTSTRAP_RESAMPLES: usize = 100;

/// Most bootstrap resamples (`summary.bootstrap_resamples`): each ratio cell sorts this many
/// medians, so the summary's time and memory grow with it.
pub const MAX_BOOTSTRAP_RESAMPLES: usize = 100_000;

/// Most worker threads (`--threads`): far more than any machine's cores; above it the command would
/// spend its time creating threads.
pub const MAX_THREADS: usize = 1024;

/// Largest `max_duration_s` (s): the cap only shortens scenarios, and a cap above a day of simulated
/// time cannot be meant.
pub const MAX_DURATION_S: f64 = 86_400.0;

/// Largest spec file (bytes) read.
pub const MAX_SPEC_BYTES: u64 = 1 << 20;

/// A number as messages print it: `{}` for ordinary magnitudes, `{:e}` (shortest round-trip digits)
/// for very large or very small ones, so `1e300` prints as `1e300` and not as 301 digits.
pub fn num(v: f64) -> String {
    let a = v.abs();
    if a.is_finite() && a != 0.0 && !(1e-5..1e16).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// A `--threads` value outside 1..=[`MAX_THREADS`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ThreadsError {
    /// No worker thread.
    #[error(
        "--threads 0: at least 1 worker thread (omit --threads for all cores or RAYON_NUM_THREADS)"
    )]
    Zero,
    /// More than [`MAX_THREADS`].
    #[error("--threads {0}: more than the limit of {MAX_THREADS} worker threads (MAX_THREADS)")]
    TooMany(usize),
}

/// Checks a worker thread count (`--threads`, absent: rayon's default): 1..=[`MAX_THREADS`].
///
/// # Errors
/// [`ThreadsError`] outside the range.
pub fn check_threads(threads: Option<usize>) -> Result<(), ThreadsError> {
    match threads {
        Some(0) => Err(ThreadsError::Zero),
        Some(t) if t > MAX_THREADS => Err(ThreadsError::TooMany(t)),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_readable_and_exact() {
        assert_eq!(num(1e300), "1e300");
        assert_eq!(num(-2.5e-300), "-2.5e-300");
        assert_eq!(num(0.5), "0.5");
        assert_eq!(num(1.0), "1");
        assert_eq!(num(0.0), "0");
        assert_eq!(num(f64::NAN), "NaN");
        assert_eq!(num(123456.75), "123456.75");
        for v in [1e300, 3.3e-7, 0.1, 1e16, f64::MAX, f64::MIN_POSITIVE] {
            assert_eq!(num(v).parse::<f64>().unwrap(), v, "{v}");
        }
    }
}
