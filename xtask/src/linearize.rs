//! `cargo xtask linearize`: trim the model, linearize it exactly (automatic differentiation) and
//! discretize it by zero-order hold; print a readable summary, or with `--json` the whole linear model
//! as one JSON object (matrices as arrays of rows, f64 printed shortest-round-trip).

use anyhow::Context;
use rollnash_linearize::analysis::{eigenvalues, reachable_subspace};
use rollnash_linearize::serde_rows::to_rows;
use rollnash_linearize::{linearize, trim};
use rollnash_model::index::{self, pos};
use rollnash_model::{Model, NW, Params};
use std::path::PathBuf;

/// Relative singular-value tolerance of the reachable-subspace rank decisions in the summary.
const REACH_TOL: f64 = 1e-10;

/// Arguments of `cargo xtask linearize`.
#[derive(clap::Args)]
pub struct Args {
    /// Formation angle alpha_F (degrees).
    #[arg(long = "alpha-f", default_value_t = 0.0, allow_negative_numbers = true)]
    pub alpha_f: f64,
    /// Cable elevation beta at the trim (degrees, in (0, 90)).
    #[arg(long, default_value_t = 45.0, allow_negative_numbers = true)]
    pub beta: f64,
    /// Parameter file (.toml or .json; missing fields take the Table 1 values). Default: Table 1.
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Sampling frequency of the zero-order hold (Hz). Default: the parameters' f_s (50 Hz).
    #[arg(long, allow_negative_numbers = true)]
    pub fs: Option<f64>,
    /// Print one JSON object {"params", "state_names", "input_names", "trim": {"x", "u"}, "A", "B_u",
    /// "B_w", "A_d", "B_ud", "B_wd"} instead of the summary.
    #[arg(long)]
    pub json: bool,
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    // Flags first, each named as given (not as the parameter it sets).
    crate::gains::check_finite_flag("--alpha-f", args.alpha_f)?;
    if !(args.beta.is_finite() && args.beta > 0.0 && args.beta < 90.0) {
        anyhow::bail!(
            "--beta = {}: must be in (0, 90) degrees",
            rollnash_model::fmt_num(args.beta)
        );
    }
    if let Some(fs) = args.fs
        && !(Params::F_S_MIN_HZ..=Params::F_S_MAX_HZ).contains(&fs)
    {
        anyhow::bail!(
            "--fs = {}: must be in [{}, {}] Hz (rollnash_model::Params::F_S_MIN_HZ, F_S_MAX_HZ)",
            rollnash_model::fmt_num(fs),
            rollnash_model::fmt_num(Params::F_S_MIN_HZ),
            rollnash_model::fmt_num(Params::F_S_MAX_HZ)
        );
    }
    let mut params = match &args.params {
        Some(p) => {
            Params::from_path(p).with_context(|| format!("reading --params {}", p.display()))?
        }
        None => Params::default(),
    };
    if let Some(fs) = args.fs {
        params.f_s = fs;
    }
    let f_s = params.f_s;
    let model =
        Model::new(params.clone(), args.alpha_f.to_radians()).context("invalid parameters")?;
    let t = trim(&model, args.beta.to_radians()).context("trim failed")?;
    let lin = linearize(&model, &t).context("linearization failed")?;
    let dis = lin.discretize(f_s).context("discretization failed")?;

    if args.json {
        let obj = serde_json::json!({
            "params": params,
            "state_names": index::STATE_NAMES,
            "input_names": index::INPUT_NAMES,
            "trim": { "x": t.x.to_vec(), "u": t.u.to_vec() },
            "A": to_rows(&lin.a),
            "B_u": to_rows(&lin.b_u),
            "B_w": to_rows(&lin.b_w),
            "A_d": to_rows(&dis.a_d),
            "B_ud": to_rows(&dis.b_ud),
            "B_wd": to_rows(&dis.b_wd),
        });
        println!("{}", serde_json::to_string(&obj)?);
        return Ok(());
    }

    let source = args.params.as_ref().map_or_else(
        || "Table 1 defaults".to_string(),
        |p| p.display().to_string(),
    );
    println!("rollnash linearize");
    println!(
        "  alpha_F = {} deg, beta = {} deg, f_s = {} Hz (dt = {} s), parameters: {}",
        args.alpha_f, args.beta, f_s, dis.dt, source
    );
    println!(
        "  m_Q1 = {} kg, m_Q2 = {} kg, m_P = {} kg, L_r = {} m, g = {} m/s^2",
        params.m_q1, params.m_q2, params.m_p, params.l_r, params.g
    );
    println!();
    println!(
        "Trim (Gauss-Newton with exact AD Jacobian, {} iterations; max|f(x_eq, u_eq, 0)| = {:.3e}):",
        t.iterations, t.residual
    );
    println!(
        "  theta1 = {:+.6} deg   theta2 = {:+.6} deg   Fz1 = {:.6} N   Fz2 = {:.6} N",
        t.theta1().to_degrees(),
        t.theta2().to_degrees(),
        t.fz1(),
        t.fz2()
    );
    println!(
        "  fixed: phi1 = phi2 = 0, psi1 = psi2 = alpha_F = {:.6} deg, alpha1 = alpha2 = 0, beta1 = beta2 = {:.6} deg, rates 0, moments 0",
        t.x[pos(index::PSI1)].to_degrees(),
        t.x[pos(index::BETA1)].to_degrees()
    );
    let tens = model.cable_tensions(&t.x, &t.u, &[0.0; NW])?;
    let bodies = model.positions(&rollnash_model::split_state(&t.x).0);
    println!(
        "  cable tensions T1 = {:.6} N, T2 = {:.6} N (m_P g / (2 sin beta) = {:.6} N)",
        tens[0],
        tens[1],
        params.m_p * params.g / (2.0 * args.beta.to_radians().sin())
    );
    let fmt3 = |v: [f64; 3]| format!("({:+.6}, {:+.6}, {:+.6})", v[0], v[1], v[2]);
    println!(
        "  positions (m): Drone 1 {}, payload {}, Drone 2 {}",
        fmt3(bodies.drone1),
        fmt3(bodies.payload),
        fmt3(bodies.drone2)
    );
    println!();
    let eig = eigenvalues("A", &lin.a)?;
    println!("Eigenvalues of A (26, continuous time, 1/s), sorted by real part:");
    for (i, z) in eig.iter().enumerate() {
        println!("  {:2}: {:+.9} {:+.9} i", i + 1, z.re, z.im);
    }
    let max_re = eig.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
    let n_zero = eig.iter().filter(|z| z.norm() < 1e-6).count();
    println!(
        "  max real part {max_re:+.3e}; {n_zero} eigenvalues with |lambda| < 1e-6 (rigid-body/integrator modes)"
    );
    println!(
        "  (zero eigenvalues sit in Jordan blocks, so rounding splits them by up to ~sqrt(eps) ~ 1e-8)"
    );
    let eig_d = eigenvalues("A_d", &dis.a_d)?;
    let rho_d = eig_d.iter().map(|z| z.norm()).fold(0.0, f64::max);
    println!("  spectral radius of A_d = e^(A dt): {rho_d:.12}");
    println!();
    let reach = reachable_subspace(&dis.a_d, &dis.b_ud, REACH_TOL)?;
    println!(
        "Reachable subspace of (A_d, B_ud): dimension {} of {} (orthogonal staircase; a direction counts when its singular value exceeds {:.0e} * max(||A_d||_F, ||B_ud||_F) = {:.3e})",
        reach.dimension,
        lin.a.nrows(),
        REACH_TOL,
        reach.threshold
    );
    let mut dims = Vec::new();
    for tol in [1e-6, 1e-8, 1e-12] {
        dims.push(format!(
            "{tol:e}: {}",
            reachable_subspace(&dis.a_d, &dis.b_ud, tol)?.dimension
        ));
    }
    println!("  same at other relative tolerances: {}", dims.join(", "));
    let reach_1 = reachable_subspace(&dis.a_d, &dis.b_u1(), REACH_TOL)?.dimension;
    let reach_2 = reachable_subspace(&dis.a_d, &dis.b_u2(), REACH_TOL)?.dimension;
    println!(
        "  from Drone 1's inputs alone (B_u1): {reach_1}; from Drone 2's alone (B_u2): {reach_2}"
    );
    Ok(())
}
