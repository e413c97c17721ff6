//! [`ControllerChoice`]: which controller a run uses, declared once, with its one name and its
//! one parser. Scenario files (through [`ControllerSpec`]'s `kind` and `equilibrium`), the
//! validation matrix (`rollnash-validate`'s `controller` axis), the tuner (`rollnash-tune`'s
//! records and file names) and the command line (`cargo xtask simulate --controller`) all name a
//! controller through this type.
//!
//! A choice says *which* controller, not how it is tuned: the weights, the horizon, the solve
//! mode, the preview, the coalitions, the adaptation and the execution stay in
//! [`ControllerSpec`]. [`ControllerChoice::of`] reads the choice a controller spec makes and
//! [`ControllerChoice::apply`] writes one into a spec (its `kind` and `equilibrium`, nothing
//! else).

use crate::config::{ControllerKind, ControllerSpec, InformationStructure};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use std::str::FromStr;

/// Which controller a run uses. Written (scenario outputs, validation specs, runs.jsonl, the
/// command line) by its [`name`](ControllerChoice::name): `nash` (rolling open-loop Nash),
/// `nash_feedback` (rolling feedback Nash) or `lqr` (the centralized LQR baseline).
///
/// Non-exhaustive: the constrained and nonlinear controllers of later issues are more variants
/// here (each with its name), not a second list elsewhere.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ControllerChoice {
    /// The rolling Nash controller: at every sample the drones play the finite-horizon game of
    /// the scenario and apply the first stage of its Nash equilibrium of this information
    /// structure (`kind = "nash"`, `equilibrium = ...`).
    Nash {
        /// Open-loop (the paper's controller, named `nash`) or feedback (`nash_feedback`).
        equilibrium: InformationStructure,
    },
    /// The centralized infinite-horizon LQR baseline (`kind = "lqr"`, named `lqr`): one player,
    /// whose open-loop and feedback equilibria coincide, so it has no equilibrium of its own.
    Lqr,
}

/// A controller name that is none of [`ControllerChoice::NAMES`] (nor an alias).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown controller `{value}`: expected one of {}", names_text())]
pub struct UnknownController {
    /// The name as given.
    pub value: String,
}

/// The names as a list for messages: `` `nash`, `lqr`, `nash_feedback` ``.
fn names_text() -> String {
    let quoted: Vec<String> = ControllerChoice::NAMES
        .iter()
        .map(|n| format!("`{n}`"))
        .collect();
    quoted.join(", ")
}

impl ControllerChoice {
    /// The paper's controller: rolling Nash at the open-loop equilibrium (`nash`).
    pub const NASH: ControllerChoice = ControllerChoice::Nash {
        equilibrium: InformationStructure::OpenLoop,
    };

    /// Rolling Nash at the feedback equilibrium (`nash_feedback`).
    pub const NASH_FEEDBACK: ControllerChoice = ControllerChoice::Nash {
        equilibrium: InformationStructure::Feedback,
    };

    /// Every controller, in the order of [`ControllerChoice::NAMES`] (the order of every list of
    /// controllers: `--help`, parse errors, a validation matrix's controllers).
    pub const ALL: [ControllerChoice; 3] = [Self::NASH, ControllerChoice::Lqr, Self::NASH_FEEDBACK];

    /// The names, in [`ControllerChoice::ALL`] order.
    pub const NAMES: [&'static str; 3] = ["nash", "lqr", "nash_feedback"];

    /// The name in every output (metrics.json's `controller`, run directories, manifests, tables,
    /// validation keys, tuning records): `nash`, `lqr` or `nash_feedback`.
    pub fn name(self) -> &'static str {
        match self {
            ControllerChoice::Nash {
                equilibrium: InformationStructure::OpenLoop,
            } => Self::NAMES[0],
            ControllerChoice::Lqr => Self::NAMES[1],
            ControllerChoice::Nash {
                equilibrium: InformationStructure::Feedback,
            } => Self::NAMES[2],
        }
    }

    /// Other spellings [`FromStr`] accepts for this controller (the command line's
    /// `nash-feedback`); outputs always use [`name`](ControllerChoice::name).
    pub fn aliases(self) -> &'static [&'static str] {
        match self {
            ControllerChoice::Nash {
                equilibrium: InformationStructure::Feedback,
            } => &["nash-feedback"],
            _ => &[],
        }
    }

    /// What the controller is, in a few words (the command line's list of controllers); the
    /// `nash` entry stands for the scenario's equilibrium unless `--equilibrium` says otherwise.
    pub fn description(self) -> &'static str {
        match self {
            ControllerChoice::Nash {
                equilibrium: InformationStructure::OpenLoop,
            } => "Rolling Nash (the scenario's equilibrium, or --equilibrium's)",
            ControllerChoice::Lqr => "The LQR baseline",
            ControllerChoice::Nash {
                equilibrium: InformationStructure::Feedback,
            } => "Rolling feedback Nash",
        }
    }

    /// The controller of name `name` exactly (no alias): what files are read with.
    pub fn from_name(name: &str) -> Option<ControllerChoice> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }

    /// The scenario file's `controller.kind` of this controller.
    pub fn kind(self) -> ControllerKind {
        match self {
            ControllerChoice::Nash { .. } => ControllerKind::Nash,
            ControllerChoice::Lqr => ControllerKind::Lqr,
        }
    }

    /// The scenario file's `controller.equilibrium` of this controller (open-loop for the LQR).
    pub fn equilibrium(self) -> InformationStructure {
        match self {
            ControllerChoice::Nash { equilibrium } => equilibrium,
            ControllerChoice::Lqr => InformationStructure::OpenLoop,
        }
    }

    /// The controller a scenario's controller spec runs (its `kind`, and for Nash its
    /// `equilibrium`; a spec's `equilibrium` is ignored with `kind = "lqr"`).
    pub fn of(spec: &ControllerSpec) -> ControllerChoice {
        match spec.kind {
            ControllerKind::Nash => ControllerChoice::Nash {
                equilibrium: spec.equilibrium,
            },
            ControllerKind::Lqr => ControllerChoice::Lqr,
        }
    }

    /// Makes `spec` run this controller: sets its `kind` and `equilibrium` (open-loop for the
    /// LQR, whose equilibria coincide, so that a file's `equilibrium = "feedback"` meant for its
    /// Nash controller does not follow it) and leaves every other field (weights, horizon, mode,
    /// preview, coalitions, adaptation, execution) as it is.
    pub fn apply(self, spec: &mut ControllerSpec) {
        spec.kind = self.kind();
        spec.equilibrium = self.equilibrium();
    }
}

impl Default for ControllerChoice {
    /// The paper's controller, [`ControllerChoice::NASH`] (as `ControllerSpec::default`).
    fn default() -> Self {
        Self::NASH
    }
}

impl From<ControllerKind> for ControllerChoice {
    /// The controller of a `kind` at its default equilibrium (open-loop): `nash` or `lqr`.
    fn from(kind: ControllerKind) -> Self {
        match kind {
            ControllerKind::Nash => Self::NASH,
            ControllerKind::Lqr => ControllerChoice::Lqr,
        }
    }
}

impl fmt::Display for ControllerChoice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ControllerChoice {
    type Err = UnknownController;

    /// A name of [`ControllerChoice::NAMES`] or an alias ([`ControllerChoice::aliases`]).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|c| c.name() == s || c.aliases().contains(&s))
            .ok_or_else(|| UnknownController { value: s.into() })
    }
}

impl Serialize for ControllerChoice {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for ControllerChoice {
    /// The name exactly ([`ControllerChoice::from_name`]: files take no alias, as they always
    /// have); another string is serde's "unknown variant" error listing the names.
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = ControllerChoice;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, "a controller name, one of {}", names_text())
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<ControllerChoice, E> {
                ControllerChoice::from_name(v)
                    .ok_or_else(|| E::unknown_variant(v, &ControllerChoice::NAMES))
            }
        }
        d.deserialize_str(V)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_and_round_trip() {
        for (c, n) in ControllerChoice::ALL
            .into_iter()
            .zip(ControllerChoice::NAMES)
        {
            assert_eq!(c.name(), n);
            assert_eq!(c.to_string(), n);
            assert_eq!(n.parse::<ControllerChoice>(), Ok(c));
            assert_eq!(ControllerChoice::from_name(n), Some(c));
            let json = serde_json::to_string(&c).unwrap();
            assert_eq!(json, format!("\"{n}\""));
            assert_eq!(serde_json::from_str::<ControllerChoice>(&json).unwrap(), c);
            // of and apply are inverse on a spec.
            let mut spec = ControllerSpec::default();
            c.apply(&mut spec);
            assert_eq!(ControllerChoice::of(&spec), c);
            assert_eq!(spec.output_name(), n);
        }
        assert_eq!(
            "nash-feedback".parse::<ControllerChoice>(),
            Ok(ControllerChoice::NASH_FEEDBACK)
        );
        // Files take the names only.
        assert!(serde_json::from_str::<ControllerChoice>("\"nash-feedback\"").is_err());
        let e = "nash_feedbak".parse::<ControllerChoice>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown controller `nash_feedbak`: expected one of `nash`, `lqr`, `nash_feedback`"
        );
        let e = serde_json::from_str::<ControllerChoice>("\"x\"").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("unknown variant `x`, expected one of `nash`, `lqr`, `nash_feedback`"),
            "{e}"
        );
    }

    /// `kind`'s serde names (scenario files) are the names of its controllers.
    #[test]
    fn kind_names_are_the_choice_names() {
        for k in [ControllerKind::Nash, ControllerKind::Lqr] {
            let json = serde_json::to_string(&k).unwrap();
            assert_eq!(json, format!("\"{}\"", ControllerChoice::from(k).name()));
            assert_eq!(ControllerChoice::from(k).kind(), k);
        }
    }

    /// Applying the LQR drops a Nash controller's feedback equilibrium.
    #[test]
    fn apply_sets_kind_and_equilibrium_only() {
        let mut spec = ControllerSpec {
            rho_w1: 2.0,
            reference_preview: true,
            ..ControllerSpec::default()
        };
        ControllerChoice::NASH_FEEDBACK.apply(&mut spec);
        assert_eq!(spec.equilibrium, InformationStructure::Feedback);
        ControllerChoice::Lqr.apply(&mut spec);
        assert_eq!(
            (
                spec.kind,
                spec.equilibrium,
                spec.rho_w1,
                spec.reference_preview
            ),
            (
                ControllerKind::Lqr,
                InformationStructure::OpenLoop,
                2.0,
                true
            )
        );
    }
}
