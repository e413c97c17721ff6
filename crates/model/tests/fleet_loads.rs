//! External forces on the drones of the N-drone model (`FleetWork::set_drone_forces`) and the
//! allocation-free velocities (`Fleet::velocities_into`), for N = 2, 3, 4:
//! - a uniform acceleration field (F_j = m_Qj a on every drone, m_P a added to w) adds a to the
//!   accelerations of x1, y1, z1 and nothing else, and leaves the tensions as they are;
//! - a force on drone j along its thrust direction R_j e_3 is the same change of Fz_j, for the
//!   accelerations and the tensions;
//! - without forces (a fresh workspace, or after set + clear) the results are today's bit for bit;
//! - wrong lengths and non-finite forces give the typed error and change nothing;
//! - `velocities_into` equals `velocities` (and the time derivative of `positions`), and the
//!   loaded evaluations allocate nothing.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rollnash_model::{Fleet, FleetError, FleetParams, Params};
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

const SIZES: [usize; 3] = [2, 3, 4];

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0_f64, |m, x| m.max(x.abs()))
}

/// max |a - b| / max(|b|_inf, 1).
fn rel(a: &[f64], b: &[f64]) -> f64 {
    let d = a
        .iter()
        .zip(b)
        .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()));
    d / max_abs(b).max(1.0)
}

/// A regular formation at alpha_F = 0.3 with slightly unequal drones (so that m_Qj a differs
/// from drone to drone).
fn fleet(n: usize) -> Fleet {
    let mut fp = FleetParams::regular(n, &Params::default());
    for (j, d) in fp.drones.iter_mut().enumerate() {
        d.m_q *= 1.0 + 0.05 * j as f64;
        d.l_r *= 1.0 + 0.03 * j as f64;
    }
    Fleet::new(fp, 0.3).unwrap()
}

/// A state near the regular trim configuration with random rates, random inputs, a payload force
/// (the same draws as the bit-for-bit reference below).
fn case(fleet: &Fleet, seed: u64) -> (Vec<f64>, Vec<f64>, [f64; 3]) {
    let lay = fleet.layout();
    let mut r = ChaCha8Rng::seed_from_u64(seed);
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
    let u: Vec<f64> = (0..lay.nu())
        .map(|i| {
            if i % 4 == 0 {
                r.random_range(3.0..9.0)
            } else {
                r.random_range(-0.02..0.02)
            }
        })
        .collect();
    (x, u, [0.3, -0.2, 0.1])
}

/// (dx, tensions) with the workspace as it is.
fn eval(
    fleet: &Fleet,
    work: &mut rollnash_model::FleetWork<f64>,
    x: &[f64],
    u: &[f64],
    w: &[f64; 3],
) -> (Vec<f64>, Vec<f64>) {
    let lay = fleet.layout();
    let mut dx = vec![0.0; lay.nx()];
    fleet.dynamics(x, u, w, work, &mut dx).unwrap();
    let mut t = vec![0.0; lay.drones()];
    fleet.cable_tensions_into(x, u, w, work, &mut t).unwrap();
    (dx, t)
}

/// Drone j's thrust direction R e_3, R = Rz(psi) Ry(theta) Rx(phi), written from the
/// conventions (not from the crate).
fn thrust_dir(fleet: &Fleet, x: &[f64], j: usize) -> [f64; 3] {
    let a = fleet.layout().attitude(j);
    let (phi, theta, psi) = (x[2 * a], x[2 * (a + 1)], x[2 * (a + 2)]);
    let (sf, cf) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = psi.sin_cos();
    [cp * st * cf + sp * sf, sp * st * cf - cp * sf, ct * cf]
}

#[test]
fn a_uniform_acceleration_field_moves_drone_one_only() {
    let a = [0.7, -1.3, 2.1];
    for n in SIZES {
        let fl = fleet(n);
        let lay = fl.layout();
        let mut worst = (0.0_f64, 0.0_f64);
        for seed in 0..10 {
            let (x, u, w) = case(&fl, 10 * n as u64 + seed);
            let mut work = fl.workspace::<f64>();
            let (dx0, t0) = eval(&fl, &mut work, &x, &u, &w);
            let forces: Vec<[f64; 3]> = fl
                .params()
                .drones
                .iter()
                .map(|d| a.map(|ai| d.m_q * ai))
                .collect();
            work.set_drone_forces(&forces).unwrap();
            let m_p = fl.params().m_p;
            let wl: [f64; 3] = std::array::from_fn(|i| w[i] + m_p * a[i]);
            let (dx1, t1) = eval(&fl, &mut work, &x, &u, &wl);
            let mut expect = dx0.clone();
            for i in 0..3 {
                expect[2 * i + 1] += a[i];
            }
            worst.0 = worst.0.max(rel(&dx1, &expect));
            worst.1 = worst.1.max(rel(&t1, &t0));
            // The positions' rates are the state's: untouched.
            for i in 0..lay.nq() {
                assert_eq!(dx1[2 * i].to_bits(), dx0[2 * i].to_bits());
            }
        }
        println!(
            "N = {n}: uniform field: max rel error of ddq {:.2e}, of the tensions {:.2e}",
            worst.0, worst.1
        );
        // Round-off of one solve of a well-conditioned (3 + 2N) system: a few 1e-15.
        assert!(worst.0 < 1e-12, "N = {n}: ddq {:e}", worst.0);
        assert!(worst.1 < 1e-12, "N = {n}: tensions {:e}", worst.1);
    }
}

#[test]
fn a_force_along_the_thrust_is_more_thrust() {
    let c = 1.7;
    for n in SIZES {
        let fl = fleet(n);
        let mut worst = (0.0_f64, 0.0_f64);
        for j in 0..n {
            let (x, u, w) = case(&fl, 100 + 10 * n as u64 + j as u64);
            let mut forces = vec![[0.0; 3]; n];
            forces[j] = thrust_dir(&fl, &x, j).map(|v| c * v);
            let mut work = fl.workspace::<f64>();
            work.set_drone_forces(&forces).unwrap();
            let (dx1, t1) = eval(&fl, &mut work, &x, &u, &w);
            let mut u2 = u.clone();
            u2[4 * j] += c;
            let (dx2, t2) = eval(&fl, &mut fl.workspace(), &x, &u2, &w);
            worst.0 = worst.0.max(rel(&dx1, &dx2));
            worst.1 = worst.1.max(rel(&t1, &t2));
            // The force changed something (so the comparison is not vacuous).
            let (dx0, _) = eval(&fl, &mut fl.workspace(), &x, &u, &w);
            assert!(rel(&dx1, &dx0) > 1e-3, "N = {n}, drone {j}");
        }
        println!(
            "N = {n}: force along the thrust vs more thrust: max rel difference of dx {:.2e}, of the tensions {:.2e}",
            worst.0, worst.1
        );
        // The thrust direction here and the model's agree to round-off.
        assert!(worst.0 < 1e-12, "N = {n}: dx {:e}", worst.0);
        assert!(worst.1 < 1e-12, "N = {n}: tensions {:e}", worst.1);
    }
}

/// FNV-1a over the bits of each value.
fn hash(v: &[f64]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for x in v {
        for b in x.to_bits().to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

#[test]
fn without_forces_the_model_is_unchanged_bit_for_bit() {
    // (N, hash of dx, hash of the tensions) of the regular formation (Params::default(),
    // alpha_F = 0.3) at the state of `case(seed 100 + N)`, printed by the model at commit
    // f24cd3c, before external drone forces existed (x86-64 Linux, glibc's sin and cos).
    let golden: [(usize, u64, u64); 3] = [
        (2, 0x82bd_3d60_79b6_28dd, 0x2ff3_35df_1485_ee78),
        (3, 0x8777_938f_abb0_6415, 0x6eb8_acd7_8256_5226),
        (4, 0x6491_688e_788f_cdfe, 0xa5e8_5df6_9e90_5ba5),
    ];
    for (n, h_dx, h_t) in golden {
        let fl = Fleet::new(FleetParams::regular(n, &Params::default()), 0.3).unwrap();
        let (x, u, w) = case(&fl, 100 + n as u64);
        let mut work = fl.workspace::<f64>();
        assert!(work.drone_forces().is_none());
        let (dx0, t0) = eval(&fl, &mut work, &x, &u, &w);
        assert_eq!(hash(&dx0), h_dx, "N = {n}: dx {dx0:?}");
        assert_eq!(hash(&t0), h_t, "N = {n}: tensions {t0:?}");
        // Set, evaluate (something changes), clear: the same bits again.
        let forces: Vec<[f64; 3]> = (0..n).map(|j| [0.1 * j as f64, -0.2, 0.3]).collect();
        work.set_drone_forces(&forces).unwrap();
        assert_eq!(work.drone_forces(), Some(&forces[..]));
        let (dx1, _) = eval(&fl, &mut work, &x, &u, &w);
        assert_ne!(hash(&dx1), h_dx);
        work.clear_drone_forces();
        assert!(work.drone_forces().is_none());
        let (dx2, t2) = eval(&fl, &mut work, &x, &u, &w);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&dx2), bits(&dx0), "N = {n}");
        assert_eq!(bits(&t2), bits(&t0), "N = {n}");
        // cable_tensions (its own fresh workspace) too.
        assert_eq!(bits(&fl.cable_tensions(&x, &u, &w).unwrap()), bits(&t0));
    }
}

#[test]
fn bad_forces_are_named_and_change_nothing() {
    for n in SIZES {
        let fl = fleet(n);
        let mut work = fl.workspace::<f64>();
        let e = work.set_drone_forces(&vec![[0.0; 3]; n + 1]).unwrap_err();
        assert!(
            matches!(e, FleetError::Length { what: "drone forces", expected, found } if expected == n && found == n + 1),
            "{e}"
        );
        println!("N = {n}: {e}");
        let e = work.set_drone_forces(&[]).unwrap_err();
        assert!(matches!(e, FleetError::Length { found: 0, .. }), "{e}");
        assert!(work.drone_forces().is_none());
        let good: Vec<[f64; 3]> = (0..n).map(|j| [j as f64, 1.0, -1.0]).collect();
        work.set_drone_forces(&good).unwrap();
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut f = good.clone();
            f[n - 1][1] = bad;
            let e = work.set_drone_forces(&f).unwrap_err();
            let name = format!("F{n}.y");
            assert!(
                matches!(&e, FleetError::NonFinite { what: "drone force", index, name: nm } if *index == 3 * (n - 1) + 1 && *nm == name),
                "{e}"
            );
            assert!(e.to_string().contains(&name), "{e}");
            // The forces set before are still the ones in use.
            assert_eq!(work.drone_forces(), Some(&good[..]));
        }
        println!("N = {n}: {}", {
            let mut f = good.clone();
            f[0][2] = f64::NAN;
            work.set_drone_forces(&f).unwrap_err()
        });
    }
}

#[test]
fn velocities_into_equals_velocities_and_the_rate_of_the_positions() {
    for n in SIZES {
        let fl = fleet(n);
        let lay = fl.layout();
        let mut worst_fd = 0.0_f64;
        for seed in 0..5 {
            let (x, _, _) = case(&fl, 300 + 10 * n as u64 + seed);
            let v = fl.velocities(&x).unwrap();
            let mut drones = vec![[f64::NAN; 3]; n];
            let payload = fl.velocities_into(&x, &mut drones).unwrap();
            assert_eq!(payload.map(f64::to_bits), v.payload.map(f64::to_bits));
            for j in 0..n {
                assert_eq!(drones[j].map(f64::to_bits), v.drones[j].map(f64::to_bits));
            }
            // Cross-check: the central difference of the positions along q + s dq.
            let h = 1e-5;
            let qs = |s: f64| {
                (0..lay.nq())
                    .map(|i| x[2 * i] + s * x[2 * i + 1])
                    .collect::<Vec<_>>()
            };
            let (pp, pm) = (
                fl.positions(&qs(h)).unwrap(),
                fl.positions(&qs(-h)).unwrap(),
            );
            let mut fd = vec![];
            let mut an = vec![];
            for i in 0..3 {
                fd.push((pp.payload[i] - pm.payload[i]) / (2.0 * h));
                an.push(payload[i]);
                for j in 0..n {
                    fd.push((pp.drones[j][i] - pm.drones[j][i]) / (2.0 * h));
                    an.push(drones[j][i]);
                }
            }
            worst_fd = worst_fd.max(rel(&an, &fd));
        }
        println!("N = {n}: velocities_into vs central difference of positions: {worst_fd:.2e}");
        // Truncation h^2/6 |d^3 xi/ds^3| ~ 1e-10 (rates ~1.5/s, lengths ~1 m) plus round-off
        // 1e-16 / h ~ 1e-11.
        assert!(worst_fd < 1e-8, "N = {n}: {worst_fd:e}");
        let mut short = vec![[0.0; 3]; n - 1];
        let e = fl
            .velocities_into(&vec![0.0; lay.nx()], &mut short)
            .unwrap_err();
        assert!(
            matches!(e, FleetError::Length { what: "drones", .. }),
            "{e}"
        );
        let e = fl
            .velocities_into(&vec![0.0; lay.nx() - 1], &mut vec![[0.0; 3]; n])
            .unwrap_err();
        assert!(matches!(e, FleetError::Length { what: "x", .. }), "{e}");
    }
}

#[test]
fn loaded_evaluations_allocate_nothing() {
    let n = 4;
    let fl = fleet(n);
    let lay = fl.layout();
    let (x, u, w) = case(&fl, 7);
    let mut work = fl.workspace::<f64>();
    let forces: Vec<[f64; 3]> = (0..n).map(|j| [0.1, -0.1 * j as f64, 0.05]).collect();
    let mut dx = vec![0.0; lay.nx()];
    let mut t = vec![0.0; n];
    let mut vel = vec![[0.0; 3]; n];
    let before = ALLOCS.with(Cell::get);
    for _ in 0..10 {
        work.set_drone_forces(&forces).unwrap();
        fl.dynamics(&x, &u, &w, &mut work, &mut dx).unwrap();
        fl.cable_tensions_into(&x, &u, &w, &mut work, &mut t)
            .unwrap();
        fl.velocities_into(&x, &mut vel).unwrap();
        work.clear_drone_forces();
        fl.dynamics(&x, &u, &w, &mut work, &mut dx).unwrap();
    }
    assert_eq!(ALLOCS.with(Cell::get) - before, 0);
}
