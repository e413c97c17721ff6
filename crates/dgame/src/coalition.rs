//! Coalitions: the game in which groups of players act as one player that minimizes the sum of its
//! members' costs.
//!
//! Given a [`Game`] with players 0..P and a partition of 0..P into coalitions C_1, ..., C_Q (each an
//! ordered list of players), [`coalition_game`] builds the Q-player game with the same dynamics A\[k\]
//! and drift c\[k\] in which coalition C is one player with
//!
//! - input u_C = (u_{c_1}, ..., u_{c_p}): its members' inputs stacked **in the order the partition
//!   lists them** (so `[vec![2, 0]]` puts u_3 above u_1), and B_C\[k\] = [B_{c_1}\[k\] | ... | B_{c_p}\[k\]];
//! - cost Gamma_C = sum_{i in C} Gamma_i, which is again of dgame's form with
//!   Q_C\[k\] = sum_{i in C} Q_i\[k\], S_C = sum_{i in C} S_i, and input weights from regrouping
//!   sum_{i in C} sum_j u_j^T R_ij u_j = sum_D u_D^T R_CD u_D:
//!   R_CD\[k\] is block diagonal over D's members in D's order, with block (j, j) = sum_{i in C} R_ij\[k\]
//!   (a missing R_ij counts as zero; R_CD is absent when every block is) and zero off the block
//!   diagonal (no cost term couples two different players' inputs);
//! - reference r_C = the members' common reference (see below).
//!
//! **The own weight R_CC.** Its blocks are R_jj + sum_{i in C, i != j} R_ij for j in C. dgame requires
//! R_CC to be present (it is: every R_jj is) and symmetric. The members' weights R_ij (i != j) on each
//! other's inputs need not be symmetric in a [`Game`] (they only enter cost values there), so inside
//! R_CC each of them is replaced by its symmetric part (R_ij + R_ij^T)/2 (when it is not exactly
//! symmetric already), which leaves every u_j^T R_ij u_j, hence Gamma_C, unchanged. R_CC is positive
//! definite when the members' R_jj are and their weights on each other's inputs are positive
//! semidefinite (the paper's R_ij = 0 among them); dgame checks existence (the stage systems) when it
//! solves. Note that within a coalition the cross weights R_ij (i, j in C) do change the equilibrium:
//! the coalition chooses u_j and pays for it in member i's cost too.
//!
//! **References.** sum_{i in C} (x - r_i)^T Q_i (x - r_i) has the single-reference form
//! (x - r)^T Q_C (x - r) (up to a constant) only in special cases; this transformation supports the
//! case that every member tracks the same reference at every stage k = 0..N (bit-equal; a member
//! without a reference counts as r_i = 0) and returns [`CoalitionError::ReferencesDiffer`] naming the
//! coalition, the two players, the stage and the entry otherwise. The coalition has a reference when
//! any member has one.
//!
//! Time-varying data stays per stage: Q_C, B_C and R_CD are per stage when any of their terms is.
//! The all-singletons partition in the order 0..P gives the same game (every matrix copied, sums
//! of one term), so its solution is bit-identical; the grand coalition is the centralized
//! (one-player) finite-horizon LQ problem on the summed weights. Everything here allocates; it is
//! done once, before solving.
//!
//! ```
//! use dgame::faer::Mat;
//! use dgame::{Game, Player, Solver, SolverSettings, coalition_game};
//! let a = Mat::from_fn(2, 2, |i, j| if i == j { 1.0 } else if j == i + 1 { 0.1 } else { 0.0 });
//! let b = Mat::from_fn(2, 1, |i, _| if i == 1 { 0.1 } else { 0.0 });
//! let eye = Mat::<f64>::identity(2, 2);
//! let one = Mat::<f64>::identity(1, 1);
//! let player = || Player::new(b.clone()).state_weight(eye.clone())
//!     .terminal_weight(eye.clone()).input_weight(one.clone());
//! let game = Game::builder(20).dynamics(a).player(player()).player(player()).player(player()).build()?;
//! // Players 1 and 3 form one coalition, player 2 stays alone.
//! let coalitions = coalition_game(&game, &[vec![0, 2], vec![1]])?;
//! assert_eq!(coalitions.players(), 2);
//! assert_eq!(coalitions.input_dims(), &[2, 1]);
//! let mut solver = Solver::new(coalitions, SolverSettings::default())?;
//! solver.solve()?;
//! assert!(solver.certificate(&[1.0, 0.0])?.max_gap_rel() < 1e-9);
//! // A partition that leaves a player out is refused, naming the player (1-based).
//! let e = coalition_game(&game, &[vec![0, 2]]).unwrap_err();
//! assert_eq!(e.to_string(), "player 2 is in no coalition (a partition lists every player once)");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use faer::{Col, Mat};

use crate::error::BuildError;
use crate::game::{Game, GameSpec, StageData};

/// Why a partition or its coalition game was refused. Players and coalitions are 0-based in the
/// fields and printed 1-based, like every dgame message.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CoalitionError {
    /// Coalition `coalition` lists no player.
    #[error("coalition {} is empty (every coalition needs at least one player)", coalition + 1)]
    EmptyCoalition {
        /// The coalition (0-based).
        coalition: usize,
    },
    /// Coalition `coalition` lists a player index the game does not have.
    #[error(
        "coalition {} lists player {}, but the game has {players} players",
        coalition.saturating_add(1),
        player.saturating_add(1)
    )]
    PlayerOutOfRange {
        /// The coalition (0-based).
        coalition: usize,
        /// The index listed (0-based).
        player: usize,
        /// The number of players of the game.
        players: usize,
    },
    /// A player is listed twice (in two coalitions, or twice in one).
    #[error(
        "player {} is listed twice (in coalition {} and in coalition {})",
        player + 1,
        first_coalition + 1,
        coalition + 1
    )]
    PlayerRepeated {
        /// The player (0-based).
        player: usize,
        /// The coalition that listed it first (0-based).
        first_coalition: usize,
        /// The coalition that listed it again (0-based; equal to `first_coalition` when one
        /// coalition lists it twice).
        coalition: usize,
    },
    /// A player of the game is in no coalition.
    #[error("player {} is in no coalition (a partition lists every player once)", player + 1)]
    PlayerMissing {
        /// The player (0-based).
        player: usize,
    },
    /// Two members of a coalition track different references, so the coalition's summed cost has
    /// no single reference (a member without a reference counts as tracking zero).
    #[error(
        "coalition {}: players {} and {} track different references (r_{}[{stage}] and r_{}[{stage}] \
         differ in entry {row}); a coalition's summed cost has one reference only when all its \
         members track the same one",
        coalition + 1,
        player + 1,
        other + 1,
        player + 1,
        other + 1
    )]
    ReferencesDiffer {
        /// The coalition (0-based).
        coalition: usize,
        /// Its first member (0-based), whose reference is compared with the others'.
        player: usize,
        /// The member whose reference differs (0-based).
        other: usize,
        /// The first stage k (0..N) at which they differ.
        stage: usize,
        /// The first entry of the state at which they differ.
        row: usize,
    },
    /// The original game's references are not finite, or dgame refused the coalition game (for
    /// example a size limit, or a summed weight that is not finite); the message names the matrix
    /// in the coalition game's numbering (player i = coalition i).
    #[error("the coalition game is invalid: {0}")]
    Game(BuildError),
}

/// A validated partition of a game's players 0..P into coalitions (each an ordered, non-empty list).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Partition {
    coalitions: Vec<Vec<usize>>,
    coalition_of: Vec<usize>,
}

impl Partition {
    /// Checks that `coalitions` partitions 0..`players`: no coalition empty, every index in range,
    /// no player twice, none missing (checked in this order, coalition by coalition).
    pub fn new<C: AsRef<[usize]>>(
        players: usize,
        coalitions: &[C],
    ) -> Result<Partition, CoalitionError> {
        let mut coalition_of = vec![usize::MAX; players];
        for (c, members) in coalitions.iter().enumerate() {
            let members = members.as_ref();
            if members.is_empty() {
                return Err(CoalitionError::EmptyCoalition { coalition: c });
            }
            for &i in members {
                let slot = coalition_of
                    .get_mut(i)
                    .ok_or(CoalitionError::PlayerOutOfRange {
                        coalition: c,
                        player: i,
                        players,
                    })?;
                if *slot != usize::MAX {
                    return Err(CoalitionError::PlayerRepeated {
                        player: i,
                        first_coalition: *slot,
                        coalition: c,
                    });
                }
                *slot = c;
            }
        }
        if let Some(player) = coalition_of.iter().position(|&c| c == usize::MAX) {
            return Err(CoalitionError::PlayerMissing { player });
        }
        Ok(Partition {
            coalitions: coalitions.iter().map(|c| c.as_ref().to_vec()).collect(),
            coalition_of,
        })
    }

    /// The coalitions, each its members in the listed order.
    pub fn coalitions(&self) -> &[Vec<usize>] {
        &self.coalitions
    }

    /// Number of coalitions (the players of the coalition game).
    pub fn len(&self) -> usize {
        self.coalitions.len()
    }

    /// True when there are no coalitions (only for a game without players, which dgame refuses).
    pub fn is_empty(&self) -> bool {
        self.coalitions.is_empty()
    }

    /// Number of players of the original game.
    pub fn players(&self) -> usize {
        self.coalition_of.len()
    }

    /// The coalition (0-based) of player `player`, `None` when out of range.
    pub fn coalition_of(&self, player: usize) -> Option<usize> {
        self.coalition_of.get(player).copied()
    }

    /// For every row of the coalition game's stacked input (u_{C_1}, ..., u_{C_Q}), the row of the
    /// original game's stacked input (u_1, ..., u_P) it is: with `rows = p.input_rows(input_dims)`,
    /// u_coalition\[r\] = u_original\[rows\[r\]\]. `input_dims` are the original m_i
    /// ([`Game::input_dims`]); `None` when their number is not the partition's number of players.
    pub fn input_rows(&self, input_dims: &[usize]) -> Option<Vec<usize>> {
        if input_dims.len() != self.players() {
            return None;
        }
        let mut offsets = Vec::with_capacity(input_dims.len());
        let mut next = 0usize;
        for &m in input_dims {
            offsets.push(next);
            next = next.checked_add(m)?;
        }
        let mut rows = Vec::with_capacity(next);
        for members in &self.coalitions {
            for &i in members {
                rows.extend(offsets[i]..offsets[i] + input_dims[i]);
            }
        }
        Some(rows)
    }
}

/// The game between the coalitions of `partition` (module docs: inputs stacked in the listed
/// order, Q_C and S_C summed, R_CD block diagonal with blocks sum_{i in C} R_ij, the members' common
/// reference, the same A and c). Validates the partition first ([`Partition::new`]).
///
/// # Errors
/// The partition's errors ([`CoalitionError::EmptyCoalition`], [`CoalitionError::PlayerOutOfRange`],
/// [`CoalitionError::PlayerRepeated`], [`CoalitionError::PlayerMissing`]);
/// [`CoalitionError::ReferencesDiffer`] when the members of a coalition track different references;
/// [`CoalitionError::Game`] when the game's references are not finite or dgame refuses the result.
pub fn coalition_game<C: AsRef<[usize]>>(
    game: &Game,
    partition: &[C],
) -> Result<Game, CoalitionError> {
    let partition = Partition::new(game.players(), partition)?;
    coalition_game_of(game, &partition)
}

/// [`coalition_game`] for an already validated [`Partition`] (which must be a partition of this
/// game's players: a different player count is [`CoalitionError::PlayerMissing`] or
/// [`CoalitionError::PlayerOutOfRange`]).
pub fn coalition_game_of(game: &Game, partition: &Partition) -> Result<Game, CoalitionError> {
    if partition.players() != game.players() {
        // Revalidate against this game: gives the precise error.
        Partition::new(game.players(), partition.coalitions())?;
    }
    game.check_references().map_err(CoalitionError::Game)?;
    let spec = game.to_spec();
    let horizon = spec.horizon;
    let coalitions = partition.coalitions();
    let mut b = Vec::with_capacity(coalitions.len());
    let mut q = Vec::with_capacity(coalitions.len());
    let mut s = Vec::with_capacity(coalitions.len());
    let mut r = Vec::with_capacity(coalitions.len());
    let mut references = Vec::with_capacity(coalitions.len());
    for (c, members) in coalitions.iter().enumerate() {
        b.push(stacked_inputs(&spec, members));
        q.push(summed(members.iter().map(|&i| &spec.q[i]), horizon));
        s.push(sum_mats(members.iter().map(|&i| &spec.s[i])));
        r.push(
            coalitions
                .iter()
                .enumerate()
                .map(|(d, others)| input_weight(&spec, members, others, c == d))
                .collect::<Vec<_>>(),
        );
        references.push(common_reference(game, c, members)?);
    }
    if references.iter().all(Option::is_none) {
        references.clear();
    }
    Game::new(GameSpec {
        horizon,
        a: spec.a,
        b,
        c: spec.c,
        q,
        s,
        r,
        references,
    })
    .map_err(CoalitionError::Game)
}

/// B_C\[k\] = [B_{c_1}\[k\] | ... | B_{c_p}\[k\]], per stage when any member's B varies.
fn stacked_inputs(spec: &GameSpec, members: &[usize]) -> StageData<Mat<f64>> {
    let n = spec.a.at(0).nrows();
    let dims: Vec<usize> = members.iter().map(|&i| spec.b[i].at(0).ncols()).collect();
    let m: usize = dims.iter().sum();
    let at = |k: usize| {
        let mut bk = Mat::zeros(n, m);
        let mut off = 0;
        for (&i, &mi) in members.iter().zip(&dims) {
            bk.as_mut().subcols_mut(off, mi).copy_from(spec.b[i].at(k));
            off += mi;
        }
        bk
    };
    per_stage(
        members.iter().all(|&i| spec.b[i].is_invariant()),
        spec.horizon,
        at,
    )
}

/// `at(0)` once when `invariant`, else `at(k)` for k = 0..horizon-1.
fn per_stage(
    invariant: bool,
    horizon: usize,
    at: impl Fn(usize) -> Mat<f64>,
) -> StageData<Mat<f64>> {
    if invariant {
        StageData::Invariant(at(0))
    } else {
        StageData::Varying((0..horizon).map(at).collect())
    }
}

/// The sum of matrices in the given order (a copy for one term, so a singleton is bit-identical).
fn sum_mats<'a>(mut terms: impl Iterator<Item = &'a Mat<f64>>) -> Mat<f64> {
    // Callers pass at least one term (coalitions are non-empty).
    let mut total = terms.next().map_or_else(|| Mat::zeros(0, 0), Mat::clone);
    for t in terms {
        total += t;
    }
    total
}

/// sum_i data_i\[k\], per stage when any term varies.
fn summed<'a>(
    terms: impl Iterator<Item = &'a StageData<Mat<f64>>> + Clone,
    horizon: usize,
) -> StageData<Mat<f64>> {
    let invariant = terms.clone().all(StageData::is_invariant);
    per_stage(invariant, horizon, |k| {
        sum_mats(terms.clone().map(|t| t.at(k)))
    })
}

/// R_CD\[k\]: block (j, j) = sum_{i in C} R_ij\[k\] for j in D (D's order), zero off the block
/// diagonal; `None` when no member of C weights any member of D's input. For D = C the terms with
/// i != j are replaced by their symmetric parts.
fn input_weight(
    spec: &GameSpec,
    members: &[usize],
    others: &[usize],
    own: bool,
) -> Option<StageData<Mat<f64>>> {
    let terms = |j: usize| {
        members
            .iter()
            .filter_map(move |&i| Some((i, spec.r[i][j].as_ref()?)))
    };
    if others.iter().all(|&j| terms(j).next().is_none()) {
        return None;
    }
    let dims: Vec<usize> = others.iter().map(|&j| spec.b[j].at(0).ncols()).collect();
    let m: usize = dims.iter().sum();
    let invariant = others
        .iter()
        .all(|&j| terms(j).all(|(_, rij)| rij.is_invariant()));
    Some(per_stage(invariant, spec.horizon, |k| {
        let mut w = Mat::zeros(m, m);
        let mut off = 0;
        for (&j, &mj) in others.iter().zip(&dims) {
            let mut block = w.as_mut().submatrix_mut(off, off, mj, mj);
            let mut first = true;
            for (i, rij) in terms(j) {
                let t = rij.at(k);
                let term = if own && i != j {
                    symmetric_part(t)
                } else {
                    t.clone()
                };
                if first {
                    block.copy_from(&term);
                    first = false;
                } else {
                    block += &term;
                }
            }
            off += mj;
        }
        w
    }))
}

/// (M + M^T)/2, or M itself when it is exactly symmetric.
fn symmetric_part(m: &Mat<f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |r, c| {
        let (a, b) = (m[(r, c)], m[(c, r)]);
        if a == b { a } else { 0.5 * a + 0.5 * b }
    })
}

/// The members' common reference (r_i\[k\], k = 0..N; zero for a member without one), `None` when
/// no member has a reference.
fn common_reference(
    game: &Game,
    coalition: usize,
    members: &[usize],
) -> Result<Option<StageData<Col<f64>>>, CoalitionError> {
    let Some((&first, rest)) = members.split_first() else {
        return Ok(None);
    };
    let r0 = game.reference(first);
    for &other in rest {
        let ro = game.reference(other);
        for stage in 0..r0.ncols() {
            for row in 0..r0.nrows() {
                if r0[(row, stage)] != ro[(row, stage)] {
                    return Err(CoalitionError::ReferencesDiffer {
                        coalition,
                        player: first,
                        other,
                        stage,
                        row,
                    });
                }
            }
        }
    }
    if !members.iter().any(|&i| game.has_reference(i)) {
        return Ok(None);
    }
    Ok(Some(StageData::Varying(
        (0..r0.ncols()).map(|k| r0.col(k).to_owned()).collect(),
    )))
}
