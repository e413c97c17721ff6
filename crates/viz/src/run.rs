//! One run read back from its directory: `trajectory.csv` (columns found by name, any number of
//! drones: `rollnash_scenarios::output`'s two-drone and N-drone headers) and `metrics.json`
//! (scenario, controller and the metrics and flags at the top level).
//!
//! Drone 1's position is the state's `x1, y1, z1`, the other drones' the plant columns
//! `xQj, yQj, zQj`, the payload's `xP, yP, zP`; attitudes `phij, thetaj, psij`; cable angles
//! `alphaj, betaj`; tensions `Tj`; inputs `Fzj, Mxj, Myj, Mzj`; the disturbance `FxP, FyP, FzP`;
//! the reference is Drone 1's `ref_x1, ref_y1, ref_z1`; the wind `wind_x, wind_y, wind_z` when the
//! run had wind. The number of drones N is the number of tension columns T1, T2, ... .

use crate::error::VizError;
use crate::geometry::P3;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The name of a run's trajectory file.
pub const TRAJECTORY: &str = "trajectory.csv";
/// The name of a run's metrics file.
pub const METRICS: &str = "metrics.json";
/// The most drones a run may have here (`rollnash_model::MAX_DRONES`).
pub const MAX_DRONES: usize = rollnash_model::MAX_DRONES;

/// An event of the run's flags: its time and what happened.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    /// Time (s).
    pub t_s: f64,
    /// What happened (for a slack cable: `cable j`).
    pub reason: String,
}

/// The metrics and flags of metrics.json that the plots and the report show.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunMetrics {
    /// The numeric top-level fields, in the file's order (pos_rmse_m, swing_rmse_deg, ...).
    pub values: Vec<(String, f64)>,
    /// The run recorded all its samples.
    pub completed: bool,
    /// First slack sample (the run continued).
    pub slack: Option<Event>,
    /// Divergence (the run stopped).
    pub diverged: Option<Event>,
    /// Controller failure (the run stopped).
    pub controller_error: Option<Event>,
}

impl RunMetrics {
    /// The value of a numeric field.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.values.iter().find(|(k, _)| k == name).map(|(_, v)| *v)
    }

    /// One line on how the run ended, or None for a clean one.
    pub fn flag_text(&self) -> Option<String> {
        let mut parts = Vec::new();
        if let Some(e) = &self.diverged {
            parts.push(format!("diverged at t = {:.2} s ({})", e.t_s, e.reason));
        }
        if let Some(e) = &self.controller_error {
            parts.push(format!(
                "controller failed at t = {:.2} s ({})",
                e.t_s, e.reason
            ));
        }
        if let Some(e) = &self.slack {
            parts.push(format!("slack {} from t = {:.2} s", e.reason, e.t_s));
        }
        if !self.completed && parts.is_empty() {
            parts.push("stopped early".to_string());
        }
        (!parts.is_empty()).then(|| parts.join("; "))
    }
}

/// A run's recorded samples, one entry per sample (per drone where it says so).
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    /// Where it was read from (the directory of trajectory.csv).
    pub dir: PathBuf,
    /// Scenario name (metrics.json).
    pub scenario: String,
    /// Controller name (metrics.json).
    pub controller: String,
    /// Number of drones N.
    pub drones: usize,
    /// Sample times (s).
    pub t: Vec<f64>,
    /// `drone[j][k]`: Drone j+1's position at sample k (m).
    pub drone: Vec<Vec<P3>>,
    /// `attitude[j][k]`: Drone j+1's [phi, theta, psi] (rad).
    pub attitude: Vec<Vec<[f64; 3]>>,
    /// `cable[j][k]`: cable j+1's [alpha, beta] (rad).
    pub cable: Vec<Vec<[f64; 2]>>,
    /// `tension[j][k]`: cable j+1's tension (N).
    pub tension: Vec<Vec<f64>>,
    /// `input[j][k]`: Drone j+1's [Fz, Mx, My, Mz] (N, N m).
    pub input: Vec<Vec<[f64; 4]>>,
    /// The payload's position (m).
    pub payload: Vec<P3>,
    /// Drone 1's reference position (m).
    pub reference: Vec<P3>,
    /// The disturbance force on the payload [FxP, FyP, FzP] (N).
    pub disturbance: Vec<P3>,
    /// The wind velocity (m/s), when the run had wind.
    pub wind: Option<Vec<P3>>,
    /// metrics.json's metrics and flags.
    pub metrics: RunMetrics,
}

impl Run {
    /// Reads the run in `dir` (its trajectory.csv and metrics.json).
    pub fn load(dir: &Path) -> Result<Self, VizError> {
        if !dir.is_dir() {
            return Err(VizError::NoDir {
                dir: dir.to_path_buf(),
            });
        }
        let csv = dir.join(TRAJECTORY);
        // exists, not is_file: a FIFO or a link to one is a fine input (read with a limit).
        if !csv.exists() {
            return Err(VizError::NotARun {
                dir: dir.to_path_buf(),
            });
        }
        Self::from_files(&csv, &dir.join(METRICS), dir)
    }

    /// Reads a run from its two files (which may have other names: staged files), `dir` being the
    /// directory the run is said to be in.
    pub fn from_files(csv: &Path, metrics: &Path, dir: &Path) -> Result<Self, VizError> {
        let (scenario, controller, metrics_v, samples) = read_metrics(metrics)?;
        let mut run = read_csv(csv)?;
        if let Some(n) = samples
            && n != run.t.len()
        {
            return Err(VizError::Csv {
                path: csv.to_path_buf(),
                reason: format!(
                    "{} samples, but {} says the run recorded {n} (a truncated file?)",
                    run.t.len(),
                    metrics.display()
                ),
            });
        }
        run.dir = dir.to_path_buf();
        run.scenario = scenario;
        run.controller = controller;
        run.metrics = metrics_v;
        Ok(run)
    }

    /// "scenario / controller".
    pub fn label(&self) -> String {
        format!("{} / {}", self.scenario, self.controller)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True when the run has no sample (never: [`Run::load`] refuses such a file).
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The sample shown at time `t` (s): the last one at or before t (the last sample after the
    /// end of the run).
    pub fn sample_at(&self, t: f64) -> usize {
        let k = self.t.partition_point(|&s| s <= t + 1e-9);
        k.saturating_sub(1).min(self.len().saturating_sub(1))
    }

    /// The time of the divergence or controller failure, if the run stopped on one.
    pub fn stop_time(&self) -> Option<f64> {
        let m = &self.metrics;
        match (&m.diverged, &m.controller_error) {
            (Some(a), Some(b)) => Some(a.t_s.min(b.t_s)),
            (Some(a), None) | (None, Some(a)) => Some(a.t_s),
            (None, None) => None,
        }
    }
}

/// (scenario, controller, metrics, recorded samples) of metrics.json.
fn read_metrics(path: &Path) -> Result<(String, String, RunMetrics, Option<usize>), VizError> {
    let text =
        rollnash_infile::read_text(path, rollnash_infile::TEXT_LIMIT).map_err(VizError::from)?;
    let jerr = |reason: String| VizError::Json {
        path: path.to_path_buf(),
        reason,
    };
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| jerr(format!("not valid JSON: {e}")))?;
    let obj = v
        .as_object()
        .ok_or_else(|| jerr("not a JSON object".into()))?;
    let name = |k: &str| -> Result<String, VizError> {
        obj.get(k)
            .and_then(|s| s.as_str())
            .map(str::to_string)
            .ok_or_else(|| jerr(format!("no string field `{k}` (not a run's metrics.json)")))
    };
    let (scenario, controller) = (name("scenario")?, name("controller")?);
    let mut m = RunMetrics {
        values: obj
            .iter()
            .filter_map(|(k, v)| v.as_f64().map(|x| (k.clone(), x)))
            .collect(),
        ..RunMetrics::default()
    };
    let flags = obj
        .get("flags")
        .and_then(|f| f.as_object())
        .ok_or_else(|| jerr("no object field `flags`".into()))?;
    m.completed = flags
        .get("completed")
        .and_then(|c| c.as_bool())
        .unwrap_or(false);
    let event = |k: &str| -> Option<Event> {
        let e = flags.get(k)?.as_object()?;
        Some(Event {
            t_s: e.get("t_s")?.as_f64()?,
            reason: e
                .get("reason")
                .and_then(|r| r.as_str())
                .unwrap_or("")
                .to_string(),
        })
    };
    m.diverged = event("diverged");
    m.controller_error = event("controller_error");
    m.slack = flags
        .get("slack")
        .and_then(|s| s.as_object())
        .map(|s| Event {
            t_s: s
                .get("first_t_s")
                .and_then(|t| t.as_f64())
                .unwrap_or(f64::NAN),
            reason: format!(
                "cable {}",
                s.get("first_cable").and_then(|c| c.as_u64()).unwrap_or(0)
            ),
        });
    let samples = flags
        .get("samples")
        .and_then(|s| s.as_u64())
        .and_then(|s| usize::try_from(s).ok());
    Ok((scenario, controller, m, samples))
}

/// The columns of a trajectory.csv by name.
struct Columns<'a> {
    path: &'a Path,
    index: HashMap<String, usize>,
}

impl Columns<'_> {
    fn get(&self, name: &str) -> Result<usize, VizError> {
        self.index
            .get(name)
            .copied()
            .ok_or_else(|| VizError::MissingColumn {
                path: self.path.to_path_buf(),
                column: name.to_string(),
            })
    }
    fn three(&self, names: [String; 3]) -> Result<[usize; 3], VizError> {
        Ok([
            self.get(&names[0])?,
            self.get(&names[1])?,
            self.get(&names[2])?,
        ])
    }
}

fn read_csv(path: &Path) -> Result<Run, VizError> {
    let cerr = |reason: String| VizError::Csv {
        path: path.to_path_buf(),
        reason,
    };
    let file =
        rollnash_infile::open_lines(path, rollnash_infile::DATA_LIMIT).map_err(VizError::from)?;
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(file);
    let header = rdr
        .headers()
        .map_err(|e| cerr(format!("cannot read the header: {e}")))?
        .clone();
    let cols = Columns {
        path,
        index: header
            .iter()
            .enumerate()
            .map(|(i, h)| (h.to_string(), i))
            .collect(),
    };
    let t_col = cols.get("t")?;
    let drones = (1..)
        .take_while(|j| cols.index.contains_key(&format!("T{j}")))
        .count();
    if drones < 2 {
        cols.get("T2")?;
    }
    if drones > MAX_DRONES {
        return Err(VizError::Limit {
            what: format!("{}: drones (tension columns)", path.display()),
            value: drones as f64,
            limit: MAX_DRONES as f64,
        });
    }
    let pos_cols = (1..=drones)
        .map(|j| {
            if j == 1 {
                cols.three(["x1", "y1", "z1"].map(String::from))
            } else {
                cols.three(["x", "y", "z"].map(|a| format!("{a}Q{j}")))
            }
        })
        .collect::<Result<Vec<_>, _>>()?;
    let att_cols = (1..=drones)
        .map(|j| cols.three(["phi", "theta", "psi"].map(|a| format!("{a}{j}"))))
        .collect::<Result<Vec<_>, _>>()?;
    let cable_cols = (1..=drones)
        .map(|j| {
            Ok([
                cols.get(&format!("alpha{j}"))?,
                cols.get(&format!("beta{j}"))?,
            ])
        })
        .collect::<Result<Vec<_>, VizError>>()?;
    let tension_cols = (1..=drones)
        .map(|j| cols.get(&format!("T{j}")))
        .collect::<Result<Vec<_>, _>>()?;
    let input_cols = (1..=drones)
        .map(|j| {
            Ok([
                cols.get(&format!("Fz{j}"))?,
                cols.get(&format!("Mx{j}"))?,
                cols.get(&format!("My{j}"))?,
                cols.get(&format!("Mz{j}"))?,
            ])
        })
        .collect::<Result<Vec<_>, VizError>>()?;
    let payload_cols = cols.three(["xP", "yP", "zP"].map(String::from))?;
    let ref_cols = cols.three(["ref_x1", "ref_y1", "ref_z1"].map(String::from))?;
    let dist_cols = cols.three(["FxP", "FyP", "FzP"].map(String::from))?;
    let wind_cols = cols
        .three(["wind_x", "wind_y", "wind_z"].map(String::from))
        .ok();

    let mut run = Run {
        dir: PathBuf::new(),
        scenario: String::new(),
        controller: String::new(),
        drones,
        t: Vec::new(),
        drone: vec![Vec::new(); drones],
        attitude: vec![Vec::new(); drones],
        cable: vec![Vec::new(); drones],
        tension: vec![Vec::new(); drones],
        input: vec![Vec::new(); drones],
        payload: Vec::new(),
        reference: Vec::new(),
        disturbance: Vec::new(),
        wind: wind_cols.map(|_| Vec::new()),
        metrics: RunMetrics::default(),
    };
    let mut rec = csv::StringRecord::new();
    let mut row: Vec<f64> = Vec::with_capacity(header.len());
    loop {
        match rdr.read_record(&mut rec) {
            Ok(true) => {}
            Ok(false) => break,
            // The csv crate names the line and the field counts of a short (truncated) row.
            Err(e) => return Err(cerr(e.to_string())),
        }
        let line = rec.position().map(|p| p.line()).unwrap_or(0);
        row.clear();
        for (i, field) in rec.iter().enumerate() {
            let v: f64 = field.trim().parse().map_err(|_| VizError::NotANumber {
                path: path.to_path_buf(),
                line,
                column: header.get(i).unwrap_or("?").to_string(),
                value: field.to_string(),
            })?;
            row.push(v);
        }
        // Every row has the header's width (the reader is not flexible), so the indices hold.
        let g = |i: usize| row.get(i).copied().unwrap_or(f64::NAN);
        let g3 = |c: [usize; 3]| [g(c[0]), g(c[1]), g(c[2])];
        run.t.push(g(t_col));
        for j in 0..drones {
            run.drone[j].push(g3(pos_cols[j]));
            run.attitude[j].push(g3(att_cols[j]));
            run.cable[j].push([g(cable_cols[j][0]), g(cable_cols[j][1])]);
            run.tension[j].push(g(tension_cols[j]));
            let u = input_cols[j];
            run.input[j].push([g(u[0]), g(u[1]), g(u[2]), g(u[3])]);
        }
        run.payload.push(g3(payload_cols));
        run.reference.push(g3(ref_cols));
        run.disturbance.push(g3(dist_cols));
        if let (Some(w), Some(c)) = (run.wind.as_mut(), wind_cols) {
            w.push(g3(c));
        }
    }
    if run.t.is_empty() {
        return Err(VizError::NoSamples {
            path: path.to_path_buf(),
        });
    }
    Ok(run)
}

/// The nominal trim inputs `[Fz, Mx, My, Mz]` of each drone for `drones` drones with Table 1's
/// parameters at formation angle `alpha_f` and cable elevation 45 deg (the conventions' trim,
/// `rollnash_linearize::fleet::fleet_trim`): the inputs are plotted about it. None when the trim
/// cannot be computed (the inputs are then plotted as they are).
pub fn nominal_trim(drones: usize, alpha_f: f64) -> Option<Vec<[f64; 4]>> {
    let p = rollnash_model::Params::default();
    let fleet =
        rollnash_model::Fleet::new(rollnash_model::FleetParams::regular(drones, &p), alpha_f)
            .ok()?;
    let trim = rollnash_linearize::fleet::fleet_trim(&fleet, 45f64.to_radians()).ok()?;
    Some(
        trim.u
            .chunks_exact(4)
            .map(|c| [c[0], c[1], c[2], c[3]])
            .collect(),
    )
}
