//! Controller designs and their [`Controller`] adapters: the rolling Nash controller
//! (`rollnash-rhc`) and the centralized LQR baseline (`rollnash-baselines`).
//!
//! A [`Design`] is everything computed from the *design* side of a two-drone scenario (design
//! parameters, alpha_F, beta, f_s and the controller spec): the closed-form model's trim and
//! zero-order hold, then the one design assembly of every N ([`FleetGains::of_game`]: the game,
//! both controllers' first-stage gains and their closed loops), kept in [`Design::gains`], with
//! the rolling Nash controller solved once for the Nash kind. It does not depend on the plant,
//! the reference or the disturbance, so one design serves every run that shares its
//! [`DesignKey`] (the validation matrix computes each design once).
//!
//! Controllers built from a design:
//! - LQR, and rolling Nash in `cached` mode without reference preview: the fixed first-stage gain,
//!   `u = u_eq - K x_delta` ([`LinearFeedback`], the kernel [`crate::controller::linear_law`]);
//! - rolling Nash in `resolve` mode, or with reference preview: a copy of the design's
//!   [`rollnash_rhc::RollingNash`] (no new solve to start a run) that solves the game at every
//!   sample, or updates its feedforward ([`NashAdapter`]).

use crate::config::{ControllerKind, ControllerMode, Scenario};
use crate::controller::{Controller, ControllerError};
use crate::error::ScenarioError;
use crate::fleet_design::{FleetDesignError, FleetGains, FleetGame, first_stage_gain};
use crate::weights::{NashGameError, PaperWeights, WeightError};
use dgame::Partition;
use faer::MatRef;
use nalgebra::DMatrix;
use rollnash_baselines::DareError;
use rollnash_linalg::EigenError;
use rollnash_linearize::{DiscreteModel, FleetTrim, LinearizeError, design_point};
use rollnash_model::{Fleet, ModelParams, NU, NW, NX};
use rollnash_rhc::{RhcError, RhcSettings, RollingNash, SolveMode};
use std::sync::Arc;

/// Why a controller design or a run could not be set up. Each design error names the controller
/// it belongs to.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DesignError {
    /// The scenario itself is invalid (parameters, files, trim).
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// Trim, linearization or discretization of the design model failed.
    #[error("design model: {0}")]
    Linearize(LinearizeError),
    /// Trim, linearization or discretization of the plant model failed (for the plant loop's
    /// spectral radius, [`plant_loop_spectral_radius`]).
    #[error("plant model: {0}")]
    PlantLinearize(LinearizeError),
    /// A weight of the rolling Nash game is unusable.
    #[error("rolling Nash design: {0}")]
    NashWeights(WeightError),
    /// The rolling Nash game could not be built from the design model.
    #[error("rolling Nash design: {0}")]
    NashGame(NashGameError),
    /// The rolling Nash controller could not be built (no Nash solution at some stage).
    #[error("rolling Nash design: {0}")]
    Nash(RhcError),
    /// A weight of the LQR baseline is unusable.
    #[error("LQR design: {0}")]
    LqrWeights(WeightError),
    /// The LQR design failed (e.g. no stabilizing DARE solution).
    #[error("LQR design: {0}")]
    Lqr(DareError),
    /// A step of the design both controllers share failed (the N-drone form of the design model,
    /// the report's Nash solve of an LQR design, a gain of the wrong shape).
    #[error(transparent)]
    Gains(FleetDesignError),
    /// A design whose `kind` was changed to Nash after [`Design::for_scenario`] computed an LQR,
    /// asked for a controller that re-solves (`resolve` mode or reference preview): it holds no
    /// rolling Nash controller (its fixed Nash gain serves `cached` mode).
    #[error(
        "rolling Nash design: this design holds no rolling Nash controller (it was computed for the LQR)"
    )]
    NoController,
    /// The eigenvalues of the designed linear closed loop could not be computed.
    #[error("{controller} design: closed loop: {error}")]
    ClosedLoop {
        /// `"rolling Nash"` or `"LQR"`.
        controller: &'static str,
        /// The eigenvalue routine's error.
        error: EigenError,
    },
}

// The wrapped errors are part of the messages above, not separate `source()`s, so an error chain
// prints each once.
impl From<LinearizeError> for DesignError {
    fn from(e: LinearizeError) -> Self {
        DesignError::Linearize(e)
    }
}

/// What determines a design: two scenarios with equal keys share one [`Design`].
///
/// Floating-point fields are compared by their bit patterns.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct DesignKey {
    kind: ControllerKind,
    mode: ControllerMode,
    equilibrium: rollnash_rhc::InformationStructure,
    preview: bool,
    horizon: usize,
    /// rho_w1, rho_w2, alpha_F (deg), beta (deg), the Q scalings (q1 then q2), then the design
    /// parameters, as bits.
    numbers: Vec<u64>,
}

impl DesignKey {
    /// The key of a scenario's controller design.
    pub fn of(scenario: &Scenario) -> Self {
        let c = &scenario.controller;
        let mut numbers = vec![c.rho_w1, c.rho_w2, scenario.alpha_f_deg, scenario.beta_deg];
        numbers.extend(c.q_scaling.q1.factors());
        numbers.extend(c.q_scaling.q2.factors());
        match &scenario.design {
            ModelParams::TwoDrone(p) => {
                numbers.extend([p.m_q1, p.m_q2, p.m_p, p.l_r, p.g, p.f_s]);
                numbers.extend(p.inertia_q1.iter().flatten());
                numbers.extend(p.inertia_q2.iter().flatten());
            }
            // Not a two-drone design (Design::for_scenario refuses it), keyed all the same.
            ModelParams::Fleet(f) => {
                numbers.extend([f.m_p, f.g, f.f_s]);
                for d in &f.drones {
                    numbers.extend([d.m_q, d.l_r, d.azimuth_deg]);
                    numbers.extend(d.inertia_q.iter().flatten());
                }
            }
        }
        Self {
            kind: c.kind,
            mode: c.mode,
            equilibrium: c.equilibrium,
            preview: c.reference_preview,
            horizon: c.horizon_steps,
            numbers: numbers.into_iter().map(f64::to_bits).collect(),
        }
    }
}

/// A two-drone scenario's controller, designed (cheap to share between threads): the scenario's
/// design point designed for both controllers ([`FleetGains`], the one design result of every N,
/// here from the closed-form two-drone model), the controller the scenario asks for, and what
/// its runs start from.
#[derive(Clone, Debug)]
pub struct Design {
    /// Which controller the scenario runs.
    pub kind: ControllerKind,
    /// The weights (paper's, with the scenario's rho_w1, rho_w2 and Q scalings).
    pub weights: PaperWeights,
    /// The rolling Nash horizon N (samples).
    pub horizon: usize,
    /// Settings of the rolling Nash controller (mode, preview).
    pub rhc: RhcSettings,
    /// The design of both controllers at the scenario's design point: the design trim (Drone 1
    /// at the origin), the discrete model, the game, the rolling Nash and the LQR first-stage
    /// gains and their closed loops' spectral radii.
    pub gains: Arc<FleetGains>,
    /// The rolling Nash and the LQR first-stage gains (`gains.nash_drone_order`, `gains.lqr`) as
    /// the two-drone loop's 8 x 26 arrays, with `u - u_eq = -gain x_delta`.
    gain: [Arc<[[f64; NX]; NU]>; 2],
    /// The trim input u_eq (`gains.trim.u`) as the two-drone loop's array.
    u_eq: [f64; NU],
    /// The rolling Nash controller, its game solved once here; each run gets a copy.
    nash: Option<Arc<RollingNash>>,
}

fn to_array(m: &DMatrix<f64>) -> [[f64; NX]; NU] {
    std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)]))
}

impl Design {
    /// Computes the design of a scenario's controller: trim, linearization and ZOH of the
    /// closed-form design model, the rolling Nash game (solved once; with the Nash kind, by the
    /// rolling controller the runs copy) and the LQR ([`FleetGains::of_game`], the assembly every
    /// design shares).
    ///
    /// # Errors
    /// [`DesignError`], naming the controller and the step. The weights are checked for the
    /// scenario's own controller first, so a bad weight is reported under its name.
    pub fn for_scenario(scenario: &Scenario) -> Result<Self, DesignError> {
        let model = scenario.design_model()?;
        let (trim, _lin, discrete) = design_point(&model, scenario.beta_rad(), scenario.f_s())?;
        let c = &scenario.controller;
        let weights = PaperWeights::new(c.rho_w1, c.rho_w2).scaled(&c.q_scaling);
        let rhc = RhcSettings::default()
            .with_mode(c.mode)
            .with_reference_preview(c.reference_preview)
            .with_equilibrium(c.equilibrium);
        weights.validate().map_err(match c.kind {
            ControllerKind::Nash => DesignError::NashWeights,
            ControllerKind::Lqr => DesignError::LqrWeights,
        })?;
        let game = weights
            .nash_game(&discrete, c.horizon_steps, c.reference_preview)
            .map_err(DesignError::NashGame)?;
        // The Nash kind solves its game in the rolling controller its runs copy; the LQR kind
        // solves it for the report's Nash gain with the same settings (the same bits).
        let (h, nash) = match c.kind {
            ControllerKind::Nash => {
                let nash =
                    RollingNash::new(game.clone(), &trim.u, rhc).map_err(DesignError::Nash)?;
                let h = rollnash_linalg::to_nalgebra(nash.first_stage_gain());
                (h, Some(Arc::new(nash)))
            }
            ControllerKind::Lqr => {
                let h = first_stage_gain(&game, c.equilibrium)
                    .map_err(|e| DesignError::Gains(FleetDesignError::Game(e)))?;
                (h, None)
            }
        };
        let fleet = Fleet::new(scenario.design_fleet(2)?, scenario.alpha_f_rad())
            .map_err(|e| DesignError::Gains(FleetDesignError::Model(e)))?;
        let tensions = model
            .cable_tensions(&trim.x, &trim.u, &[0.0; NW])
            .map_err(|e| DesignError::Linearize(LinearizeError::Model(e)))?
            .to_vec();
        let point = FleetGame {
            fleet,
            game,
            trim: FleetTrim {
                alpha_f: trim.alpha_f,
                beta: trim.beta,
                x: trim.x.to_vec(),
                u: trim.u.to_vec(),
                tensions,
                residual: trim.residual,
            },
            discrete,
            weights: weights.fleet(),
            players: vec![vec![0], vec![1]],
            partition: Partition::new(2, &[[0], [1]])
                .map_err(|e| DesignError::Gains(FleetDesignError::Coalition(e)))?,
        };
        let gains = FleetGains::of_game(point, &h).map_err(|e| match e {
            FleetDesignError::Lqr(e) => DesignError::Lqr(e),
            FleetDesignError::ClosedLoop { controller, error } => {
                DesignError::ClosedLoop { controller, error }
            }
            other => DesignError::Gains(other),
        })?;
        let gain = [
            Arc::new(to_array(&gains.nash_drone_order)),
            Arc::new(to_array(&gains.lqr)),
        ];
        Ok(Self {
            kind: c.kind,
            u_eq: trim.u,
            weights,
            horizon: c.horizon_steps,
            rhc,
            gains: Arc::new(gains),
            gain,
            nash,
        })
    }

    /// The first-stage gain of the scenario's controller as the two-drone loop's 8 x 26 array
    /// (`u - u_eq = -gain x_delta`): `gains.nash_drone_order` for Nash, `gains.lqr` for the LQR.
    pub fn gain(&self) -> &[[f64; NX]; NU] {
        self.gain_of(self.kind)
    }

    /// The loop's array of `kind`'s first-stage gain.
    fn gain_of(&self, kind: ControllerKind) -> &Arc<[[f64; NX]; NU]> {
        match kind {
            ControllerKind::Nash => &self.gain[0],
            ControllerKind::Lqr => &self.gain[1],
        }
    }

    /// Spectral radius of the discrete closed loop `A_d - B_ud gain` of the scenario's controller
    /// (< 1: the linear loop is stable), from [`Design::gains`].
    pub fn spectral_radius(&self) -> f64 {
        match self.kind {
            ControllerKind::Nash => self.gains.nash_spectral_radius,
            ControllerKind::Lqr => self.gains.lqr_spectral_radius,
        }
    }

    /// The zero-order-hold model at the design trim (`gains.discrete`).
    pub fn discrete(&self) -> &DiscreteModel {
        &self.gains.discrete
    }

    /// The rolling Nash controller of a Nash design (its game solved once, in
    /// [`Design::for_scenario`]); `None` for the LQR.
    pub fn rolling_nash(&self) -> Option<&RollingNash> {
        self.nash.as_deref()
    }

    /// A fresh controller for one run.
    pub fn controller(&self) -> Result<Box<dyn Controller + Send>, DesignError> {
        let fixed = |name: &'static str| LinearFeedback {
            name,
            u_eq: self.u_eq,
            gain: Arc::clone(self.gain_of(self.kind)),
        };
        let cached = self.rhc.mode == SolveMode::Cached && !self.rhc.reference_preview;
        Ok(match (self.kind, &self.nash) {
            (ControllerKind::Lqr, _) => {
                Box::new(fixed(rollnash_scenario_file::ControllerChoice::Lqr.name()))
            }
            // Every design holds the Nash first-stage gain, whichever kind it was computed for.
            (ControllerKind::Nash, _) if cached => Box::new(fixed(
                rollnash_scenario_file::ControllerChoice::Nash {
                    equilibrium: self.rhc.equilibrium(),
                }
                .name(),
            )),
            (ControllerKind::Nash, Some(nash)) => Box::new(NashAdapter::new(
                nash.try_clone().map_err(DesignError::Nash)?,
            )),
            // Re-solving needs the rolling controller, which only a Nash design builds.
            (ControllerKind::Nash, None) => return Err(DesignError::NoController),
        })
    }
}

/// A fixed linear state feedback `u = u_eq - K (x - x_ref)`: the LQR, or the rolling Nash law in
/// cached mode (its first-stage gain is state-independent for time-invariant data).
#[derive(Clone, Debug)]
pub struct LinearFeedback {
    name: &'static str,
    u_eq: [f64; NU],
    gain: Arc<[[f64; NX]; NU]>,
}

impl LinearFeedback {
    /// A feedback law named `name` with trim input `u_eq` and gain `gain` (8 x 26).
    pub fn new(name: &'static str, u_eq: [f64; NU], gain: Arc<[[f64; NX]; NU]>) -> Self {
        Self { name, u_eq, gain }
    }
}

impl Controller for LinearFeedback {
    fn name(&self) -> &str {
        self.name
    }

    fn control(
        &mut self,
        _j: usize,
        x: &[f64; NX],
        refs: &[[f64; NX]],
    ) -> Result<[f64; NU], ControllerError> {
        let r = refs
            .first()
            .ok_or_else(|| ControllerError::InvalidInput("empty reference window".into()))?;
        let mut u = [0.0; NU];
        let gain = MatRef::from_row_major_slice(self.gain.as_flattened(), NU, NX);
        crate::controller::linear_law(gain, &self.u_eq, x, r, &mut u);
        Ok(u)
    }
}

/// The rolling Nash controller behind the [`Controller`] interface.
#[derive(Debug)]
pub struct NashAdapter {
    inner: RollingNash,
}

impl NashAdapter {
    /// Wraps a built controller.
    pub fn new(inner: RollingNash) -> Self {
        Self { inner }
    }
}

impl Controller for NashAdapter {
    fn name(&self) -> &str {
        rollnash_scenario_file::ControllerChoice::Nash {
            equilibrium: self.inner.settings().equilibrium(),
        }
        .name()
    }

    fn control(
        &mut self,
        _j: usize,
        x: &[f64; NX],
        refs: &[[f64; NX]],
    ) -> Result<[f64; NU], ControllerError> {
        let window = MatRef::from_column_major_slice(refs.as_flattened(), NX, refs.len());
        let mut u = [0.0; NU];
        self.inner.control(x, window, &mut u).map_err(|e| match e {
            RhcError::NoNashSolution { stage, error } => ControllerError::NoNashSolution {
                stage,
                reason: error.to_string(),
            },
            RhcError::EmptyReference | RhcError::NonFinite { .. } => {
                ControllerError::InvalidInput(e.to_string())
            }
            other => ControllerError::Other(other.to_string()),
        })?;
        Ok(u)
    }
}

/// The design controller's first-stage gain on the plant: the spectral radius of
/// `A_p - B_p gain`, with (A_p, B_p) the zero-order-hold linearization of the **plant** model at
/// the **plant's** own trim (scenario's beta and f_s). The gain acts on x - x_ref with the
/// design's reference, so the loop's offsets (u_eq - u_eq,plant, x_eq,plant - x_eq) are constant
/// inputs of this linear loop and do not change its eigenvalues. With the plant equal to the
/// design this is [`Design::spectral_radius`] (computed again, the same numbers). For the rolling
/// Nash controller in resolve mode the first-stage gain is the same at every sample (the game is
/// time-invariant), so this is its linear loop too.
pub fn plant_loop_spectral_radius(
    scenario: &Scenario,
    design: &Design,
) -> Result<f64, DesignError> {
    let model = scenario.plant_model()?;
    let (_, _, discrete) = design_point(&model, scenario.beta_rad(), scenario.f_s())
        .map_err(DesignError::PlantLinearize)?;
    let gain = DMatrix::from_fn(NU, NX, |r, c| design.gain()[r][c]);
    rollnash_linalg::spectral_radius("A_p - B_p gain", &(&discrete.a_d - &discrete.b_ud * &gain))
        .map_err(|error| DesignError::ClosedLoop {
            controller: "design controller on the plant model",
            error,
        })
}
