//! The N-drone model (`rollnash_model::fleet`):
//! - N = 2: equal to the two-drone closed form (`Model`) at random states, parameters and alpha_F:
//!   G, dynamics, tensions, energy, positions, names;
//! - N = 3, 4, 6: energy conserved with zero inputs, the error shrinking with RK4's order; the
//!   payload's Newton equation holds with the tensions from each drone's own equation (the payload's
//!   acceleration from an independent chain differentiated by hyper-dual numbers); rotating the whole
//!   formation by alpha_F rotates the accelerations;
//! - errors name the drone, the field, the entry; `dynamics` with a workspace does not allocate.

mod common;
use common::*;
use num_dual::HyperDual64;
use rand::RngExt;
use rollnash_model::index::{COORD_NAMES, INPUT_NAMES, STATE_NAMES};
use rollnash_model::integrate::rk4;
use rollnash_model::{
    DroneParams, Fleet, FleetError, FleetParams, Model, NQ, NU, NW, NX, Params, join_state,
};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;
thread_local! { static ALLOCS: Cell<usize> = const { Cell::new(0) }; }
// SAFETY: forwards to the system allocator; only counts.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;

fn rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = max_abs(b).max(1.0);
    a.iter()
        .zip(b)
        .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

#[test]
fn two_drones_equal_the_closed_form() {
    let mut r = rng(11);
    let mut worst = [0.0_f64; 5];
    for case in 0..40 {
        let (p, alpha_f) = if case == 0 {
            (Params::default(), 0.0)
        } else {
            random_params(&mut r)
        };
        let model = Model::new(p.clone(), alpha_f).unwrap();
        let fleet = Fleet::new(FleetParams::regular(2, &p), alpha_f).unwrap();
        let mut q = random_q(&mut r);
        // Keep away from the singularities (pitch or cable elevation near 90 deg).
        for i in [4, 7, 9, 11] {
            q[i] *= 0.8;
        }
        let dq = random_dq(&mut r, 1.0);
        let (u, w) = (random_u(&mut r), random_w(&mut r));
        let x = join_state(&q, &dq);

        let g2 = model.mass_matrix(&q);
        let gn = fleet.mass_matrix(&q).unwrap();
        let g2f: Vec<f64> = g2.iter().flatten().copied().collect();
        worst[0] = worst[0].max(rel(&gn, &g2f));

        let dx2 = model.dynamics(&x, &u, &w).unwrap();
        let mut work = fleet.workspace::<f64>();
        let mut dxn = vec![0.0; NX];
        fleet.dynamics(&x, &u, &w, &mut work, &mut dxn).unwrap();
        worst[1] = worst[1].max(rel(&dxn, &dx2));

        let t2 = model.cable_tensions(&x, &u, &w).unwrap();
        let tn = fleet.cable_tensions(&x, &u, &w).unwrap();
        worst[2] = worst[2].max(rel(&tn, &t2));

        let (e2, en) = (model.energy(&x), fleet.energy(&x).unwrap());
        worst[3] = worst[3].max(rel(
            &[en.kinetic, en.potential],
            &[e2.kinetic, e2.potential],
        ));

        let (p2, pn) = (model.positions(&q), fleet.positions(&q).unwrap());
        let a: Vec<f64> = [pn.drones[0], pn.payload, pn.drones[1]].concat();
        let b: Vec<f64> = [p2.drone1, p2.payload, p2.drone2].concat();
        worst[4] = worst[4].max(rel(&a, &b));
    }
    println!(
        "N = 2 vs closed form, max relative difference: G {:.2e}, dx {:.2e}, tensions {:.2e}, energy {:.2e}, positions {:.2e}",
        worst[0], worst[1], worst[2], worst[3], worst[4]
    );
    for (what, v) in ["G", "dynamics", "tensions", "energy", "positions"]
        .iter()
        .zip(worst)
    {
        assert!(v < 1e-12, "{what}: {v:e}");
    }
    let lay = Fleet::new(FleetParams::regular(2, &Params::default()), 0.0)
        .unwrap()
        .layout();
    assert_eq!(lay.coord_names(), COORD_NAMES);
    assert_eq!(lay.state_names(), STATE_NAMES);
    assert_eq!(lay.input_names(), INPUT_NAMES);
    assert_eq!((lay.nq(), lay.nx(), lay.nu()), (NQ, NX, NU));
}

/// A start near the regular trim configuration with random rates.
fn start(fleet: &Fleet, r: &mut rand_chacha::ChaCha8Rng) -> Vec<f64> {
    let lay = fleet.layout();
    let mut x = vec![0.0; lay.nx()];
    for j in 0..lay.drones() {
        let (c, a) = (lay.cable(j), lay.attitude(j));
        x[2 * c] = r.random_range(-0.2..0.2);
        x[2 * (c + 1)] = 0.785 + r.random_range(-0.1..0.1);
        for i in 0..3 {
            x[2 * (a + i)] = r.random_range(-0.2..0.2);
        }
    }
    for v in x.iter_mut().skip(1).step_by(2) {
        *v = r.random_range(-1.5..1.5);
    }
    x
}

fn energy_drift<const N: usize>(n: usize, steps: usize) -> f64 {
    let fleet = Fleet::new(FleetParams::regular(n, &Params::default()), 0.3).unwrap();
    let x0: [f64; N] = start(&fleet, &mut rng(n as u64)).try_into().unwrap();
    let (u, w) = (vec![0.0; fleet.layout().nu()], [0.0; NW]);
    let mut work = fleet.workspace::<f64>();
    let f = |x: &[f64; N]| -> Result<[f64; N], FleetError> {
        let mut dx = [0.0; N];
        fleet.dynamics(x, &u, &w, &mut work, &mut dx)?;
        Ok(dx)
    };
    let x1 = rk4(f, &x0, 1.0, steps).unwrap();
    let e0 = fleet.energy(&x0).unwrap().total();
    let e1 = fleet.energy(&x1).unwrap().total();
    (e1 - e0).abs() / e0.abs().max(1.0)
}

#[test]
fn energy_is_conserved_without_inputs_for_three_four_and_six_drones() {
    for (n, coarse, fine) in [
        (3, energy_drift::<36>(3, 50), energy_drift::<36>(3, 100)),
        (4, energy_drift::<46>(4, 50), energy_drift::<46>(4, 100)),
        (6, energy_drift::<66>(6, 50), energy_drift::<66>(6, 100)),
    ] {
        let ratio = coarse / fine;
        println!(
            "N = {n}: relative energy drift over 1 s {coarse:.2e} (h = 20 ms), {fine:.2e} (h = 10 ms), ratio {ratio:.1}"
        );
        assert!(fine < 1e-5, "N = {n}: drift {fine:e}");
        // RK4: the error falls by about 2^4 when the step halves.
        assert!(ratio > 12.0, "N = {n}: ratio {ratio}");
    }
}

/// rho_j from the conventions, written independently (a rotation matrix, degrees to radians).
fn rho<T: D>(alpha_f: f64, gamma_deg: f64, a: T, b: T) -> [T; 3] {
    let v = [b.cos() * a.cos(), b.cos() * a.sin(), b.sin()];
    matvec(&rz(T::from(alpha_f + gamma_deg.to_radians())), &v)
}

#[test]
fn the_payload_obeys_newton_with_the_cable_tensions() {
    let mut r = rng(5);
    for n in [3, 4, 6] {
        let mut fp = FleetParams::regular(n, &Params::default());
        for (j, d) in fp.drones.iter_mut().enumerate() {
            d.m_q *= 1.0 + 0.1 * j as f64;
            d.l_r *= 1.0 - 0.05 * j as f64;
        }
        let alpha_f = 0.4;
        let fleet = Fleet::new(fp.clone(), alpha_f).unwrap();
        let lay = fleet.layout();
        let x = start(&fleet, &mut r);
        let u: Vec<f64> = (0..lay.nu())
            .map(|i| {
                if i % 4 == 0 {
                    r.random_range(3.0..9.0)
                } else {
                    r.random_range(-0.02..0.02)
                }
            })
            .collect();
        let w = [0.3, -0.2, 0.1];
        let mut work = fleet.workspace::<f64>();
        let mut dx = vec![0.0; lay.nx()];
        fleet.dynamics(&x, &u, &w, &mut work, &mut dx).unwrap();
        // xi_P(q(t)) = xi_Q1 - L_1 rho_1; its second time derivative is the eps1 eps2 part at
        // q + (eps1 + eps2) dq + eps1 eps2 ddq.
        let (c1, l1) = (lay.cable(0), fp.drones[0].l_r);
        let hd = |i: usize| HyperDual64::new(x[2 * i], x[2 * i + 1], x[2 * i + 1], dx[2 * i + 1]);
        let r1 = rho(alpha_f, fp.drones[0].azimuth_deg, hd(c1), hd(c1 + 1));
        let a_p: [f64; 3] = std::array::from_fn(|i| (hd(i) - r1[i] * l1).eps1eps2);
        let t = fleet.cable_tensions(&x, &u, &w).unwrap();
        let mut residual = [0.0; 3];
        for i in 0..3 {
            residual[i] = fp.m_p * a_p[i] - w[i] + if i == 2 { fp.m_p * fp.g } else { 0.0 };
        }
        for (j, tj) in t.iter().enumerate() {
            let c = lay.cable(j);
            let rj = rho(alpha_f, fp.drones[j].azimuth_deg, x[2 * c], x[2 * (c + 1)]);
            for i in 0..3 {
                residual[i] -= tj * rj[i];
            }
        }
        let scale = t.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
        println!(
            "N = {n}: tensions {t:?}, payload equation residual {:.2e}",
            max_abs(&residual)
        );
        assert!(max_abs(&residual) < 1e-11 * scale, "N = {n}: {residual:?}");
    }
}

#[test]
fn rotating_the_formation_rotates_the_accelerations() {
    let mut r = rng(9);
    let a = 0.7_f64;
    let (s, c) = a.sin_cos();
    for n in [3, 5] {
        let fp = FleetParams::regular(n, &Params::default());
        let (f0, fa) = (
            Fleet::new(fp.clone(), 0.0).unwrap(),
            Fleet::new(fp, a).unwrap(),
        );
        let lay = f0.layout();
        let x0 = start(&f0, &mut r);
        let mut xa = x0.clone();
        // (x1, y1) and (dx1, dy1) rotated by a, every yaw turned by a.
        xa[0] = c * x0[0] - s * x0[2];
        xa[2] = s * x0[0] + c * x0[2];
        xa[1] = c * x0[1] - s * x0[3];
        xa[3] = s * x0[1] + c * x0[3];
        for j in 0..n {
            xa[2 * (lay.attitude(j) + 2)] += a;
        }
        let u: Vec<f64> = (0..lay.nu())
            .map(|i| {
                if i % 4 == 0 {
                    6.0
                } else {
                    r.random_range(-0.02..0.02)
                }
            })
            .collect();
        let w = [0.0; 3];
        let (mut d0, mut da) = (vec![0.0; lay.nx()], vec![0.0; lay.nx()]);
        f0.dynamics(&x0, &u, &w, &mut f0.workspace(), &mut d0)
            .unwrap();
        fa.dynamics(&xa, &u, &w, &mut fa.workspace(), &mut da)
            .unwrap();
        let mut expect = d0.clone();
        expect[1] = c * d0[1] - s * d0[3];
        expect[3] = s * d0[1] + c * d0[3];
        expect[0] = c * d0[0] - s * d0[2];
        expect[2] = s * d0[0] + c * d0[2];
        let e = rel(&da, &expect);
        println!("N = {n}: rotated formation, max relative difference {e:.2e}");
        assert!(e < 1e-12, "N = {n}: {e:e}");
    }
}

#[test]
fn dynamics_with_a_workspace_does_not_allocate() {
    let fleet = Fleet::new(FleetParams::regular(4, &Params::default()), 0.1).unwrap();
    let x = start(&fleet, &mut rng(1));
    let u = vec![6.0; fleet.layout().nu()];
    let mut work = fleet.workspace::<f64>();
    let mut dx = vec![0.0; x.len()];
    fleet
        .dynamics(&x, &u, &[0.0; 3], &mut work, &mut dx)
        .unwrap();
    let before = ALLOCS.with(Cell::get);
    for _ in 0..10 {
        fleet
            .dynamics(&x, &u, &[0.0; 3], &mut work, &mut dx)
            .unwrap();
    }
    assert_eq!(ALLOCS.with(Cell::get) - before, 0);
}

#[test]
fn bad_input_is_named() {
    let p = Params::default();
    for n in [0, 1, 17] {
        let e = Fleet::new(FleetParams::regular(n, &p), 0.0).unwrap_err();
        assert!(matches!(e, FleetError::DroneCount { drones } if drones == n));
    }
    let mut fp = FleetParams::regular(3, &p);
    fp.drones[2].m_q = -1.0;
    let e = Fleet::new(fp, 0.0).unwrap_err();
    assert_eq!(
        e.to_string(),
        "drone 3: parameter `m_q` must be > 0 (got -1)"
    );
    let mut fp = FleetParams::regular(3, &p);
    fp.drones[1].inertia_q[0][1] = 0.5;
    let e = Fleet::new(fp, 0.0).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("drone 2: inertia `inertia_q` is not symmetric"),
        "{e}"
    );
    let mut fp = FleetParams::regular(3, &p);
    fp.drones[0].azimuth_deg = f64::NAN;
    assert!(
        Fleet::new(fp, 0.0)
            .unwrap_err()
            .to_string()
            .starts_with("drone 1: parameter `azimuth_deg`")
    );
    let mut fp = FleetParams::regular(3, &p);
    fp.m_p = 0.0;
    assert_eq!(
        Fleet::new(fp, 0.0).unwrap_err().to_string(),
        "parameter `m_p` must be > 0 (got 0)"
    );
    // Irregular formations are fine: three drones on one side.
    let mut fp = FleetParams::regular(3, &p);
    fp.drones[2] = DroneParams {
        m_q: 0.4,
        inertia_q: p.inertia_q1,
        l_r: 0.8,
        azimuth_deg: 100.0,
    };
    assert!(Fleet::new(fp, 0.0).is_ok());

    let fleet = Fleet::new(FleetParams::regular(3, &p), 0.0).unwrap();
    let lay = fleet.layout();
    let mut work = fleet.workspace::<f64>();
    let mut x = start(&fleet, &mut rng(2));
    let u = vec![6.0; lay.nu()];
    let mut dx = vec![0.0; lay.nx()];
    assert!(matches!(
        fleet.dynamics(&x[1..], &u, &[0.0; 3], &mut work, &mut dx),
        Err(FleetError::Length {
            what: "x",
            expected: 36,
            found: 35
        })
    ));
    assert!(matches!(
        fleet.dynamics(&x, &u[1..], &[0.0; 3], &mut work, &mut dx),
        Err(FleetError::Length {
            what: "u",
            expected: 12,
            ..
        })
    ));
    let i = 2 * (lay.cable(2) + 1) + 1; // dbeta3
    x[i] = f64::NAN;
    let e = fleet
        .dynamics(&x, &u, &[0.0; 3], &mut work, &mut dx)
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        format!("state entry `dbeta3` (index {i}) is not finite")
    );
    x[i] = 0.0;
    x[2 * (lay.cable(1) + 1)] = std::f64::consts::FRAC_PI_2; // beta2 = 90 deg
    let e = fleet
        .dynamics(&x, &u, &[0.0; 3], &mut work, &mut dx)
        .unwrap_err();
    assert!(
        matches!(&e, FleetError::MassMatrixNotPositiveDefinite { coordinate, .. } if coordinate == "alpha2"),
        "{e}"
    );
}

/// Dual numbers pass through the N-drone model (what an exact linearization needs): the real part
/// is the f64 result to round-off, and the derivative along a direction equals the difference of two
/// evaluations to the order of a central difference (a cross-check only).
#[test]
fn dual_numbers_give_the_directional_derivative() {
    use num_dual::Dual64;
    let fleet = Fleet::new(FleetParams::regular(3, &Params::default()), 0.2).unwrap();
    let lay = fleet.layout();
    let mut r = rng(4);
    let x = start(&fleet, &mut r);
    let dir: Vec<f64> = (0..lay.nx()).map(|_| r.random_range(-1.0..1.0)).collect();
    let u: Vec<f64> = (0..lay.nu())
        .map(|i| if i % 4 == 0 { 6.0 } else { 0.01 })
        .collect();
    let xd: Vec<Dual64> = x
        .iter()
        .zip(&dir)
        .map(|(&v, &d)| Dual64::new(v, d))
        .collect();
    let ud: Vec<Dual64> = u.iter().map(|&v| Dual64::from(v)).collect();
    let wd = [Dual64::from(0.0); 3];
    let mut dxd = vec![Dual64::from(0.0); lay.nx()];
    fleet
        .dynamics(&xd, &ud, &wd, &mut fleet.workspace(), &mut dxd)
        .unwrap();
    let eval = |t: f64| {
        let xt: Vec<f64> = x.iter().zip(&dir).map(|(v, d)| v + t * d).collect();
        let mut dx = vec![0.0; lay.nx()];
        fleet
            .dynamics(&xt, &u, &[0.0; 3], &mut fleet.workspace(), &mut dx)
            .unwrap();
        dx
    };
    let (f0, fp, fm) = (eval(0.0), eval(1e-6), eval(-1e-6));
    // num-dual's operations order their real parts slightly differently (a division is a
    // multiplication by a reciprocal): equal to round-off, not to the bit.
    let re: Vec<f64> = dxd.iter().map(|d| d.re).collect();
    assert!(rel(&re, &f0) < 1e-14, "{:e}", rel(&re, &f0));
    let ad: Vec<f64> = dxd.iter().map(|d| d.eps).collect();
    let fd: Vec<f64> = fp.iter().zip(&fm).map(|(a, b)| (a - b) / 2e-6).collect();
    let e = rel(&ad, &fd);
    println!("dual vs central difference: {e:.2e}");
    assert!(e < 1e-7, "{e:e}");
}
