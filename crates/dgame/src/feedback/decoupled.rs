//! The feedback recursion of a game that splits exactly into independent sub-games
//! ([`crate::decouple::feedback_decoupled_blocks`]): each sub-game runs the dense feedback
//! recursion on its own buffers, and the blocks are scattered into the full solution, with the
//! full stage systems' conditioning formed from the blocks' (as the open-loop
//! [`crate::decouple`]). The value constants const_i\[k\] add over the blocks (the cost of a
//! decoupled game is the sum of its blocks' costs).

use crate::decouple::{self, Block};
use crate::error::DgameError;
use crate::game::Game;
use crate::solution::Diagnostics;

use super::step::Step;
use super::{FeedbackSettings, FeedbackSolution, backward};

/// One sub-game, its solution and buffers, and where its rows and columns go.
struct Part {
    block: Block,
    game: Game,
    sol: FeedbackSolution,
    step: Step,
}

/// The independent sub-games of a decoupled game.
pub(crate) struct Decoupled {
    parts: Vec<Part>,
}

impl Decoupled {
    /// Splits `game` when it decouples into two or more blocks (`None` otherwise, or when a block
    /// fails [`Game::new`]'s checks; see [`decouple::sub_game`]).
    pub(crate) fn new(
        game: &Game,
        settings: &FeedbackSettings,
    ) -> Result<Option<Self>, DgameError> {
        let blocks = decouple::feedback_decoupled_blocks(game);
        if blocks.len() < 2 {
            return Ok(None);
        }
        let spec = game.to_spec();
        let mut parts = Vec::with_capacity(blocks.len());
        for block in blocks {
            let Some(sub) = decouple::sub_game(game, &spec, &block, true) else {
                return Ok(None);
            };
            parts.push(Part {
                block,
                sol: FeedbackSolution::zeros(&sub),
                step: Step::new(&sub, settings.par),
                game: sub,
            });
        }
        Ok(Some(Self { parts }))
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
        settings: &FeedbackSettings,
        sol: &mut FeedbackSolution,
    ) -> Result<(), DgameError> {
        let (np, nh) = (game.players(), game.horizon());
        let mut failure: Option<(usize, DgameError)> = None;
        for part in &mut self.parts {
            decouple::copy_references(game, &part.block, &mut part.game)?;
            match backward(&part.game, &mut part.step, &mut part.sol, settings) {
                Ok(()) => {}
                Err(e @ DgameError::SingularStage { stage, .. }) => {
                    if failure.as_ref().is_none_or(|(f, _)| stage > *f) {
                        failure = Some((stage, e));
                    }
                }
                Err(e) => return Err(e),
            }
        }
        let first = failure.as_ref().map_or(0, |(f, _)| f + 1);
        sol.consts[first * np..].fill(0.0);
        for part in &self.parts {
            scatter(part, game, first, sol);
        }
        let mut diag = Diagnostics::none();
        let tol = settings.stage_tolerances();
        for k in (first..nh).rev() {
            let (all, cond) = decouple::full_stage_conditioning(
                game,
                k,
                self.parts.iter().map(|p| p.sol.inner.norms[k]),
                sol.inner.kinv[k].as_ref(),
                tol,
            )?;
            sol.inner.norms[k] = all;
            sol.inner.conditioning[k] = cond;
            diag.record(k, cond);
        }
        if let Some((_, e)) = failure {
            return Err(e);
        }
        sol.inner.diagnostics = diag;
        Ok(())
    }
}

/// Copies one block's results for the stages `first..` into the full solution; adds its value
/// constants.
fn scatter(part: &Part, game: &Game, first: usize, sol: &mut FeedbackSolution) {
    let (n, np, nh) = (game.state_dim(), game.players(), game.horizon());
    let (st, inp) = (&part.block.states, &part.block.inputs);
    let nb = st.len();
    let sub = &part.sol;
    let full = &mut sol.inner;
    // Column n of [K | k] and [F | d] (the affine terms) is column nb in the block.
    for k in first..nh {
        decouple::scatter_block(&mut full.gains[k], &sub.inner.gains[k], inp, st, 0, 0);
        decouple::scatter_col(&mut full.gains[k], n, &sub.inner.gains[k], nb, inp);
        decouple::scatter_block(&mut full.phi[k], &sub.inner.phi[k], st, st, 0, 0);
        decouple::scatter_col(&mut full.phi[k], n, &sub.inner.phi[k], nb, st);
        decouple::scatter_block(&mut full.kinv[k], &sub.inner.kinv[k], inp, inp, 0, 0);
    }
    for k in first..=nh {
        for i in 0..np {
            decouple::scatter_block(&mut full.p[k], &sub.inner.p[k], st, st, i * n, i * nb);
            decouple::scatter_col(&mut sol.lin[k], i, &sub.lin[k], i, st);
            sol.consts[k * np + i] += sub.consts[k * np + i];
        }
    }
}
