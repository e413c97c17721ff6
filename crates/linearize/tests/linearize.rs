//! Linearization tests: AD Jacobians against central finite differences (test-only cross-check),
//! the rotation covariance of A, B_u, B_w in alpha_F, the B_u partition, serde, and error cases.

use nalgebra::DMatrix;
use rollnash_linearize::{LinearModel, LinearizeError, design_point, linearize, trim};
use rollnash_model::index::{self, X1, Y1, pos, vel};
use rollnash_model::{Model, NU, NW, NX, Params};

fn design(params: Params, alpha_f_deg: f64, beta_deg: f64) -> (Model, LinearModel) {
    let model = Model::new(params, alpha_f_deg.to_radians()).expect("valid params");
    let t = trim(&model, beta_deg.to_radians()).expect("trim exists");
    let lin = linearize(&model, &t).expect("linearizes");
    (model, lin)
}

/// Central differences of `model.dynamics::<f64>` at the trim, step `h` per variable.
fn fd_jacobians(
    model: &Model,
    lin: &LinearModel,
    h: f64,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let x0 = lin.trim.x;
    let u0 = lin.trim.u;
    let w0 = [0.0; NW];
    let f =
        |x: &[f64; NX], u: &[f64; NU], w: &[f64; NW]| model.dynamics(x, u, w).expect("evaluates");
    let mut a = DMatrix::zeros(NX, NX);
    for j in 0..NX {
        let (mut xp, mut xm) = (x0, x0);
        xp[j] += h;
        xm[j] -= h;
        let (fp, fm) = (f(&xp, &u0, &w0), f(&xm, &u0, &w0));
        for i in 0..NX {
            a[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    let mut b = DMatrix::zeros(NX, NU);
    for j in 0..NU {
        let (mut up, mut um) = (u0, u0);
        up[j] += h;
        um[j] -= h;
        let (fp, fm) = (f(&x0, &up, &w0), f(&x0, &um, &w0));
        for i in 0..NX {
            b[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    let mut bw = DMatrix::zeros(NX, NW);
    for j in 0..NW {
        let (mut wp, mut wm) = (w0, w0);
        wp[j] += h;
        wm[j] -= h;
        let (fp, fm) = (f(&x0, &u0, &wp), f(&x0, &u0, &wm));
        for i in 0..NX {
            bw[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    (a, b, bw)
}

fn max_abs_diff(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).amax()
}

#[test]
fn jacobians_match_central_differences() {
    let cases = [
        (Params::default(), 0.0, 45.0),
        (
            Params {
                m_q1: 0.62,
                m_q2: 0.47,
                m_p: 0.33,
                ..Params::default()
            },
            -60.0,
            40.0,
        ),
    ];
    for (params, alpha, beta) in cases {
        let (model, lin) = design(params, alpha, beta);
        let (a, b, bw) = fd_jacobians(&model, &lin, 1e-5);
        let (ea, eb, ew) = (
            max_abs_diff(&lin.a, &a),
            max_abs_diff(&lin.b_u, &b),
            max_abs_diff(&lin.b_w, &bw),
        );
        println!(
            "alpha_F {alpha}, beta {beta}: max |AD - FD|: A {ea:e}, B_u {eb:e}, B_w {ew:e}; max |A| {:e}",
            lin.a.amax()
        );
        assert!(
            ea < 1e-6 && eb < 1e-6 && ew < 1e-6,
            "A {ea:e}, B_u {eb:e}, B_w {ew:e}"
        );
        // The kinematic rows are exactly the identity on the rates.
        for c in 0..13 {
            for j in 0..NX {
                let expected = if j == vel(c) { 1.0 } else { 0.0 };
                assert_eq!(lin.a[(pos(c), j)], expected);
            }
        }
        // Not trivially zero: thrust moves the vertical velocity, the payload force the cables.
        assert!(lin.b_u[(vel(index::Z1), index::FZ1)] > 0.1);
        assert!(lin.b_w.column(1).amax() > 0.1);
    }
}

/// The exact similarity of a formation rotation. Rotating the whole configuration of the
/// alpha_F = 0 model by `Rz(a)` about the ground z axis maps a solution to a solution of the
/// alpha_F = a model: Drone 1's position and velocity rotate in the x-y plane, the yaw angles shift
/// by `a` (`Rz(a) Rz(psi) = Rz(psi + a)`), roll, pitch, cable angles (defined in the rotated frame S)
/// and all body-frame inputs are unchanged, and the ground-frame payload force rotates, `w' = Rz(a) w`.
/// So `x' = T x + c` with `T` = identity except the rotation `[[cos a, -sin a], [sin a, cos a]]` acting
/// on the pairs (x1, y1) and (dx1, dy1) (`c` shifts psi_1, psi_2 by a), and
/// `f_a(T x + c, u, Rz w) = T f_0(x, u, w)`. Differentiating at the trims (x_eq(a) = T x_eq(0) + c):
/// `A(a) = T A(0) T^{-1}`, `B_u(a) = T B_u(0)`, `B_w(a) = T B_w(0) Rz(a)^T`.
fn rotation_t(a: f64) -> DMatrix<f64> {
    let (s, c) = a.sin_cos();
    let mut t = DMatrix::identity(NX, NX);
    for (ix, iy) in [(pos(X1), pos(Y1)), (vel(X1), vel(Y1))] {
        t[(ix, ix)] = c;
        t[(ix, iy)] = -s;
        t[(iy, ix)] = s;
        t[(iy, iy)] = c;
    }
    t
}

#[test]
fn linearization_rotates_with_the_formation_angle() {
    let (_, lin0) = design(Params::default(), 0.0, 45.0);
    for alpha_deg in [37.0, -60.0, 90.0, 180.0] {
        let a = f64::to_radians(alpha_deg);
        let (_, lin) = design(Params::default(), alpha_deg, 45.0);
        let t = rotation_t(a);
        let ti = t.transpose(); // T is orthogonal
        let (s, c) = a.sin_cos();
        let rz = DMatrix::from_row_slice(3, 3, &[c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0]);
        let ea = max_abs_diff(&lin.a, &(&t * &lin0.a * &ti));
        let eb = max_abs_diff(&lin.b_u, &(&t * &lin0.b_u));
        let ew = max_abs_diff(&lin.b_w, &(&t * &lin0.b_w * rz.transpose()));
        assert!(
            ea < 1e-11 && eb < 1e-11 && ew < 1e-11,
            "alpha {alpha_deg}: A {ea:e}, B_u {eb:e}, B_w {ew:e}"
        );
        // The trims map the same way (Drone 1 at the origin, yaw = alpha_F, the rest equal).
        for i in 0..NX {
            let expected = if i == pos(index::PSI1) || i == pos(index::PSI2) {
                lin0.trim.x[i] + a
            } else {
                lin0.trim.x[i]
            };
            assert!(
                (lin.trim.x[i] - expected).abs() < 1e-13,
                "trim state {}",
                index::STATE_NAMES[i]
            );
        }
        // Non-trivial: for alpha_F != 0 the matrices really differ from alpha_F = 0 ones.
        assert!(max_abs_diff(&lin.b_w, &lin0.b_w) > 1e-3);
    }
}

#[test]
fn partition_and_discretization_shapes() {
    let model = Model::new(Params::default(), 0.0).expect("valid");
    let (t, lin, dis) = design_point(&model, 45f64.to_radians(), 50.0).expect("design point");
    assert_eq!(t, lin.trim);
    assert_eq!(
        (lin.a.shape(), lin.b_u.shape(), lin.b_w.shape()),
        ((NX, NX), (NX, NU), (NX, NW))
    );
    assert_eq!(
        (dis.a_d.shape(), dis.b_ud.shape(), dis.b_wd.shape()),
        ((NX, NX), (NX, NU), (NX, NW))
    );
    assert_eq!(dis.dt, 0.02);
    let (b1, b2) = (lin.b_u1(), lin.b_u2());
    assert_eq!((b1.shape(), b2.shape()), ((NX, 4), (NX, 4)));
    for i in 0..NX {
        for j in 0..4 {
            assert_eq!(b1[(i, j)], lin.b_u[(i, j)]);
            assert_eq!(b2[(i, j)], lin.b_u[(i, j + 4)]);
            assert_eq!(dis.b_u1()[(i, j)], dis.b_ud[(i, j)]);
            assert_eq!(dis.b_u2()[(i, j)], dis.b_ud[(i, j + 4)]);
        }
    }
    // Drone 1's thrust acts on Drone 1's vertical acceleration; Drone 2's moments on Drone 2's attitude only.
    assert!(b1[(vel(index::Z1), 0)] > 0.0);
    for c in [index::PHI1, index::THETA1, index::PSI1] {
        for j in 1..4 {
            assert_eq!(b2[(vel(c), j)], 0.0);
        }
    }
    // Discrete model consistency: A_d B_ud relation to first order, A_d ~ I + A dt.
    let approx = DMatrix::identity(NX, NX) + &lin.a * dis.dt;
    assert!(
        max_abs_diff(&dis.a_d, &approx) < 0.5 * dis.dt * dis.dt * (lin.a.norm().powi(2)) + 1e-12
    );
}

#[test]
fn serde_writes_arrays_of_rows_and_round_trips() {
    let model = Model::new(Params::default(), 0.3).expect("valid");
    let (_, lin, dis) = design_point(&model, 0.8, 50.0).expect("design point");
    let json = serde_json::to_value(&lin).expect("serializes");
    let rows = json["a"].as_array().expect("array of rows");
    assert_eq!(rows.len(), NX);
    assert_eq!(rows[3].as_array().expect("row").len(), NX);
    assert_eq!(rows[3][4].as_f64(), Some(lin.a[(3, 4)]));
    assert_eq!(json["b_u"][5].as_array().expect("row").len(), NU);
    // serde_json prints the shortest representation that round-trips (ryu): a correctly rounded
    // parser (std's) gets every bit back.
    let text = serde_json::to_string(&lin).expect("to string");
    for i in 0..NX {
        for j in 0..NX {
            let printed = serde_json::to_string(&lin.a[(i, j)]).expect("number");
            assert!(text.contains(&printed));
            assert_eq!(
                printed.parse::<f64>().expect("parses").to_bits(),
                lin.a[(i, j)].to_bits()
            );
        }
    }
    // serde_json's own default float parser is not correctly rounded (it may be off by one ulp
    // without its `float_roundtrip` feature), so the struct round trip is checked to 1 ulp.
    let ulp_close = |a: &DMatrix<f64>, b: &DMatrix<f64>| {
        a.shape() == b.shape()
            && a.iter()
                .zip(b.iter())
                .all(|(x, y)| (x - y).abs() <= 2.3e-16 * x.abs())
    };
    let back: LinearModel = serde_json::from_str(&text).expect("parses");
    assert!(
        ulp_close(&back.a, &lin.a)
            && ulp_close(&back.b_u, &lin.b_u)
            && ulp_close(&back.b_w, &lin.b_w)
    );
    assert_eq!(back.trim.x.len(), NX);
    let dis_back: rollnash_linearize::DiscreteModel =
        serde_json::from_str(&serde_json::to_string(&dis).expect("to string")).expect("parses");
    assert!(
        ulp_close(&dis_back.a_d, &dis.a_d)
            && ulp_close(&dis_back.b_ud, &dis.b_ud)
            && ulp_close(&dis_back.b_wd, &dis.b_wd)
    );
    assert_eq!(dis_back.dt, dis.dt);
    // Ragged rows are rejected with a message naming the row.
    let mut bad = json.clone();
    bad["b_w"][2] = serde_json::json!([1.0, 2.0]);
    let err = serde_json::from_value::<LinearModel>(bad).expect_err("ragged");
    assert!(err.to_string().contains("row 2"), "{err}");
}

#[test]
fn bad_inputs_give_typed_errors() {
    let model0 = Model::new(Params::default(), 0.0).expect("valid");
    let model1 = Model::new(Params::default(), 0.5).expect("valid");
    let t0 = trim(&model0, 0.7).expect("trim");
    assert!(matches!(
        linearize(&model1, &t0),
        Err(LinearizeError::AlphaFMismatch { .. })
    ));
    let lin = linearize(&model0, &t0).expect("linearizes");
    for f_s in [0.0, -50.0, f64::NAN, f64::INFINITY] {
        assert!(
            matches!(
                lin.discretize(f_s),
                Err(LinearizeError::InvalidSampleRate { .. })
            ),
            "f_s = {f_s}"
        );
    }
    let mut broken = lin.clone();
    broken.b_w[(4, 1)] = f64::NAN;
    assert!(matches!(
        broken.discretize(50.0),
        Err(LinearizeError::NonFiniteMatrix {
            matrix: "B_w",
            row: 4,
            col: 1
        })
    ));
    let mut wrong = lin.clone();
    wrong.b_u = DMatrix::zeros(NX, 3);
    assert!(matches!(
        wrong.discretize(50.0),
        Err(LinearizeError::DimensionMismatch { matrix: "B_u", .. })
    ));
    // A trim with a NaN state is reported by the model, not a panic.
    let mut t_bad = t0.clone();
    t_bad.x[7] = f64::NAN;
    assert!(matches!(
        linearize(&model0, &t_bad),
        Err(LinearizeError::Model(_))
    ));
    assert!(matches!(
        design_point(&model0, 2.0, 50.0),
        Err(LinearizeError::Trim(_))
    ));
}

/// Structure the physics fixes: Drone i's attitude (phi_i, theta_i, psi_i and rates) is driven only by
/// its own body moments (the attitude block of G is separate and thrust acts at the centre of mass),
/// so it is unreachable from the other drone's inputs; the whole state is reachable from both.
#[test]
fn reachable_subspaces_follow_the_attitude_decoupling() {
    use rollnash_linearize::analysis::reachable_subspace;
    let model = Model::new(Params::default(), 0.0).expect("valid");
    let (_, _, dis) = design_point(&model, 45f64.to_radians(), 50.0).expect("design point");
    let att = |d: usize| -> Vec<usize> {
        let c = if d == 1 {
            [index::PHI1, index::THETA1, index::PSI1]
        } else {
            [index::PHI2, index::THETA2, index::PSI2]
        };
        c.iter().flat_map(|&c| [pos(c), vel(c)]).collect()
    };
    let full = reachable_subspace(&dis.a_d, &dis.b_ud, 1e-10).expect("ok");
    assert_eq!(full.dimension, NX);
    for (b, other) in [(dis.b_u1(), 2), (dis.b_u2(), 1)] {
        let r = reachable_subspace(&dis.a_d, &b, 1e-10).expect("ok");
        let k = r.dimension;
        assert!((r.basis.transpose() * &r.basis - DMatrix::<f64>::identity(k, k)).amax() < 1e-12);
        assert!(
            k <= NX - 6,
            "reachable dimension {k} from one drone's inputs"
        );
        for &i in &att(other) {
            assert!(
                r.basis.row(i).amax() < 1e-12,
                "state {} reached from the other drone",
                index::STATE_NAMES[i]
            );
        }
    }
}

/// The spectrum of A is invariant under the formation rotation (a similarity), and the eigenvalue
/// routine copes with the many zero eigenvalues in Jordan blocks at every alpha_F.
#[test]
fn spectrum_is_the_same_for_every_formation_angle() {
    use rollnash_linearize::analysis::eigenvalues;
    let (_, lin0) = design(Params::default(), 0.0, 45.0);
    let e0 = eigenvalues("A", &lin0.a).expect("eigenvalues");
    assert_eq!(e0.len(), NX);
    let osc = |e: &[nalgebra::Complex<f64>]| {
        let mut w: Vec<f64> = e.iter().filter(|z| z.norm() > 1e-3).map(|z| z.im).collect();
        w.sort_by(f64::total_cmp);
        w
    };
    let w0 = osc(&e0);
    assert_eq!(w0.len(), 8, "four undamped pendulum pairs: {w0:?}");
    for alpha in [-60.0, 37.0, 120.0] {
        for beta in [45.0, 40.0] {
            let (_, lin) = design(Params::default(), alpha, beta);
            let e = eigenvalues("A", &lin.a).expect("eigenvalues converge");
            assert_eq!(e.len(), NX);
            assert!(e.iter().all(|z| z.re.abs() < 1e-6), "undamped model: {e:?}");
            if beta == 45.0 {
                let w = osc(&e);
                assert_eq!(w.len(), w0.len());
                for (a, b) in w.iter().zip(&w0) {
                    assert!((a - b).abs() < 1e-9, "alpha {alpha}: {a} vs {b}");
                }
            }
        }
    }
}
