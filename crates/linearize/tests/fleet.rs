//! Trim and linearization of N drones (`rollnash_linearize::fleet`):
//! - N = 2 agrees with the two-drone trim (Gauss-Newton on the closed form) and its linearization;
//! - N = 3, 4, 6: the trim's residual is below 1e-12, a regular formation of equal drones has equal
//!   tensions and thrusts, followers roll; the dual-number Jacobians agree with central differences
//!   (a cross-check); the ZOH agrees with the exponential series;
//! - errors: beta out of range, cables that cannot hold the payload.

use nalgebra::DMatrix;
use rollnash_linearize::{FleetTrimError, fleet_linearize, fleet_trim, linearize, trim};
use rollnash_model::{Fleet, FleetParams, Model, Params};

fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).amax() / b.amax().max(1.0)
}

#[test]
fn two_drones_agree_with_the_two_drone_pipeline() {
    let mut p = Params::default();
    for (m2, alpha_f, beta_deg) in [(0.55, 0.0, 45.0), (0.7, 0.6, 40.0), (0.45, -1.0, 55.0)] {
        p.m_q2 = m2;
        let model = Model::new(p.clone(), alpha_f).unwrap();
        let t2 = trim(&model, f64::to_radians(beta_deg)).unwrap();
        let fleet = Fleet::new(FleetParams::regular(2, &p), alpha_f).unwrap();
        let tn = fleet_trim(&fleet, f64::to_radians(beta_deg)).unwrap();
        let dx =
            t2.x.iter()
                .zip(&tn.x)
                .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
        let du =
            t2.u.iter()
                .zip(&tn.u)
                .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
        let l2 = linearize(&model, &t2).unwrap();
        let ln = fleet_linearize(&fleet, &tn).unwrap();
        let (ea, eb) = (rel(&ln.a, &l2.a), rel(&ln.b_u, &l2.b_u));
        let ew = rel(&ln.b_w, &l2.b_w);
        println!(
            "m_Q2 = {m2}, alpha_F = {alpha_f}, beta = {beta_deg}: trim |dx| {dx:.1e}, |du| {du:.1e}; A {ea:.1e}, B_u {eb:.1e}, B_w {ew:.1e}; residual {:.1e}",
            tn.residual
        );
        assert!(dx < 1e-12 && du < 1e-12, "{dx:e} {du:e}");
        assert!(
            ea < 1e-10 && eb < 1e-10 && ew < 1e-10,
            "{ea:e} {eb:e} {ew:e}"
        );
    }
}

#[test]
fn regular_formations_trim_symmetrically() {
    for n in [3, 4, 6] {
        let fleet = Fleet::new(FleetParams::regular(n, &Params::default()), 0.3).unwrap();
        let t = fleet_trim(&fleet, 45f64.to_radians()).unwrap();
        let lay = fleet.layout();
        let spread = |v: &[f64]| {
            let (lo, hi) = v
                .iter()
                .fold((f64::MAX, f64::MIN), |(l, h), &x| (l.min(x), h.max(x)));
            (hi - lo) / hi.abs()
        };
        let thrusts: Vec<f64> = (0..n).map(|j| t.u[4 * j]).collect();
        let rolls: Vec<f64> = (0..n).map(|j| t.x[2 * lay.attitude(j)]).collect();
        println!(
            "N = {n}: residual {:.1e}, tensions {:?}, thrusts {:?}, rolls (deg) {:?}",
            t.residual,
            t.tensions,
            thrusts,
            rolls.iter().map(|r| r.to_degrees()).collect::<Vec<_>>()
        );
        assert!(t.residual <= 1e-12);
        assert!(spread(&t.tensions) < 1e-12, "{:?}", t.tensions);
        assert!(spread(&thrusts) < 1e-12, "{thrusts:?}");
        // The payload's weight shared equally: N T sin(beta) = m_P g.
        let p = Params::default();
        let expect = p.m_p * p.g / (n as f64 * 45f64.to_radians().sin());
        assert!((t.tensions[0] - expect).abs() < 1e-12 * expect);
        // Drone 1 leans along x only; the followers at other azimuths need roll too.
        assert!(rolls[0].abs() < 1e-12);
        assert!(rolls[1].abs() > 1e-3, "{rolls:?}");
    }
}

#[test]
fn jacobians_agree_with_central_differences_and_the_zoh_with_the_series() {
    let fleet = Fleet::new(FleetParams::regular(3, &Params::default()), 0.2).unwrap();
    let t = fleet_trim(&fleet, 45f64.to_radians()).unwrap();
    let lin = fleet_linearize(&fleet, &t).unwrap();
    let lay = fleet.layout();
    let f = |x: &[f64], u: &[f64]| {
        let mut dx = vec![0.0; lay.nx()];
        fleet
            .dynamics(x, u, &[0.0; 3], &mut fleet.workspace(), &mut dx)
            .unwrap();
        dx
    };
    let h = 1e-6;
    let mut worst = 0.0_f64;
    for k in 0..lay.nx() {
        let (mut xp, mut xm) = (t.x.clone(), t.x.clone());
        xp[k] += h;
        xm[k] -= h;
        let (fp, fm) = (f(&xp, &t.u), f(&xm, &t.u));
        for i in 0..lay.nx() {
            worst = worst.max(((fp[i] - fm[i]) / (2.0 * h) - lin.a[(i, k)]).abs());
        }
    }
    for k in 0..lay.nu() {
        let (mut up, mut um) = (t.u.clone(), t.u.clone());
        up[k] += h;
        um[k] -= h;
        let (fp, fm) = (f(&t.x, &up), f(&t.x, &um));
        for i in 0..lay.nx() {
            worst = worst.max(((fp[i] - fm[i]) / (2.0 * h) - lin.b_u[(i, k)]).abs());
        }
    }
    println!("N = 3: max |dual-number Jacobian - central difference| = {worst:.1e}");
    assert!(worst < 1e-6, "{worst:e}");

    let d = lin.discretize(50.0).unwrap();
    let dt = d.dt;
    // e^{A dt} by its series (||A dt|| is small at 50 Hz).
    let n = lin.a.nrows();
    let mut term = DMatrix::<f64>::identity(n, n);
    let mut series = term.clone();
    let mut int_term = DMatrix::<f64>::identity(n, n) * dt;
    let mut integral = int_term.clone();
    for k in 1..25 {
        term = &term * &lin.a * (dt / k as f64);
        series += &term;
        int_term = &int_term * &lin.a * (dt / (k + 1) as f64);
        integral += &int_term;
    }
    let e_a = rel(&d.a_d, &series);
    let e_b = rel(&d.b_ud, &(&integral * &lin.b_u));
    println!("N = 3 ZOH vs series: A_d {e_a:.1e}, B_ud {e_b:.1e}");
    assert!(e_a < 1e-13 && e_b < 1e-13, "{e_a:e} {e_b:e}");
    assert_eq!(d.b_ud.shape(), (36, 12));
    assert_eq!(d.b_wd.shape(), (36, 3));
}

#[test]
fn errors_name_the_cause() {
    let fleet = Fleet::new(FleetParams::regular(3, &Params::default()), 0.0).unwrap();
    for beta in [0.0, 90f64.to_radians(), f64::NAN] {
        assert!(matches!(
            fleet_trim(&fleet, beta),
            Err(FleetTrimError::InvalidBeta { .. })
        ));
    }
    // Two drones at azimuths 0 and 90 deg cannot hold the payload still: their cables' horizontal
    // pulls do not cancel. The formation check names the azimuths before any solve.
    let mut fp = FleetParams::regular(2, &Params::default());
    fp.drones[1].azimuth_deg = 90.0;
    let fleet = Fleet::new(fp, 0.0).unwrap();
    let e = fleet_trim(&fleet, 45f64.to_radians()).unwrap_err();
    assert!(
        matches!(
            e,
            FleetTrimError::Model(rollnash_model::FleetError::OneSided { .. })
        ),
        "{e}"
    );
    assert_eq!(
        e.to_string(),
        "no trim: drone azimuths (azimuth_deg) [0, 90] leave a gap of 270 deg between neighbours, \
         more than 180 deg: the drones must surround the payload, or their cables cannot hold it"
    );
    // Three drones at one azimuth: one place.
    let mut fp = FleetParams::regular(3, &Params::default());
    for d in &mut fp.drones {
        d.azimuth_deg = 30.0;
    }
    let e = fleet_trim(&Fleet::new(fp, 0.0).unwrap(), 45f64.to_radians()).unwrap_err();
    assert!(
        e.to_string().starts_with(
            "no trim: drones 1 and 2 are at the same place: azimuth_deg = 30 and l_r = 1 m"
        ),
        "{e}"
    );
    // A gap of exactly 180 deg is the paper's pair, which hangs.
    let fp = FleetParams::regular(2, &Params::default());
    assert!(fp.check_formation().is_ok());
}

/// Cables in one vertical plane (azimuths 0 and 180 deg only) do not span space: the normal
/// equations are singular and the smallest-norm tensions come from the pseudo-inverse. By
/// symmetry the drones on one side share their side's load equally (whatever their cable lengths).
#[test]
fn planar_formations_trim_with_the_smallest_norm_tensions() {
    let p = Params::default();
    let beta = 45f64.to_radians();
    for (azimuths, expected) in [
        // T1 = T2 + T3 (horizontal balance), T1 + T2 + T3 = m_P g / sin beta; smallest norm: T2 = T3.
        (vec![0.0, 180.0, 180.0], vec![2.0, 1.0, 1.0]),
        (vec![0.0, 0.0, 180.0, 180.0], vec![1.0, 1.0, 1.0, 1.0]),
    ] {
        let mut fp = FleetParams::regular(azimuths.len(), &p);
        for (j, (d, a)) in fp.drones.iter_mut().zip(&azimuths).enumerate() {
            d.azimuth_deg = *a;
            // Drones on one azimuth need their own cable lengths, or they would be one point
            // (`check_formation`); the tensions depend on the cable directions only.
            d.l_r = 1.0 + 0.1 * j as f64;
        }
        let fleet = Fleet::new(fp, 0.0).unwrap();
        let t = fleet_trim(&fleet, beta).unwrap();
        let unit = p.m_p * p.g / (beta.sin() * expected.iter().sum::<f64>());
        println!(
            "azimuths {azimuths:?}: tensions {:?}, residual {:.1e}",
            t.tensions, t.residual
        );
        assert!(t.residual < 1e-12);
        for (tj, e) in t.tensions.iter().zip(&expected) {
            assert!((tj - e * unit).abs() < 1e-12 * unit, "{tj} vs {}", e * unit);
        }
        fleet_linearize(&fleet, &t).unwrap();
    }
}
