//! Overrides of a loaded scenario (weights, solve mode, adaptation, a recorded disturbance, the
//! rolling Nash equilibrium: the flags of `cargo xtask simulate`) and its expansion into one
//! validated scenario per listed controller.

use crate::config::{Adaptation, ControllerMode, DisturbanceSpec};
use crate::limits::{FlagError, check_weight_flag};
use crate::{ControllerChoice, Scenario, ScenarioError};
use rollnash_rhc::InformationStructure;
use std::path::PathBuf;

/// Why the overrides or the controller list do not apply to a scenario.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OverrideError {
    /// A weight override outside its range (named by its flag).
    #[error(transparent)]
    Flag(#[from] FlagError),
    /// An equilibrium override without a `nash` entry in the controller list.
    #[error(
        "--equilibrium {equilibrium} applies to the Nash controller only, the `nash` entries of \
         --controller (the scenario or --controller selects {selected}; lqr is the one-player game \
         whose equilibria coincide, and nash_feedback is always the feedback equilibrium)"
    )]
    EquilibriumWithoutNash {
        /// The equilibrium given.
        equilibrium: InformationStructure,
        /// The controllers selected, comma-separated.
        selected: String,
    },
    /// The same controller listed twice (both runs would go to one directory).
    #[error(
        "--controller lists {name} twice (each controller's run goes to --out/{name}/); \
         `nash` is {name} with this scenario's equilibrium"
    )]
    Duplicate {
        /// The controller's output name.
        name: &'static str,
    },
    /// The scenario with one of the controllers (and the overrides) is invalid.
    #[error("{origin} with {name}")]
    Invalid {
        /// Where the scenario came from (its file).
        origin: String,
        /// The controller's output name.
        name: &'static str,
        /// What is invalid (boxed: the error is large).
        #[source]
        source: Box<ScenarioError>,
    },
}

/// What to change in a scenario before running it; `None` keeps the scenario's own value.
#[derive(Clone, Debug, Default)]
pub struct ScenarioOverrides {
    /// `controller.rho_w1`, in [[`crate::limits::WEIGHT_FACTOR_MIN`],
    /// [`crate::limits::WEIGHT_FACTOR_MAX`]].
    pub rho_w1: Option<f64>,
    /// `controller.rho_w2`, in the same range.
    pub rho_w2: Option<f64>,
    /// `controller.mode`.
    pub mode: Option<ControllerMode>,
    /// `controller.adaptation`.
    pub adaptation: Option<Adaptation>,
    /// A recorded disturbance CSV in place of the scenario's disturbance.
    pub disturbance_csv: Option<PathBuf>,
    /// The equilibrium of the `nash` entries of the controller list.
    pub equilibrium: Option<InformationStructure>,
}

impl ScenarioOverrides {
    /// Applies the weights, mode, adaptation and disturbance to `scenario` (the equilibrium
    /// applies per controller, in [`ScenarioOverrides::variants`]).
    ///
    /// # Errors
    /// [`FlagError::Weight`] for a weight out of range (named `--rho-w1`, `--rho-w2`).
    pub fn apply(&self, scenario: &mut Scenario) -> Result<(), FlagError> {
        if let Some(r) = self.rho_w1 {
            check_weight_flag("--rho-w1", r)?;
            scenario.controller.rho_w1 = r;
        }
        if let Some(r) = self.rho_w2 {
            check_weight_flag("--rho-w2", r)?;
            scenario.controller.rho_w2 = r;
        }
        if let Some(m) = self.mode {
            scenario.controller.mode = m;
        }
        if let Some(a) = self.adaptation {
            scenario.controller.adaptation = a;
        }
        if let Some(file) = &self.disturbance_csv {
            scenario.disturbance = DisturbanceSpec::Csv { file: file.clone() };
        }
        Ok(())
    }

    /// The scenario of each controller of `controllers` (the scenario's own kind when empty),
    /// with the overrides applied, each validated. A `nash` entry ([`ControllerChoice::NASH`]) is
    /// rolling Nash at the overridden equilibrium, else the scenario's; `nash_feedback` and `lqr`
    /// are what they name (the LQR has one equilibrium: a file's `equilibrium = "feedback"` is its
    /// Nash controller's, not the LQR's). `origin` names the scenario in errors.
    ///
    /// # Errors
    /// [`OverrideError`]: a weight out of range, an equilibrium without a `nash` entry, a
    /// controller listed twice, an invalid variant.
    pub fn variants(
        &self,
        mut base: Scenario,
        controllers: &[ControllerChoice],
        origin: &str,
    ) -> Result<Vec<Scenario>, OverrideError> {
        self.apply(&mut base)?;
        let kinds = if controllers.is_empty() {
            vec![ControllerChoice::from(base.controller.kind)]
        } else {
            controllers.to_vec()
        };
        if let Some(equilibrium) = self.equilibrium
            && !kinds.contains(&ControllerChoice::NASH)
        {
            let selected = kinds.iter().map(|k| k.name()).collect::<Vec<_>>();
            return Err(OverrideError::EquilibriumWithoutNash {
                equilibrium,
                selected: selected.join(","),
            });
        }
        let mut out: Vec<Scenario> = Vec::with_capacity(kinds.len());
        for k in kinds {
            let mut s = base.clone();
            let k = match k {
                ControllerChoice::NASH => ControllerChoice::Nash {
                    equilibrium: self.equilibrium.unwrap_or(base.controller.equilibrium),
                },
                other => other,
            };
            k.apply(&mut s.controller);
            let name = s.controller.output_name();
            if out.iter().any(|o| o.controller.output_name() == name) {
                return Err(OverrideError::Duplicate { name });
            }
            s.validate().map_err(|source| OverrideError::Invalid {
                origin: origin.to_string(),
                name,
                source: Box::new(source),
            })?;
            out.push(s);
        }
        Ok(out)
    }
}
