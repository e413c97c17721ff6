//! [`InformationStructure`]: which Nash equilibrium a [`crate::Solver`] computes.
//!
//! Both solve the same game over the same horizon; they differ in what a player's strategy may
//! depend on (Basar and Olsder, *Dynamic Noncooperative Game Theory*, 2nd ed., SIAM 1999, Ch. 6):
//! open-loop strategies depend on x\[0\] only, feedback (Markov-perfect) laws on the current
//! state, and every player's law is optimal from every stage and state on. Both give a linear law
//! of the state at every stage, u\[k\] = -H\[k\] x\[k\] - h\[k\], and the same stage-system form; they
//! differ in the cost-to-go recursion (see the crate docs and [`crate::feedback`]).

/// The equilibrium concept of a solve: the information each player's strategy may use.
///
/// Deliberately exhaustive: a new kind (the constrained, generalized equilibrium) must be handled
/// by every `match` on it, which the compiler then lists.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
pub enum InformationStructure {
    /// Open-loop Nash: every player knows only x\[0\] (the recursion of the crate docs).
    #[default]
    OpenLoop,
    /// Feedback (stagewise, Markov-perfect) Nash: every player observes x\[k\] ([`crate::feedback`]).
    Feedback,
}

impl InformationStructure {
    /// The names, as written in files and on the command line.
    pub const NAMES: [&'static str; 2] = ["open-loop", "feedback"];

    /// The name (`"open-loop"` or `"feedback"`).
    pub fn name(self) -> &'static str {
        match self {
            InformationStructure::OpenLoop => Self::NAMES[0],
            InformationStructure::Feedback => Self::NAMES[1],
        }
    }
}

/// A name that is not one of [`InformationStructure::NAMES`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown equilibrium `{0}`: expected open-loop or feedback")]
pub struct UnknownInformationStructure(pub String);

impl core::str::FromStr for InformationStructure {
    type Err = UnknownInformationStructure;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "open-loop" => Ok(InformationStructure::OpenLoop),
            "feedback" => Ok(InformationStructure::Feedback),
            other => Err(UnknownInformationStructure(other.to_string())),
        }
    }
}

impl core::fmt::Display for InformationStructure {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::InformationStructure;

    #[test]
    fn names_round_trip_and_unknown_is_named() {
        for e in [
            InformationStructure::OpenLoop,
            InformationStructure::Feedback,
        ] {
            assert_eq!(e.name().parse::<InformationStructure>(), Ok(e));
            assert_eq!(e.to_string(), e.name());
        }
        let err = "stackelberg".parse::<InformationStructure>().unwrap_err();
        assert!(err.to_string().contains("`stackelberg`"), "{err}");
    }
}
