//! The kernels by which an equilibrium plugs into the one solver core ([`crate::Solver`]):
//! [`Recursion`], the dense backward recursion of one kind on one game's buffers; [`feedforward`],
//! its affine terms alone; and
//! [`Decoupled`], the one decoupling layer of every kind (the sub-games of a game that splits
//! exactly, [`crate::decouple`], each solved by its own [`Recursion`] and assembled).

use crate::decouple::{
    Block, blocks, copy_references, full_stage_conditioning, scatter_block, scatter_col, sub_game,
};
use faer::{MatMut, Par};

use crate::error::SolveError;
use crate::feedback::{self, step::Step};
use crate::game::Game;
use crate::information::InformationStructure;
use crate::recursion::Dense;
use crate::settings::SolverSettings;
use crate::solution::{Diagnostics, Solution};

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
    /// [`SolveError::SingularStage`] at the first (largest) failing stage and with
    /// [`SolveError::NonFiniteSolution`] on overflow.
    pub(crate) fn solve(
        &mut self,
        game: &Game,
        settings: &SolverSettings,
        sol: &mut Solution,
    ) -> Result<(), SolveError> {
        match self {
            Recursion::OpenLoop(d) => d.solve(game, settings, sol),
            Recursion::Feedback(step) => feedback::backward(game, step, sol, settings),
        }
    }
}

/// Work columns of the feedforward update and the forward pass ([`feedforward`]): n x w and
/// M x w, w = 2 open-loop, 3 feedback.
pub(crate) fn work_columns(equilibrium: InformationStructure) -> usize {
    match equilibrium {
        InformationStructure::OpenLoop => 2,
        InformationStructure::Feedback => 3,
    }
}

/// The affine terms alone of `equilibrium`'s recursion for the current drift and references,
/// reusing the factored stage systems and P_i\[k\] in `sol` ([`crate::Solver::update_feedforward`]).
/// `vx`, `vu`: n x [`work_columns`] and M x [`work_columns`]. Allocation-free.
pub(crate) fn feedforward(
    equilibrium: InformationStructure,
    game: &Game,
    sol: &mut Solution,
    vx: MatMut<'_, f64>,
    vu: MatMut<'_, f64>,
    par: Par,
) -> Result<(), SolveError> {
    match equilibrium {
        InformationStructure::OpenLoop => crate::recursion::feedforward(game, sol, vx, vu, par),
        InformationStructure::Feedback => feedback::feedforward(game, sol, vx, vu, par),
    }
}

/// One sub-game (its data, solution and recursion buffers) and where its rows and columns go in
/// the full game.
struct Part {
    block: Block,
    game: Game,
    sol: Solution,
    recursion: Recursion,
}

/// The independent sub-games of a decoupled game, each solved by the dense recursion of the
/// solver's equilibrium; the one decoupling layer of every equilibrium.
pub(crate) struct Decoupled {
    parts: Vec<Part>,
}

impl Decoupled {
    /// Splits `game` when it decouples into two or more blocks for `settings.equilibrium`
    /// ([`decoupled_blocks`], [`feedback_decoupled_blocks`]); `None` otherwise, or when a block
    /// fails [`Game::new`]'s checks (see [`sub_game`]).
    pub(crate) fn new(game: &Game, settings: &SolverSettings) -> Option<Self> {
        let cross_weights = settings.equilibrium == InformationStructure::Feedback;
        let blocks = blocks(game, cross_weights);
        if blocks.len() < 2 {
            return None;
        }
        let spec = game.to_spec();
        let mut parts = Vec::with_capacity(blocks.len());
        for block in blocks {
            let sub_game = sub_game(game, &spec, &block, cross_weights)?;
            parts.push(Part {
                block,
                sol: Solution::zeros(&sub_game, settings.equilibrium, settings.compute_psi),
                recursion: Recursion::new(&sub_game, settings),
                game: sub_game,
            });
        }
        Some(Self { parts })
    }

    /// The blocks, in order.
    pub(crate) fn blocks(&self) -> impl Iterator<Item = &Block> {
        self.parts.iter().map(|p| &p.block)
    }

    /// Solves every sub-game and assembles the full solution into `sol` (whose entries outside the
    /// blocks are zero from construction and never written). Allocation-free. The errors are the
    /// dense solve's: the largest failing stage of any block, or of the full system formed from the
    /// blocks' pivots and norms.
    pub(crate) fn solve(
        &mut self,
        game: &Game,
        settings: &SolverSettings,
        sol: &mut Solution,
    ) -> Result<(), SolveError> {
        let (np, nh) = (game.players(), game.horizon());
        // The failure at the largest stage, with that stage.
        let mut failure: Option<(usize, SolveError)> = None;
        for part in &mut self.parts {
            copy_references(game, &part.block, &mut part.game)?;
            match part.recursion.solve(&part.game, settings, &mut part.sol) {
                Ok(()) => {}
                Err(e @ SolveError::SingularStage { stage, .. }) => {
                    // Report the largest failing stage, as the dense recursion would.
                    if failure.as_ref().is_none_or(|(f, _)| stage > *f) {
                        failure = Some((stage, e));
                    }
                }
                Err(e) => return Err(e),
            }
        }
        // Stages above every block's failure are valid in all blocks: assemble and check them.
        let first_valid = failure.as_ref().map_or(0, |(f, _)| f + 1);
        // psi is formed forward after a complete recursion, so it exists only without a failure.
        let psi = settings.compute_psi && failure.is_none();
        // The feedback value constants add over the blocks.
        if !sol.consts.is_empty() {
            sol.consts[first_valid * np..].fill(0.0);
        }
        for part in &self.parts {
            scatter(part, game, first_valid, psi, sol);
        }
        let mut diag = Diagnostics::none();
        let tol = settings.stage_tolerances();
        for k in (first_valid..nh).rev() {
            let (all, cond) = full_stage_conditioning(
                game,
                k,
                self.parts.iter().map(|p| p.sol.norms[k]),
                sol.kinv[k].as_ref(),
                tol,
            )?;
            sol.norms[k] = all;
            sol.conditioning[k] = cond;
            diag.record(k, cond);
        }
        if let Some((_, e)) = failure {
            return Err(e);
        }
        sol.diagnostics = diag;
        Ok(())
    }
}

/// Copies one block's results for the stages `first..` into the full solution: the terms every
/// equilibrium has, then the open-loop costate offsets (and psi) or the feedback value offsets
/// (and adds the value constants).
fn scatter(part: &Part, game: &Game, first: usize, psi: bool, sol: &mut Solution) {
    let (n, np, nh) = (game.state_dim(), game.players(), game.horizon());
    let (st, inp) = (&part.block.states, &part.block.inputs);
    let nb = st.len();
    let sub = &part.sol;
    // Column n of [H | h] and [Phi | d] (the affine terms) is column nb in the block.
    for k in first..nh {
        scatter_block(&mut sol.gains[k], &sub.gains[k], inp, st, 0, 0);
        scatter_col(&mut sol.gains[k], n, &sub.gains[k], nb, inp);
        scatter_block(&mut sol.phi[k], &sub.phi[k], st, st, 0, 0);
        scatter_col(&mut sol.phi[k], n, &sub.phi[k], nb, st);
        scatter_block(&mut sol.kinv[k], &sub.kinv[k], inp, inp, 0, 0);
    }
    for k in first..=nh {
        for i in 0..np {
            scatter_block(&mut sol.p[k], &sub.p[k], st, st, i * n, i * nb);
        }
        if psi {
            scatter_block(&mut sol.psi[k], &sub.psi[k], st, st, 0, 0);
        }
    }
    match sol.equilibrium() {
        InformationStructure::OpenLoop => {
            for i in 0..np {
                let (a, sa) = (&mut sol.alpha[i], &sub.alpha[i]);
                for k in first..=nh {
                    scatter_col(a, k, sa, k, st);
                }
            }
        }
        InformationStructure::Feedback => {
            for k in first..=nh {
                for i in 0..np {
                    scatter_col(&mut sol.lin[k], i, &sub.lin[k], i, st);
                    sol.consts[k * np + i] += sub.consts[k * np + i];
                }
            }
        }
    }
}
