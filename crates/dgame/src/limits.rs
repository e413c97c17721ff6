//! Size limits of a game, checked by [`crate::Game::new`] (and so by the JSON path,
//! [`crate::json::GameFile::to_game`]) and by [`crate::Solver::new`] before anything of the game's
//! size is allocated.
//!
//! They are far above any real use (the paper's game is N = 100, n = 26, P = 2, sum m_i = 8, about
//! 0.26 million stored values) and low enough that an absurd size (a horizon near `u64::MAX`, or
//! 1e9 stages) is an error naming the value and the limit instead of an integer overflow or an
//! aborted allocation. Every size computed from them uses checked arithmetic.

use crate::error::BuildError;

/// Largest horizon N (number of stages).
pub const MAX_HORIZON: usize = 1_000_000;

/// Largest state dimension n.
pub const MAX_STATE_DIM: usize = 4096;

/// Largest total input dimension sum m_i (the size M of every stage system).
pub const MAX_TOTAL_INPUTS: usize = 4096;

/// Largest number of players P.
pub const MAX_PLAYERS: usize = 64;

/// Largest number of f64 values the game's per-stage data and the solver's buffers may hold
/// together ([`stored_values`]): 2^28 values, 2 GiB. A decoupled solve adds the sub-games' buffers,
/// which are at most as large again.
pub const MAX_STORED_VALUES: usize = 1 << 28;

/// Number of f64 values that [`crate::Game::new`] and [`crate::Solver::new`] allocate for a game
/// with `n` states, `m_total` stacked inputs, `players` players and horizon `horizon`:
/// `varying` when A, a B_i or c is given per stage (the game then keeps stacked copies per stage),
/// `compute_psi` for [`crate::SolverSettings::compute_psi`]. `None` when the count overflows `usize`.
pub fn stored_values(
    n: usize,
    m_total: usize,
    players: usize,
    horizon: usize,
    varying: bool,
    compute_psi: bool,
) -> Option<usize> {
    let (m, p) = (m_total, players);
    let add = |a: usize, b: usize| a.checked_add(b);
    let mul = |a: usize, b: usize| a.checked_mul(b);
    let n1 = add(n, 1)?;
    let nn = mul(n, n)?;
    // Per stage k = 0..N (N + 1 stages bound every per-stage buffer from above).
    let mut per_stage = mul(m, n1)?; // [H | h]
    per_stage = add(per_stage, mul(p, nn)?)?; // P_i
    per_stage = add(per_stage, mul(p, n)?)?; // alpha_i
    per_stage = add(per_stage, mul(n, n1)?)?; // [Phi | d]
    per_stage = add(per_stage, mul(m, m)?)?; // K^{-1}
    per_stage = add(per_stage, add(n, m)?)?; // x, u
    per_stage = add(per_stage, mul(p, n)?)?; // references r_i
    per_stage = add(per_stage, 8)?; // conditioning and norms
    if compute_psi {
        per_stage = add(per_stage, nn)?;
    }
    if varying {
        // Stacked B and B^T, A^T, [B | A | c].
        let bac = mul(n, add(add(m, n)?, 1)?)?;
        per_stage = add(per_stage, add(add(mul(2, mul(n, m)?)?, nn)?, bac)?)?;
    }
    let stages = add(horizon, 1)?;
    // Work buffers (independent of N): T, [T B | T A | T c], LU, Y, Z, L_i and B_i^T Q_i.
    let nm = add(n, m)?;
    let mut work = mul(m, n)?;
    work = add(work, mul(m, add(nm, 1)?)?)?;
    work = add(work, mul(m, m)?)?;
    work = add(work, mul(mul(p, n)?, n1)?)?;
    work = add(work, mul(nm, n)?)?;
    work = add(work, mul(mul(p, nm)?, n)?)?;
    work = add(work, mul(m, n)?)?;
    add(mul(stages, per_stage)?, work)
}

/// Checks one size against its limit.
pub(crate) fn check(
    what: &'static str,
    value: usize,
    limit: usize,
    constant: &'static str,
) -> Result<(), BuildError> {
    if value > limit {
        return Err(BuildError::TooLarge {
            what,
            value,
            limit,
            constant,
        });
    }
    Ok(())
}

/// Checks the horizon against [`MAX_HORIZON`].
pub(crate) fn check_horizon(horizon: usize) -> Result<(), BuildError> {
    check("horizon N", horizon, MAX_HORIZON, "MAX_HORIZON")
}

/// Checks [`stored_values`] against [`MAX_STORED_VALUES`] (after the single sizes were checked).
pub(crate) fn check_stored_values(
    n: usize,
    m_total: usize,
    players: usize,
    horizon: usize,
    varying: bool,
    compute_psi: bool,
) -> Result<(), BuildError> {
    let values = stored_values(n, m_total, players, horizon, varying, compute_psi);
    match values {
        Some(v) if v <= MAX_STORED_VALUES => Ok(()),
        _ => Err(BuildError::TooManyValues {
            values,
            limit: MAX_STORED_VALUES,
            horizon,
            n,
            m_total,
            players,
        }),
    }
}
