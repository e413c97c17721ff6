//! The equilibrium for one x\[0\]: the forward pass through the closed-loop law of a [`Solution`].

use faer::linalg::matmul::matmul;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Accum, ColMut, Mat, MatMut, MatRef, Par};

use crate::cost::{CostScratch, add_stage_cost};
use crate::error::{EquilibriumQuantity, SolveError};
use crate::game::Game;
use crate::solution::Solution;

/// The equilibrium for one x\[0\]: inputs, trajectory and costs. [`Equilibrium::input`] panics on an
/// out-of-range player index.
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
/// solver.solve()?;
/// let eq = solver.equilibrium(&[1.0, 0.0])?;
/// assert_eq!(eq.states().ncols(), 21); // x[0..=N]
/// assert_eq!(eq.input(1).ncols(), 20); // u_2[0..N]
/// assert!(eq.costs().iter().all(|&c| c > 0.0));
/// # Ok::<(), dgame::DgameError>(())
/// ```
#[derive(Clone, Debug)]
pub struct Equilibrium {
    offsets: Vec<usize>,
    dims: Vec<usize>,
    x: Mat<f64>,
    u: Mat<f64>,
    costs: Vec<f64>,
}

impl Equilibrium {
    /// Copies `other` (an equilibrium of the same game) into these buffers in place.
    pub(crate) fn copy_from(&mut self, other: &Equilibrium) {
        self.x.copy_from(&other.x);
        self.u.copy_from(&other.u);
        self.costs.copy_from_slice(&other.costs);
    }

    /// Zeroed buffers for `game`.
    pub(crate) fn zeros(game: &Game) -> Self {
        Equilibrium {
            offsets: game.input_offsets().to_vec(),
            dims: game.input_dims().to_vec(),
            x: Mat::zeros(game.state_dim(), game.horizon() + 1),
            u: Mat::zeros(game.total_inputs(), game.horizon()),
            costs: vec![0.0; game.players()],
        }
    }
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

    /// The forward pass from `x0` (length n, checked by the caller): x\[k+1\] = A x\[k\] + B u\[k\] + c\[k\]
    /// with u\[k\] = -H\[k\] x\[k\] - h\[k\], and the costs. Allocation-free: `scratch_x` is n x 2,
    /// `scratch_u` has at least max m_i entries.
    pub(crate) fn compute(
        &mut self,
        g: &Game,
        sol: &Solution,
        x0: &[f64],
        mut scratch_x: MatMut<'_, f64>,
        mut scratch_u: ColMut<'_, f64>,
        par: Par,
    ) -> Result<(), SolveError> {
        let (n, np, nh) = (g.state_dim(), g.players(), g.horizon());
        for r in 0..n {
            self.x[(r, 0)] = x0[r];
        }
        for c in self.costs.iter_mut() {
            *c = 0.0;
        }
        for k in 0..=nh {
            let (lo, mut hi) = self.x.as_mut().split_at_col_mut(k + 1);
            let xk = lo.rb().col(k);
            if k < nh {
                // u[k] = -(H[k] x[k] + h[k]).
                let gk = sol.gains[k].as_ref();
                let mut uk = self.u.as_mut().col_mut(k);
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
            }
            // u has N columns; at k = N the (absent) input is not read.
            let uk = self.u.col(k.min(nh - 1));
            for i in 0..np {
                add_stage_cost(
                    &mut self.costs[i],
                    g,
                    i,
                    k,
                    xk,
                    uk,
                    scratch_x.rb_mut(),
                    scratch_u.rb_mut(),
                    par,
                );
            }
            if k == nh {
                break;
            }
            // x[k+1] = A x[k] + B u[k] + c[k].
            let mut xn = hi.rb_mut().col_mut(0);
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
                uk.as_mat(),
                1.0,
                par,
            );
        }
        self.check_finite(g, x0)
    }

    /// The first non-finite state, input or (running) cost, in stage order (x\[k\], then u\[k\], then
    /// the costs through stage k). One scan after the forward pass, allocation-free unless a cost
    /// overflowed.
    fn check_finite(&self, g: &Game, x0: &[f64]) -> Result<(), SolveError> {
        let (np, nh) = (g.players(), g.horizon());
        let x0_max = x0.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let fail = |quantity, stage, value| {
            Err(SolveError::NonFiniteEquilibrium {
                quantity,
                stage,
                value,
                x0_max,
            })
        };
        if self.costs.iter().all(|c| c.is_finite())
            && self.x.as_ref().is_all_finite()
            && self.u.as_ref().is_all_finite()
        {
            return Ok(());
        }
        for k in 0..=nh {
            let xk = self.x.col(k);
            for r in 0..xk.nrows() {
                if !xk[r].is_finite() {
                    return fail(EquilibriumQuantity::State { row: r }, k, xk[r]);
                }
            }
            if k == nh {
                break;
            }
            let uk = self.u.col(k);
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
        // States and inputs are finite, so a cost overflowed in its sum: repeat the same sum to the
        // first stage whose partial sum is not finite (the error path only; it allocates).
        let mut scratch = CostScratch::new(g);
        for i in 0..np {
            if self.costs[i].is_finite() {
                continue;
            }
            let mut total = 0.0;
            for k in 0..=nh {
                scratch.add(&mut total, g, i, k, self.x.as_ref(), self.u.as_ref());
                if !total.is_finite() {
                    return fail(EquilibriumQuantity::Cost { player: i }, k, total);
                }
            }
            return fail(EquilibriumQuantity::Cost { player: i }, nh, self.costs[i]);
        }
        Ok(())
    }
}
