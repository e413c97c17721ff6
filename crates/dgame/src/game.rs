//! The game data: dynamics, costs and references, validated once at construction.

use faer::{Col, ColRef, Mat, MatMut, MatRef};

use crate::error::{BuildError, MatrixKind, MatrixName};
use crate::limits;

/// Data that is either the same at every stage (stored once) or given per stage.
///
/// `#[non_exhaustive]` like every public enum of the crate: a `match` outside dgame needs a
/// wildcard arm; [`StageData::at`] reads either form.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum StageData<T> {
    /// The same value at every stage k = 0..N-1.
    Invariant(T),
    /// One value per stage, `values[k]` for k = 0..N-1 (N+1 entries for references: k = 0..N).
    Varying(Vec<T>),
}

impl<T> StageData<T> {
    /// The value at stage `k` (the invariant value for every k). `k` must be in range for
    /// [`StageData::Varying`]; the [`Game`] checks the stage counts at construction.
    #[inline]
    pub fn at(&self, k: usize) -> &T {
        match self {
            StageData::Invariant(v) => v,
            StageData::Varying(v) => &v[k],
        }
    }

    /// True for [`StageData::Invariant`].
    pub fn is_invariant(&self) -> bool {
        matches!(self, StageData::Invariant(_))
    }

    pub(crate) fn values(&self) -> &[T] {
        match self {
            StageData::Invariant(v) => core::slice::from_ref(v),
            StageData::Varying(v) => v,
        }
    }
}

/// Unvalidated description of a game; turn it into a [`Game`] with [`Game::new`].
///
/// Players are indexed 0..P (the paper's players 1..P). With n the state size and m_i the input
/// sizes (taken from the columns of B_i):
///
/// - `a`: A\[k\], n x n, k = 0..N-1.
/// - `b[i]`: B_i\[k\], n x m_i.
/// - `c`: optional drift c\[k\], length n.
/// - `q[i]`: Q_i\[k\], n x n symmetric (Q_i\[0\] only adds a constant to the cost, since x\[0\] is given).
/// - `s[i]`: S_i, n x n symmetric.
/// - `r[i][j]`: R_ij\[k\], m_j x m_j; `r[i][i]` is required and symmetric; `None` off the diagonal means
///   zero. R_ij with i != j only enters player i's cost value, never the open-loop equilibrium.
/// - `references[i]`: optional r_i\[k\], length n, k = 0..N (`Varying` needs N+1 entries).
#[derive(Clone, Debug, PartialEq)]
pub struct GameSpec {
    /// Horizon N (number of stages).
    pub horizon: usize,
    /// A\[k\].
    pub a: StageData<Mat<f64>>,
    /// B_i\[k\], one per player.
    pub b: Vec<StageData<Mat<f64>>>,
    /// Optional drift c\[k\].
    pub c: Option<StageData<Col<f64>>>,
    /// Q_i\[k\], one per player.
    pub q: Vec<StageData<Mat<f64>>>,
    /// S_i, one per player.
    pub s: Vec<Mat<f64>>,
    /// R_ij\[k\], a P x P table; off-diagonal entries may be `None` (zero).
    pub r: Vec<Vec<Option<StageData<Mat<f64>>>>>,
    /// Optional references r_i\[k\], one entry per player (may be empty: no references).
    pub references: Vec<Option<StageData<Col<f64>>>>,
}

/// One value for every stage: `Mat` and `Col` convert into [`StageData::Invariant`].
impl<T> From<T> for StageData<T> {
    fn from(v: T) -> Self {
        StageData::Invariant(v)
    }
}

/// One value per stage: a `Vec` converts into [`StageData::Varying`].
impl<T> From<Vec<T>> for StageData<T> {
    fn from(v: Vec<T>) -> Self {
        StageData::Varying(v)
    }
}

impl GameSpec {
    /// A time-invariant game without drift or references, from six positional matrices (nothing
    /// stops Q and S from being swapped): use [`Game::builder`], which names every field.
    #[deprecated(note = "use `Game::builder` (named fields, references and drift)")]
    pub fn time_invariant(
        horizon: usize,
        a: Mat<f64>,
        b: Vec<Mat<f64>>,
        q: Vec<Mat<f64>>,
        s: Vec<Mat<f64>>,
        r: Vec<Vec<Option<Mat<f64>>>>,
    ) -> Self {
        Self {
            horizon,
            a: StageData::Invariant(a),
            b: b.into_iter().map(StageData::Invariant).collect(),
            c: None,
            q: q.into_iter().map(StageData::Invariant).collect(),
            s,
            r: r.into_iter()
                .map(|row| {
                    row.into_iter()
                        .map(|e| e.map(StageData::Invariant))
                        .collect()
                })
                .collect(),
            references: Vec::new(),
        }
    }
}

/// A validated N-player linear-quadratic difference game (see the crate docs for the math).
///
/// The per-matrix accessors (`a(k)`, `b_i(i, k)`, `q(i, k)`, ...) panic on an out-of-range player or
/// stage index, like slice indexing; every shape was checked at construction.
///
/// Time-invariant data is stored once. The input matrices are stored stacked,
/// B\[k\] = [B_1\[k\] | ... | B_P\[k\]] (n x sum m_i); when any B_i varies, every stage holds its stacked B\[k\].
/// References are stored densely (n x (N+1) per player, zero when absent) so that a receding-horizon
/// controller can overwrite them in place through [`Game::reference_mut`] without allocating.
#[derive(Clone, Debug)]
pub struct Game {
    n: usize,
    m: Vec<usize>,
    offsets: Vec<usize>,
    m_total: usize,
    horizon: usize,
    a: StageData<Mat<f64>>,
    b: StageData<Mat<f64>>,
    b_invariant: bool,
    /// A\[k\]^T and B\[k\]^T stored column-major: the recursion multiplies by them at every stage and
    /// faer's kernels are faster on contiguous columns than on transposed views.
    a_t: StageData<Mat<f64>>,
    b_t: StageData<Mat<f64>>,
    /// [B\[k\] | A\[k\] | c\[k\]] (c = 0 when absent): one product T [B | A | c] gives the stage matrix,
    /// the gain right-hand side and the drift term at once.
    bac: StageData<Mat<f64>>,
    c: Option<StageData<Col<f64>>>,
    q: Vec<StageData<Mat<f64>>>,
    s: Vec<Mat<f64>>,
    r: Vec<Vec<Option<StageData<Mat<f64>>>>>,
    refs: Vec<Mat<f64>>,
    has_refs: Vec<bool>,
}

fn check_mat(
    name: MatrixName,
    m: MatRef<'_, f64>,
    rows: usize,
    cols: usize,
) -> Result<(), BuildError> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(BuildError::Shape {
            matrix: name,
            expected_rows: rows,
            expected_cols: cols,
            rows: m.nrows(),
            cols: m.ncols(),
        });
    }
    for j in 0..cols {
        for i in 0..rows {
            if !m[(i, j)].is_finite() {
                return Err(BuildError::NonFinite {
                    matrix: name,
                    row: i,
                    col: j,
                });
            }
        }
    }
    Ok(())
}

/// Weights must be symmetric because the first-order conditions use M (not (M + M^T)/2); a relative
/// tolerance lets values that went through decimal text pass.
fn check_sym(name: MatrixName, m: MatRef<'_, f64>) -> Result<(), BuildError> {
    let mut asym = 0.0f64;
    let mut scale = 0.0f64;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            asym = asym.max((m[(i, j)] - m[(j, i)]).abs());
            scale = scale.max(m[(i, j)].abs());
        }
    }
    if asym > 1e-10 * scale.max(1.0) {
        return Err(BuildError::NotSymmetric {
            matrix: name,
            asymmetry: asym,
        });
    }
    Ok(())
}

fn check_stages<T>(name: MatrixName, d: &StageData<T>, expected: usize) -> Result<(), BuildError> {
    if let StageData::Varying(v) = d
        && v.len() != expected
    {
        return Err(BuildError::StageCount {
            matrix: name,
            expected,
            found: v.len(),
        });
    }
    Ok(())
}

fn stage_name(name: MatrixName, d_invariant: bool, k: usize) -> MatrixName {
    if d_invariant { name } else { name.stage(k) }
}

fn check_stage_mats(
    name: MatrixName,
    d: &StageData<Mat<f64>>,
    horizon: usize,
    rows: usize,
    cols: usize,
    symmetric: bool,
) -> Result<(), BuildError> {
    check_stages(name, d, horizon)?;
    for (k, m) in d.values().iter().enumerate() {
        let nm = stage_name(name, d.is_invariant(), k);
        check_mat(nm, m.as_ref(), rows, cols)?;
        if symmetric {
            check_sym(nm, m.as_ref())?;
        }
    }
    Ok(())
}

fn check_stage_cols(
    name: MatrixName,
    d: &StageData<Col<f64>>,
    stages: usize,
    n: usize,
) -> Result<(), BuildError> {
    check_stages(name, d, stages)?;
    for (k, c) in d.values().iter().enumerate() {
        check_mat(
            stage_name(name, d.is_invariant(), k),
            c.as_ref().as_mat(),
            n,
            1,
        )?;
    }
    Ok(())
}

impl Game {
    /// Validates `spec` (player counts, every shape, stage counts, finiteness, symmetry of Q_i, S_i,
    /// R_ii, and the size limits of [`crate::limits`], before anything of the horizon's size is
    /// allocated) and builds the game. Errors name the offending matrix, e.g. `B_2[7] is 26 x 3, expected
    /// 26 x 4`.
    pub fn new(spec: GameSpec) -> Result<Game, BuildError> {
        let GameSpec {
            horizon,
            a,
            b,
            c,
            q,
            s,
            r,
            references,
        } = spec;
        let np = b.len();
        if np == 0 {
            return Err(BuildError::NoPlayers);
        }
        if horizon == 0 {
            return Err(BuildError::ZeroHorizon);
        }
        // Limits first: nothing below may compute `horizon + 1` or allocate per stage before them.
        limits::check_horizon(horizon)?;
        limits::check(
            "number of players P",
            np,
            limits::MAX_PLAYERS,
            "MAX_PLAYERS",
        )?;
        let a_first = a.values().first().ok_or(BuildError::StageCount {
            matrix: MatrixName::new(MatrixKind::A),
            expected: horizon,
            found: 0,
        })?;
        let n = a_first.nrows();
        if n == 0 {
            return Err(BuildError::ZeroState);
        }
        limits::check(
            "state dimension n",
            n,
            limits::MAX_STATE_DIM,
            "MAX_STATE_DIM",
        )?;
        check_stage_mats(MatrixName::new(MatrixKind::A), &a, horizon, n, n, false)?;
        let count = |what, found| {
            if found != np {
                Err(BuildError::PlayerCount {
                    what,
                    expected: np,
                    found,
                })
            } else {
                Ok(())
            }
        };
        count("Q", q.len())?;
        count("S", s.len())?;
        count("R", r.len())?;
        if !references.is_empty() {
            count("r", references.len())?;
        }
        let mut m = Vec::with_capacity(np);
        for (i, bi) in b.iter().enumerate() {
            let name = MatrixName::new(MatrixKind::B).player(i);
            let first = bi.values().first().ok_or(BuildError::StageCount {
                matrix: name,
                expected: horizon,
                found: 0,
            })?;
            let mi = first.ncols();
            if mi == 0 {
                return Err(BuildError::NoInputs { player: i });
            }
            check_stage_mats(name, bi, horizon, n, mi, false)?;
            m.push(mi);
        }
        // Checked sum of the input sizes (each is bounded only by the caller's matrices).
        let m_total = m
            .iter()
            .try_fold(0usize, |acc, &mi| acc.checked_add(mi))
            .unwrap_or(usize::MAX);
        limits::check(
            "total input dimension sum m_i",
            m_total,
            limits::MAX_TOTAL_INPUTS,
            "MAX_TOTAL_INPUTS",
        )?;
        let varying = !a.is_invariant()
            || !b.iter().all(StageData::is_invariant)
            || c.as_ref().is_some_and(|c| !c.is_invariant());
        limits::check_stored_values(n, m_total, np, horizon, varying, false)?;
        for i in 0..np {
            check_stage_mats(
                MatrixName::new(MatrixKind::Q).player(i),
                &q[i],
                horizon,
                n,
                n,
                true,
            )?;
            let sname = MatrixName::new(MatrixKind::S).player(i);
            check_mat(sname, s[i].as_ref(), n, n)?;
            check_sym(sname, s[i].as_ref())?;
            if r[i].len() != np {
                return Err(BuildError::PlayerCount {
                    what: "R row",
                    expected: np,
                    found: r[i].len(),
                });
            }
            for j in 0..np {
                let name = MatrixName::new(MatrixKind::R).pair(i, j);
                match &r[i][j] {
                    Some(rij) => check_stage_mats(name, rij, horizon, m[j], m[j], i == j)?,
                    None if i == j => return Err(BuildError::MissingOwnWeight { player: i }),
                    None => {}
                }
            }
        }
        if let Some(c) = &c {
            check_stage_cols(MatrixName::new(MatrixKind::C), c, horizon, n)?;
        }
        let mut refs = Vec::with_capacity(np);
        let mut has_refs = vec![false; np];
        for i in 0..np {
            let mut dense = Mat::zeros(n, horizon + 1);
            if let Some(Some(ri)) = references.get(i) {
                check_stage_cols(
                    MatrixName::new(MatrixKind::Reference).player(i),
                    ri,
                    horizon + 1,
                    n,
                )?;
                for k in 0..=horizon {
                    dense.col_mut(k).copy_from(ri.at(k));
                }
                has_refs[i] = true;
            }
            refs.push(dense);
        }
        let mut offsets = Vec::with_capacity(np);
        let mut next = 0;
        for &mi in &m {
            offsets.push(next);
            next += mi;
        }
        let b_invariant = b.iter().all(StageData::is_invariant);
        let stack = |k: usize| {
            let mut bk = Mat::zeros(n, m_total);
            for i in 0..np {
                bk.as_mut()
                    .subcols_mut(offsets[i], m[i])
                    .copy_from(b[i].at(k));
            }
            bk
        };
        let b_stacked = if b_invariant {
            StageData::Invariant(stack(0))
        } else {
            StageData::Varying((0..horizon).map(stack).collect())
        };
        let transpose = |d: &StageData<Mat<f64>>| match d {
            StageData::Invariant(m) => StageData::Invariant(m.transpose().to_owned()),
            StageData::Varying(v) => {
                StageData::Varying(v.iter().map(|m| m.transpose().to_owned()).collect())
            }
        };
        let a_t = transpose(&a);
        let b_t = transpose(&b_stacked);
        let all_invariant =
            a.is_invariant() && b_invariant && c.as_ref().is_none_or(StageData::is_invariant);
        let bac_at = |k: usize| {
            let mut m = Mat::zeros(n, m_total + n + 1);
            m.as_mut()
                .subcols_mut(0, m_total)
                .copy_from(b_stacked.at(k));
            m.as_mut().subcols_mut(m_total, n).copy_from(a.at(k));
            if let Some(c) = &c {
                m.as_mut().col_mut(m_total + n).copy_from(c.at(k));
            }
            m
        };
        let bac = if all_invariant {
            StageData::Invariant(bac_at(0))
        } else {
            StageData::Varying((0..horizon).map(bac_at).collect())
        };
        Ok(Game {
            bac,
            a_t,
            b_t,
            n,
            m,
            offsets,
            m_total,
            horizon,
            a,
            b: b_stacked,
            b_invariant,
            c,
            q,
            s,
            r,
            refs,
            has_refs,
        })
    }

    /// Replaces stage `k`'s dynamics in place: A\[k\] (n x n), the stacked
    /// B\[k\] = \[B_1\[k\] | ... | B_P\[k\]\] (n x sum m_i) and, in a game with a drift, c\[k\]
    /// (`c` must be given exactly when the game has one). Allocation-free: a receding-horizon
    /// controller of a time-varying model shifts its window with it instead of building a new game.
    ///
    /// The game must store its dynamics per stage: built with [`StageData::Varying`] A, B_i (and
    /// c), even if the values were equal at first.
    ///
    /// # Errors
    /// [`BuildError::StageUpdate`] for a stage out of range, dynamics stored once for every stage
    /// or a drift mismatch; [`BuildError::Shape`], [`BuildError::NonFinite`] for bad matrices
    /// (named with the stage). Nothing is changed on an error.
    pub fn set_stage_dynamics(
        &mut self,
        k: usize,
        a: MatRef<'_, f64>,
        b: MatRef<'_, f64>,
        c: Option<ColRef<'_, f64>>,
    ) -> Result<(), BuildError> {
        let update = |reason| BuildError::StageUpdate { stage: k, reason };
        if k >= self.horizon {
            return Err(update("the stage is not below the horizon"));
        }
        if self.a.is_invariant() || self.b.is_invariant() || self.bac.is_invariant() {
            return Err(update(
                "the game stores A and B once for every stage (build it with StageData::Varying)",
            ));
        }
        match (&self.c, c) {
            (Some(StageData::Invariant(_)), Some(_)) => {
                return Err(update(
                    "the game stores c once for every stage (build it with StageData::Varying)",
                ));
            }
            (None, Some(_)) => return Err(update("the game has no drift c")),
            (Some(_), None) => return Err(update("the game has a drift: give c[k]")),
            _ => {}
        }
        let (n, mt) = (self.n, self.m_total);
        check_mat(MatrixName::new(MatrixKind::A).stage(k), a, n, n)?;
        check_mat(MatrixName::new(MatrixKind::B).stage(k), b, n, mt)?;
        if let Some(c) = c {
            let name = MatrixName::new(MatrixKind::C).stage(k);
            if c.nrows() != n {
                return Err(BuildError::Shape {
                    matrix: name,
                    expected_rows: n,
                    expected_cols: 1,
                    rows: c.nrows(),
                    cols: 1,
                });
            }
            if let Some(i) = (0..n).find(|&i| !c[i].is_finite()) {
                return Err(BuildError::NonFinite {
                    matrix: name,
                    row: i,
                    col: 0,
                });
            }
        }
        // Every copy the recursion reads: A, A^T, B, B^T and [B | A | c].
        if let (
            StageData::Varying(av),
            StageData::Varying(atv),
            StageData::Varying(bv),
            StageData::Varying(btv),
            StageData::Varying(bacv),
        ) = (
            &mut self.a,
            &mut self.a_t,
            &mut self.b,
            &mut self.b_t,
            &mut self.bac,
        ) {
            av[k].copy_from(a);
            atv[k].copy_from(a.transpose());
            bv[k].copy_from(b);
            btv[k].copy_from(b.transpose());
            let bac = &mut bacv[k];
            bac.as_mut().subcols_mut(0, mt).copy_from(b);
            bac.as_mut().subcols_mut(mt, n).copy_from(a);
            if let (Some(c), Some(StageData::Varying(cv))) = (c, &mut self.c) {
                cv[k].copy_from(c);
                bac.as_mut().col_mut(mt + n).copy_from(c);
            }
        }
        Ok(())
    }

    /// True when the game keeps its stacked data per stage (A, a B_i or c varies); used for
    /// [`crate::limits::stored_values`].
    pub(crate) fn stores_per_stage(&self) -> bool {
        !self.bac.is_invariant()
    }
    /// State dimension n.
    pub fn state_dim(&self) -> usize {
        self.n
    }
    /// Number of players P.
    pub fn players(&self) -> usize {
        self.m.len()
    }
    /// Input sizes m_i.
    pub fn input_dims(&self) -> &[usize] {
        &self.m
    }
    /// Offset of player i's input in the stacked input u = (u_1, ..., u_P).
    pub fn input_offsets(&self) -> &[usize] {
        &self.offsets
    }
    /// Total input size sum m_i.
    pub fn total_inputs(&self) -> usize {
        self.m_total
    }
    /// Horizon N.
    pub fn horizon(&self) -> usize {
        self.horizon
    }
    /// True when A, every B_i, Q_i, R_ij and c are time-invariant (references may still vary).
    pub fn is_time_invariant(&self) -> bool {
        self.a.is_invariant()
            && self.b_invariant
            && self.q.iter().all(StageData::is_invariant)
            && self
                .r
                .iter()
                .flatten()
                .flatten()
                .all(StageData::is_invariant)
            && self.c.as_ref().is_none_or(StageData::is_invariant)
    }
    /// A\[k\].
    #[inline]
    pub fn a(&self, k: usize) -> MatRef<'_, f64> {
        self.a.at(k).as_ref()
    }
    /// A\[k\]^T (stored column-major).
    #[inline]
    pub(crate) fn a_transpose(&self, k: usize) -> MatRef<'_, f64> {
        self.a_t.at(k).as_ref()
    }
    /// B\[k\]^T = [B_1\[k\]^T; ...; B_P\[k\]^T] (stored column-major).
    #[inline]
    pub(crate) fn b_transpose(&self, k: usize) -> MatRef<'_, f64> {
        self.b_t.at(k).as_ref()
    }
    /// [B\[k\] | A\[k\] | c\[k\]] (n x (sum m_i + n + 1), c = 0 without drift).
    #[inline]
    pub(crate) fn bac(&self, k: usize) -> MatRef<'_, f64> {
        self.bac.at(k).as_ref()
    }
    /// Stacked B\[k\] = [B_1\[k\] | ... | B_P\[k\]].
    #[inline]
    pub fn b(&self, k: usize) -> MatRef<'_, f64> {
        self.b.at(k).as_ref()
    }
    /// B_i\[k\].
    #[inline]
    pub fn b_i(&self, i: usize, k: usize) -> MatRef<'_, f64> {
        self.b(k).subcols(self.offsets[i], self.m[i])
    }
    /// c\[k\], if the game has a drift.
    #[inline]
    pub fn c(&self, k: usize) -> Option<ColRef<'_, f64>> {
        self.c.as_ref().map(|c| c.at(k).as_ref())
    }
    /// True when the game has a drift c.
    pub fn has_drift(&self) -> bool {
        self.c.is_some()
    }
    /// Q_i\[k\].
    #[inline]
    pub fn q(&self, i: usize, k: usize) -> MatRef<'_, f64> {
        self.q[i].at(k).as_ref()
    }
    /// S_i.
    #[inline]
    pub fn s(&self, i: usize) -> MatRef<'_, f64> {
        self.s[i].as_ref()
    }
    /// R_ij\[k\] (`None`: zero).
    #[inline]
    pub fn r(&self, i: usize, j: usize, k: usize) -> Option<MatRef<'_, f64>> {
        self.r[i][j].as_ref().map(|d| d.at(k).as_ref())
    }
    /// Player i's references r_i\[k\] as the columns k = 0..N of an n x (N+1) matrix (zero when the
    /// player has none).
    pub fn reference(&self, i: usize) -> MatRef<'_, f64> {
        self.refs[i].as_ref()
    }
    /// True when player i has a (possibly zero) reference.
    pub fn has_reference(&self, i: usize) -> bool {
        self.has_refs[i]
    }
    /// Writable references of player i (n x (N+1), column k = r_i\[k\]); marks the player as having a
    /// reference. Allocation-free, for receding-horizon use. The caller must write finite values.
    pub fn reference_mut(&mut self, i: usize) -> Result<MatMut<'_, f64>, BuildError> {
        if i >= self.players() {
            return Err(BuildError::PlayerIndex {
                player: i,
                players: self.players(),
            });
        }
        self.has_refs[i] = true;
        Ok(self.refs[i].as_mut())
    }
    /// Checks that every reference written through [`Game::reference_mut`] is finite.
    pub fn check_references(&self) -> Result<(), BuildError> {
        for (i, r) in self.refs.iter().enumerate() {
            if !self.has_refs[i] {
                continue;
            }
            for k in 0..r.ncols() {
                for j in 0..r.nrows() {
                    if !r[(j, k)].is_finite() {
                        return Err(BuildError::NonFinite {
                            matrix: MatrixName::new(MatrixKind::Reference).player(i).stage(k),
                            row: j,
                            col: 0,
                        });
                    }
                }
            }
        }
        Ok(())
    }
    /// Removes every reference (sets r_i = 0 and marks the players as having none).
    pub fn clear_references(&mut self) {
        for (r, h) in self.refs.iter_mut().zip(self.has_refs.iter_mut()) {
            r.fill(0.0);
            *h = false;
        }
    }
    /// True when the game has a drift or any reference (so the equilibrium has affine terms).
    pub fn is_affine(&self) -> bool {
        self.c.is_some() || self.has_refs.iter().any(|&h| h)
    }
    /// Returns the (unvalidated) description this game was built from, with references expanded
    /// per stage. Used for serialization.
    pub fn to_spec(&self) -> GameSpec {
        let np = self.players();
        let b = (0..np)
            .map(|i| {
                if self.b_invariant {
                    StageData::Invariant(self.b_i(i, 0).to_owned())
                } else {
                    StageData::Varying(
                        (0..self.horizon)
                            .map(|k| self.b_i(i, k).to_owned())
                            .collect(),
                    )
                }
            })
            .collect();
        let references = (0..np)
            .map(|i| {
                self.has_refs[i].then(|| {
                    StageData::Varying(
                        (0..=self.horizon)
                            .map(|k| self.refs[i].col(k).to_owned())
                            .collect(),
                    )
                })
            })
            .collect();
        GameSpec {
            horizon: self.horizon,
            a: self.a.clone(),
            b,
            c: self.c.clone(),
            q: self.q.clone(),
            s: self.s.clone(),
            r: self.r.clone(),
            references,
        }
    }
}
