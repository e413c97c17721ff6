//! The backward recursion (gains, cost-to-go matrices, feedforward terms), the forward pass for a
//! given x\[0\], and the receding-horizon first-stage law.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::matmul::matmul;
use faer::reborrow::{IntoConst, Reborrow, ReborrowMut};
use faer::{Accum, ColRef, Mat, MatMut, MatRef, Par, unzip, zip};

use crate::decouple::{Block, Decoupled};
use crate::error::{DgameError, EquilibriumQuantity, MatrixKind, MatrixName, Players};
use crate::game::Game;
use crate::stage::{self, StageConditioning, StageNorms, StageTolerances};

/// Typed, validated solver settings.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct SolverSettings {
    /// A stage system whose smallest/largest |LU pivot| is at or below this is rejected
    /// ([`DgameError::SingularStage`]). Default 1e-14. Must be in [0, 1).
    pub pivot_tolerance: f64,
    /// A stage system whose reciprocal 1-norm condition number 1 / (||K||_1 ||K^{-1}||_1) is at or
    /// below this is rejected.
    /// Default 1e-12. Must be in [0, 1).
    pub rcond_tolerance: f64,
    /// Also compute psi\[k\] (n x n each, 2 n^3 flops per stage). Default false: the gains, the
    /// equilibrium and the first-stage law do not need it.
    pub compute_psi: bool,
    /// faer parallelism for the dense kernels. Default `Par::Seq` (the matrices are small).
    pub par: Par,
    /// Solve a game that splits exactly into independent sub-games (block-diagonal A, B, Q_i, S_i,
    /// R_ii after a permutation; see [`crate::decouple`]) one sub-game at a time. Same equilibrium
    /// up to rounding, same conditioning checks; default true. [`Solver::blocks`] shows the split.
    pub decouple: bool,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            pivot_tolerance: 1e-14,
            rcond_tolerance: 1e-12,
            compute_psi: false,
            par: Par::Seq,
            decouple: true,
        }
    }
}

impl SolverSettings {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), DgameError> {
        for (field, value) in [
            ("pivot_tolerance", self.pivot_tolerance),
            ("rcond_tolerance", self.rcond_tolerance),
        ] {
            if !(value.is_finite() && (0.0..1.0).contains(&value)) {
                return Err(DgameError::InvalidSetting {
                    field,
                    value,
                    reason: "must be finite and in [0, 1)",
                });
            }
        }
        Ok(())
    }
}

/// Conditioning diagnostics of the last solve.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Diagnostics {
    /// Smallest pivot ratio over all stages, and its stage.
    pub min_pivot_ratio: f64,
    /// Stage with the smallest pivot ratio.
    pub min_pivot_stage: usize,
    /// Smallest reciprocal 1-norm condition number over all stages.
    pub min_rcond: f64,
    /// Stage with the smallest reciprocal condition number.
    pub min_rcond_stage: usize,
}

impl Diagnostics {
    /// Before any stage: infinite ratios (so that the first stage recorded sets them).
    pub(crate) fn none() -> Self {
        Self {
            min_pivot_ratio: f64::INFINITY,
            min_pivot_stage: 0,
            min_rcond: f64::INFINITY,
            min_rcond_stage: 0,
        }
    }
    /// Takes stage k's conditioning into the minima.
    pub(crate) fn record(&mut self, k: usize, cond: StageConditioning) {
        if cond.pivot_ratio < self.min_pivot_ratio {
            self.min_pivot_ratio = cond.pivot_ratio;
            self.min_pivot_stage = k;
        }
        if cond.rcond < self.min_rcond {
            self.min_rcond = cond.rcond;
            self.min_rcond_stage = k;
        }
    }
}

/// The result of the backward recursion: everything that does not depend on x\[0\].
///
/// With u\[k\] = (u_1\[k\], ..., u_P\[k\]) the stacked input, the open-loop Nash equilibrium satisfies
/// u\[k\] = -H\[k\] x\[k\] - h\[k\] along the equilibrium trajectory, x\[k+1\] = Phi\[k\] x\[k\] + d\[k\], with
/// Phi\[k\] = A\[k\] - B\[k\] H\[k\] and d\[k\] = c\[k\] - B\[k\] h\[k\]. Without affine terms x\[k\] = psi\[k\] x\[0\] and
/// u_i\[k\] = -H_i\[k\] psi\[k\] x\[0\] (the paper's form). P_i\[k\] is *not* symmetric in general.
///
/// Player indices i are 0-based; the accessors panic on an out-of-range player or stage index,
/// like slice indexing.
#[derive(Clone, Debug)]
pub struct Solution {
    n: usize,
    horizon: usize,
    offsets: Vec<usize>,
    dims: Vec<usize>,
    /// [H\[k\] | h\[k\]], M x (n+1).
    pub(crate) gains: Vec<Mat<f64>>,
    /// [P_1\[k\]; ...; P_P\[k\]] ((P n) x n), k = 0..N: stacked so that P_i\[k+1\] [Phi | d] is one
    /// product for all players.
    pub(crate) p: Vec<Mat<f64>>,
    /// alpha_i\[k\] (costate offset lambda_i\[k\] = P_i\[k\] x\[k\] + alpha_i\[k\]), n x (N+1) per player.
    pub(crate) alpha: Vec<Mat<f64>>,
    /// [Phi\[k\] | d\[k\]], n x (n+1).
    pub(crate) phi: Vec<Mat<f64>>,
    pub(crate) psi: Vec<Mat<f64>>,
    /// K\[k\]^{-1} (M x M): h\[k\] for new references is one product (see
    /// [`Solver::update_feedforward`]).
    pub(crate) kinv: Vec<Mat<f64>>,
    pub(crate) conditioning: Vec<StageConditioning>,
    /// Pivot extremes and 1-norms of K\[k\], from which a decoupled solve forms the full conditioning.
    pub(crate) norms: Vec<StageNorms>,
    pub(crate) diagnostics: Diagnostics,
}

impl Solution {
    /// Number of players.
    pub fn players(&self) -> usize {
        self.dims.len()
    }
    /// Horizon N.
    pub fn horizon(&self) -> usize {
        self.horizon
    }
    /// State dimension n.
    pub fn state_dim(&self) -> usize {
        self.n
    }
    /// H_i\[k\] (m_i x n), the paper's H_ui\[k\].
    pub fn gain(&self, i: usize, k: usize) -> MatRef<'_, f64> {
        self.gains[k]
            .as_ref()
            .submatrix(self.offsets[i], 0, self.dims[i], self.n)
    }
    /// Stacked H\[k\] = [H_1\[k\]; ...; H_P\[k\]] (sum m_i x n).
    pub fn gain_stacked(&self, k: usize) -> MatRef<'_, f64> {
        self.gains[k].as_ref().subcols(0, self.n)
    }
    /// Feedforward h_i\[k\] (m_i): u_i\[k\] = -H_i\[k\] x\[k\] - h_i\[k\]. Zero without drift and references.
    pub fn feedforward(&self, i: usize, k: usize) -> ColRef<'_, f64> {
        self.gains[k]
            .col(self.n)
            .subrows(self.offsets[i], self.dims[i])
    }
    /// Stacked feedforward h\[k\].
    pub fn feedforward_stacked(&self, k: usize) -> ColRef<'_, f64> {
        self.gains[k].col(self.n)
    }
    /// Cost-to-go matrix P_i\[k\], k = 0..N (P_i\[N\] = S_i). Not symmetric in general.
    pub fn cost_to_go(&self, i: usize, k: usize) -> MatRef<'_, f64> {
        self.p[k].as_ref().subrows(i * self.n, self.n)
    }
    /// Costate offset alpha_i\[k\], k = 0..N: lambda_i\[k\] = P_i\[k\] x\[k\] + alpha_i\[k\].
    pub fn costate_offset(&self, i: usize, k: usize) -> ColRef<'_, f64> {
        self.alpha[i].col(k)
    }
    /// Closed-loop transition Phi\[k\] = A\[k\] - sum_j B_j\[k\] H_j\[k\].
    pub fn transition(&self, k: usize) -> MatRef<'_, f64> {
        self.phi[k].as_ref().subcols(0, self.n)
    }
    /// Closed-loop offset d\[k\] = c\[k\] - sum_j B_j\[k\] h_j\[k\].
    pub fn transition_offset(&self, k: usize) -> ColRef<'_, f64> {
        self.phi[k].col(self.n)
    }
    /// psi\[k\] (k = 0..N, psi\[0\] = I, psi\[k+1\] = Phi\[k\] psi\[k\]) when
    /// [`SolverSettings::compute_psi`] was set.
    pub fn psi(&self, k: usize) -> Option<MatRef<'_, f64>> {
        self.psi.get(k).map(Mat::as_ref)
    }
    /// Conditioning of stage k's system.
    pub fn stage_conditioning(&self, k: usize) -> StageConditioning {
        self.conditioning[k]
    }
    /// Worst conditioning over the horizon.
    pub fn diagnostics(&self) -> Diagnostics {
        self.diagnostics
    }
}

/// The equilibrium for one x\[0\]: inputs, trajectory and costs. [`Equilibrium::input`] panics on an
/// out-of-range player index.
#[derive(Clone, Debug)]
pub struct Equilibrium {
    offsets: Vec<usize>,
    dims: Vec<usize>,
    x: Mat<f64>,
    u: Mat<f64>,
    costs: Vec<f64>,
}

impl Equilibrium {
    /// States x\[k\], k = 0..N, as the columns of an n x (N+1) matrix.
    pub fn states(&self) -> MatRef<'_, f64> {
        self.x.as_ref()
    }
    /// Stacked inputs u\[k\], k = 0..N-1, as the columns of a (sum m_i) x N matrix.
    pub fn inputs(&self) -> MatRef<'_, f64> {
        self.u.as_ref()
    }
    /// Player i's inputs u_i\[k\] as the columns of an m_i x N matrix.
    pub fn input(&self, i: usize) -> MatRef<'_, f64> {
        self.u.as_ref().subrows(self.offsets[i], self.dims[i])
    }
    /// The costs Gamma_i (with the 1/2 factors of the paper).
    pub fn costs(&self) -> &[f64] {
        &self.costs
    }
}

/// Owns a [`Game`] and every buffer of the recursion: after [`Solver::new`], [`Solver::solve`],
/// [`Solver::update_feedforward`], [`Solver::equilibrium`] and [`Solver::first_stage_input`] do not
/// allocate.
pub struct Solver {
    game: Game,
    settings: SolverSettings,
    sol: Solution,
    eq: Equilibrium,
    solved: bool,
    /// The groups solved independently (one group holding everything: the dense recursion).
    blocks: Vec<Block>,
    /// The sub-game solvers when the game decouples into two or more groups.
    decoupled: Option<Box<Decoupled>>,
    // Work buffers.
    t: Mat<f64>,
    /// For time-invariant A, B_i, Q_i: per player L_i = [A^T; (A B_i)^T] ((n + m_i) x n) and
    /// B_i^T Q_i (m_i x n). Since B_i^T P_i\[k\] = B_i^T Q_i + (A B_i)^T Y_i, the one product
    /// L_i Y_i gives both P_i\[k\] - Q_i and next stage's T_i (empty for time-varying or
    /// decoupled games).
    fused_l: Vec<Mat<f64>>,
    fused_bq: Vec<Mat<f64>>,
    /// L_i Y_i, (n + max m_i) x n.
    z: Mat<f64>,
    /// [T B | T A | T c], then K (first M columns, plus R_ii) and the right-hand side.
    tk: Mat<f64>,
    /// LU factors of K (overwritten every stage) and their row permutation.
    lu: Mat<f64>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    y: Mat<f64>,
    vx: Mat<f64>,
    vu: Mat<f64>,
    mem: MemBuffer,
}

impl core::fmt::Debug for Solver {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Solver")
            .field("game", &self.game)
            .field("settings", &self.settings)
            .field("solved", &self.solved)
            .finish_non_exhaustive()
    }
}

/// Stack memory the solver needs for a game with `n` states and `m_total` stacked inputs (only the
/// M x M stage LU uses it, so `n` does not matter any more; kept so that callers need not change).
pub fn solver_scratch(_n: usize, m_total: usize, par: Par) -> StackReq {
    stage::stage_scratch(m_total, par)
}

/// Floating-point operations of one [`Solver::solve`] (gains and feedforward, without psi), counting a
/// multiply-add as 2 flops: per stage 2 n^2 M (T_i = B_i^T P_i, all i) + 2 n M^2 (K) + 2 M n^2 (F)
/// + (2/3) M^3 (LU) + 2 M^3 (K^{-1} from the LU factors) + 2 M^2 (n+1) ([H | h] = K^{-1} [F | f])
/// + 2 n M (n+1) (Phi) + P * 4 n^2 (n+1) (P_i and alpha_i).
pub fn solve_flops(n: usize, m_total: usize, players: usize, horizon: usize) -> f64 {
    let (n, m, p) = (n as f64, m_total as f64, players as f64);
    let per_stage = 2.0 * n * n * m
        + 2.0 * n * m * m
        + 2.0 * m * n * n
        + 2.0 / 3.0 * m * m * m
        + 2.0 * m * m * m
        + 2.0 * m * m * (n + 1.0)
        + 2.0 * n * m * (n + 1.0)
        + p * 4.0 * n * n * (n + 1.0);
    per_stage * horizon as f64
}

impl Solver {
    /// Allocates every buffer for `game` and validates `settings`.
    pub fn new(game: Game, settings: SolverSettings) -> Result<Solver, DgameError> {
        settings.validate()?;
        let n = game.state_dim();
        let mt = game.total_inputs();
        let np = game.players();
        let nh = game.horizon();
        // `Game::new` checked the sizes without psi; psi adds (N+1) n^2 values.
        crate::limits::check_stored_values(
            n,
            mt,
            np,
            nh,
            game.stores_per_stage(),
            settings.compute_psi,
        )?;
        let sol = Solution {
            n,
            horizon: nh,
            offsets: game.input_offsets().to_vec(),
            dims: game.input_dims().to_vec(),
            gains: (0..nh).map(|_| Mat::zeros(mt, n + 1)).collect(),
            p: (0..=nh).map(|_| Mat::zeros(np * n, n)).collect(),
            alpha: (0..np).map(|_| Mat::zeros(n, nh + 1)).collect(),
            phi: (0..nh).map(|_| Mat::zeros(n, n + 1)).collect(),
            psi: if settings.compute_psi {
                (0..=nh).map(|_| Mat::zeros(n, n)).collect()
            } else {
                Vec::new()
            },
            kinv: (0..nh).map(|_| Mat::zeros(mt, mt)).collect(),
            conditioning: vec![
                StageConditioning {
                    pivot_ratio: 0.0,
                    rcond: 0.0
                };
                nh
            ],
            norms: vec![StageNorms::default(); nh],
            diagnostics: Diagnostics {
                min_pivot_ratio: 0.0,
                min_pivot_stage: 0,
                min_rcond: 0.0,
                min_rcond_stage: 0,
            },
        };
        let eq = Equilibrium {
            offsets: game.input_offsets().to_vec(),
            dims: game.input_dims().to_vec(),
            x: Mat::zeros(n, nh + 1),
            u: Mat::zeros(mt, nh),
            costs: vec![0.0; np],
        };
        let decoupled = if settings.decouple {
            Decoupled::new(&game, &settings)?.map(Box::new)
        } else {
            None
        };
        let blocks = match &decoupled {
            Some(d) => d.blocks().cloned().collect(),
            None => vec![Block {
                states: (0..n).collect(),
                inputs: (0..mt).collect(),
            }],
        };
        // The dense recursion's work buffers; empty when the sub-game solvers do the work.
        let (dn, dm, dp) = if decoupled.is_none() {
            (n, mt, np)
        } else {
            (0, 0, 0)
        };
        let mem = MemBuffer::new(solver_scratch(dn, dm, settings.par));
        let (mut fused_l, mut fused_bq) = (Vec::new(), Vec::new());
        if game.is_time_invariant() && decoupled.is_none() {
            let at = game.a_transpose(0);
            for i in 0..np {
                let (off, mi) = (game.input_offsets()[i], game.input_dims()[i]);
                let bt_i = game.b_transpose(0).subrows(off, mi);
                let mut l = Mat::zeros(n + mi, n);
                l.as_mut().subrows_mut(0, n).copy_from(at);
                // (A B_i)^T = B_i^T A^T.
                matmul(
                    l.as_mut().subrows_mut(n, mi),
                    Accum::Replace,
                    bt_i,
                    at,
                    1.0,
                    Par::Seq,
                );
                let mut bq = Mat::zeros(mi, n);
                matmul(
                    bq.as_mut(),
                    Accum::Replace,
                    bt_i,
                    game.q(i, 0),
                    1.0,
                    Par::Seq,
                );
                fused_l.push(l);
                fused_bq.push(bq);
            }
        }
        let m_max = game.input_dims().iter().copied().max().unwrap_or(0);
        Ok(Solver {
            blocks,
            decoupled,
            t: Mat::zeros(dm, dn),
            fused_l,
            fused_bq,
            z: Mat::zeros(dn + m_max, dn),
            tk: Mat::zeros(dm, dm + dn + 1),
            lu: Mat::zeros(dm, dm),
            perm: vec![0; dm],
            perm_inv: vec![0; dm],
            y: Mat::zeros(dp * dn, dn + 1),
            vx: Mat::zeros(n, 2),
            vu: Mat::zeros(mt, 2),
            game,
            settings,
            sol,
            eq,
            solved: false,
            mem,
        })
    }

    /// The game.
    pub fn game(&self) -> &Game {
        &self.game
    }
    /// The game, mutable (for [`Game::reference_mut`]); call [`Solver::solve`] or
    /// [`Solver::update_feedforward`] afterwards.
    /// The gains stay valid after reference changes (they do not depend on c or r_i); only the
    /// feedforward terms must be recomputed.
    pub fn game_mut(&mut self) -> &mut Game {
        &mut self.game
    }
    /// The settings.
    pub fn settings(&self) -> &SolverSettings {
        &self.settings
    }
    /// The last solution, if [`Solver::solve`] succeeded.
    pub fn solution(&self) -> Option<&Solution> {
        self.solved.then_some(&self.sol)
    }
    /// The solution buffers whatever the outcome of the last solve (for assembling a decoupled
    /// solve, which also reads the stages above a failing one).
    pub(crate) fn solution_unchecked(&self) -> &Solution {
        &self.sol
    }
    /// The independent sub-games this solver solves one by one: the exact decoupling of the game
    /// ([`crate::decouple::decoupled_blocks`]) when [`SolverSettings::decouple`] is set, else (or
    /// when the game does not split) one block holding every state and input (the dense recursion).
    pub fn blocks(&self) -> &[Block] {
        &self.blocks
    }

    /// Runs the full backward recursion from P_i\[N\] = S_i, alpha_i\[N\] = -S_i r_i\[N\]: at every stage
    /// k = N-1..0 build and factor the stacked system
    /// sum_j (delta_ij R_ii + B_i^T P_i\[k+1\] B_j) [H_j | h_j] = [B_i^T P_i\[k+1\] A | B_i^T (P_i\[k+1\] c + alpha_i\[k+1\])],
    /// then P_i\[k\] = Q_i + A^T P_i\[k+1\] Phi\[k\] and
    /// alpha_i\[k\] = A^T (P_i\[k+1\] d\[k\] + alpha_i\[k+1\]) - Q_i r_i\[k\].
    /// Allocation-free. Fails with [`DgameError::SingularStage`] naming the first (largest) stage k
    /// whose system is singular or ill-conditioned.
    pub fn solve(&mut self) -> Result<&Solution, DgameError> {
        self.solved = false;
        self.game.check_references()?;
        if let Some(d) = self.decoupled.as_mut() {
            d.solve(&self.game, &self.settings, &mut self.sol)?;
            self.solved = true;
            return Ok(&self.sol);
        }
        let par = self.settings.par;
        let tol = StageTolerances {
            pivot: self.settings.pivot_tolerance,
            rcond: self.settings.rcond_tolerance,
        };
        let g = &self.game;
        let s = &mut self.sol;
        let (n, np, nh) = (g.state_dim(), g.players(), g.horizon());
        let mt = g.total_inputs();
        let affine = g.is_affine();
        let stack = MemStack::new(&mut self.mem);
        for i in 0..np {
            if !affine {
                // Without drift and references every affine term is zero.
                s.alpha[i].fill(0.0);
            }
            s.p[nh].as_mut().subrows_mut(i * n, n).copy_from(g.s(i));
            terminal_offset(g, i, s.alpha[i].as_mut().col_mut(nh), par);
        }
        let mut diag = Diagnostics::none();
        for k in (0..nh).rev() {
            let b = g.b(k);
            let bt = g.b_transpose(k);
            let at = g.a_transpose(k);
            // T = [B_1^T P_1[k+1]; ...; B_P^T P_P[k+1]] (already made by stage k+1 when fused).
            let fused = !self.fused_l.is_empty();
            let t_ready = fused && k + 1 < nh;
            for i in (0..np).filter(|_| !t_ready) {
                let (off, mi) = (g.input_offsets()[i], g.input_dims()[i]);
                matmul(
                    self.t.as_mut().subrows_mut(off, mi),
                    Accum::Replace,
                    bt.subrows(off, mi),
                    s.p[k + 1].as_ref().subrows(i * n, n),
                    1.0,
                    par,
                );
            }
            // [T B | T A | T c] in one product.
            matmul(
                self.tk.as_mut(),
                Accum::Replace,
                self.t.as_ref(),
                g.bac(k),
                1.0,
                par,
            );
            let lu = &mut self.lu;
            lu.copy_from(self.tk.as_ref().subcols(0, mt));
            for i in 0..np {
                let (off, mi) = (g.input_offsets()[i], g.input_dims()[i]);
                let rii = g
                    .r(i, i, k)
                    .ok_or(DgameError::MissingOwnWeight { player: i })?;
                let mut blk = lu.as_mut().submatrix_mut(off, off, mi, mi);
                for cc in 0..mi {
                    for rr in 0..mi {
                        blk[(rr, cc)] += rii[(rr, cc)];
                    }
                }
            }
            // Right-hand side [T A | T c + B_i^T alpha_i[k+1]], in place in tk.
            if affine {
                let mut rc = self.tk.as_mut().col_mut(mt + n);
                for i in 0..np {
                    let (off, mi) = (g.input_offsets()[i], g.input_dims()[i]);
                    matmul(
                        rc.rb_mut().subrows_mut(off, mi).as_mat_mut(),
                        Accum::Add,
                        bt.subrows(off, mi),
                        s.alpha[i].col(k + 1).as_mat(),
                        1.0,
                        par,
                    );
                }
            }
            let (cond, norms) = stage::factor_and_invert(
                lu.as_mut(),
                s.kinv[k].as_mut(),
                &mut self.perm,
                &mut self.perm_inv,
                g.input_offsets(),
                g.input_dims(),
                tol,
                par,
                stack,
            )
            .map_err(|f| DgameError::SingularStage {
                stage: k,
                players: Players(f.players),
                pivot_ratio: f.conditioning.pivot_ratio,
                rcond: f.conditioning.rcond,
            })?;
            s.conditioning[k] = cond;
            s.norms[k] = norms;
            diag.record(k, cond);
            // [H | h] = K^{-1} [F | f].
            matmul(
                s.gains[k].as_mut(),
                Accum::Replace,
                s.kinv[k].as_ref(),
                self.tk.as_ref().subcols(mt, n + 1),
                1.0,
                par,
            );
            // K passed its checks, but K^{-1} [F | f] can still overflow (F = T A with a large A).
            if !s.gains[k].as_ref().is_all_finite() {
                return Err(DgameError::NonFiniteSolution {
                    quantity: "gains [H | h]",
                    stage: k,
                });
            }
            // [Phi | d] = [A | c] - B [H | h].
            let phi = &mut s.phi[k];
            phi.copy_from(g.bac(k).subcols(mt, n + 1));
            matmul(phi.as_mut(), Accum::Add, b, s.gains[k].as_ref(), -1.0, par);
            // Y = [P_1[k+1]; ...; P_P[k+1]] [Phi | d] (+ [0 | alpha_i[k+1]] below), one product.
            let (lo, hi) = s.p.split_at_mut(k + 1);
            let pk_all = &mut lo[k];
            matmul(
                self.y.as_mut(),
                Accum::Replace,
                hi[0].as_ref(),
                phi.as_ref(),
                1.0,
                par,
            );
            for i in 0..np {
                let (mut al_k, al_next) = two_cols(s.alpha[i].as_mut(), k);
                let mut yi = self.y.as_mut().subrows_mut(i * n, n);
                if affine {
                    let mut yc = yi.rb_mut().col_mut(n);
                    for r in 0..n {
                        yc[r] += al_next[r];
                    }
                }
                let yi = yi.into_const();
                // P_i[k] = Q_i + A^T Y_i[:, :n]; alpha_i[k] = A^T Y_i[:, n] (- Q_i r_i below).
                let q = g.q(i, k);
                let mut pk = pk_all.as_mut().subrows_mut(i * n, n);
                if fused && k > 0 {
                    // [P_i[k] - Q_i; B_i^T P_i[k] - B_i^T Q_i] = L_i Y_i[:, :n].
                    let (off, mi) = (g.input_offsets()[i], g.input_dims()[i]);
                    let mut z = self.z.as_mut().subrows_mut(0, n + mi);
                    matmul(
                        z.rb_mut(),
                        Accum::Replace,
                        self.fused_l[i].as_ref(),
                        yi.subcols(0, n),
                        1.0,
                        par,
                    );
                    let (zp, zt) = z.rb().split_at_row(n);
                    zip!(pk.rb_mut(), q, zp).for_each(|unzip!(p, q, z)| *p = *q + *z);
                    zip!(
                        self.t.as_mut().subrows_mut(off, mi),
                        self.fused_bq[i].as_ref(),
                        zt
                    )
                    .for_each(|unzip!(t, bq, z)| *t = *bq + *z);
                } else {
                    pk.copy_from(q);
                    matmul(pk.rb_mut(), Accum::Add, at, yi.subcols(0, n), 1.0, par);
                }
                if !affine {
                    continue;
                }
                matmul(
                    al_k.rb_mut().as_mat_mut(),
                    Accum::Replace,
                    at,
                    yi.col(n).as_mat(),
                    1.0,
                    par,
                );
                if g.has_reference(i) {
                    matmul(
                        al_k.as_mat_mut(),
                        Accum::Add,
                        q,
                        g.reference(i).col(k).as_mat(),
                        -1.0,
                        par,
                    );
                }
            }
        }
        // P_i[k+1] and alpha_i[k+1] enter K[k] and its right-hand side (checked above); those of
        // stage 0 enter nothing, so they are checked here.
        if !s.p[0].as_ref().is_all_finite() {
            return Err(DgameError::NonFiniteSolution {
                quantity: "cost-to-go P_i",
                stage: 0,
            });
        }
        if affine && !s.alpha.iter().all(|a| a.col(0).as_mat().is_all_finite()) {
            return Err(DgameError::NonFiniteSolution {
                quantity: "costate offset alpha_i",
                stage: 0,
            });
        }
        if self.settings.compute_psi {
            s.psi[0].fill(0.0);
            for d in 0..n {
                s.psi[0][(d, d)] = 1.0;
            }
            for k in 0..nh {
                let (lo, hi) = s.psi.split_at_mut(k + 1);
                matmul(
                    hi[0].as_mut(),
                    Accum::Replace,
                    s.phi[k].as_ref().subcols(0, n),
                    lo[k].as_ref(),
                    1.0,
                    par,
                );
            }
        }
        s.diagnostics = diag;
        self.solved = true;
        Ok(&self.sol)
    }

    /// Recomputes only the affine terms (h\[k\], d\[k\], alpha_i\[k\]) for the current drift c and
    /// references r_i, reusing the factored stage systems and P_i\[k\] of the last [`Solver::solve`].
    /// Valid when only the references changed since (the gains do not depend on them). About
    /// 6 P n^2 flops per stage; allocation-free.
    pub fn update_feedforward(&mut self) -> Result<&Solution, DgameError> {
        if !self.solved {
            return Err(DgameError::NotSolved);
        }
        self.game.check_references()?;
        let par = self.settings.par;
        let g = &self.game;
        let s = &mut self.sol;
        let (n, np, nh) = (g.state_dim(), g.players(), g.horizon());
        for i in 0..np {
            terminal_offset(g, i, s.alpha[i].as_mut().col_mut(nh), par);
        }
        for k in (0..nh).rev() {
            let b = g.b(k);
            // g_i = B_i^T (P_i[k+1] c + alpha_i[k+1]).
            let (mut gk, mut hk) = self.vu.as_mut().two_cols_mut(0, 1);
            for i in 0..np {
                let (off, mi) = (g.input_offsets()[i], g.input_dims()[i]);
                let mut w = self.vx.as_mut().col_mut(0);
                w.copy_from(s.alpha[i].col(k + 1));
                if let Some(c) = g.c(k) {
                    matmul(
                        w.rb_mut().as_mat_mut(),
                        Accum::Add,
                        s.p[k + 1].as_ref().subrows(i * n, n),
                        c.as_mat(),
                        1.0,
                        par,
                    );
                }
                matmul(
                    gk.rb_mut().subrows_mut(off, mi).as_mat_mut(),
                    Accum::Replace,
                    g.b_transpose(k).subrows(off, mi),
                    w.as_mat(),
                    1.0,
                    par,
                );
            }
            matmul(
                hk.rb_mut().as_mat_mut(),
                Accum::Replace,
                s.kinv[k].as_ref(),
                gk.rb().as_mat(),
                1.0,
                par,
            );
            s.gains[k].as_mut().col_mut(n).copy_from(hk.rb());
            // d = c - B h.
            let mut d = s.phi[k].as_mut().col_mut(n);
            match g.c(k) {
                Some(c) => d.copy_from(c),
                None => d.fill(0.0),
            }
            matmul(
                d.rb_mut().as_mat_mut(),
                Accum::Add,
                b,
                hk.rb().as_mat(),
                -1.0,
                par,
            );
            for i in 0..np {
                // alpha_i[k] = A^T (P_i[k+1] d + alpha_i[k+1]) - Q_i r_i[k].
                let mut w = self.vx.as_mut().col_mut(1);
                w.copy_from(s.alpha[i].col(k + 1));
                matmul(
                    w.rb_mut().as_mat_mut(),
                    Accum::Add,
                    s.p[k + 1].as_ref().subrows(i * n, n),
                    s.phi[k].col(n).as_mat(),
                    1.0,
                    par,
                );
                let (mut al_k, _) = two_cols(s.alpha[i].as_mut(), k);
                matmul(
                    al_k.rb_mut().as_mat_mut(),
                    Accum::Replace,
                    g.a_transpose(k),
                    self.vx.col(1).as_mat(),
                    1.0,
                    par,
                );
                if g.has_reference(i) {
                    matmul(
                        al_k.as_mat_mut(),
                        Accum::Add,
                        g.q(i, k),
                        g.reference(i).col(k).as_mat(),
                        -1.0,
                        par,
                    );
                }
            }
        }
        Ok(&self.sol)
    }

    /// The equilibrium for `x0` and its [`crate::certificate`] (allocates; a diagnostic).
    pub fn certificate(&mut self, x0: &[f64]) -> Result<crate::NashCertificate, DgameError> {
        self.equilibrium(x0)?;
        crate::certify(&self.game, &self.eq)
    }

    /// Stacked first-stage gain H\[0\] = [H_1\[0\]; ...; H_P\[0\]] (sum m_i x n) of the last solve: the
    /// receding-horizon law is u\[0\] = -H\[0\] x0 - h\[0\]. For a time-invariant game H\[0\] does not depend on
    /// x0, the drift or the references, so it can be computed once.
    pub fn first_stage_gain(&self) -> Result<MatRef<'_, f64>, DgameError> {
        if !self.solved {
            return Err(DgameError::NotSolved);
        }
        Ok(self.sol.gain_stacked(0))
    }

    /// Writes the first-stage equilibrium input u\[0\] = -H\[0\] x0 - h\[0\] (stacked, sum m_i) into `u`.
    /// Allocation-free; O(n sum m_i).
    pub fn first_stage_input(&self, x0: &[f64], u: &mut [f64]) -> Result<(), DgameError> {
        if !self.solved {
            return Err(DgameError::NotSolved);
        }
        let (n, mt) = (self.game.state_dim(), self.game.total_inputs());
        if x0.len() != n {
            return Err(DgameError::Length {
                matrix: MatrixName::new(MatrixKind::X0),
                expected: n,
                found: x0.len(),
            });
        }
        if u.len() != mt {
            return Err(DgameError::Length {
                matrix: MatrixName::new(MatrixKind::U),
                expected: mt,
                found: u.len(),
            });
        }
        let gk = self.sol.gains[0].as_ref();
        for r in 0..mt {
            let mut acc = gk[(r, n)];
            for c in 0..n {
                acc += gk[(r, c)] * x0[c];
            }
            u[r] = -acc;
        }
        Ok(())
    }

    /// The equilibrium for initial state `x0`: x\[k+1\] = A x\[k\] + B u\[k\] + c\[k\] with
    /// u\[k\] = -H\[k\] x\[k\] - h\[k\], and every player's cost Gamma_i. Allocation-free.
    /// Fails with [`DgameError::NonFiniteEquilibrium`] (the first non-finite state, input or cost,
    /// with its stage) when the values overflow f64, e.g. for x0 = 1e308.
    pub fn equilibrium(&mut self, x0: &[f64]) -> Result<&Equilibrium, DgameError> {
        if !self.solved {
            return Err(DgameError::NotSolved);
        }
        let g = &self.game;
        let (n, np, nh) = (g.state_dim(), g.players(), g.horizon());
        if x0.len() != n {
            return Err(DgameError::Length {
                matrix: MatrixName::new(MatrixKind::X0),
                expected: n,
                found: x0.len(),
            });
        }
        let par = self.settings.par;
        let eq = &mut self.eq;
        for r in 0..n {
            eq.x[(r, 0)] = x0[r];
        }
        for c in eq.costs.iter_mut() {
            *c = 0.0;
        }
        for k in 0..=nh {
            let (lo, hi) = eq.x.as_mut().split_at_col_mut(k + 1);
            let xk = lo.rb().col(k);
            // Stage (or terminal) state cost 1/2 (x - r_i)^T Q_i (x - r_i).
            for i in 0..np {
                let mut e = self.vx.as_mut().col_mut(0);
                e.copy_from(xk);
                if g.has_reference(i) {
                    for r in 0..n {
                        e[r] -= g.reference(i)[(r, k)];
                    }
                }
                let w = if k < nh { g.q(i, k) } else { g.s(i) };
                let (e, tmp) = self.vx.as_mut().two_cols_mut(0, 1);
                eq.costs[i] += 0.5 * quad(w, e.into_const(), tmp);
            }
            if k == nh {
                break;
            }
            let gk = self.sol.gains[k].as_ref();
            let mut uk = eq.u.as_mut().col_mut(k);
            uk.copy_from(gk.col(n));
            matmul(
                uk.rb_mut().as_mat_mut(),
                Accum::Add,
                gk.subcols(0, n),
                xk.as_mat(),
                1.0,
                par,
            );
            for r in 0..uk.nrows() {
                uk[r] = -uk[r];
            }
            for i in 0..np {
                for j in 0..np {
                    if let Some(rij) = g.r(i, j, k) {
                        let (off, mj) = (g.input_offsets()[j], g.input_dims()[j]);
                        let uj = uk.rb().subrows(off, mj);
                        let mut tmp = self.vu.as_mut().col_mut(0).subrows_mut(0, mj);
                        matmul(
                            tmp.rb_mut().as_mat_mut(),
                            Accum::Replace,
                            rij,
                            uj.as_mat(),
                            1.0,
                            par,
                        );
                        let mut acc = 0.0;
                        for r in 0..mj {
                            acc += uj[r] * tmp[r];
                        }
                        eq.costs[i] += 0.5 * acc;
                    }
                }
            }
            // x[k+1] = A x[k] + B u[k] + c[k].
            let mut xn = hi.col_mut(0);
            match g.c(k) {
                Some(c) => xn.copy_from(c),
                None => xn.fill(0.0),
            }
            matmul(
                xn.rb_mut().as_mat_mut(),
                Accum::Add,
                g.a(k),
                xk.as_mat(),
                1.0,
                par,
            );
            matmul(
                xn.rb_mut().as_mat_mut(),
                Accum::Add,
                g.b(k),
                uk.rb().as_mat(),
                1.0,
                par,
            );
        }
        check_equilibrium_finite(g, &self.eq, x0)?;
        Ok(&self.eq)
    }
}

/// The first non-finite state, input or (running) cost of `eq`, in stage order (x\[k\], then
/// u\[k\], then the costs through stage k). One scan after the forward pass, allocation-free.
fn check_equilibrium_finite(g: &Game, eq: &Equilibrium, x0: &[f64]) -> Result<(), DgameError> {
    let (np, nh) = (g.players(), g.horizon());
    let x0_max = x0.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let fail = |quantity, stage, value| {
        Err(DgameError::NonFiniteEquilibrium {
            quantity,
            stage,
            value,
            x0_max,
        })
    };
    if eq.costs.iter().all(|c| c.is_finite())
        && eq.x.as_ref().is_all_finite()
        && eq.u.as_ref().is_all_finite()
    {
        return Ok(());
    }
    for k in 0..=nh {
        let xk = eq.x.col(k);
        for r in 0..xk.nrows() {
            if !xk[r].is_finite() {
                return fail(EquilibriumQuantity::State { row: r }, k, xk[r]);
            }
        }
        if k == nh {
            break;
        }
        let uk = eq.u.col(k);
        for i in 0..np {
            let (off, mi) = (g.input_offsets()[i], g.input_dims()[i]);
            for r in 0..mi {
                if !uk[off + r].is_finite() {
                    return fail(
                        EquilibriumQuantity::Input { player: i, row: r },
                        k,
                        uk[off + r],
                    );
                }
            }
        }
    }
    // States and inputs are finite, so a cost overflowed in its sum: find the first stage whose
    // partial sum is not finite (the error path only; it allocates).
    for i in 0..np {
        if eq.costs[i].is_finite() {
            continue;
        }
        let mut total = 0.0;
        for k in 0..=nh {
            total += crate::certificate::stage_cost(g, i, k, eq.x.as_ref(), eq.u.as_ref());
            if !total.is_finite() {
                return fail(EquilibriumQuantity::Cost { player: i }, k, total);
            }
        }
        return fail(EquilibriumQuantity::Cost { player: i }, nh, eq.costs[i]);
    }
    Ok(())
}

/// alpha_i\[N\] = -S_i r_i\[N\] (zero without a reference).
fn terminal_offset(g: &Game, i: usize, mut a_n: faer::ColMut<'_, f64>, par: Par) {
    a_n.fill(0.0);
    if g.has_reference(i) {
        matmul(
            a_n.as_mat_mut(),
            Accum::Replace,
            g.s(i),
            g.reference(i).col(g.horizon()).as_mat(),
            -1.0,
            par,
        );
    }
}

/// e^T W e, using `tmp` (length n) for W e.
fn quad(w: MatRef<'_, f64>, e: ColRef<'_, f64>, mut tmp: faer::ColMut<'_, f64>) -> f64 {
    matmul(
        tmp.rb_mut().as_mat_mut(),
        Accum::Replace,
        w,
        e.as_mat(),
        1.0,
        Par::Seq,
    );
    let mut acc = 0.0;
    for r in 0..e.nrows() {
        acc += e[r] * tmp[r];
    }
    acc
}

/// Column k (writable) and column k+1 (read-only) of `m`.
fn two_cols(m: MatMut<'_, f64>, k: usize) -> (faer::ColMut<'_, f64>, ColRef<'_, f64>) {
    let (lo, hi) = m.split_at_col_mut(k + 1);
    (lo.col_mut(k), hi.into_const().col(0))
}
