//! The gains of the paper's design point and of N drones as text and JSON (`cargo xtask gains`):
//! the rolling-Nash first-stage gains (open-loop or feedback equilibrium) and the centralized LQR
//! gain K, with the spectral radius of each discrete closed loop, and the two-drone rolling-Nash
//! game as a dgame game file. Signs are the paper's: u - u_eq = -H x_delta and -K x_delta. Also
//! the command line's syntaxes of per-drone weights and coalitions ([`rho_list`],
//! [`parse_coalitions`]), the N-drone design's printed output ([`fleet_gains_output`]) and the
//! whole request of the command line ([`GainsRequest::run`]).

use crate::builtin::paper_scenario1;
use crate::config::{ControllerKind, ControllerMode};
use crate::controllers::{Design, DesignError};
use crate::fleet_design::{FleetDesignSpec, FleetGains};
use crate::{Scenario, ScenarioError};
use nalgebra::DMatrix;
use rollnash_model::{FleetParams, ModelParams, Params};
use rollnash_rhc::InformationStructure;
use serde_json::json;

/// Why the paper's design point could not be designed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GainsError {
    /// The design point's scenario is invalid (a weight or angle out of range).
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A design failed.
    #[error(transparent)]
    Design(#[from] DesignError),
}

/// The rolling Nash and LQR designs of the paper's design point.
pub struct PaperGains {
    /// The design point: the paper's scenario 1 with the given parameters, alpha_F and weights
    /// (cached mode, the rolling Nash controller).
    pub scenario: Scenario,
    /// The design: both controllers' gains in `design.gains`, the rolling Nash controller (of
    /// the given equilibrium) for the game file.
    pub design: Design,
    /// The rolling Nash controller's equilibrium.
    pub equilibrium: InformationStructure,
}

/// Designs the paper's design point: scenario 1 with `params` (Table 1 when `None`), formation
/// angle `alpha_f_deg`, weights `rho_w1`, `rho_w2`, rolling Nash of `equilibrium` and the LQR.
///
/// # Errors
/// [`GainsError`]: an invalid design point, a failed design.
pub fn paper_gains(
    params: Option<Params>,
    alpha_f_deg: f64,
    rho_w1: f64,
    rho_w2: f64,
    equilibrium: InformationStructure,
) -> Result<PaperGains, GainsError> {
    let mut s = paper_scenario1();
    if let Some(p) = params {
        s.design = rollnash_model::ModelParams::TwoDrone(p);
    }
    s.alpha_f_deg = alpha_f_deg;
    s.controller.rho_w1 = rho_w1;
    s.controller.rho_w2 = rho_w2;
    s.controller.mode = ControllerMode::Cached;
    s.validate()?;
    s.controller.kind = ControllerKind::Nash;
    s.controller.equilibrium = equilibrium;
    let design = Design::for_scenario(&s)?;
    Ok(PaperGains {
        scenario: s,
        design,
        equilibrium,
    })
}

/// Rows `r` of `g`, each as a vector.
fn rows(g: &DMatrix<f64>, r: std::ops::Range<usize>) -> Vec<Vec<f64>> {
    r.map(|i| g.row(i).iter().copied().collect()).collect()
}

impl PaperGains {
    /// The design line: where the parameters come from (`label`), alpha_F, beta, f_s, N and the
    /// weights.
    fn design_line(&self, label: &str) -> String {
        let s = &self.scenario;
        format!(
            "design: {}, alpha_F = {} deg, beta = 45 deg, f_s = {} Hz, N = {}, rho_w1 = {}, rho_w2 = {}",
            label,
            s.alpha_f_deg,
            s.f_s(),
            s.controller.horizon_steps,
            s.controller.rho_w1,
            s.controller.rho_w2
        )
    }

    /// The rolling-Nash regulation game of the design point (A_d, B_u1, B_u2, Q_i = S_i, R_ii, N,
    /// no x0) as a dgame game file, its comment naming the design point (`label`: where the
    /// parameters come from).
    ///
    /// # Errors
    /// [`DesignError::NoController`] when the Nash design has no rolling-Nash controller.
    pub fn game_file(&self, label: &str) -> Result<dgame::json::GameFile, DesignError> {
        let controller = self
            .design
            .rolling_nash()
            .ok_or(DesignError::NoController)?;
        let s = &self.scenario;
        let mut file = dgame::json::GameFile::from_game(controller.game(), None);
        file.comment = Some(format!(
            "The paper's rolling-Nash regulation game: {}, alpha_F = {} deg, beta = 45 deg, \
             f_s = {} Hz, N = {}, rho_w1 = {}, rho_w2 = {}; written by `cargo xtask gains --export-game`. \
             State order: {}. Inputs: Drone 1 (Fz, Mx, My, Mz), Drone 2 (same).",
            label,
            s.alpha_f_deg,
            s.f_s(),
            s.controller.horizon_steps,
            s.controller.rho_w1,
            s.controller.rho_w2,
            rollnash_model::index::STATE_NAMES.join(", ")
        ));
        Ok(file)
    }

    /// The JSON object {"players", "equilibrium", "nash": {"H", "H_u1", "H_u2",
    /// "spectral_radius"}, "lqr": {"K", "spectral_radius"}}.
    pub fn json(&self) -> serde_json::Value {
        let g = &self.design.gains;
        let h = &g.nash_drone_order;
        json!({
            "players": [[1], [2]],
            "equilibrium": self.equilibrium.name(),
            "nash": {
                "H": [rows(h, 0..4), rows(h, 4..8)],
                "H_u1": rows(h, 0..4),
                "H_u2": rows(h, 4..8),
                "spectral_radius": g.nash_spectral_radius,
            },
            "lqr": {
                "K": rows(&g.lqr, 0..8),
                "spectral_radius": g.lqr_spectral_radius,
            },
        })
    }

    /// The text summary, one line ended by a newline each: the design line, both spectral radii
    /// and, per gain, the largest |entry| of each input's row with its state.
    pub fn text(&self, label: &str) -> String {
        let g = &self.design.gains;
        let mut out = self.design_line(label) + "\n";
        out += &format!(
            "rolling Nash ({}): closed-loop spectral radius {:.9}\n",
            self.equilibrium, g.nash_spectral_radius
        );
        out += &format!(
            "LQR:          closed-loop spectral radius {:.9}\n",
            g.lqr_spectral_radius
        );
        let names = rollnash_model::index::STATE_NAMES;
        let inputs = rollnash_model::index::INPUT_NAMES;
        let nash_title = match self.equilibrium {
            InformationStructure::OpenLoop => "H[0] (open-loop Nash)",
            InformationStructure::Feedback => "K[0] (feedback Nash)",
        };
        for (title, m) in [(nash_title, &g.nash_drone_order), ("K (LQR)", &g.lqr)] {
            out += &format!("\n{title}: largest |entry| per input\n");
            for (r, row) in m.row_iter().enumerate() {
                let (c, v) = row
                    .iter()
                    .enumerate()
                    .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
                    .map(|(c, v)| (c, *v))
                    .unwrap_or((0, 0.0));
                out += &format!("  {:>4}: {:>12.5} on {}\n", inputs[r], v, names[c]);
            }
        }
        out + "\n(--json prints the full matrices)\n"
    }
}

/// The JSON object of an N-drone design {"drones", "players", "equilibrium", "nash": {"H",
/// "spectral_radius"}, "lqr": {"K", "spectral_radius"}} (H: one gain per player).
pub fn fleet_gains_json(
    params: &FleetParams,
    g: &FleetGains,
    equilibrium: InformationStructure,
) -> serde_json::Value {
    let to_rows = rollnash_linearize::serde_rows::to_rows;
    json!({
        "drones": params.drones(),
        "players": g.players,
        "equilibrium": equilibrium.name(),
        "nash": {
            "H": g.nash.iter().map(to_rows).collect::<Vec<_>>(),
            "spectral_radius": g.nash_spectral_radius,
        },
        "lqr": { "K": to_rows(&g.lqr), "spectral_radius": g.lqr_spectral_radius },
    })
}

/// The text summary of an N-drone design, one line ended by a newline each: the design (`label`:
/// where the drones come from), the players and both spectral radii.
pub fn fleet_gains_text(
    label: &str,
    params: &FleetParams,
    spec: &FleetDesignSpec,
    g: &FleetGains,
) -> String {
    format!(
        "design: {label}, alpha_F = {} deg, beta = 45 deg, f_s = {} Hz, N = {}, rho_w = {:?}\n\
         players (coalitions of drones): {:?}\n\
         rolling Nash ({}): closed-loop spectral radius {:.9}\n\
         LQR:          closed-loop spectral radius {:.9}\n\
         \n(--json prints the gains)\n",
        spec.alpha_f_deg,
        params.f_s,
        spec.horizon,
        spec.rho_w,
        g.players,
        spec.equilibrium,
        g.nash_spectral_radius,
        g.lqr_spectral_radius
    )
}

/// A malformed or contradictory weight (`--rho-w J=X`) or coalition (`--coalition J,K,...`) of
/// the command line; each message names the flag as given.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GainsFlagError {
    /// A `--rho-w` value without `=` (a usage error).
    #[error("{flag}: expected J=X, e.g. --rho-w 3=2.5")]
    NotJX {
        /// The flag and its value (`--rho-w 3`).
        flag: String,
    },
    /// J of `J=X` is not a number (a usage error).
    #[error("{flag}: J = `{j}` is not a drone number")]
    NotADrone {
        /// The flag and its value.
        flag: String,
        /// The J given.
        j: String,
    },
    /// X of `J=X` is not a number (a usage error).
    #[error("{flag}: X = `{x}` is not a number")]
    NotANumber {
        /// The flag and its value.
        flag: String,
        /// The X given.
        x: String,
    },
    /// A coalition entry is not a number (a usage error).
    #[error("--coalition {coalition}: `{entry}` is not a drone number (1-based)")]
    NotACoalitionDrone {
        /// The coalition as given.
        coalition: String,
        /// The entry that is not a number.
        entry: String,
    },
    /// Drone J is not one of the drones 1..N.
    #[error("{flag}: drone {j} does not exist (the drones are 1..{n})")]
    NoSuchDrone {
        /// The flag (and its value).
        flag: String,
        /// The drone given.
        j: usize,
        /// The number of drones.
        n: usize,
    },
    /// A weight out of range.
    #[error(transparent)]
    Weight(#[from] crate::limits::FlagError),
    /// `--export-game` with an N-drone design (the game file is the two-drone game's).
    #[error(
        "--export-game writes the two-drone game: not with --drones N > 2, --coalition or a \
         --params file with `drones`"
    )]
    ExportGameNotTwoDrone,
    /// A drone's weight given twice.
    #[error("{flag}: rho_w{j} is already given by {first}")]
    Twice {
        /// The second flag.
        flag: String,
        /// The drone.
        j: usize,
        /// The flag that gave it first.
        first: String,
    },
}

impl GainsFlagError {
    /// Whether this is a malformed value (a usage error, exit status 2, as clap's own).
    pub fn is_usage(&self) -> bool {
        matches!(
            self,
            Self::NotJX { .. }
                | Self::NotADrone { .. }
                | Self::NotANumber { .. }
                | Self::NotACoalitionDrone { .. }
        )
    }
}

/// rho_wj of each of the `n` drones from `--rho-w1` (`rho_w1`), `--rho-w2` (`rho_w2`), both
/// checked by the caller, and `--rho-w J=X` (`rho_w`, each checked here), each drone at most
/// once; 1 for a drone not given.
///
/// # Errors
/// [`GainsFlagError`]: the first malformed, out-of-range or repeated entry, in flag order.
pub fn rho_list(
    n: usize,
    rho_w1: Option<f64>,
    rho_w2: Option<f64>,
    rho_w: &[String],
) -> Result<Vec<f64>, GainsFlagError> {
    let mut rho: Vec<Option<(f64, String)>> = vec![None; n];
    let mut set = |j: usize, x: f64, flag: String| -> Result<(), GainsFlagError> {
        if j == 0 || j > n {
            return Err(GainsFlagError::NoSuchDrone { flag, j, n });
        }
        if flag.starts_with("--rho-w ") {
            crate::limits::check_weight_flag(&format!("rho_w{j} ({flag})"), x)?;
        }
        if let Some((_, first)) = &rho[j - 1] {
            let first = first.clone();
            return Err(GainsFlagError::Twice { flag, j, first });
        }
        rho[j - 1] = Some((x, flag));
        Ok(())
    };
    if let Some(x) = rho_w1 {
        set(1, x, "--rho-w1".into())?;
    }
    if let Some(x) = rho_w2 {
        set(2, x, "--rho-w2".into())?;
    }
    for v in rho_w {
        let flag = format!("--rho-w {v}");
        let Some((j, x)) = v.split_once('=') else {
            return Err(GainsFlagError::NotJX { flag });
        };
        let Ok(jn) = j.trim().parse::<usize>() else {
            let j = j.to_string();
            return Err(GainsFlagError::NotADrone { flag, j });
        };
        let Ok(xv) = x.trim().parse::<f64>() else {
            let x = x.to_string();
            return Err(GainsFlagError::NotANumber { flag, x });
        };
        set(jn, xv, flag)?;
    }
    Ok(rho.into_iter().map(|r| r.map_or(1.0, |(x, _)| x)).collect())
}

/// The coalitions of `--coalition` values (comma-separated 1-based drone numbers each).
///
/// # Errors
/// [`GainsFlagError::NotACoalitionDrone`] for the first entry that is not a number.
pub fn parse_coalitions(list: &[String]) -> Result<Vec<Vec<usize>>, GainsFlagError> {
    list.iter()
        .map(|c| {
            c.split(',')
                .map(|d| {
                    d.trim()
                        .parse::<usize>()
                        .map_err(|_| GainsFlagError::NotACoalitionDrone {
                            coalition: c.clone(),
                            entry: d.to_string(),
                        })
                })
                .collect()
        })
        .collect()
}

/// Where the design's parameters come from, for the text: `Table 1 parameters` without a file,
/// else `parameters from FILE`.
pub fn params_label(file: Option<&str>) -> String {
    file.map_or_else(
        || "Table 1 parameters".to_string(),
        |f| format!("parameters from {f}"),
    )
}

/// Where an N-drone design's drones come from: `N drones from FILE` for a file's `drones` array
/// (`drones_file`), else `N drones in a regular formation (PARAMS)` with `params` the
/// [`params_label`].
pub fn fleet_label(n: usize, drones_file: Option<&str>, params: &str) -> String {
    match drones_file {
        Some(f) => format!("{n} drones from {f}"),
        None => format!("{n} drones in a regular formation ({params})"),
    }
}

/// The N-drone design of `params` at the paper's design point (beta = 45 deg, scenario 1's
/// horizon, no reference preview) with formation angle `alpha_f_deg`, weights `rho_w`,
/// `coalitions` and rolling Nash of `equilibrium`, as printed by `cargo xtask gains`: one JSON
/// line ([`fleet_gains_json`]) when `json`, else the text ([`fleet_gains_text`], `label` saying
/// where the drones came from).
///
/// # Errors
/// [`crate::fleet_design::FleetDesignError`]: the design failed (a bad coalition, weights or
/// model).
pub fn fleet_gains_output(
    params: &FleetParams,
    alpha_f_deg: f64,
    rho_w: Vec<f64>,
    coalitions: Vec<Vec<usize>>,
    equilibrium: InformationStructure,
    label: &str,
    json: bool,
) -> Result<String, crate::fleet_design::FleetDesignError> {
    let spec = FleetDesignSpec {
        alpha_f_deg,
        beta_deg: 45.0,
        horizon: paper_scenario1().controller.horizon_steps,
        rho_w,
        q_scaling: Default::default(),
        coalitions,
        reference_preview: false,
        equilibrium,
    };
    let g = crate::fleet_design::fleet_gains(params, &spec)?;
    Ok(if json {
        fleet_gains_json(params, &g, equilibrium).to_string() + "\n"
    } else {
        fleet_gains_text(label, params, &spec, &g)
    })
}

/// What `cargo xtask gains` asks for, with its weights and the parameters' file checked by the
/// caller; [`GainsRequest::run`] designs it.
#[derive(Clone, Debug)]
pub struct GainsRequest<'a> {
    /// `--rho-w1`.
    pub rho_w1: Option<f64>,
    /// `--rho-w2`.
    pub rho_w2: Option<f64>,
    /// `--rho-w J=X` values, unparsed.
    pub rho_w: &'a [String],
    /// `--coalition J,K,...` values, unparsed.
    pub coalition: &'a [String],
    /// Formation angle alpha_F (degrees).
    pub alpha_f_deg: f64,
    /// The rolling Nash controller's equilibrium.
    pub equilibrium: InformationStructure,
    /// One JSON line instead of the text.
    pub json: bool,
    /// Where to write the two-drone game file (`--export-game`).
    pub export_game: Option<&'a std::path::Path>,
}

/// What [`GainsRequest::run`] printed and wrote.
#[derive(Clone, Debug)]
pub struct GainsOutput {
    /// The text (or JSON line) for stdout.
    pub stdout: String,
    /// The game file written, if one was asked for.
    pub wrote: Option<std::path::PathBuf>,
}

/// Why a [`GainsRequest`] failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GainsRequestError {
    /// A malformed or contradictory weight or coalition.
    #[error(transparent)]
    Flag(#[from] GainsFlagError),
    /// The N-drone design failed.
    #[error(transparent)]
    FleetDesign(#[from] crate::fleet_design::FleetDesignError),
    /// The two-drone design failed.
    #[error(transparent)]
    Gains(#[from] GainsError),
    /// The game file could not be built.
    #[error(transparent)]
    GameFile(#[from] DesignError),
    /// The game file could not be serialized.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// The game file's path is unusable or the file could not be written.
    #[error(transparent)]
    File(#[from] rollnash_outdir::OutDirError),
}

impl GainsRequestError {
    /// Whether this is a malformed flag value (a usage error, exit status 2).
    pub fn is_usage(&self) -> bool {
        matches!(self, Self::Flag(e) if e.is_usage())
    }
}

impl GainsRequest<'_> {
    /// Designs the request for `params` (read from `file`, or Table 1) with `fleet` its N-drone
    /// parameters: the paper's two-drone design ([`paper_gains`]) for two drones of two-drone
    /// parameters without coalitions, else the N-drone design ([`fleet_gains_output`]). The
    /// `--export-game` path is checked before the design and written after it.
    ///
    /// # Errors
    /// [`GainsRequestError`], the first in flag order: a weight or coalition, `--export-game`
    /// for an N-drone design or an unusable path, a design, the file.
    pub fn run(
        &self,
        params: &ModelParams,
        fleet: &FleetParams,
        file: Option<&str>,
    ) -> Result<GainsOutput, GainsRequestError> {
        let n = fleet.drones();
        let rho = rho_list(n, self.rho_w1, self.rho_w2, self.rho_w)?;
        let coalitions = parse_coalitions(self.coalition)?;
        let label = params_label(file);
        let two_drone = match params {
            ModelParams::TwoDrone(p) if n == 2 && coalitions.is_empty() => p.clone(),
            ModelParams::TwoDrone(_) | ModelParams::Fleet(_) => {
                if self.export_game.is_some() {
                    return Err(GainsFlagError::ExportGameNotTwoDrone.into());
                }
                let drones_file = file.filter(|_| matches!(params, ModelParams::Fleet(_)));
                let label = fleet_label(n, drones_file, &label);
                let (alpha_f, eq, json) = (self.alpha_f_deg, self.equilibrium, self.json);
                let stdout = fleet_gains_output(fleet, alpha_f, rho, coalitions, eq, &label, json)?;
                return Ok(GainsOutput {
                    stdout,
                    wrote: None,
                });
            }
        };
        if let Some(path) = self.export_game {
            rollnash_outdir::check_file("--export-game", path)?;
        }
        let given = file.is_some().then_some(two_drone);
        let g = paper_gains(given, self.alpha_f_deg, rho[0], rho[1], self.equilibrium)?;
        if let Some(path) = self.export_game {
            let text = serde_json::to_string(&g.game_file(&label)?)?;
            rollnash_outdir::write_file(path, text + "\n")?;
        }
        let stdout = if self.json {
            serde_json::to_string(&g.json())? + "\n"
        } else {
            g.text(&label)
        };
        Ok(GainsOutput {
            stdout,
            wrote: self.export_game.map(std::path::Path::to_path_buf),
        })
    }
}
