//! The paper's Table 2: both scenarios with the rolling Nash controller and the LQR baseline, the
//! paper's printed values beside them, and the comparison with a committed golden file that guards
//! the numbers in CI.
//!
//! The paper prints one Table 2 without saying which scenario it summarizes (its text introduces the
//! LQR comparison with scenario 2); we compute the metrics for both scenarios and show the paper's
//! values beside each.

use crate::builtin::{paper_scenario1, paper_scenario2};
use crate::config::{ControllerKind, ControllerMode, InformationStructure, Scenario};
use crate::controllers::{Design, DesignError};
use crate::metrics::{Metric, Metrics};
use crate::run::run_with;
use crate::sim::{SimOptions, SimResult, SolveTimeStats};
use crate::weights::QScaling;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One metric of Table 2 as the paper prints it (its row label is [`Metric::description`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PaperValue {
    /// The metric.
    pub metric: Metric,
    /// The paper's rolling Nash value.
    pub nash: f64,
    /// The paper's LQR value.
    pub lqr: f64,
}

/// The paper's Table 2, row by row.
pub const PAPER_TABLE2: [PaperValue; 4] = [
    PaperValue {
        metric: Metric::PosRmse,
        nash: 0.12,
        lqr: 0.25,
    },
    PaperValue {
        metric: Metric::SwingRmse,
        nash: 3.5,
        lqr: 7.2,
    },
    PaperValue {
        metric: Metric::Effort,
        nash: 15.8,
        lqr: 14.5,
    },
    PaperValue {
        metric: Metric::FormationRmse,
        nash: 0.08,
        lqr: 0.18,
    },
];

/// The metrics guarded by the golden file, in table order: all of them.
pub const GUARDED_METRICS: &[Metric] = Metric::ALL;

/// One run of Table 2.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Table2Entry {
    /// Scenario name (`paper-scenario1`, `paper-scenario2`).
    pub scenario: String,
    /// Controller name (`nash`, `lqr`).
    pub controller: String,
    /// Spectral radius of the linear discrete closed loop of the design.
    pub spectral_radius: f64,
    /// The metrics and flags.
    pub metrics: Metrics,
    /// Control-call wall times (absent in the golden file: not deterministic).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solve_time: Option<SolveTimeStats>,
}

/// Table 2 as computed: every (scenario, controller) run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Table2 {
    /// What produced it (command and settings), for the reader of the JSON.
    pub produced_by: String,
    /// The weights' design set ([`DesignSet::name`]; absent in JSON: `paper`, the paper's).
    #[serde(default = "paper_name", skip_serializing_if = "is_paper")]
    pub design: String,
    /// The rolling Nash controller's equilibrium (absent in JSON: open-loop, the paper's).
    #[serde(default, skip_serializing_if = "is_open_loop")]
    pub equilibrium: InformationStructure,
    /// The runs, scenario 1 then 2, Nash then LQR.
    pub entries: Vec<Table2Entry>,
}

fn paper_name() -> String {
    PAPER_DESIGN.to_string()
}

fn is_paper(d: &String) -> bool {
    d == PAPER_DESIGN
}

fn is_open_loop(e: &InformationStructure) -> bool {
    *e == InformationStructure::OpenLoop
}

impl Table2 {
    /// The output name of the table's Nash controller: `nash` or `nash_feedback`.
    pub fn nash_controller(&self) -> &'static str {
        crate::ControllerChoice::Nash {
            equilibrium: self.equilibrium,
        }
        .name()
    }

    /// The entry of a scenario and controller.
    pub fn entry(&self, scenario: &str, controller: &str) -> Option<&Table2Entry> {
        self.entries
            .iter()
            .find(|e| e.scenario == scenario && e.controller == controller)
    }

    /// The same table without wall-clock data (what the golden file holds).
    pub fn without_timing(&self) -> Self {
        let mut t = self.clone();
        for e in &mut t.entries {
            e.solve_time = None;
        }
        t
    }
}

/// The two paper scenarios with the given controller and Nash mode.
pub fn paper_scenarios() -> [Scenario; 2] {
    [paper_scenario1(), paper_scenario2()]
}

/// The name of the paper's own weights ([`DesignSet::paper`]).
pub const PAPER_DESIGN: &str = "paper";

/// The weights of one controller in one scenario: what a design set may change.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Weights {
    /// rho_w1.
    pub rho_w1: f64,
    /// rho_w2.
    pub rho_w2: f64,
    /// The per-block scalings of Q_1 and Q_2.
    pub q_scaling: QScaling,
}

impl Weights {
    /// The weights of a scenario's controller.
    pub fn of(s: &Scenario) -> Self {
        Weights {
            rho_w1: s.controller.rho_w1,
            rho_w2: s.controller.rho_w2,
            q_scaling: s.controller.q_scaling,
        }
    }

    fn apply(&self, s: &mut Scenario) {
        s.controller.rho_w1 = self.rho_w1;
        s.controller.rho_w2 = self.rho_w2;
        s.controller.q_scaling = self.q_scaling;
    }
}

/// The weights of the four Table 2 runs: the paper's, or designs read from scenario files
/// (e.g. those `cargo xtask tune` writes), `reproduce-paper --design`.
#[derive(Clone, Debug, PartialEq)]
pub struct DesignSet {
    /// `paper`, or what names the files (e.g. `tuned`).
    pub name: String,
    /// `weights[scenario][controller]`: scenario 1 and 2, rolling Nash then LQR.
    pub weights: [[Weights; 2]; 2],
    /// The files read (empty for the paper's).
    pub files: Vec<PathBuf>,
}

/// A design file that cannot stand for a paper scenario's weights.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DesignSetError {
    /// The file is missing or is not a valid scenario.
    #[error("{message}")]
    File {
        /// The design file.
        path: PathBuf,
        /// What is wrong (the scenario crate's error, which names the file).
        message: String,
    },
    /// The file is for the other controller.
    #[error("{path}: controller.kind = {found:?}: this file must hold the {expected:?} design")]
    Kind {
        /// The design file.
        path: PathBuf,
        /// The kind the file name says.
        expected: ControllerKind,
        /// The kind it holds.
        found: ControllerKind,
    },
    /// The file changes more of the scenario than the weights.
    #[error(
        "{path}: `{field}` differs from {scenario}: a design file may change only the name, controller.kind, mode, rho_w1, rho_w2 and q_scaling"
    )]
    Differs {
        /// The design file.
        path: PathBuf,
        /// The paper scenario it stands for.
        scenario: String,
        /// The first differing field (dotted path).
        field: String,
    },
}

/// The first dotted path at which two TOML values differ.
fn first_difference(a: &toml::Value, b: &toml::Value, at: &str) -> Option<String> {
    match (a, b) {
        (toml::Value::Table(x), toml::Value::Table(y)) => {
            let keys: std::collections::BTreeSet<&String> = x.keys().chain(y.keys()).collect();
            keys.into_iter().find_map(|k| {
                let path = if at.is_empty() {
                    k.clone()
                } else {
                    format!("{at}.{k}")
                };
                match (x.get(k), y.get(k)) {
                    (Some(u), Some(v)) => first_difference(u, v, &path),
                    _ => Some(path),
                }
            })
        }
        _ => (a != b).then(|| at.to_string()),
    }
}

impl DesignSet {
    /// The paper's weights (those of the built-in scenarios).
    pub fn paper() -> Self {
        let [s1, s2] = paper_scenarios();
        let (w1, w2) = (Weights::of(&s1), Weights::of(&s2));
        DesignSet {
            name: PAPER_DESIGN.into(),
            weights: [[w1.clone(), w1], [w2.clone(), w2]],
            files: Vec::new(),
        }
    }

    /// The file names of a set: `{prefix}-{nash|lqr}-paper-scenario{1|2}.toml`, as
    /// `[scenario][controller]`.
    pub fn file_names(prefix: &str) -> [[String; 2]; 2] {
        [1, 2].map(|i| ["nash", "lqr"].map(|c| format!("{prefix}-{c}-paper-scenario{i}.toml")))
    }

    /// Reads the four design files `dir/{prefix}-{nash|lqr}-paper-scenario{1|2}.toml`. Each must
    /// be the paper scenario it names with only the name, the controller's kind (the one its
    /// name says), mode and weights changed: anything else is refused, naming the field.
    ///
    /// # Errors
    /// [`DesignSetError`] for the first file that is missing, unparsable, of the other
    /// controller, or changes more than the weights.
    pub fn from_files(name: &str, dir: &Path, prefix: &str) -> Result<Self, DesignSetError> {
        let papers = paper_scenarios();
        let names = Self::file_names(prefix);
        let mut files = Vec::new();
        let mut weights = Self::paper().weights;
        for (si, paper) in papers.iter().enumerate() {
            for (ci, kind) in [ControllerKind::Nash, ControllerKind::Lqr]
                .into_iter()
                .enumerate()
            {
                let path = dir.join(&names[si][ci]);
                let f = Scenario::from_path(&path).map_err(|e| DesignSetError::File {
                    path: path.clone(),
                    message: e.to_string(),
                })?;
                if f.controller.kind != kind {
                    return Err(DesignSetError::Kind {
                        path,
                        expected: kind,
                        found: f.controller.kind,
                    });
                }
                let w = Weights::of(&f);
                let mut same = f.clone();
                same.name = paper.name.clone();
                same.controller.kind = paper.controller.kind;
                same.controller.mode = paper.controller.mode;
                Weights::of(paper).apply(&mut same);
                if &same != paper {
                    let text = |s: &Scenario| {
                        s.to_toml_string()
                            .ok()
                            .and_then(|t| t.parse::<toml::Table>().ok())
                            .map(toml::Value::Table)
                    };
                    let field = match (text(&same), text(paper)) {
                        (Some(a), Some(b)) => first_difference(&a, &b, ""),
                        _ => None,
                    }
                    .unwrap_or_else(|| "a field".into());
                    return Err(DesignSetError::Differs {
                        path,
                        scenario: paper.name.clone(),
                        field,
                    });
                }
                weights[si][ci] = w;
                files.push(path);
            }
        }
        Ok(DesignSet {
            name: name.to_string(),
            weights,
            files,
        })
    }
}

/// Runs one (scenario, controller) pair of Table 2.
pub fn run_entry(
    scenario: &Scenario,
    kind: ControllerKind,
    mode: ControllerMode,
    equilibrium: InformationStructure,
) -> Result<(Table2Entry, SimResult), DesignError> {
    let mut s = scenario.clone();
    s.controller.kind = kind;
    s.controller.mode = mode;
    if kind == ControllerKind::Nash {
        s.controller.equilibrium = equilibrium;
    }
    let design = Design::for_scenario(&s)?;
    let result = run_with(&s, &design, &SimOptions::default())?;
    let entry = Table2Entry {
        scenario: s.name.clone(),
        controller: result.controller.clone(),
        spectral_radius: design.spectral_radius(),
        metrics: result.metrics.clone(),
        solve_time: Some(result.solve_time.clone()),
    };
    Ok((entry, result))
}

/// Relative difference used by the golden comparison: |a - b| / max(|a|, |b|, 1e-12).
pub fn relative_difference(a: f64, b: f64) -> f64 {
    if a == b {
        return 0.0;
    }
    (a - b).abs() / a.abs().max(b.abs()).max(1e-12)
}

/// Compares a computed table with the golden one: every guarded metric within `rel_tol`
/// (relative), the same runs, the same flags. Returns one line per mismatch (empty: equal).
pub fn compare_with_golden(got: &Table2, golden: &Table2, rel_tol: f64) -> Vec<String> {
    let mut out = Vec::new();
    if got.entries.len() != golden.entries.len() {
        out.push(format!(
            "{} runs computed, {} in the golden file",
            got.entries.len(),
            golden.entries.len()
        ));
    }
    for g in &golden.entries {
        let Some(e) = got.entry(&g.scenario, &g.controller) else {
            out.push(format!(
                "{} / {}: missing from the computed table",
                g.scenario, g.controller
            ));
            continue;
        };
        for &name in GUARDED_METRICS {
            let (a, b) = (name.value(&e.metrics), name.value(&g.metrics));
            let d = relative_difference(a, b);
            if d.is_nan() || d > rel_tol {
                out.push(format!(
                    "{} / {}: {name} = {a:.12e}, golden {b:.12e} (relative difference {d:.3e} > {rel_tol:e})",
                    g.scenario, g.controller
                ));
            }
        }
        let d = relative_difference(e.spectral_radius, g.spectral_radius);
        if d.is_nan() || d > rel_tol {
            out.push(format!(
                "{} / {}: spectral radius {:.12e}, golden {:.12e}",
                g.scenario, g.controller, e.spectral_radius, g.spectral_radius
            ));
        }
        if e.metrics.flags != g.metrics.flags {
            out.push(format!(
                "{} / {}: flags {:?}, golden {:?}",
                g.scenario, g.controller, e.metrics.flags, g.metrics.flags
            ));
        }
    }
    out
}

/// Runs the four Table 2 runs (scenario 1 and 2, rolling Nash then LQR) with the Nash solve `mode`;
/// `on_run` is called before each run with its label (for a progress display).
pub fn run_table2(
    mode: ControllerMode,
    equilibrium: InformationStructure,
    on_run: impl FnMut(&str),
) -> Result<(Table2, Vec<SimResult>), DesignError> {
    run_table2_with(&DesignSet::paper(), mode, equilibrium, on_run)
}

/// [`run_table2`] with the weights of `designs` (`reproduce-paper --design`).
pub fn run_table2_with(
    designs: &DesignSet,
    mode: ControllerMode,
    equilibrium: InformationStructure,
    mut on_run: impl FnMut(&str),
) -> Result<(Table2, Vec<SimResult>), DesignError> {
    let mut entries = Vec::new();
    let mut results = Vec::new();
    for (si, scenario) in paper_scenarios().into_iter().enumerate() {
        for (ci, kind) in [ControllerKind::Nash, ControllerKind::Lqr]
            .into_iter()
            .enumerate()
        {
            on_run(&format!("{} / {kind:?}", scenario.name));
            let mut s = scenario.clone();
            designs.weights[si][ci].apply(&mut s);
            let (entry, result) = run_entry(&s, kind, mode, equilibrium)?;
            entries.push(entry);
            results.push(result);
        }
    }
    let mode_name = match mode {
        ControllerMode::Resolve => "resolve",
        ControllerMode::Cached => "cached",
    };
    Ok((
        Table2 {
            produced_by: format!(
                "cargo xtask reproduce-paper{} (rolling {}Nash in {mode_name} mode; conventions.md; nonlinear plant, RK4 with 20 sub-steps per period{})",
                if designs.name == PAPER_DESIGN {
                    String::new()
                } else {
                    format!(" --design {}", designs.name)
                },
                match equilibrium {
                    InformationStructure::OpenLoop => "",
                    InformationStructure::Feedback => "feedback ",
                },
                if designs.files.is_empty() {
                    String::new()
                } else {
                    format!(
                        "; weights of {}",
                        designs
                            .files
                            .iter()
                            .filter_map(|f| f.file_name())
                            .map(|f| f.to_string_lossy().into_owned())
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                }
            ),
            design: designs.name.clone(),
            equilibrium,
            entries,
        },
        results,
    ))
}

/// Why a design set named on the command line (`--design`) cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DesignFlagError {
    /// A design file of the set is refused.
    #[error("--design {value}: {error}")]
    Set {
        /// The value given.
        value: String,
        /// Why (part of the message).
        error: DesignSetError,
    },
    /// The value names no file prefix (it ends in `/` or is empty).
    #[error(
        "--design {value}: must be paper, tuned, a directory of tuned-* design files, or DIR/PREFIX"
    )]
    NoPrefix {
        /// The value given.
        value: String,
    },
    /// The directory of `DIR/PREFIX` is not a directory.
    #[error(
        "--design {value}: {} is not a directory (give paper, tuned, a directory of tuned-* design files, or DIR/PREFIX)",
        dir.display()
    )]
    NoDir {
        /// The value given.
        value: String,
        /// Its directory part.
        dir: PathBuf,
    },
}

impl DesignSet {
    /// The design set of a `--design` value: `paper` ([`DesignSet::paper`]), `tuned` (the
    /// `tuned-*` files of `scenarios_dir`), a directory holding `tuned-*` files (or, from
    /// `tune --quick`, only `quick-tuned-*` files), or `DIR/PREFIX`
    /// for the files `DIR/PREFIX-{nash,lqr}-paper-scenario{1,2}.toml` ([`DesignSet::from_files`]).
    ///
    /// # Errors
    /// [`DesignFlagError`] naming the value.
    pub fn from_flag(value: &str, scenarios_dir: &Path) -> Result<Self, DesignFlagError> {
        let named = |error: DesignSetError| DesignFlagError::Set {
            value: value.to_string(),
            error,
        };
        match value {
            PAPER_DESIGN => return Ok(DesignSet::paper()),
            "tuned" => {
                return DesignSet::from_files("tuned", scenarios_dir, "tuned").map_err(named);
            }
            _ => {}
        }
        let p = Path::new(value);
        let (dir, prefix) = if p.is_dir() {
            // A `tune --quick` directory holds quick-tuned-* files (never named tuned-*).
            let quick = !p.join("tuned-nash-paper-scenario1.toml").exists()
                && p.join("quick-tuned-nash-paper-scenario1.toml").exists();
            let prefix = if quick { "quick-tuned" } else { "tuned" };
            (p.to_path_buf(), prefix.to_string())
        } else {
            let prefix = p
                .file_name()
                .map(|f| f.to_string_lossy().into_owned())
                .filter(|f| !f.is_empty())
                .ok_or_else(|| DesignFlagError::NoPrefix {
                    value: value.to_string(),
                })?;
            let dir = p.parent().map(Path::to_path_buf).unwrap_or_default();
            let dir = if dir.as_os_str().is_empty() {
                PathBuf::from(".")
            } else {
                dir
            };
            if !dir.is_dir() {
                return Err(DesignFlagError::NoDir {
                    value: value.to_string(),
                    dir,
                });
            }
            (dir, prefix)
        };
        DesignSet::from_files(value, &dir, &prefix).map_err(named)
    }
}
