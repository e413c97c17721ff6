//! [`Recursion`]: the kernels by which an equilibrium plugs into the one solver core
//! ([`crate::Solver`]) and its decoupling layer ([`crate::decouple`]).

use crate::error::DgameError;
use crate::feedback::{self, step::Step};
use crate::game::Game;
use crate::information::InformationStructure;
use crate::recursion::Dense;
use crate::settings::SolverSettings;
use crate::solution::Solution;

/// The dense backward recursion of one equilibrium, with its work buffers for one game (the
/// whole game, or one sub-game of a decoupled one).
pub(crate) enum Recursion {
    /// The open-loop recursion (crate docs).
    OpenLoop(Dense),
    /// The feedback recursion ([`crate::feedback`]).
    Feedback(Step),
}

impl Recursion {
    /// The buffers of `settings.equilibrium`'s recursion for `game`.
    pub(crate) fn new(game: &Game, settings: &SolverSettings) -> Self {
        match settings.equilibrium {
            InformationStructure::OpenLoop => Recursion::OpenLoop(Dense::new(game, settings.par)),
            InformationStructure::Feedback => Recursion::Feedback(Step::new(game, settings.par)),
        }
    }

    /// The backward recursion of `game` into `sol`. Allocation-free. Fails with
    /// [`DgameError::SingularStage`] at the first (largest) failing stage and with
    /// [`DgameError::NonFiniteSolution`] on overflow.
    pub(crate) fn solve(
        &mut self,
        game: &Game,
        settings: &SolverSettings,
        sol: &mut Solution,
    ) -> Result<(), DgameError> {
        match self {
            Recursion::OpenLoop(d) => d.solve(game, settings, sol),
            Recursion::Feedback(step) => feedback::backward(game, step, sol, settings),
        }
    }
}
