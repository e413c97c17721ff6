//! Feedback Nash equilibria: against an independent finite-horizon LQR (P = 1), an independent
//! stacked formulation of Basar and Olsder's coupled recursion (P = 2), the per-player certificate
//! (P = 2..4), the effect of the cross weights R_ij, the existence and convergence errors, the
//! stationary solve (against a doubling DARE solver for P = 1 and a long horizon for P > 1), the
//! JSON forms and the allocation-free hot path.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use common::random_game;
use dgame::faer::{Col, Mat, MatRef};
use dgame::{
    BuildError, FeedbackCertificate, Game, GameSpec, Player, Players, SolveError, Solver,
    SolverSettings, StageData, certify_stationary, stationary_feedback_nash,
};
use faer::linalg::solvers::Solve;

// ---- counting allocator (as tests/alloc.rs) ----

struct Counting;

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

fn note_allocation() {
    let _ = ARMED.try_with(|armed| {
        if armed.get() {
            let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        }
    });
}

#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note_allocation();
        // SAFETY: forwarding to the system allocator with the caller's layout.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: ptr came from System.alloc with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note_allocation();
        // SAFETY: forwarding to the system allocator.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn count<R>(f: impl FnOnce() -> R) -> (R, usize) {
    COUNT.with(|c| c.set(0));
    ARMED.with(|a| a.set(true));
    let r = f();
    ARMED.with(|a| a.set(false));
    (r, COUNT.with(Cell::get))
}

// ---- helpers ----

fn max_abs(m: MatRef<'_, f64>) -> f64 {
    let mut v = 0.0f64;
    for c in 0..m.ncols() {
        for r in 0..m.nrows() {
            v = v.max(m[(r, c)].abs());
        }
    }
    v
}

/// max |a - b| / max(1, max |b|).
fn rel(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> f64 {
    assert_eq!((a.nrows(), a.ncols()), (b.nrows(), b.ncols()));
    let d = Mat::from_fn(a.nrows(), a.ncols(), |r, c| a[(r, c)] - b[(r, c)]);
    max_abs(d.as_ref()) / max_abs(b).max(1.0)
}

fn solve_lin(m: &Mat<f64>, rhs: &Mat<f64>) -> Mat<f64> {
    // Full pivoting: a different factorization from the solver's partial-pivot kernel.
    m.full_piv_lu().solve(rhs)
}

fn scalar(v: f64) -> Mat<f64> {
    Mat::from_fn(1, 1, |_, _| v)
}

fn feedback(game: Game) -> Solver {
    let mut s = Solver::new(game, SolverSettings::feedback()).unwrap();
    s.solve().unwrap();
    s
}

/// The stage data of a game seen through the public accessors.
struct Stage {
    a: Mat<f64>,
    c: Col<f64>,
}

fn stage(g: &Game, k: usize) -> Stage {
    let n = g.state_dim();
    Stage {
        a: g.a(k).to_owned(),
        c: g.c(k).map_or_else(|| Col::zeros(n), |c| c.to_owned()),
    }
}

/// Independent finite-horizon LQ tracking (P = 1) by the textbook Riccati recursion:
/// returns per stage (L[k], l[k], V[k]) with u = -L x - l and V[N] = S.
#[allow(clippy::type_complexity)]
fn lqr(g: &Game) -> (Vec<Mat<f64>>, Vec<Col<f64>>, Vec<Mat<f64>>) {
    let nh = g.horizon();
    let mut v = g.s(0).to_owned();
    let mut vv: Col<f64> = -(g.s(0) * g.reference(0).col(nh));
    let (mut ls, mut lfs, mut vs) = (vec![], vec![], vec![v.clone()]);
    for k in (0..nh).rev() {
        let st = stage(g, k);
        let b = g.b_i(0, k);
        let r = g.r(0, 0, k).unwrap();
        let gm = r + b.transpose() * &v * b;
        let l = solve_lin(&gm, &(b.transpose() * &v * &st.a));
        let rhs = b.transpose() * (&v * &st.c + &vv);
        let lf = solve_lin(&gm, &rhs.as_mat().to_owned());
        let lf = lf.col(0).to_owned();
        let acl = &st.a - b * &l;
        let v_new = g.q(0, k) + st.a.transpose() * &v * &acl;
        vv = st.a.transpose() * (&v * (&st.c - b * &lf) + &vv) - g.q(0, k) * g.reference(0).col(k);
        v = Mat::from_fn(v_new.nrows(), v_new.ncols(), |i, j| {
            0.5 * (v_new[(i, j)] + v_new[(j, i)])
        });
        ls.push(l);
        lfs.push(lf);
        vs.push(v.clone());
    }
    ls.reverse();
    lfs.reverse();
    vs.reverse();
    (ls, lfs, vs)
}

/// The coupled feedback recursion of Basar and Olsder (1999, Cor. 6.1) with affine terms, written
/// independently: every player's best-response condition
/// K_i = G_i^{-1} B_i^T Z_i (A - sum_{j != i} B_j K_j) (and its affine analogue) stacked into one
/// system [I + G^{-1} C] [K | k] = G^{-1} [B^T Z A | B^T (Z c - z)] (a different matrix from the
/// solver's, row-scaled by G_i^{-1}), solved by full-pivot LU; then
/// Z_i <- Q_i + sum_j K_j^T R_ij K_j + F^T Z_i F and the linear term by its own formula.
/// Returns per stage the stacked [K | k] and per player P_i[k], p_i[k].
#[allow(clippy::type_complexity)]
fn coupled_reference(g: &Game) -> (Vec<Mat<f64>>, Vec<Vec<Mat<f64>>>, Vec<Vec<Col<f64>>>) {
    let (n, np, nh, mt) = (g.state_dim(), g.players(), g.horizon(), g.total_inputs());
    let off = g.input_offsets().to_vec();
    let dims = g.input_dims().to_vec();
    let mut z: Vec<Mat<f64>> = (0..np).map(|i| g.s(i).to_owned()).collect();
    let mut zl: Vec<Col<f64>> = (0..np).map(|i| g.s(i) * g.reference(i).col(nh)).collect();
    let mut gains = vec![Mat::<f64>::zeros(mt, n + 1); nh];
    let mut ps = vec![z.clone()];
    let mut pls = vec![zl.clone()];
    for k in (0..nh).rev() {
        let st = stage(g, k);
        let mut big = Mat::<f64>::identity(mt, mt);
        let mut rhs = Mat::<f64>::zeros(mt, n + 1);
        for i in 0..np {
            let bi = g.b_i(i, k);
            let gi = g.r(i, i, k).unwrap() + bi.transpose() * &z[i] * bi;
            for j in (0..np).filter(|&j| j != i) {
                let blk = solve_lin(&gi, &(bi.transpose() * &z[i] * g.b_i(j, k)));
                big.as_mut()
                    .submatrix_mut(off[i], off[j], dims[i], dims[j])
                    .copy_from(&blk);
            }
            let mut ri = Mat::<f64>::zeros(n, n + 1);
            ri.as_mut().subcols_mut(0, n).copy_from(&z[i] * &st.a);
            let aff = &z[i] * &st.c - &zl[i];
            ri.as_mut().col_mut(n).copy_from(&aff);
            let ri = solve_lin(&gi, &(bi.transpose() * &ri));
            rhs.as_mut().subrows_mut(off[i], dims[i]).copy_from(&ri);
        }
        let gk = solve_lin(&big, &rhs);
        let kk = gk.as_ref().subcols(0, n);
        let kf = gk.col(n);
        let f = &st.a - g.b(k) * kk;
        let d = &st.c - g.b(k) * kf;
        let mut z_new = Vec::with_capacity(np);
        let mut zl_new = Vec::with_capacity(np);
        for i in 0..np {
            let mut p = g.q(i, k) + f.transpose() * &z[i] * &f;
            let mut pl: Col<f64> =
                g.q(i, k) * g.reference(i).col(k) + f.transpose() * (&zl[i] - &z[i] * &d);
            for j in 0..np {
                if let Some(rij) = g.r(i, j, k) {
                    let kj = kk.subrows(off[j], dims[j]);
                    let fj = kf.subrows(off[j], dims[j]);
                    p += kj.transpose() * rij * kj;
                    pl -= kj.transpose() * (rij * fj);
                }
            }
            z_new.push(p);
            zl_new.push(pl);
        }
        z = z_new;
        zl = zl_new;
        gains[k] = gk;
        ps.push(z.clone());
        pls.push(zl.clone());
    }
    ps.reverse();
    pls.reverse();
    // Regroup per player: ps[k][i] -> out[i][k].
    let p_out = (0..np)
        .map(|i| ps.iter().map(|pk| pk[i].clone()).collect())
        .collect();
    let l_out = (0..np)
        .map(|i| pls.iter().map(|lk| lk[i].clone()).collect())
        .collect();
    (gains, p_out, l_out)
}

// ---- P = 1 ----

#[test]
fn single_player_feedback_equals_open_loop_equals_lqr() {
    for (seed, tv, affine) in [
        (1, false, false),
        (2, true, false),
        (3, true, true),
        (4, false, true),
    ] {
        let rg = random_game(seed, 5, &[2], 15, tv, affine);
        let game = Game::new(rg.spec.clone()).unwrap();
        let mut fb = feedback(game.clone());
        let mut ol = Solver::new(game.clone(), SolverSettings::default()).unwrap();
        ol.solve().unwrap();
        let (ls, lfs, vs) = lqr(&game);
        let (mut wg, mut wf, mut wp, mut wo) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        {
            let sol = fb.solution().unwrap();
            let osol = ol.solution().unwrap();
            for k in 0..game.horizon() {
                wg = wg.max(rel(sol.gain(0, k), ls[k].as_ref()));
                wf = wf.max(rel(sol.feedforward(0, k).as_mat(), lfs[k].as_mat()));
                wp = wp.max(rel(sol.cost_to_go(0, k), vs[k].as_ref()));
                wo = wo.max(rel(sol.gain(0, k), osol.gain(0, k)));
                wo = wo.max(rel(
                    sol.feedforward(0, k).as_mat(),
                    osol.feedforward(0, k).as_mat(),
                ));
            }
        }
        let x_fb = fb.equilibrium(&rg.x0).unwrap().clone();
        let x_ol = ol.equilibrium(&rg.x0).unwrap();
        let wx = rel(x_fb.states(), x_ol.states());
        let wc = (x_fb.costs()[0] - x_ol.costs()[0]).abs() / x_ol.costs()[0].abs().max(1.0);
        println!(
            "P=1 seed {seed} tv {tv} affine {affine}: gain {wg:.2e} ff {wf:.2e} P {wp:.2e} vs open-loop {wo:.2e} x {wx:.2e} cost {wc:.2e}"
        );
        // 1e-10: both sides are backward-stable recursions over 15 stages with well-conditioned
        // (R >= 0.5 I) systems; observed errors are ~1e-14.
        for (what, e) in [
            ("gain", wg),
            ("ff", wf),
            ("P", wp),
            ("open-loop", wo),
            ("x", wx),
            ("cost", wc),
        ] {
            assert!(e < 1e-10, "{what}: {e:e}");
        }
    }
}

/// Stabilizing DARE solution by the structured doubling algorithm (Chu, Fan, Lin, Wang 2004):
/// A_{t+1} = A_t W^{-1} A_t, G_{t+1} = G_t + A_t W^{-1} G_t A_t^T, H_{t+1} = H_t + A_t^T H_t W^{-1} A_t,
/// W = I + G_t H_t, from (A, B R^{-1} B^T, Q); H_t -> P quadratically. Independent of the
/// fixed-point iteration under test.
fn dare_sda(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
) -> Mat<f64> {
    let n = a.nrows();
    let mut ak = a.to_owned();
    let mut gk = b * solve_lin(&r.to_owned(), &b.transpose().to_owned());
    let mut hk = q.to_owned();
    for _ in 0..60 {
        let w = Mat::<f64>::identity(n, n) + &gk * &hk;
        let lu = w.full_piv_lu();
        let wa = lu.solve(&ak);
        let wg = lu.solve(&gk);
        let h_new = &hk + ak.transpose() * &hk * &wa;
        let g_new = &gk + &ak * &wg * ak.transpose();
        let a_new = &ak * &wa;
        let change = rel(h_new.as_ref(), hk.as_ref());
        hk = h_new;
        gk = g_new;
        ak = a_new;
        if change < 1e-16 {
            break;
        }
    }
    hk
}

#[test]
fn single_player_stationary_equals_dare() {
    for seed in [11, 12, 13] {
        let rg = random_game(seed, 6, &[2], 10, false, false);
        let game = Game::new(rg.spec.clone()).unwrap();
        let settings = SolverSettings::feedback().with_tolerance(1e-14);
        let st = stationary_feedback_nash(&game, settings).unwrap();
        let p = dare_sda(
            game.a(0),
            game.b_i(0, 0),
            game.q(0, 0),
            game.r(0, 0, 0).unwrap(),
        );
        let b = game.b_i(0, 0);
        let gm = game.r(0, 0, 0).unwrap() + b.transpose() * &p * b;
        let h = solve_lin(&gm, &(b.transpose() * &p * game.a(0)));
        let ep = rel(st.cost_to_go[0].as_ref(), p.as_ref());
        let eh = rel(st.gains[0].as_ref(), h.as_ref());
        println!(
            "stationary P=1 seed {seed}: {} iterations, residual {:.2e}, rho {:.4}, |P - P_dare| {ep:.2e}, |H - H_dare| {eh:.2e}",
            st.iterations, st.residual, st.spectral_radius
        );
        // Iteration stopped at a relative change of 1e-14; with rho(F) < 1 the distance to the fixed
        // point is at most change / (1 - rho^2), well below 1e-10.
        assert!(ep < 1e-10 && eh < 1e-10, "{ep:e} {eh:e}");
        assert!(st.spectral_radius < 1.0 && st.residual <= 1e-14);
    }
}

// ---- P = 2 against the independent coupled recursion ----

#[test]
fn two_players_match_the_independent_coupled_recursion() {
    for (seed, tv, affine) in [
        (21, false, false),
        (22, true, false),
        (23, true, true),
        (24, false, true),
        (25, true, true),
    ] {
        let rg = random_game(seed, 6, &[2, 3], 12, tv, affine);
        let game = Game::new(rg.spec.clone()).unwrap();
        let mut fb = feedback(game.clone());
        let (gains, ps, pls) = coupled_reference(&game);
        let sol = fb.solution().unwrap();
        let (mut wg, mut wp, mut wl) = (0.0f64, 0.0f64, 0.0f64);
        for k in 0..game.horizon() {
            let mut mine = Mat::<f64>::zeros(game.total_inputs(), game.state_dim() + 1);
            mine.as_mut()
                .subcols_mut(0, game.state_dim())
                .copy_from(sol.gain_stacked(k));
            mine.as_mut()
                .col_mut(game.state_dim())
                .copy_from(sol.feedforward_stacked(k));
            wg = wg.max(rel(mine.as_ref(), gains[k].as_ref()));
        }
        for i in 0..2 {
            for k in 0..=game.horizon() {
                wp = wp.max(rel(sol.cost_to_go(i, k), ps[i][k].as_ref()));
                wl = wl.max(rel(
                    sol.value_offset(i, k).unwrap().as_mat(),
                    pls[i][k].as_mat(),
                ));
            }
        }
        // The value functions give the equilibrium costs: V_i[0](x0) = Gamma_i.
        let v: Vec<f64> = (0..2).map(|i| sol.value(i, 0, &rg.x0).unwrap()).collect();
        let costs = fb.equilibrium(&rg.x0).unwrap().costs().to_vec();
        let wv = (0..2)
            .map(|i| (v[i] - costs[i]).abs() / costs[i].abs().max(1.0))
            .fold(0.0, f64::max);
        println!(
            "P=2 seed {seed} tv {tv} affine {affine}: [K|k] {wg:.2e} P {wp:.2e} p {wl:.2e} V(x0) vs Gamma {wv:.2e}"
        );
        // 1e-9 (the brief's tolerance): two different factorizations of well-conditioned stage
        // systems over 12 stages; observed ~1e-14.
        for (what, e) in [("gains", wg), ("P", wp), ("p", wl), ("value", wv)] {
            assert!(e < 1e-9, "{what}: {e:e}");
        }
    }
}

// ---- certificate and cross weights ----

#[test]
fn certificate_is_tight_for_random_games() {
    for (seed, m) in [
        (31u64, vec![2, 2]),
        (32, vec![1, 2, 3]),
        (33, vec![2, 1, 2, 1]),
    ] {
        for (tv, affine) in [(false, false), (true, true)] {
            let rg = random_game(seed, 6, &m, 15, tv, affine);
            let mut fb = feedback(Game::new(rg.spec).unwrap());
            let c = fb_certificate(&mut fb).unwrap();
            println!(
                "certificate P={} tv {tv} affine {affine}: gain {:.2e} ff {:.2e} value {:.2e}",
                m.len(),
                c.max_gain_gap_rel(),
                c.max_feedforward_gap_rel(),
                c.max_value_gap_rel()
            );
            // 1e-9 (the brief's bound); the best response is an independent Cholesky-based Riccati
            // recursion, observed ~1e-14.
            assert!(
                c.max_gap_rel() < 1e-9 && c.max_value_gap_rel() < 1e-9,
                "{c:?}"
            );
            assert_eq!(c.players.len(), m.len());
        }
    }
}

#[test]
fn certificate_detects_a_wrong_law() {
    // The certificate can fail: the open-loop equilibrium's laws are not feedback best responses.
    let rg = random_game(34, 6, &[2, 2], 15, false, true);
    let game = Game::new(rg.spec).unwrap();
    let fb = feedback(game.clone());
    let mut ol = Solver::new(game.clone(), SolverSettings::default()).unwrap();
    ol.solve().unwrap();
    let fg = rel(
        fb.solution().unwrap().gain_stacked(0),
        ol.solution().unwrap().gain_stacked(0),
    );
    println!("open-loop vs feedback first-stage gain: {fg:.3e}");
    assert!(fg > 1e-3, "open-loop and feedback gains coincide ({fg:e})");
}

fn without_cross_weights(spec: &GameSpec) -> GameSpec {
    let mut s = spec.clone();
    for (i, row) in s.r.iter_mut().enumerate() {
        for (j, e) in row.iter_mut().enumerate() {
            if i != j {
                *e = None;
            }
        }
    }
    s
}

#[test]
fn cross_weights_change_feedback_but_not_open_loop() {
    for (seed, m) in [
        (41u64, vec![2, 2]),
        (42, vec![1, 2, 2]),
        (43, vec![1, 1, 1, 1]),
    ] {
        let rg = random_game(seed, 5, &m, 12, true, true);
        assert!(
            rg.spec
                .r
                .iter()
                .enumerate()
                .any(|(i, row)| row.iter().enumerate().any(|(j, e)| i != j && e.is_some())),
            "the random game has cross weights"
        );
        let with = Game::new(rg.spec.clone()).unwrap();
        let without = Game::new(without_cross_weights(&rg.spec)).unwrap();
        let fa = feedback(with.clone());
        let fbb = feedback(without.clone());
        let mut oa = Solver::new(with, SolverSettings::default()).unwrap();
        let mut ob = Solver::new(without, SolverSettings::default()).unwrap();
        oa.solve().unwrap();
        ob.solve().unwrap();
        let (mut dfb, mut dol) = (0.0f64, 0.0f64);
        for k in 0..12 {
            dfb = dfb.max(rel(
                fa.solution().unwrap().gain_stacked(k),
                fbb.solution().unwrap().gain_stacked(k),
            ));
            dol = dol.max(rel(
                oa.solution().unwrap().gain_stacked(k),
                ob.solution().unwrap().gain_stacked(k),
            ));
            dol = dol.max(rel(
                oa.solution().unwrap().feedforward_stacked(k).as_mat(),
                ob.solution().unwrap().feedforward_stacked(k).as_mat(),
            ));
        }
        println!(
            "P={}: R_ij changes the feedback gains by {dfb:.3e}, the open-loop ones by {dol:e}",
            m.len()
        );
        // Open loop: R_ij never enters the recursion, so the gains are bit-identical.
        assert_eq!(dol, 0.0);
        // Feedback: R_ij enters P_i; the random R_ij are O(1), so the change is O(1e-2) or more.
        assert!(dfb > 1e-4, "{dfb:e}");
        // The last stage does not see R_ij yet (P_i[N] = S_i): K[N-1] is the same.
        let last = rel(
            fa.solution().unwrap().gain_stacked(11),
            fbb.solution().unwrap().gain_stacked(11),
        );
        assert_eq!(last, 0.0);
    }
}

// ---- existence and convergence errors ----

fn coupled_scalar_game(eps: f64, horizon: usize) -> Game {
    let player = || {
        Player::new(scalar(1.0))
            .state_weight(scalar(0.0))
            .terminal_weight(scalar(1.0))
            .input_weight(scalar(eps))
    };
    Game::builder(horizon)
        .dynamics(scalar(1.0))
        .player(player())
        .player(player())
        .build()
        .unwrap()
}

#[test]
fn singular_stage_system_names_the_stage() {
    // K[N-1] = [[eps + 1, 1], [1, 1 + eps]] is singular for eps = 0.
    let mut s = Solver::new(coupled_scalar_game(0.0, 5), SolverSettings::feedback()).unwrap();
    match s.solve() {
        Err(SolveError::SingularStage {
            stage,
            players,
            pivot_ratio,
            ..
        }) => {
            assert_eq!(stage, 4);
            assert_eq!(players, Players(vec![0, 1]));
            assert!(pivot_ratio < 1e-14);
        }
        other => panic!("expected SingularStage, got {other:?}"),
    }
    assert_eq!(s.solution().unwrap_err(), SolveError::NotSolved);
    assert_eq!(s.equilibrium(&[1.0]).unwrap_err(), SolveError::NotSolved);
    // A player without influence (B_1 = 0) whose R_11[2] = 0: only stage 2's system is singular.
    let r11: Vec<Mat<f64>> = (0..6)
        .map(|k| scalar(if k == 2 { 0.0 } else { 1.0 }))
        .collect();
    let game = Game::builder(6)
        .dynamics(scalar(0.9))
        .player(
            Player::new(scalar(0.0))
                .state_weight(scalar(1.0))
                .terminal_weight(scalar(1.0))
                .input_weight(r11),
        )
        .player(
            Player::new(scalar(1.0))
                .state_weight(scalar(1.0))
                .terminal_weight(scalar(1.0))
                .input_weight(scalar(1.0)),
        )
        .build()
        .unwrap();
    let mut s = Solver::new(game, SolverSettings::feedback()).unwrap();
    let e = s.solve().unwrap_err();
    println!("{e}");
    match e {
        SolveError::SingularStage { stage, players, .. } => {
            // The stage is named exactly; an exactly zero pivot column makes faer's LU produce NaN
            // further down, so the kernel (crate::stage) names every player instead of player 1.
            assert_eq!(stage, 2);
            assert!(players.0.contains(&0), "{players:?}");
        }
        other => panic!("expected SingularStage, got {other:?}"),
    }
    // The stationary iteration of the first game fails at its first stage system.
    let e = stationary_feedback_nash(&coupled_scalar_game(0.0, 5), SolverSettings::feedback())
        .unwrap_err();
    assert!(
        matches!(e, SolveError::SingularIteration { iteration: 0, .. }),
        "{e:?}"
    );
}

#[test]
fn stationary_errors() {
    // Unstabilizable: A = 1.5, B_i = 0, Q_i = 1: P_i grows like 2.25^t and overflows.
    let game = unstabilizable_game();
    let e = stationary_feedback_nash(&game, SolverSettings::feedback()).unwrap_err();
    println!("{e}");
    match e {
        SolveError::NotConverged {
            residual,
            iterations,
            ..
        } => {
            assert!(residual.is_infinite() && iterations > 100 && iterations < 100_000);
        }
        other => panic!("expected NotConverged, got {other:?}"),
    }
    // An iteration limit of 1 on a good game.
    let good = Game::new(random_game(51, 4, &[1, 2], 10, false, false).spec).unwrap();
    let e = stationary_feedback_nash(&good, SolverSettings::feedback().with_max_iterations(1))
        .unwrap_err();
    assert!(
        matches!(e, SolveError::NotConverged { iterations: 1, residual, .. } if residual > 1e-12),
        "{e:?}"
    );
    // Converges, but an unweighted unstable mode stays: A = diag(0.5, 1.5), B = e_1, Q = S = e_1 e_1^T.
    let a = Mat::from_fn(2, 2, |i, j| {
        if i != j {
            0.0
        } else if i == 0 {
            0.5
        } else {
            1.5
        }
    });
    let b = Mat::from_fn(2, 1, |i, _| if i == 0 { 1.0 } else { 0.0 });
    let q = Mat::from_fn(2, 2, |i, j| if i == 0 && j == 0 { 1.0 } else { 0.0 });
    let p = || {
        Player::new(b.clone())
            .state_weight(q.clone())
            .terminal_weight(q.clone())
            .input_weight(scalar(1.0))
    };
    let game = Game::builder(10)
        .dynamics(a)
        .player(p())
        .player(p())
        .build()
        .unwrap();
    let e = stationary_feedback_nash(&game, SolverSettings::feedback()).unwrap_err();
    match e {
        SolveError::UnstableClosedLoop { spectral_radius } => {
            assert!((spectral_radius - 1.5).abs() < 1e-12, "{spectral_radius}")
        }
        other => panic!("expected UnstableClosedLoop, got {other:?}"),
    }
    // Time-varying data.
    let tv = Game::new(random_game(52, 4, &[1, 2], 10, true, false).spec).unwrap();
    assert_eq!(
        stationary_feedback_nash(&tv, SolverSettings::feedback()).unwrap_err(),
        SolveError::NotTimeInvariant
    );
    // Settings are validated and name the field.
    match SolverSettings::feedback().with_tolerance(0.0).validate() {
        Err(BuildError::InvalidSetting {
            field: "tolerance", ..
        }) => {}
        other => panic!("{other:?}"),
    }
    match Solver::new(
        good,
        SolverSettings::feedback().with_rcond_tolerance(f64::NAN),
    ) {
        Err(BuildError::InvalidSetting {
            field: "rcond_tolerance",
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
}

/// The game of tests/bad-inputs/solve-game-stationary-work-limit.toml: n = 2, eight players of 20
/// inputs each (sum m_i = 160), A = I, B_i = 0, Q_i = S_i = I, R_ii = I. P_i grows by Q_i every
/// iteration and never settles, so the iteration runs to max_iterations (100 000 by default,
/// 1.25e7 flops each: minutes before the work limit).
fn non_convergent_wide_game() -> Game {
    let eye = |k: usize| Mat::from_fn(k, k, |i, j| if i == j { 1.0 } else { 0.0 });
    let mut b = Game::builder(1).dynamics(eye(2));
    for _ in 0..8 {
        b = b.player(
            Player::new(Mat::zeros(2, 20))
                .state_weight(eye(2))
                .terminal_weight(eye(2))
                .input_weight(eye(20)),
        );
    }
    b.build().unwrap()
}

#[test]
fn stationary_work_is_bounded_before_the_first_iteration() {
    use dgame::feedback::{
        MAX_ITERATIONS, MAX_STATIONARY_FLOPS, stationary_certificate_iteration_flops,
        stationary_iteration_flops,
    };
    // The paper's game (n = 26, sum m_i = 8, P = 2) at the default 100 000 iterations fits, with
    // the certificate; a 2-state game of sum m_i = 160 does not.
    let default_iterations = SolverSettings::feedback().stationary.max_iterations as f64;
    assert!(
        default_iterations * stationary_iteration_flops(26, 8, 2) < 0.25 * MAX_STATIONARY_FLOPS
    );
    assert!(
        default_iterations * stationary_certificate_iteration_flops(26, 8, 2)
            < 0.5 * MAX_STATIONARY_FLOPS
    );
    // The leading terms: 4 P n^3 and 6 P n^3 for n >> M, (8/3) M^3 for M >> n.
    let r = stationary_iteration_flops(1000, 1, 2) / (4.0 * 2.0 * 1e9);
    assert!((r - 1.0).abs() < 0.01, "{r}");
    let r = stationary_certificate_iteration_flops(1000, 1, 2) / (6.0 * 2.0 * 1e9);
    assert!((r - 1.0).abs() < 0.01, "{r}");
    let r = stationary_iteration_flops(1, 1000, 1) / (8.0 / 3.0 * 1e9);
    assert!((r - 1.0).abs() < 0.01, "{r}");

    let game = non_convergent_wide_game();
    let per = stationary_iteration_flops(2, 160, 8);
    let t = std::time::Instant::now();
    let e = stationary_feedback_nash(&game, SolverSettings::feedback()).unwrap_err();
    let took = t.elapsed().as_secs_f64();
    let text = e.to_string();
    println!("{text} ({took:.3} s)");
    assert_eq!(
        e,
        SolveError::TooMuchWork {
            what: "stationary feedback iteration",
            n: 2,
            m_total: 160,
            players: 8,
            iterations: 100_000,
            per_iteration: per,
            flops: 1e5 * per,
            limit: 1e11,
        }
    );
    // Refused before the first iteration (one takes about 1 ms), and readable.
    assert!(took < 0.5, "{took} s");
    let fits = (MAX_STATIONARY_FLOPS / per).floor();
    for part in [
        "the stationary feedback iteration could take 1.24e12 flops",
        "iterations of 1.24e7 flops each",
        "n = 2, sum m_i = 160, P = 8",
        "max_iterations = 100000 iterations",
        "over the limit 1e11 flops (dgame::feedback::MAX_STATIONARY_FLOPS)",
        &format!("lower max_iterations to at most {fits}"),
    ] {
        assert!(text.contains(part), "{part:?} not in {text}");
    }
    // Within the limit it runs (and stops at max_iterations: the game does not converge).
    let e = stationary_feedback_nash(&game, SolverSettings::feedback().with_max_iterations(20))
        .unwrap_err();
    assert!(
        matches!(e, SolveError::NotConverged { iterations: 20, .. }),
        "{e:?}"
    );
    // The certificate is bounded the same way, before it looks at the equilibrium it is given.
    let small = Game::new(random_game(51, 4, &[1, 2], 10, false, false).spec).unwrap();
    let st = stationary_feedback_nash(&small, SolverSettings::feedback()).unwrap();
    match certify_stationary(&game, &st, SolverSettings::feedback()) {
        Err(SolveError::TooMuchWork {
            what: "stationary feedback certificate",
            iterations: 100_000,
            flops,
            ..
        }) => assert!(flops > MAX_STATIONARY_FLOPS, "{flops:e}"),
        other => panic!("expected TooMuchWork, got {other:?}"),
    }
    // A game whose one iteration is over the limit: no iteration count fits.
    let e = SolveError::TooMuchWork {
        what: "stationary feedback iteration",
        n: 4096,
        m_total: 4096,
        players: 64,
        iterations: 1,
        per_iteration: 2e14,
        flops: 2e14,
        limit: MAX_STATIONARY_FLOPS,
    };
    assert!(
        e.to_string()
            .ends_with("even one iteration is over it: shrink the game"),
        "{e}"
    );
    // max_iterations itself has a limit, named with the field.
    let e = stationary_feedback_nash(
        &small,
        SolverSettings::feedback().with_max_iterations(MAX_ITERATIONS + 1),
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            SolveError::Input(BuildError::InvalidSetting {
                field: "max_iterations",
                ..
            })
        ) && e
            .to_string()
            .contains("100000000 (dgame::feedback::MAX_ITERATIONS)"),
        "{e}"
    );
}

// ---- stationary, P > 1 ----

#[test]
fn stationary_is_the_long_horizon_limit_and_certified() {
    for (seed, m) in [(61u64, vec![2, 2]), (62, vec![1, 2, 1])] {
        let mut rg = random_game(seed, 5, &m, 300, false, false);
        let game = Game::new(rg.spec.clone()).unwrap();
        let st = stationary_feedback_nash(&game, SolverSettings::feedback()).unwrap();
        let fb = feedback(game.clone());
        let e0 = rel(fb.first_stage_gain().unwrap(), st.gain_stacked().as_ref());
        let cert = certify_stationary(&game, &st, SolverSettings::feedback()).unwrap();
        println!(
            "stationary P={}: {} iterations, residual {:.2e}, rho {:.4}; |K[0] (N = 300) - H| {e0:.2e}; certificate gain {:.2e} value {:.2e}",
            m.len(),
            st.iterations,
            st.residual,
            st.spectral_radius,
            cert.max_gain_gap_rel(),
            cert.max_value_gap_rel()
        );
        // 300 stages with rho(F) < 1: the finite-horizon gain has converged to rounding.
        assert!(e0 < 1e-9, "{e0:e}");
        // The certificate's own iteration stops at 1e-12 relative change: 1e-9 leaves margin for
        // the 1 / (1 - rho^2) amplification.
        assert!(
            cert.max_gap_rel() < 1e-9 && cert.max_value_gap_rel() < 1e-9,
            "{cert:?}"
        );
        assert!(st.spectral_radius < 1.0 && st.residual <= 1e-12);
        // The certificate fails for a law that is not the equilibrium's.
        let mut wrong = st.clone();
        wrong.gains[0][(0, 0)] += 0.1;
        let bad = certify_stationary(&game, &wrong, SolverSettings::feedback()).unwrap();
        assert!(bad.max_gap_rel() > 1e-3);
        // Drift and references do not change the stationary gains.
        rg.spec.c = Some(StageData::Invariant(Col::from_fn(5, |i| i as f64)));
        let affine = Game::new(rg.spec).unwrap();
        let st2 = stationary_feedback_nash(&affine, SolverSettings::feedback()).unwrap();
        assert_eq!(st2.gains, st.gains);
    }
}

// ---- JSON, clone, allocation ----

#[test]
fn try_clone_and_first_stage_law() {
    let rg = random_game(81, 5, &[2, 1], 10, true, true);
    let fb = feedback(Game::new(rg.spec).unwrap());
    let c = fb.try_clone().unwrap();
    let (mut u1, mut u2) = (vec![0.0; 3], vec![0.0; 3]);
    fb.first_stage_input(&rg.x0, &mut u1).unwrap();
    c.first_stage_input(&rg.x0, &mut u2).unwrap();
    assert_eq!(u1, u2);
    // u[0] = -K[0] x0 - k[0].
    let k0 = fb.first_stage_gain().unwrap();
    let kf = fb.solution().unwrap().feedforward_stacked(0);
    for r in 0..3 {
        let mut acc = kf[r];
        for j in 0..5 {
            acc += k0[(r, j)] * rg.x0[j];
        }
        assert_eq!(u1[r], -acc);
    }
    assert!(matches!(
        fb.first_stage_input(&rg.x0[..4], &mut u1),
        Err(SolveError::Input(BuildError::Length {
            expected: 5,
            found: 4,
            ..
        }))
    ));
}

#[test]
fn hot_path_does_not_allocate() {
    let (v, c) = count(|| vec![1.0f64; 8]);
    assert_eq!((v.len(), c), (8, 1));
    // The last game decouples (paper-like blocks, 12 + 14 states): the split path too.
    let mut o = common::Opts::new(false, true);
    o.cross_in_blocks = true;
    let split = common::planted(3, &[(12, vec![2, 2]), (14, vec![2, 2])], 100, &o);
    for (n, m, nh, tv, affine, blocks) in [
        (26, vec![4, 4], 100, false, false, 1),
        (26, vec![4, 4], 100, false, true, 1),
        (12, vec![2, 3, 1], 30, true, true, 1),
        (26, vec![4, 4], 100, false, true, 2),
    ] {
        let rg = if blocks == 1 {
            random_game(3, n, &m, nh, tv, affine)
        } else {
            common::RandomGame {
                spec: split.spec.clone(),
                x0: split.x0.clone(),
            }
        };
        let mut s = Solver::new(Game::new(rg.spec).unwrap(), SolverSettings::feedback()).unwrap();
        assert_eq!(s.blocks().len(), blocks);
        let mut u0 = vec![0.0; m.iter().sum()];
        for rep in 0..3 {
            let (r, c) = count(|| s.solve().map(|_| ()));
            r.unwrap();
            assert_eq!(
                c, 0,
                "solve() allocated {c} times (n {n}, repetition {rep})"
            );
            let (r, c) = count(|| {
                s.reference_mut(0).unwrap()[(0, 2)] = 0.2 * rep as f64;
                s.update_feedforward().map(|_| ())
            });
            r.unwrap();
            assert_eq!(c, 0, "update_feedforward() allocated {c} times");
            let (r, c) = count(|| s.equilibrium(&rg.x0).map(|_| ()));
            r.unwrap();
            assert_eq!(c, 0, "equilibrium() allocated {c} times");
            let (r, c) = count(|| s.first_stage_input(&rg.x0, &mut u0));
            r.unwrap();
            assert_eq!(c, 0, "first_stage_input() allocated {c} times");
        }
    }
}

// ---- feedforward-only update ----

/// Writes new random references (all players) into `s` through `reference_mut`.
fn perturb_references(s: &mut Solver, seed: u64) {
    use rand::RngExt;
    let mut g = common::rng(seed);
    for i in 0..s.game().players() {
        let mut r = s.reference_mut(i).unwrap();
        for c in 0..r.ncols() {
            for row in 0..r.nrows() {
                r[(row, c)] = g.random_range(-1.0..1.0);
            }
        }
    }
}

/// The largest relative difference of two solutions' gains, feedforward, transitions, value
/// matrices, offsets and constants.
fn solution_gap(a: &dgame::Solution, b: &dgame::Solution) -> f64 {
    let (np, nh) = (a.players(), a.horizon());
    let mut w = 0.0f64;
    for k in 0..nh {
        w = w.max(rel(a.gain_stacked(k), b.gain_stacked(k)));
        w = w.max(rel(
            a.feedforward_stacked(k).as_mat(),
            b.feedforward_stacked(k).as_mat(),
        ));
        w = w.max(rel(a.transition(k), b.transition(k)));
        w = w.max(rel(
            a.transition_offset(k).as_mat(),
            b.transition_offset(k).as_mat(),
        ));
    }
    for k in 0..=nh {
        for i in 0..np {
            w = w.max(rel(a.cost_to_go(i, k), b.cost_to_go(i, k)));
            w = w.max(rel(
                a.value_offset(i, k).unwrap().as_mat(),
                b.value_offset(i, k).unwrap().as_mat(),
            ));
            let (ca, cb) = (
                a.value_constant(i, k).unwrap(),
                b.value_constant(i, k).unwrap(),
            );
            w = w.max((ca - cb).abs() / cb.abs().max(1.0));
        }
    }
    w
}

#[test]
fn update_feedforward_equals_a_fresh_solve() {
    for (seed, m, tv, affine, decouple) in [
        (61u64, vec![2, 3], false, true, true),
        (62, vec![2, 3], true, true, false),
        (63, vec![1, 2, 2], true, false, true),
        (64, vec![3, 1, 2], false, false, false),
    ] {
        let rg = random_game(seed, 7, &m, 15, tv, affine);
        let settings = SolverSettings::feedback().with_decouple(decouple);
        let mut s = Solver::new(Game::new(rg.spec).unwrap(), settings).unwrap();
        assert_eq!(s.update_feedforward().unwrap_err(), SolveError::NotSolved);
        s.solve().unwrap();
        let k0 = s.first_stage_gain().unwrap().to_owned();
        perturb_references(&mut s, seed + 100);
        // Stale: the feedforward-dependent accessors refuse, the gain stays available.
        assert_eq!(s.solution().unwrap_err(), SolveError::FeedforwardStale);
        assert_eq!(
            s.equilibrium(&rg.x0).unwrap_err(),
            SolveError::FeedforwardStale
        );
        let mut u = vec![0.0; m.iter().sum()];
        assert_eq!(
            s.first_stage_input(&rg.x0, &mut u).unwrap_err(),
            SolveError::FeedforwardStale
        );
        assert_eq!(
            fb_certificate(&mut s).unwrap_err(),
            SolveError::FeedforwardStale
        );
        assert_eq!(rel(s.first_stage_gain().unwrap(), k0.as_ref()), 0.0);
        s.update_feedforward().unwrap();
        let mut fresh = Solver::new(s.game().clone(), settings).unwrap();
        fresh.solve().unwrap();
        let gap = solution_gap(s.solution().unwrap(), fresh.solution().unwrap());
        // Twice more (the update reads only what solve() left and its own previous output).
        perturb_references(&mut s, seed + 200);
        s.update_feedforward().unwrap();
        let mut fresh2 = Solver::new(s.game().clone(), settings).unwrap();
        fresh2.solve().unwrap();
        let gap2 = solution_gap(s.solution().unwrap(), fresh2.solution().unwrap());
        let cost = s.equilibrium(&rg.x0).unwrap().costs().to_vec();
        let cost_f = fresh2.equilibrium(&rg.x0).unwrap().costs().to_vec();
        let gc = cost
            .iter()
            .zip(&cost_f)
            .map(|(a, b)| (a - b).abs() / b.abs().max(1.0))
            .fold(0.0, f64::max);
        println!(
            "update_feedforward vs fresh solve (seed {seed}, P {}, decouple {decouple}): {gap:.2e}, {gap2:.2e}, costs {gc:.2e}",
            m.len()
        );
        // 1e-12 relative (the brief's bound): the same quantities from the same P_i and M^{-1},
        // summed in a different order (B^T (Z c - z) against T c - B^T z); observed ~1e-15.
        for e in [gap, gap2, gc] {
            assert!(e < 1e-12, "{e:e}");
        }
        // A non-finite reference is refused by name and leaves the feedforward stale.
        s.reference_mut(0).unwrap()[(0, 3)] = f64::NAN;
        assert!(matches!(
            s.update_feedforward(),
            Err(SolveError::Input(BuildError::NonFinite { .. }))
        ));
        assert_eq!(s.solution().unwrap_err(), SolveError::FeedforwardStale);
    }
}

// ---- exact decoupling ----

fn both_ways(spec: GameSpec) -> (Solver, Solver) {
    let game = Game::new(spec).unwrap();
    let mut split = Solver::new(game.clone(), SolverSettings::feedback()).unwrap();
    let mut dense = Solver::new(game, SolverSettings::feedback().with_decouple(false)).unwrap();
    split.solve().unwrap();
    dense.solve().unwrap();
    assert_eq!(dense.blocks().len(), 1);
    (split, dense)
}

#[test]
fn decoupled_feedback_equals_dense() {
    let two = vec![(5, vec![1, 2]), (7, vec![2, 1])];
    let three = vec![(4, vec![1, 1, 1]), (6, vec![2, 1, 1]), (3, vec![1, 1, 1])];
    for (seed, blocks, tv, affine) in [
        (71u64, &two, false, false),
        (72, &two, true, true),
        (73, &three, false, true),
        (74, &three, true, false),
    ] {
        let mut o = common::Opts::new(tv, affine);
        o.cross_in_blocks = true;
        let pl = common::planted(seed, blocks, 20, &o);
        let (mut split, mut dense) = both_ways(pl.spec.clone());
        let got: Vec<(Vec<usize>, Vec<usize>)> = split
            .blocks()
            .iter()
            .map(|b| (b.states().to_vec(), b.inputs().to_vec()))
            .collect();
        let mut want = pl.groups.clone();
        want.sort();
        assert_eq!(
            got, want,
            "seed {seed}: the planted blocks (by smallest state)"
        );
        let gap = solution_gap(split.solution().unwrap(), dense.solution().unwrap());
        let (cs, cd) = (
            split.equilibrium(&pl.x0).unwrap().costs().to_vec(),
            dense.equilibrium(&pl.x0).unwrap().costs().to_vec(),
        );
        let gc = cs
            .iter()
            .zip(&cd)
            .map(|(a, b)| (a - b).abs() / b.abs().max(1.0))
            .fold(0.0, f64::max);
        let (ds, dd) = (
            split.solution().unwrap().diagnostics(),
            dense.solution().unwrap().diagnostics(),
        );
        let gr = (ds.min_rcond - dd.min_rcond).abs() / dd.min_rcond;
        // Feedforward update on the split solver against the dense solve of the same references.
        perturb_references(&mut split, seed + 7);
        split.update_feedforward().unwrap();
        perturb_references(&mut dense, seed + 7);
        dense.solve().unwrap();
        let gu = solution_gap(split.solution().unwrap(), dense.solution().unwrap());
        let cert = fb_certificate(&mut split).unwrap().max_gap_rel();
        println!(
            "decoupled vs dense feedback (seed {seed}, P {}, {} blocks): solution {gap:.2e}, costs {gc:.2e}, rcond {gr:.2e}, after update_feedforward {gu:.2e}, certificate {cert:.2e}",
            blocks[0].1.len(),
            blocks.len()
        );
        // 1e-12 (the brief's bound): the same recursion with the additions of exact zeros left out;
        // observed ~1e-15. The rcond is formed from the blocks' norms: equal up to rounding.
        for e in [gap, gc, gu, gr] {
            assert!(e < 1e-12, "seed {seed}: {e:e}");
        }
        assert!(cert < 1e-9, "{cert:e}");
    }
}

#[test]
fn a_cross_weight_alone_couples_the_feedback_game() {
    // Two planted blocks whose only link is R_12 (player 1's weight on player 2's inputs), dense
    // across the blocks: the open-loop split ignores it (R_ij does not enter that recursion), the
    // feedback one must not.
    let blocks = vec![(5, vec![1, 2]), (6, vec![2, 1])];
    let mut o = common::Opts::new(false, true);
    o.cross_in_blocks = true;
    let pl = common::planted(81, &blocks, 20, &o);
    let mut spec = pl.spec.clone();
    let block_diag_r12 = match &spec.r[0][1] {
        Some(StageData::Invariant(m)) => m.clone(),
        _ => unreachable!("planted writes invariant R_ij"),
    };
    let mut g = common::rng(82);
    let dense_r12 = common::spd(&mut g, 3, 0.5);
    spec.r[0][1] = Some(StageData::Invariant(dense_r12.clone()));
    let game = Game::new(spec.clone()).unwrap();
    assert_eq!(dgame::decoupled_blocks(&game).len(), 2);
    assert_eq!(dgame::feedback_decoupled_blocks(&game).len(), 1);
    let ol = Solver::new(game.clone(), SolverSettings::default()).unwrap();
    assert_eq!(ol.blocks().len(), 2);
    let (split, dense) = both_ways(spec.clone());
    assert_eq!(split.blocks().len(), 1, "R_12 couples the blocks");
    let gap = solution_gap(split.solution().unwrap(), dense.solution().unwrap());
    assert_eq!(gap, 0.0, "one block is the dense recursion");
    // Splitting anyway (keeping only R_12's diagonal blocks, as a split that ignored the cross
    // weights would) gives a different equilibrium: the test above is not vacuous.
    let mut wrong = spec;
    let mut r12 = dense_r12;
    let groups: Vec<Vec<usize>> = pl
        .groups
        .iter()
        .map(|(_, inp)| inp.iter().filter(|&&u| u >= 3).map(|&u| u - 3).collect())
        .collect();
    for a in 0..3 {
        for b in 0..3 {
            if !groups.iter().any(|gr| gr.contains(&a) && gr.contains(&b)) {
                r12[(a, b)] = 0.0;
            }
        }
    }
    assert!(r12 != block_diag_r12);
    wrong.r[0][1] = Some(StageData::Invariant(r12));
    let (wrong_split, _) = both_ways(wrong);
    assert_eq!(wrong_split.blocks().len(), 2);
    let d = rel(
        wrong_split.solution().unwrap().gain_stacked(0),
        split.solution().unwrap().gain_stacked(0),
    );
    println!("cross-weight coupling: dropping R_12's off-block entries moves K[0] by {d:.3e}");
    assert!(d > 1e-6, "{d:e}");
}

/// The paper's two-drone game (`cargo xtask gains --export-game`, copied into benches/data).
#[cfg(feature = "serde")]
fn paper_game() -> Game {
    let text = include_str!("../benches/data/paper_game.json");
    let file: dgame::json::GameFile = serde_json::from_str(text).unwrap();
    file.to_game().unwrap().0
}

#[cfg(feature = "serde")]
#[test]
fn paper_game_splits_for_feedback_as_for_open_loop() {
    let game = paper_game();
    let fb_blocks = dgame::feedback_decoupled_blocks(&game);
    let ol_blocks = dgame::decoupled_blocks(&game);
    let sizes: Vec<(usize, usize)> = fb_blocks
        .iter()
        .map(|b| (b.states().len(), b.inputs().len()))
        .collect();
    println!("paper game: feedback blocks (states, inputs) {sizes:?}");
    // The paper's R_ij are diagonal: the feedback split is the open-loop one, longitudinal
    // (12 states, 2 + 2 inputs) and lateral (14 states, 2 + 2 inputs).
    assert_eq!(fb_blocks, ol_blocks);
    assert_eq!(sizes, vec![(12, 4), (14, 4)]);
    let (split, dense) = both_ways(game.to_spec());
    assert_eq!(split.blocks().len(), 2);
    let gap = solution_gap(split.solution().unwrap(), dense.solution().unwrap());
    println!("paper game: decoupled vs dense feedback solution {gap:.2e}");
    assert!(gap < 1e-12, "{gap:e}");
}

// ---- the two stationary methods ----

/// Both stationary methods of `game`, and the larger relative gap of their gains and values.
fn both_stationary(game: &Game) -> (dgame::StationaryFeedback, dgame::StationaryFeedback, f64) {
    use dgame::StationaryMethod;
    let tight = SolverSettings::feedback().with_tolerance(1e-13);
    let ly = stationary_feedback_nash(game, tight).unwrap();
    let fp = stationary_feedback_nash(
        game,
        tight.with_stationary_method(StationaryMethod::FixedPoint),
    )
    .unwrap();
    let mut gap = 0.0f64;
    for i in 0..game.players() {
        gap = gap.max(rel(ly.gains[i].as_ref(), fp.gains[i].as_ref()));
        gap = gap.max(rel(ly.cost_to_go[i].as_ref(), fp.cost_to_go[i].as_ref()));
    }
    (ly, fp, gap)
}

#[test]
fn lyapunov_iterations_find_the_fixed_point_of_the_riccati_iteration() {
    use dgame::StationaryMethod;
    for (seed, n, m) in [
        (61u64, 6, vec![2]),
        (62, 6, vec![1, 2]),
        (63, 8, vec![2, 2]),
        (64, 10, vec![1, 2, 2]),
        (65, 12, vec![3, 1]),
        (66, 5, vec![1, 1, 1, 1]),
    ] {
        let game = Game::new(random_game(seed, n, &m, 10, false, false).spec).unwrap();
        let (ly, fp, gap) = both_stationary(&game);
        println!(
            "seed {seed} (n {n}, m {m:?}): lyapunov {} steps ({:?}), fixed point {} steps, rho {:.4}, gap {gap:.2e}",
            ly.iterations, ly.method, fp.iterations, ly.spectral_radius
        );
        assert_eq!(fp.method, StationaryMethod::FixedPoint);
        assert!(ly.residual <= 1e-13 && fp.residual <= 1e-13);
        // Both stop at a relative change of 1e-13 of the same contraction: their distance to the
        // fixed point is at most about 1e-13 / (1 - rho^2).
        let bound = 1e-13 / (1.0 - ly.spectral_radius.powi(2)) * 10.0;
        assert!(
            gap < bound.max(1e-11),
            "seed {seed}: {gap:e} (bound {bound:e})"
        );
        if ly.method == StationaryMethod::Lyapunov {
            assert!(
                ly.iterations < fp.iterations,
                "{} {}",
                ly.iterations,
                fp.iterations
            );
        }
    }
}

#[cfg(feature = "serde")]
#[test]
fn the_paper_game_converges_by_lyapunov_iterations_in_a_few_steps() {
    use dgame::StationaryMethod;
    let game = paper_game();
    let (ly, fp, gap) = both_stationary(&game);
    println!(
        "paper game: lyapunov {} steps ({:?}, residual {:.2e}), fixed point {} steps (residual {:.2e}), rho {:.6}, gap {gap:.2e}",
        ly.iterations, ly.method, ly.residual, fp.iterations, fp.residual, ly.spectral_radius
    );
    let time = |s: SolverSettings| {
        let t = std::time::Instant::now();
        for _ in 0..20 {
            stationary_feedback_nash(&game, s).unwrap();
        }
        t.elapsed().as_secs_f64() / 20.0
    };
    let fps = SolverSettings::feedback().with_stationary_method(StationaryMethod::FixedPoint);
    println!(
        "paper game wall time per solve (not a speed test): lyapunov {:.2} ms, fixed point {:.2} ms",
        time(SolverSettings::feedback()) * 1e3,
        time(fps) * 1e3
    );
    assert_eq!(ly.method, StationaryMethod::Lyapunov);
    assert!(ly.iterations < fp.iterations / 10, "{}", ly.iterations);
    let bound = 1e-13 / (1.0 - ly.spectral_radius.powi(2)) * 10.0;
    assert!(gap < bound, "{gap:e} (bound {bound:e})");
    // The certificate of the Lyapunov result: every player's best response is its own law.
    let cert = certify_stationary(&game, &ly, SolverSettings::feedback()).unwrap();
    println!("paper game: stationary certificate {cert:?}");
}

#[test]
fn lyapunov_iterations_hand_an_unstable_start_to_the_fixed_point_iteration() {
    use dgame::StationaryMethod;
    // A = 1.5, B_i = 0: no gain stabilizes, the doubling diverges, and the fallback overflows as
    // the fixed-point iteration alone does.
    let game = unstabilizable_game();
    let ly = stationary_feedback_nash(&game, SolverSettings::feedback()).unwrap_err();
    let fp = stationary_feedback_nash(
        &game,
        SolverSettings::feedback().with_stationary_method(StationaryMethod::FixedPoint),
    )
    .unwrap_err();
    assert_eq!(ly, fp);
    // A terminal weight of zero on an unstable open loop: the first gains are zero, so the first
    // closed loop is the unstable A; the solve still converges (by the fallback if need be).
    let b = scalar(1.0);
    let p = || {
        Player::new(b.clone())
            .state_weight(scalar(1.0))
            .terminal_weight(scalar(0.0))
            .input_weight(scalar(1.0))
    };
    let game = Game::builder(10)
        .dynamics(scalar(1.2))
        .player(p())
        .player(p())
        .build()
        .unwrap();
    let (ly, fp, gap) = both_stationary(&game);
    println!(
        "unstable start: {:?} after {} steps, gap {gap:.2e}",
        ly.method, ly.iterations
    );
    assert_eq!(fp.method, StationaryMethod::FixedPoint);
    assert!(gap < 1e-10, "{gap:e}");
}

/// The feedback certificate of a feedback solver (its x0 argument is checked for length only).
fn fb_certificate(s: &mut Solver) -> Result<FeedbackCertificate, SolveError> {
    let x0 = vec![0.0; s.game().state_dim()];
    s.certificate(&x0)
        .map(|c| c.into_feedback().expect("a feedback solver's certificate"))
}

/// From 20 states on a stage forms only the lower triangle of E_i (the triangular product): P_i
/// must still be exactly symmetric, V_1[0](x0) must be the equilibrium's cost, and the laws must
/// pass the best-response certificate. (The decoupled-vs-dense tests compare the two products:
/// a 26-state game solved dense uses the triangular one, its 12- and 14-state blocks do not.)
#[test]
fn large_stages_use_the_triangular_product_with_the_same_equilibrium() {
    for (seed, affine) in [(91u64, false), (92, true)] {
        let rg = random_game(seed, 24, &[3, 2], 12, true, affine);
        let x0 = rg.x0.clone();
        let mut fb = feedback(Game::new(rg.spec).unwrap());
        let sol = fb.solution().unwrap();
        for k in 0..=sol.horizon() {
            for i in 0..2 {
                let p = sol.cost_to_go(i, k);
                for c in 0..24 {
                    for r in 0..24 {
                        assert_eq!(p[(r, c)].to_bits(), p[(c, r)].to_bits(), "P_{i}[{k}]");
                    }
                }
            }
        }
        let v0 = sol.value(0, 0, &x0).unwrap();
        let cost = fb.equilibrium(&x0).unwrap().costs()[0];
        assert!(
            (v0 - cost).abs() <= 1e-10 * cost.abs().max(1.0),
            "{v0} vs {cost}"
        );
        let cert = fb_certificate(&mut fb).unwrap();
        println!(
            "n = 24 (triangular), affine {affine}: certificate {:.2e}",
            cert.max_gap_rel()
        );
        assert!(cert.max_gap_rel() < 1e-9, "{cert:?}");
    }
    // A 26-state game of a 12- and a 14-state block: dense (triangular product) against split
    // (full product in each block).
    let mut o = common::Opts::new(false, true);
    o.cross_in_blocks = true;
    let pl = common::planted(5, &[(12, vec![2, 2]), (14, vec![2, 2])], 40, &o);
    let (split, dense) = both_ways(pl.spec);
    assert_eq!((split.blocks().len(), dense.blocks().len()), (2, 1));
    let gap = solution_gap(split.solution().unwrap(), dense.solution().unwrap());
    println!("12 + 14 states, split (full product) vs dense (triangular): {gap:.2e}");
    assert!(gap < 1e-11, "{gap:.2e}");
}

/// One solver, two kinds: the settings name the kind, the solution says which it is, and the
/// quantities of one kind are refused (typed, not garbage) for the other.
#[test]
fn each_kind_names_itself_and_refuses_the_others_quantities() {
    let rg = random_game(95, 4, &[1, 2], 6, false, true);
    let game = Game::new(rg.spec).unwrap();
    let mut ol = Solver::new(game.clone(), SolverSettings::default()).unwrap();
    ol.solve().unwrap();
    let fb = feedback(game.clone());
    let (so, sf) = (ol.solution().unwrap(), fb.solution().unwrap());
    assert_eq!(so.equilibrium(), dgame::InformationStructure::OpenLoop);
    assert_eq!(sf.equilibrium(), dgame::InformationStructure::Feedback);
    assert!(so.costate_offset(0, 0).is_some() && sf.costate_offset(0, 0).is_none());
    assert!(so.value_offset(0, 0).is_none() && sf.value_offset(0, 0).is_some());
    assert!(so.value_constant(1, 0).is_none() && sf.value_constant(1, 0).is_some());
    let e = so.value(0, 0, &rg.x0).unwrap_err();
    assert!(
        matches!(e, SolveError::WrongEquilibrium { .. })
            && e.to_string()
                == "value functions exist for the feedback equilibrium only; this solution is open-loop",
        "{e}"
    );
    assert!(matches!(
        dgame::certify_feedback(&game, so),
        Err(SolveError::WrongEquilibrium { .. })
    ));
    let c = ol.certificate(&rg.x0).unwrap();
    assert_eq!(c.equilibrium(), dgame::InformationStructure::OpenLoop);
    assert!(c.feedback().is_none() && c.max_gap_rel() < 1e-9);
    let e = Solver::new(game, SolverSettings::feedback().with_compute_psi(true)).unwrap_err();
    assert!(
        matches!(
            e,
            BuildError::InvalidSetting {
                field: "compute_psi",
                ..
            }
        ),
        "{e}"
    );
}

/// A = 1.5, B_i = 0, Q_i = S_i = R_ii = 1, two players: no gain stabilizes it.
fn unstabilizable_game() -> Game {
    let p = || {
        Player::new(scalar(0.0))
            .state_weight(scalar(1.0))
            .terminal_weight(scalar(1.0))
            .input_weight(scalar(1.0))
    };
    Game::builder(10)
        .dynamics(scalar(1.5))
        .player(p())
        .player(p())
        .build()
        .unwrap()
}
