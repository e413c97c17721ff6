//! What the backward recursion produces: [`Solution`] (everything that does not depend on x\[0\])
//! and the conditioning [`Diagnostics`] of the stage systems.

use faer::{ColRef, Mat, MatRef};

use crate::error::{BuildError, MatrixKind, MatrixName, SolveError};
use crate::game::Game;
use crate::information::InformationStructure;
use crate::stage::{StageConditioning, StageNorms};

/// Conditioning diagnostics of the last solve.
#[derive(Copy, Clone, Debug, PartialEq)]
#[non_exhaustive]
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

/// The result of the backward recursion of either equilibrium ([`Solution::equilibrium`] names
/// it): everything that does not depend on x\[0\].
///
/// Both kinds give the stage law u\[k\] = -H\[k\] x\[k\] - h\[k\] with the closed loop
/// x\[k+1\] = Phi\[k\] x\[k\] + d\[k\], so the gains, feedforward terms, transitions, cost-to-go
/// matrices and conditioning have one set of accessors. Each kind adds its own terms:
/// the open-loop costate offsets alpha_i\[k\] and psi\[k\]; the feedback value functions
/// V_i\[k\](x) = 1/2 x^T P_i\[k\] x - p_i\[k\]^T x + const_i\[k\] ([`Solution::value_offset`],
/// [`Solution::value_constant`], [`Solution::value`]; see [`crate::feedback`]). Their accessors
/// return `None` (or [`SolveError::WrongEquilibrium`]) for the other kind.
///
/// Open-loop: with u\[k\] = (u_1\[k\], ..., u_P\[k\]) the stacked input, the open-loop Nash equilibrium satisfies
/// u\[k\] = -H\[k\] x\[k\] - h\[k\] along the equilibrium trajectory, x\[k+1\] = Phi\[k\] x\[k\] + d\[k\], with
/// Phi\[k\] = A\[k\] - B\[k\] H\[k\] and d\[k\] = c\[k\] - B\[k\] h\[k\]. Without affine terms x\[k\] = psi\[k\] x\[0\] and
/// u_i\[k\] = -H_i\[k\] psi\[k\] x\[0\] (the paper's form). P_i\[k\] is *not* symmetric in general.
/// Feedback: u\[k\] = -K\[k\] x\[k\] - k\[k\] at every state (the accessors' H and h are K and k),
/// and P_i\[k\] is symmetric (stored exactly symmetric).
///
/// Player indices i are 0-based; the accessors panic on an out-of-range player or stage index,
/// like slice indexing. Obtained from [`crate::Solver::solve`] or [`crate::Solver::solution`],
/// which never hand out a solution whose feedforward terms are stale.
///
/// ```
/// # use dgame::{Game, Player, Solver, SolverSettings};
/// # use faer::Mat;
/// # let a = Mat::from_fn(2, 2, |i, j| if i == j { 1.0 } else if j == i + 1 { 0.1 } else { 0.0 });
/// # let b = Mat::from_fn(2, 1, |i, _| if i == 1 { 0.1 } else { 0.0 });
/// # let eye = Mat::<f64>::identity(2, 2);
/// # let one = Mat::<f64>::identity(1, 1);
/// # let player = || Player::new(b.clone()).state_weight(eye.clone())
/// #     .terminal_weight(eye.clone()).input_weight(one.clone());
/// # let game = Game::builder(20).dynamics(a).player(player()).player(player()).build()?;
/// let mut solver = Solver::new(game, SolverSettings::default())?;
/// let sol = solver.solve()?;
/// // Player 1's first-stage gain H_1[0] (m_1 x n) and cost-to-go P_1[N] = S_1.
/// assert_eq!((sol.gain(0, 0).nrows(), sol.gain(0, 0).ncols()), (1, 2));
/// assert_eq!(sol.cost_to_go(0, sol.horizon())[(0, 0)], 1.0);
/// assert!(sol.diagnostics().min_rcond > 1e-6);
/// # Ok::<(), dgame::DgameError>(())
/// ```
#[derive(Clone, Debug)]
pub struct Solution {
    equilibrium: InformationStructure,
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
    /// [`crate::Solver::update_feedforward`]).
    pub(crate) kinv: Vec<Mat<f64>>,
    pub(crate) conditioning: Vec<StageConditioning>,
    /// Pivot extremes and 1-norms of K\[k\], from which a decoupled solve forms the full conditioning.
    pub(crate) norms: Vec<StageNorms>,
    pub(crate) diagnostics: Diagnostics,
    /// Feedback only: [p_1\[k\] | ... | p_P\[k\]] (n x P), k = 0..N; empty for open-loop.
    pub(crate) lin: Vec<Mat<f64>>,
    /// Feedback only: const_i\[k\] at `consts[k * P + i]`, k = 0..N; empty for open-loop.
    pub(crate) consts: Vec<f64>,
}

impl Solution {
    /// Copies `other` (a solution of the same game and settings) into these buffers in place, so
    /// the copy keeps the memory layout [`Solution::zeros`] gave it.
    pub(crate) fn copy_from(&mut self, other: &Solution) {
        for (dst, src) in [
            (&mut self.gains, &other.gains),
            (&mut self.p, &other.p),
            (&mut self.alpha, &other.alpha),
            (&mut self.phi, &other.phi),
            (&mut self.psi, &other.psi),
            (&mut self.kinv, &other.kinv),
            (&mut self.lin, &other.lin),
        ] {
            for (d, s) in dst.iter_mut().zip(src) {
                d.copy_from(s);
            }
        }
        self.conditioning.copy_from_slice(&other.conditioning);
        self.norms.copy_from_slice(&other.norms);
        self.diagnostics = other.diagnostics;
        self.consts.copy_from_slice(&other.consts);
    }

    /// Zeroed buffers for `game` and `equilibrium` (psi only with `compute_psi`, the value
    /// offsets and constants only for feedback). Entries a decoupled solve never writes (outside
    /// the blocks) stay zero. The buffers are allocated in one order for every kind (alpha
    /// included, unused by feedback): their relative addresses change the cache behaviour
    /// measurably.
    pub(crate) fn zeros(game: &Game, equilibrium: InformationStructure, compute_psi: bool) -> Self {
        let (n, np, nh) = (game.state_dim(), game.players(), game.horizon());
        let mt = game.total_inputs();
        let feedback = equilibrium == InformationStructure::Feedback;
        Solution {
            equilibrium,
            n,
            horizon: nh,
            offsets: game.input_offsets().to_vec(),
            dims: game.input_dims().to_vec(),
            gains: (0..nh).map(|_| Mat::zeros(mt, n + 1)).collect(),
            p: (0..=nh).map(|_| Mat::zeros(np * n, n)).collect(),
            alpha: (0..np).map(|_| Mat::zeros(n, nh + 1)).collect(),
            phi: (0..nh).map(|_| Mat::zeros(n, n + 1)).collect(),
            psi: if compute_psi {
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
            lin: if feedback {
                (0..=nh).map(|_| Mat::zeros(n, np)).collect()
            } else {
                Vec::new()
            },
            consts: if feedback {
                vec![0.0; (nh + 1) * np]
            } else {
                Vec::new()
            },
        }
    }

    /// The equilibrium this solution is of.
    pub fn equilibrium(&self) -> InformationStructure {
        self.equilibrium
    }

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
    /// Cost-to-go matrix P_i\[k\], k = 0..N (P_i\[N\] = S_i). Open-loop: not symmetric in general;
    /// feedback: the value matrix, symmetric.
    pub fn cost_to_go(&self, i: usize, k: usize) -> MatRef<'_, f64> {
        self.p[k].as_ref().subrows(i * self.n, self.n)
    }
    /// Open-loop costate offset alpha_i\[k\], k = 0..N: lambda_i\[k\] = P_i\[k\] x\[k\] + alpha_i\[k\].
    /// `None` for a feedback solution.
    pub fn costate_offset(&self, i: usize, k: usize) -> Option<ColRef<'_, f64>> {
        (self.equilibrium == InformationStructure::OpenLoop).then(|| self.alpha[i].col(k))
    }
    /// Feedback linear term p_i\[k\] of V_i\[k\](x) = 1/2 x^T P_i x - p_i^T x + const_i, k = 0..N
    /// (p_i\[N\] = S_i r_i\[N\]). `None` for an open-loop solution.
    pub fn value_offset(&self, i: usize, k: usize) -> Option<ColRef<'_, f64>> {
        // The kind first: an out-of-range i or k panics like the other accessors.
        (self.equilibrium == InformationStructure::Feedback).then(|| self.lin[k].col(i))
    }
    /// Feedback constant const_i\[k\] of V_i\[k\], k = 0..N. `None` for an open-loop solution.
    pub fn value_constant(&self, i: usize, k: usize) -> Option<f64> {
        if self.equilibrium != InformationStructure::Feedback {
            return None;
        }
        assert!(i < self.players(), "player {i} of {}", self.players());
        Some(self.consts[k * self.players() + i])
    }
    /// Feedback V_i\[k\](x): player i's cost from stage k and state x when everyone plays the
    /// equilibrium laws (so V_i\[0\](x\[0\]) = Gamma_i). `x` must have n entries
    /// ([`BuildError::Length`]); [`SolveError::WrongEquilibrium`] for an open-loop solution (whose
    /// P_i are costate matrices, not value functions).
    pub fn value(&self, i: usize, k: usize, x: &[f64]) -> Result<f64, SolveError> {
        let (Some(l), Some(mut v)) = (self.value_offset(i, k), self.value_constant(i, k)) else {
            return Err(SolveError::WrongEquilibrium {
                what: "value functions",
                needs: InformationStructure::Feedback,
                found: self.equilibrium,
            });
        };
        let n = self.n;
        if x.len() != n {
            return Err(BuildError::Length {
                matrix: MatrixName::new(MatrixKind::X0),
                expected: n,
                found: x.len(),
            }
            .into());
        }
        let p = self.cost_to_go(i, k);
        for c in 0..n {
            let mut px = 0.0;
            for r in 0..n {
                px += p[(r, c)] * x[r];
            }
            v += x[c] * (0.5 * px - l[c]);
        }
        Ok(v)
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
    /// [`crate::SolverSettings::compute_psi`] was set.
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
