//! The gains of the paper's design point and of N drones as text and JSON (`cargo xtask gains`):
//! the rolling-Nash first-stage gains (open-loop or feedback equilibrium) and the centralized LQR
//! gain K, with the spectral radius of each discrete closed loop, and the two-drone rolling-Nash
//! game as a dgame game file. Signs are the paper's: u - u_eq = -H x_delta and -K x_delta.

use crate::builtin::paper_scenario1;
use crate::config::{ControllerKind, ControllerMode};
use crate::controllers::{Design, DesignError};
use crate::fleet_design::{FleetDesignSpec, FleetGains};
use crate::{Scenario, ScenarioError};
use nalgebra::DMatrix;
use rollnash_model::{FleetParams, Params};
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
