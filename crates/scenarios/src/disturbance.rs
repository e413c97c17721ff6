//! The disturbance force on the payload, one value per control sample j = 0..M-1 (held over the
//! control period [j/f_s, (j+1)/f_s)).
//!
//! Generated disturbance (conventions, "Scenarios"): d[j] = A * s[j] + n[j] along one axis, where
//! - s[j] is the 0/1 square wave, computed in integer samples to avoid floating-point drift:
//!   s[j] = 1 iff j >= j_on and (j - j_on) mod j_period < j_on_len, with j_on = round(start_s f_s),
//!   j_period = round(period_s f_s), j_on_len = round(duty period_s f_s) (the paper: 50, 200, 100);
//! - n[j] is white Gaussian noise drawn once per sample, in order j = 0, 1, ..., M-1, from
//!   `rand_chacha::ChaCha8Rng::seed_from_u64(seed)` (rand_chacha 0.10) through
//!   `rand_distr::Normal::new(0.0, sigma_n)` (rand_distr 0.6) and `Distribution::sample`.
//!   Anyone with those two crates can regenerate the exact sequence.
//!
//! Recorded disturbance: a CSV file with header `t,Fx,Fy,Fz` and exactly M rows, row j at
//! t = j / f_s (checked to 1e-6 s), forces in N in the ground frame.

use crate::config::{NoiseSpec, SquareWaveSpec};
use crate::error::{OutputError, ScenarioError, fmt_num};
use crate::limits::{MAX_SAMPLES, MAX_WAVE_SAMPLES, checked_samples};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rollnash_model::NW;
use std::path::Path;

/// Tolerance on the CSV time column (s): values printed with 6 decimals still pass.
pub const CSV_TIME_TOLERANCE_S: f64 = 1e-6;

/// The square wave in samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SquareWaveSamples {
    /// First sample that is on.
    pub j_on: usize,
    /// Period in samples (>= 1).
    pub j_period: usize,
    /// Number of on samples per period.
    pub j_on_len: usize,
}

impl SquareWaveSamples {
    /// Rounds the spec's times to samples at f_s (a validated spec gives j_period >= 1). Times
    /// that are not finite or negative count as 0 samples, times above
    /// [`crate::limits::MAX_WAVE_SAMPLES`] samples as that limit (validation rejects both).
    pub fn from_spec(spec: &SquareWaveSpec, f_s: f64) -> Self {
        let to_samples = |v: f64| {
            let r = v * f_s;
            if r.is_finite() && r > MAX_WAVE_SAMPLES as f64 {
                MAX_WAVE_SAMPLES
            } else {
                checked_samples(r, MAX_WAVE_SAMPLES).unwrap_or(0)
            }
        };
        Self {
            j_on: to_samples(spec.start_s),
            j_period: to_samples(spec.period_s).max(1),
            j_on_len: to_samples(spec.duty * spec.period_s),
        }
    }

    /// Whether the wave is on at sample j.
    pub fn is_on(&self, j: usize) -> bool {
        j >= self.j_on && (j - self.j_on) % self.j_period < self.j_on_len
    }
}

/// Adds the noise sequence n[0..out.len()] of `spec` to `out`, in sample order.
pub fn add_noise(spec: &NoiseSpec, out: &mut [f64]) -> Result<(), ScenarioError> {
    let normal = Normal::new(0.0, spec.sigma_n).map_err(|e| ScenarioError::InvalidField {
        field: "disturbance.noise.sigma_n".to_string(),
        value: fmt_num(spec.sigma_n),
        reason: e.to_string(),
    })?;
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    for v in out.iter_mut() {
        *v += normal.sample(&mut rng);
    }
    Ok(())
}

/// The scalar generated disturbance d[j] (N), j = 0..m-1: square wave plus noise (either may be absent).
pub fn generated_scalar(
    square: Option<&SquareWaveSpec>,
    noise: Option<&NoiseSpec>,
    f_s: f64,
    m: usize,
) -> Result<Vec<f64>, ScenarioError> {
    let mut d = vec![0.0; m];
    if let Some(sq) = square {
        let s = SquareWaveSamples::from_spec(sq, f_s);
        for (j, v) in d.iter_mut().enumerate() {
            if s.is_on(j) {
                *v = sq.amplitude_n;
            }
        }
    }
    if let Some(n) = noise {
        add_noise(n, &mut d)?;
    }
    Ok(d)
}

fn csv_err(path: &Path, row: usize, reason: impl Into<String>) -> ScenarioError {
    ScenarioError::Csv {
        field: "disturbance.file",
        path: path.to_path_buf(),
        row,
        reason: reason.into(),
    }
}

/// Opens a scenario CSV file (`field` names the scenario field holding its path) and checks that its
/// header is exactly `header`; the reader then yields the data rows (1-based row numbers in errors).
pub(crate) fn open_csv(
    path: &Path,
    field: &'static str,
    header: &[&str],
) -> Result<csv::Reader<std::fs::File>, ScenarioError> {
    let err = |reason: String| ScenarioError::Csv {
        field,
        path: path.to_path_buf(),
        row: 0,
        reason,
    };
    let file = std::fs::File::open(path).map_err(|error| ScenarioError::Io {
        field,
        path: path.to_path_buf(),
        error,
    })?;
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(file);
    let names: Vec<String> = rdr
        .headers()
        .map_err(|e| err(format!("cannot read the header: {e}")))?
        .iter()
        .map(str::to_string)
        .collect();
    if names != header {
        // Name the first column that differs.
        let which = (0..header.len().max(names.len()))
            .find(|&c| names.get(c).map(String::as_str) != header.get(c).copied())
            .map_or_else(String::new, |c| {
                format!(
                    " (column {}: expected `{}`, found `{}`)",
                    c + 1,
                    header.get(c).copied().unwrap_or("nothing"),
                    names.get(c).map_or("nothing", String::as_str)
                )
            });
        return Err(err(format!(
            "header must be {}, found {}{which}",
            header.join(","),
            names.join(",")
        )));
    }
    Ok(rdr)
}

/// The "expected 4 columns" reason of a data row with `found` fields, naming the first missing or
/// the first extra column.
pub(crate) fn column_count_reason(header: &[&str], found: usize) -> String {
    let detail = match header.get(found) {
        Some(missing) => format!("column {missing} is missing"),
        None => format!(
            "extra column {} after {}",
            found,
            header.last().copied().unwrap_or("")
        ),
    };
    format!(
        "expected {} columns ({}), found {found}: {detail}",
        header.len(),
        header.join(",")
    )
}

/// Reads a recorded disturbance: header `t,Fx,Fy,Fz`, exactly `m` rows, row j at t = j / f_s.
pub fn read_disturbance_csv(
    path: &Path,
    m: usize,
    f_s: f64,
) -> Result<Vec<[f64; NW]>, ScenarioError> {
    const HEADER: [&str; 4] = ["t", "Fx", "Fy", "Fz"];
    let mut rdr = open_csv(path, "disturbance.file", &HEADER)?;
    // A validated scenario has m <= MAX_SAMPLES; the capacity is bounded for any caller.
    let mut out = Vec::with_capacity(m.min(MAX_SAMPLES));
    for (i, rec) in rdr.records().enumerate() {
        let row = i + 1;
        let rec = rec.map_err(|e| csv_err(path, row, e.to_string()))?;
        if rec.len() != HEADER.len() {
            return Err(csv_err(path, row, column_count_reason(&HEADER, rec.len())));
        }
        let mut v = [0.0; 4];
        for ((c, field), name) in rec.iter().enumerate().zip(HEADER) {
            v[c] = field.parse::<f64>().map_err(|_| {
                csv_err(
                    path,
                    row,
                    format!("column {name}: `{field}` is not a number"),
                )
            })?;
            if !v[c].is_finite() {
                return Err(csv_err(
                    path,
                    row,
                    format!("column {name}: {} is not finite", fmt_num(v[c])),
                ));
            }
        }
        if i >= m {
            return Err(csv_err(
                path,
                row,
                format!(
                    "more data rows than the scenario's {m} control samples (one row per sample)"
                ),
            ));
        }
        let t_expected = i as f64 / f_s;
        if (v[0] - t_expected).abs() > CSV_TIME_TOLERANCE_S {
            return Err(csv_err(
                path,
                row,
                format!(
                    "column t: t = {} but control sample {i} is at t = {}",
                    fmt_num(v[0]),
                    fmt_num(t_expected)
                ),
            ));
        }
        out.push([v[1], v[2], v[3]]);
    }
    if out.len() != m {
        return Err(csv_err(
            path,
            0,
            format!(
                "{} data rows, the scenario has {m} control samples (one row per sample)",
                out.len()
            ),
        ));
    }
    Ok(out)
}

/// Writes a disturbance in the format [`read_disturbance_csv`] reads (row j at t = j / f_s).
pub fn write_disturbance_csv(path: &Path, f_s: f64, w: &[[f64; NW]]) -> Result<(), OutputError> {
    let cerr = |source| OutputError::Csv {
        path: path.to_path_buf(),
        source,
    };
    let mut wtr = csv::Writer::from_path(path).map_err(cerr)?;
    wtr.write_record(["t", "Fx", "Fy", "Fz"]).map_err(cerr)?;
    for (j, f) in w.iter().enumerate() {
        let t = j as f64 / f_s;
        wtr.write_record([
            t.to_string(),
            f[0].to_string(),
            f[1].to_string(),
            f[2].to_string(),
        ])
        .map_err(cerr)?;
    }
    wtr.flush().map_err(|source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    })
}
