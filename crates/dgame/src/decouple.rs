//! Exact decoupling of a game into independent sub-games.
//!
//! Number the states 0..n and the stacked inputs 0..M. Call two of them *coupled* when some data of
//! the recursion links them at some stage: A\[k\]\_ab != 0 or (Q_i\[k\])\_ab != 0 or (S_i)\_ab != 0 (states a,
//! b), B\[k\]\_au != 0 (state a, input u), (R_ii\[k\])\_uv != 0 (inputs u, v of player i). If the states
//! and inputs split into groups with no coupling between groups, then after a permutation A\[k\], B\[k\],
//! Q_i\[k\], S_i and R_ii\[k\] are all block diagonal, and so, by induction down the recursion, are
//! P_i\[k\], the stage systems K\[k\], the gains H\[k\] and Phi\[k\]: the game is a set of independent
//! games, one per group, with the same players. Solving them one by one gives the same equilibrium
//! (up to rounding: only the order of the additions changes) for a fraction of the cost, since the
//! recursion costs O(n^3) per stage: the paper's two-drone game splits into a longitudinal group
//! (12 states, 2 + 2 inputs) and a lateral one (14 states, 2 + 2 inputs), 12^3 + 14^3 = 4472 against
//! 26^3 = 17576.
//!
//! The drift c\[k\] and the references r_i\[k\] never couple anything (they are vectors: each entry
//! belongs to its state's group), and in the open-loop recursion neither does R_ij with i != j,
//! which does not enter it (see the crate docs). The feedback recursion ([`crate::Solver`] with [`crate::InformationStructure::Feedback`])
//! is different: there R_ij enters P_i, so [`feedback_decoupled_blocks`] also links inputs u, v of
//! player j when (R_ij)\_uv != 0; a game whose only coupling is a cross weight splits for the
//! open-loop solver and not for the feedback one. The test is structural (exact zeros, no threshold), so a game
//! with any non-zero coupling, however small, is solved densely.
//!
//! Every group must contain states and at least one input of every player (a sub-game is a
//! [`Game`], whose players all have inputs); a group that does not is merged greedily with the
//! smallest other group that supplies what it lacks, until all qualify, so the fallback is one
//! group: the dense solve. (Greedy merging is exact but not always the finest qualifying split.)
//! If a sub-game fails [`Game::new`]'s checks although the full game passed them (the symmetry test
//! is relative to a matrix's largest entry, which a block may not contain), the game is solved
//! densely.
//!
//! With decoupling the solver reports the conditioning of the full stage system K\[k\] (pivot ratio
//! and 1 / (||K||_1 ||K^{-1}||_1), formed from the blocks' pivots and norms: equal to the dense values
//! up to rounding), and applies the same tolerances, so a game is rejected at the same stage as by the
//! dense solve (barring a value within rounding of a tolerance). The error's details can differ: when a
//! block fails on its own, [`SolveError::SingularStage`] carries that block's pivot ratio, rcond and
//! players (of the first such block at the failing stage); when the blocks pass but the full pivot
//! ratio does not, it names every player.

use faer::{Col, Mat};

use crate::error::{Players, SolveError};
use crate::game::{Game, GameSpec, StageData};
use crate::stage::{self, StageConditioning, StageNorms, StageTolerances};

/// One group of an exact decoupling: the states and stacked inputs of an independent sub-game.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Block {
    pub(crate) states: Vec<usize>,
    pub(crate) inputs: Vec<usize>,
}

impl Block {
    /// The group's state indices, increasing.
    pub fn states(&self) -> &[usize] {
        &self.states
    }
    /// The group's indices into the stacked input u = (u_1, ..., u_P), increasing (so grouped by
    /// player).
    pub fn inputs(&self) -> &[usize] {
        &self.inputs
    }
}

/// Union-find with path halving; the representative of a set is its smallest member, so the
/// groups come out in a deterministic order.
struct Sets(Vec<usize>);

impl Sets {
    fn find(&mut self, mut x: usize) -> usize {
        while self.0[x] != x {
            self.0[x] = self.0[self.0[x]];
            x = self.0[x];
        }
        x
    }
    fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
        self.0[hi] = lo;
    }
}

/// An exact decoupling of `game` into independent sub-games in which every group has states and at
/// least one input of every player: the connected components of the coupling graph, with those that
/// lack something merged greedily (see the module docs), in order of their smallest state index. One
/// block holding everything means the game does not decouple. This is the open-loop split
/// ([`crate::Solver`]): the cross weights R_ij (i != j) do not couple anything.
pub fn decoupled_blocks(game: &Game) -> Vec<Block> {
    blocks(game, false)
}

/// The exact decoupling for the feedback recursion ([`crate::Solver`] with [`crate::InformationStructure::Feedback`]): as
/// [`decoupled_blocks`], with one more set of edges, since there R_ij (i != j) enters P_i
/// (P_i = Q_i + sum_j K_j^T R_ij K_j + F^T Z_i F): inputs u, v of player j are coupled when
/// (R_ij\[k\])\_uv != 0 for some i != j and some stage k. With those edges every R_ij is block
/// diagonal after the permutation too, and the induction of the module docs goes through for the
/// feedback P_i, K\[k\] and F\[k\]. Every group of this split is a union of groups of
/// [`decoupled_blocks`] (more edges, coarser components).
pub fn feedback_decoupled_blocks(game: &Game) -> Vec<Block> {
    blocks(game, true)
}

/// The coupling graph's groups; `cross_weights`: R_ij (i != j) add edges (the feedback recursion).
pub(crate) fn blocks(game: &Game, cross_weights: bool) -> Vec<Block> {
    let (n, nh, np) = (game.state_dim(), game.horizon(), game.players());
    let mt = game.total_inputs();
    let mut sets = Sets((0..n + mt).collect());
    let couple_square = |sets: &mut Sets, m: faer::MatRef<'_, f64>, base: usize| {
        for c in 0..m.ncols() {
            for r in 0..m.nrows() {
                if r != c && m[(r, c)] != 0.0 {
                    sets.union(base + r, base + c);
                }
            }
        }
    };
    // Invariant data returns the same matrix at every k, so looking at each stage is exact either
    // way; this runs once per solver.
    for k in 0..nh {
        couple_square(&mut sets, game.a(k), 0);
        for i in 0..np {
            couple_square(&mut sets, game.q(i, k), 0);
            if let Some(rii) = game.r(i, i, k) {
                couple_square(&mut sets, rii, n + game.input_offsets()[i]);
            }
            // R_ij weighs player j's inputs, so its entries couple inputs of player j.
            for j in (0..np).filter(|&j| cross_weights && j != i) {
                if let Some(rij) = game.r(i, j, k) {
                    couple_square(&mut sets, rij, n + game.input_offsets()[j]);
                }
            }
        }
        let b = game.b(k);
        for u in 0..mt {
            for a in 0..n {
                if b[(a, u)] != 0.0 {
                    sets.union(a, n + u);
                }
            }
        }
    }
    for i in 0..np {
        couple_square(&mut sets, game.s(i), 0);
    }
    // Groups keyed by representative (the smallest member); states come first in the numbering,
    // so a group with any state is ordered by its smallest state.
    let mut groups: Vec<Block> = Vec::new();
    let mut slot = vec![usize::MAX; n + mt];
    for v in 0..n + mt {
        let root = sets.find(v);
        if slot[root] == usize::MAX {
            slot[root] = groups.len();
            groups.push(Block {
                states: Vec::new(),
                inputs: Vec::new(),
            });
        }
        let g = &mut groups[slot[root]];
        if v < n {
            g.states.push(v);
        } else {
            g.inputs.push(v - n);
        }
    }
    let offsets = game.input_offsets();
    let dims = game.input_dims();
    let has_player = |g: &Block, i: usize| {
        g.inputs
            .iter()
            .any(|&u| u >= offsets[i] && u < offsets[i] + dims[i])
    };
    let qualifies = |g: &Block| !g.states.is_empty() && (0..np).all(|i| has_player(g, i));
    // What `g` lacks and `h` has: merging g into such an h makes progress towards qualifying.
    let supplies = |g: &Block, h: &Block| {
        (g.states.is_empty() && !h.states.is_empty())
            || (0..np).any(|i| !has_player(g, i) && has_player(h, i))
    };
    let size = |g: &Block| g.states.len() + g.inputs.len();
    // Greedy: merge the smallest unqualified group into the smallest other group that supplies
    // something it lacks (else into the smallest other group), until all qualify. Not always the
    // finest qualifying split, but exact whatever it merges.
    while groups.len() > 1 {
        let Some(bad) = (0..groups.len())
            .filter(|&g| !qualifies(&groups[g]))
            .min_by_key(|&g| (size(&groups[g]), g))
        else {
            break;
        };
        let into = (0..groups.len())
            .filter(|&g| g != bad)
            .min_by_key(|&g| (!supplies(&groups[bad], &groups[g]), size(&groups[g]), g))
            .expect("at least two groups");
        let moved = groups.remove(bad);
        let into = if into > bad { into - 1 } else { into };
        groups[into].states.extend(moved.states);
        groups[into].inputs.extend(moved.inputs);
        groups[into].states.sort_unstable();
        groups[into].inputs.sort_unstable();
    }
    groups.sort_by_key(|g| g.states.first().copied().unwrap_or(usize::MAX));
    groups
}

/// The sub-game of `game` (whose [`Game::to_spec`] is `spec`) on `block`, without references
/// (they are copied in at every solve, [`copy_references`]). `cross_weights`: keep the R_ij
/// (i != j) restricted to the block (the feedback recursion needs them; the open-loop one does
/// not, and its costs are evaluated on the full game). `None` when the sub-game fails
/// [`Game::new`]'s checks although the full game passed them (the relative symmetry test: a block
/// may not contain a matrix's largest entry): the caller then solves densely.
pub(crate) fn sub_game(
    game: &Game,
    spec: &GameSpec,
    block: &Block,
    cross_weights: bool,
) -> Option<Game> {
    let np = game.players();
    let st = &block.states;
    // Player i's inputs in this block, as indices into u_i.
    let local: Vec<Vec<usize>> = (0..np)
        .map(|i| {
            let (off, mi) = (game.input_offsets()[i], game.input_dims()[i]);
            block
                .inputs
                .iter()
                .filter(|&&u| u >= off && u < off + mi)
                .map(|&u| u - off)
                .collect()
        })
        .collect();
    let sub = GameSpec {
        horizon: spec.horizon,
        a: map_stages(&spec.a, |m| sub_mat(m, st, st)),
        b: (0..np)
            .map(|i| map_stages(&spec.b[i], |m| sub_mat(m, st, &local[i])))
            .collect(),
        c: spec
            .c
            .as_ref()
            .map(|c| map_stages(c, |v| Col::from_fn(st.len(), |r| v[st[r]]))),
        q: (0..np)
            .map(|i| map_stages(&spec.q[i], |m| sub_mat(m, st, st)))
            .collect(),
        s: (0..np).map(|i| sub_mat(&spec.s[i], st, st)).collect(),
        // R_ij weighs u_j: its block is R_ij restricted to player j's local inputs.
        r: (0..np)
            .map(|i| {
                (0..np)
                    .map(|j| {
                        if i != j && !cross_weights {
                            return None;
                        }
                        spec.r[i][j]
                            .as_ref()
                            .map(|rij| map_stages(rij, |m| sub_mat(m, &local[j], &local[j])))
                    })
                    .collect()
            })
            .collect(),
        references: Vec::new(),
    };
    Game::new(sub).ok()
}

/// Copies the full game's references, restricted to the block's states, into the sub-game
/// (clearing those of players without one). Allocation-free.
pub(crate) fn copy_references(
    game: &Game,
    block: &Block,
    sub: &mut Game,
) -> Result<(), SolveError> {
    let nh = game.horizon();
    sub.clear_references();
    for i in (0..game.players()).filter(|&i| game.has_reference(i)) {
        let full = game.reference(i);
        let mut r = sub.reference_mut(i)?;
        for k in 0..=nh {
            for (row, &s) in block.states.iter().enumerate() {
                r[(row, k)] = full[(s, k)];
            }
        }
    }
    Ok(())
}

/// The conditioning of the full stage system at stage `k` from its blocks' pivots and norms
/// (pivot ratio min/max over all blocks, rcond 1 / (max ||K_b||_1 max ||K_b^{-1}||_1), equal to the
/// dense values up to rounding), checked against the tolerances. `kinv` is the full (block
/// diagonal) inverse, used to name the players of the near-null direction on failure, as the dense
/// path does.
pub(crate) fn full_stage_conditioning(
    game: &Game,
    k: usize,
    blocks: impl Iterator<Item = StageNorms>,
    kinv: faer::MatRef<'_, f64>,
    tol: StageTolerances,
) -> Result<(StageNorms, StageConditioning), SolveError> {
    let mut all = StageNorms {
        pivot_min: f64::INFINITY,
        ..StageNorms::default()
    };
    for b in blocks {
        all.pivot_min = all.pivot_min.min(b.pivot_min);
        all.pivot_max = all.pivot_max.max(b.pivot_max);
        all.norm = all.norm.max(b.norm);
        all.inv_norm = all.inv_norm.max(b.inv_norm);
    }
    let cond = StageConditioning {
        pivot_ratio: all.pivot_min / all.pivot_max,
        rcond: 1.0 / (all.norm * all.inv_norm),
    };
    let bad_pivot = cond.pivot_ratio <= tol.pivot;
    if bad_pivot || cond.rcond <= tol.rcond {
        // Each block passed on its own: the blocks are scaled too differently for the full
        // system. Name the players of the near-null direction, as the dense path does.
        let (_, col) = stage::largest_column(kinv);
        let v: Vec<f64> = kinv.col(col).iter().copied().collect();
        let mut players = stage::players_of(&v, game.input_offsets(), game.input_dims());
        if players.is_empty() || bad_pivot {
            players = (0..game.players()).collect();
        }
        return Err(SolveError::SingularStage {
            stage: k,
            players: Players(players),
            pivot_ratio: cond.pivot_ratio,
            rcond: if bad_pivot { 0.0 } else { cond.rcond },
        });
    }
    Ok((all, cond))
}

fn sub_mat(m: &Mat<f64>, rows: &[usize], cols: &[usize]) -> Mat<f64> {
    Mat::from_fn(rows.len(), cols.len(), |r, c| m[(rows[r], cols[c])])
}

fn map_stages<T, U>(d: &StageData<T>, f: impl Fn(&T) -> U) -> StageData<U> {
    match d {
        StageData::Invariant(v) => StageData::Invariant(f(v)),
        StageData::Varying(v) => StageData::Varying(v.iter().map(f).collect()),
    }
}

/// `dst[rows[r] + shift, cols[c]] = src[r + src_shift, c]`, through column slices: indexed element
/// access costs several times more, and this runs for ~10^5 entries per solve.
pub(crate) fn scatter_block(
    dst: &mut Mat<f64>,
    src: &Mat<f64>,
    rows: &[usize],
    cols: &[usize],
    shift: usize,
    src_shift: usize,
) {
    for (c, &dc) in cols.iter().enumerate() {
        let s = &src.col_as_slice(c)[src_shift..src_shift + rows.len()];
        let d = dst.col_as_slice_mut(dc);
        for (&r, &v) in rows.iter().zip(s) {
            d[r + shift] = v;
        }
    }
}

/// `dst[rows[r], dst_col] = src[r, src_col]`.
pub(crate) fn scatter_col(
    dst: &mut Mat<f64>,
    dst_col: usize,
    src: &Mat<f64>,
    src_col: usize,
    rows: &[usize],
) {
    let (s, d) = (src.col_as_slice(src_col), dst.col_as_slice_mut(dst_col));
    for (&r, &v) in rows.iter().zip(s) {
        d[r] = v;
    }
}
