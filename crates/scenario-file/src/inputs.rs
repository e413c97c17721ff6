//! The files a scenario names, read in one place: the waypoint CSV of `reference.file` and the
//! recorded disturbance CSV of `disturbance.file` (and the writer of the latter's format).
//!
//! A [`Scenario`] is pure configuration; [`Scenario::load_files`] reads and checks its CSV files
//! once into [`ScenarioFiles`], which [`Scenario::prepare_with`] and [`Scenario::realize_with`] use.
//! Callers that must reject bad input before any work (the CLI, the validation matrix) load the
//! files first; [`Scenario::prepare`] loads them itself.
//!
//! Errors name the scenario field, the file, the data row (1-based, with its line) and the column by
//! its header name.

use crate::config::{DisturbanceSpec, ReferenceSpec, Scenario};
use crate::error::{OutputError, ScenarioError, fmt_num};
use crate::limits::{MAX_SAMPLES, MAX_WAYPOINTS};
use crate::reference::Waypoints;
use rollnash_model::NW;
use std::path::Path;

/// Tolerance on the CSV time column (s): values printed with 6 decimals still pass.
pub const CSV_TIME_TOLERANCE_S: f64 = 1e-6;

/// The content of the CSV files a scenario names, loaded and checked by [`Scenario::load_files`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ScenarioFiles {
    /// The waypoints of `reference.file` (for `kind = "waypoints"`).
    pub waypoints: Option<Waypoints>,
    /// The recorded disturbance of `disturbance.file` (for `kind = "csv"`), one row per sample.
    pub disturbance: Option<Vec<[f64; NW]>>,
}

impl Scenario {
    /// Reads the CSV files the scenario names and checks their content (header, columns, numbers,
    /// times, one disturbance row per control sample). Call it on a validated scenario.
    pub fn load_files(&self) -> Result<ScenarioFiles, ScenarioError> {
        let waypoints = match &self.reference {
            ReferenceSpec::Waypoints { file } => Some(read_waypoints_csv(file)?),
            _ => None,
        };
        let disturbance = match &self.disturbance {
            DisturbanceSpec::Csv { file } => {
                Some(read_disturbance_csv(file, self.samples(), self.f_s())?)
            }
            _ => None,
        };
        Ok(ScenarioFiles {
            waypoints,
            disturbance,
        })
    }

    /// The CSV files the scenario names (`reference.file` of waypoints, then `disturbance.file`
    /// of a recorded disturbance): inputs a command must not overwrite with its outputs.
    pub fn file_paths(&self) -> Vec<&Path> {
        let mut paths = Vec::new();
        if let ReferenceSpec::Waypoints { file } = &self.reference {
            paths.push(file.as_path());
        }
        if let DisturbanceSpec::Csv { file } = &self.disturbance {
            paths.push(file.as_path());
        }
        paths
    }

    /// Checks the CSV files the scenario names, as [`Scenario::load_files`] does, discarding their
    /// content.
    pub fn check_files(&self) -> Result<(), ScenarioError> {
        self.load_files().map(|_| ())
    }
}

/// Reads waypoints from a CSV file with header `t,x,y,z`.
pub fn read_waypoints_csv(path: &Path) -> Result<Waypoints, ScenarioError> {
    let err = |row: usize, reason: String| ScenarioError::Csv {
        field: "reference.file",
        path: path.to_path_buf(),
        row,
        reason,
    };
    const HEADER: [&str; 4] = ["t", "x", "y", "z"];
    let mut rdr = open_csv(path, "reference.file", &HEADER)?;
    let mut t = Vec::new();
    let mut p = Vec::new();
    for (i, rec) in rdr.records().enumerate() {
        let row = i + 1;
        if row > MAX_WAYPOINTS {
            return Err(err(
                row,
                format!(
                    "more than {MAX_WAYPOINTS} data rows (rollnash_scenarios::limits::MAX_WAYPOINTS)"
                ),
            ));
        }
        let rec = rec.map_err(|e| err(row, e.to_string()))?;
        if rec.len() != HEADER.len() {
            return Err(err(row, column_count_reason(&HEADER, rec.len())));
        }
        let mut v = [0.0; 4];
        for ((c, field), name) in rec.iter().enumerate().zip(HEADER) {
            v[c] = field
                .parse::<f64>()
                .map_err(|_| err(row, format!("column {name}: `{field}` is not a number")))?;
        }
        t.push(v[0]);
        p.push([v[1], v[2], v[3]]);
    }
    if t.is_empty() {
        return Err(err(
            0,
            "no data rows (at least one waypoint is needed)".to_string(),
        ));
    }
    Waypoints::build(t, p).map_err(|(row, reason)| err(row, reason))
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
fn open_csv(
    path: &Path,
    field: &'static str,
    header: &[&str],
) -> Result<csv::Reader<rollnash_infile::Limited<std::fs::File>>, ScenarioError> {
    let err = |reason: String| ScenarioError::Csv {
        field,
        path: path.to_path_buf(),
        row: 0,
        reason,
    };
    let file = rollnash_infile::open_lines(path, rollnash_infile::DATA_LIMIT)
        .map_err(|e| ScenarioError::read(field, e))?;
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
fn column_count_reason(header: &[&str], found: usize) -> String {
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
