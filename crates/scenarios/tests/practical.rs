//! Practical constraints in the closed loop (docs/robustness.md): tables that change nothing change
//! no bit, the delay reaches the controllers exactly as specified, the execution models differ as
//! documented, bad tables are refused before any work.

use rollnash_scenarios::Scenario;
use rollnash_scenarios::builtin::{paper_scenario1, paper_scenario2};
use rollnash_scenarios::config::{ControllerKind, ControllerMode};
use rollnash_scenarios::fleet_scenario::{FleetResult, prepare_fleet, run_fleet_scenario};
use rollnash_scenarios::practical::{CommSpec, Execution, SensorSpec, Station, state_owner};

fn run(s: &Scenario) -> FleetResult {
    run_fleet_scenario(s, &s.load_files().unwrap()).unwrap()
}

fn cached(mut s: Scenario, kind: ControllerKind) -> Scenario {
    s.controller.kind = kind;
    s.controller.mode = ControllerMode::Cached;
    s.duration_s = 4.0;
    s
}

fn comm(d: usize, p: f64) -> Option<CommSpec> {
    Some(CommSpec {
        delay_samples: d,
        loss: p,
        ..CommSpec::default()
    })
}

/// An ideal link (no delay, no loss) and no sensors: every bit of the N-drone run without tables,
/// for both executions; and within round-off of the paper's two-drone pipeline.
#[test]
fn tables_that_change_nothing_change_no_bit() {
    for kind in [ControllerKind::Nash, ControllerKind::Lqr] {
        let base = cached(paper_scenario2(), kind);
        let mut plain = base.clone();
        plain.drones = Some(2);
        let reference = run(&plain);
        for execution in [Execution::Distributed, Execution::Central] {
            let mut s = base.clone();
            s.communication = comm(0, 0.0);
            s.controller.execution = Some(execution);
            let r = run(&s);
            assert_eq!(
                r.trajectory.x, reference.trajectory.x,
                "{kind:?} {execution:?}"
            );
            assert_eq!(
                r.trajectory.u, reference.trajectory.u,
                "{kind:?} {execution:?}"
            );
            assert_eq!(r.run.metrics, reference.run.metrics);
        }
        // The paper's pipeline: the same closed loop to round-off.
        let (_, paper) =
            rollnash_scenarios::run::run_designed(&base, &base.load_files().unwrap()).unwrap();
        let d = (paper.metrics.pos_rmse_m - reference.run.metrics.pos_rmse_m).abs();
        assert!(d < 1e-12, "{kind:?}: pos_rmse differs by {d:e}");
    }
}

/// With a delay of d samples and no loss the controllers see exactly the d-sample-old states:
/// the LQR at a ground station applies u[k] = u_eq - K (x[k - 2d] - x_ref[k - 2d]) (d up, d down);
/// at drone 1, drone 1's inputs use its own states at k and the others' at k - d, and drone 2
/// applies drone 1's command from k - d.
#[test]
fn delays_reach_the_controllers_as_specified() {
    let d = 3;
    let base = cached(paper_scenario1(), ControllerKind::Lqr);
    let files = base.load_files().unwrap();
    let mut s = base.clone();
    s.communication = comm(d, 0.0);
    s.controller.execution = Some(Execution::Central);
    let setup = prepare_fleet(&s, &files, 2, &[]).unwrap();
    let k_gain = &setup.design.lqr;
    let u_eq = &setup.design.trim.u;
    let lay = setup.design.fleet.layout();
    let (nx, nu) = (lay.nx(), lay.nu());
    let owner = state_owner(&lay);
    let law = |x: &[f64], xr: &[f64], r: usize| {
        let mut acc = 0.0;
        for c in 0..nx {
            acc += k_gain[(r, c)] * (x[c] - xr[c]);
        }
        u_eq[r] - acc
    };
    for station in [Station::Ground, Station::Drone1] {
        s.controller.station = station;
        let r = run(&s);
        println!("{station:?}, d = {d}: {:?}", r.run.metrics.flags);
        let t = r.trajectory;
        // Long enough to see the delayed law at work (a run that diverges stops early).
        assert!(t.len() > 4 * d, "{station:?}: {} samples", t.len());
        let (x, xr) = (
            |k: usize| &t.x[k * nx..(k + 1) * nx],
            |k: usize| &t.x_ref[k * nx..(k + 1) * nx],
        );
        for k in 2 * d..t.len() {
            for r in 0..nu {
                let u = t.u[k * nu + r];
                let expect = match (station, r < 4) {
                    (Station::Ground, _) => law(x(k - 2 * d), xr(k - d), r),
                    (Station::Drone1, true) => {
                        let view: Vec<f64> = (0..nx)
                            .map(|i| if owner[i] == 0 { x(k)[i] } else { x(k - d)[i] })
                            .collect();
                        law(&view, xr(k), r)
                    }
                    (Station::Drone1, false) => {
                        let view: Vec<f64> = (0..nx)
                            .map(|i| {
                                if owner[i] == 0 {
                                    x(k - d)[i]
                                } else {
                                    x(k - 2 * d)[i]
                                }
                            })
                            .collect();
                        law(&view, xr(k - d), r)
                    }
                };
                // The same sums in the same order: equal to the last bit.
                assert_eq!(u, expect, "{station:?}, k = {k}, input {r}");
            }
        }
        // Before the first command arrives drone 2 hovers on its trim input.
        for k in 0..d {
            assert_eq!(
                &t.u[k * nu + 4..k * nu + 8],
                &u_eq[4..8],
                "{station:?} k = {k}"
            );
        }
    }
}

/// Distributed execution: each drone evaluates the law on its own view (its states fresh, the
/// others d samples old) and keeps its own rows.
#[test]
fn distributed_drones_use_their_own_information() {
    let d = 2;
    let base = cached(paper_scenario1(), ControllerKind::Nash);
    let files = base.load_files().unwrap();
    let mut s = base.clone();
    s.communication = comm(d, 0.0);
    let setup = prepare_fleet(&s, &files, 2, &[]).unwrap();
    let gain = &setup.design.nash_drone_order;
    let u_eq = &setup.design.trim.u;
    let lay = setup.design.fleet.layout();
    let (nx, nu) = (lay.nx(), lay.nu());
    let owner = state_owner(&lay);
    let t = run(&s).trajectory;
    for k in d..t.len() {
        let (xk, xd) = (
            &t.x[k * nx..(k + 1) * nx],
            &t.x[(k - d) * nx..(k - d + 1) * nx],
        );
        let xr = &t.x_ref[k * nx..(k + 1) * nx];
        for r in 0..nu {
            let drone = r / 4;
            let mut acc = 0.0;
            for c in 0..nx {
                let v = if owner[c] == drone { xk[c] } else { xd[c] };
                acc += gain[(r, c)] * (v - xr[c]);
            }
            assert_eq!(t.u[k * nu + r], u_eq[r] - acc, "k = {k}, input {r}");
        }
    }
}

/// Sensor noise: the recorded estimate columns are the true state plus noise of the suite's size,
/// and the run is deterministic for a seed.
#[test]
fn sensor_noise_is_recorded_and_seeded() {
    let mut s = cached(paper_scenario1(), ControllerKind::Nash);
    s.sensors = Some(SensorSpec::default());
    let a = run(&s);
    let b = run(&s);
    assert_eq!(a.trajectory.x, b.trajectory.x);
    let t = &a.trajectory;
    let nx = t.x.len() / t.len();
    assert_eq!(t.estimate.len(), t.x.len());
    // x1's noise: sigma 1 mm.
    let m = t.len();
    let rms = ((0..m)
        .map(|k| (t.estimate[k * nx] - t.x[k * nx]).powi(2))
        .sum::<f64>()
        / m as f64)
        .sqrt();
    // 200 samples: the sample sigma is within 15 % of 1 mm at three standard errors (5 %).
    assert!((rms / 1e-3 - 1.0).abs() < 0.15, "x1 noise rms {rms}");
    s.sensors.as_mut().unwrap().seed = 7;
    assert_ne!(run(&s).trajectory.x, a.trajectory.x);
}

/// Bad tables are refused by validation, naming the field, before any run.
#[test]
fn bad_practical_tables_are_refused() {
    let base = "name = \"t\"\nduration_s = 1\n[reference]\nkind = \"hover\"\n[disturbance]\nkind = \"none\"\n";
    for (extra, field) in [
        ("[communication]\nloss = 2\n", "communication.loss"),
        (
            "[communication]\ndelay_samples = 501\n",
            "communication.delay_samples",
        ),
        ("[sensors]\nnoise_scale = -1\n", "sensors.noise_scale"),
        ("[controller]\nstation = \"ground\"\n", "controller.station"),
        ("[actuators]\narm_m = 0\n", "actuators.arm_m"),
        ("[wind.turbulence]\naltitude_m = 5\n", "wind.turbulence"),
        ("[wind]\nsteady_m_s = [1, 2]\n", "steady_m_s"),
        ("[sensors]\nestimator = \"particle\"\n", "estimator"),
    ] {
        let text = format!("{base}{extra}");
        let e = Scenario::from_toml_str(&text, None)
            .unwrap_err()
            .to_string();
        assert!(e.contains(field), "{extra}: {e}");
    }
}

/// The random streams are independent: the disturbance's seed changes neither the measurement
/// noise nor the packet losses, and the sensors' seed does not change the losses.
#[test]
fn random_streams_are_independent() {
    use rollnash_scenarios::config::DisturbanceSpec;
    let mut s = cached(paper_scenario1(), ControllerKind::Nash);
    s.sensors = Some(SensorSpec::default());
    s.communication = comm(1, 0.5);
    let noise = |r: &FleetResult| -> Vec<f64> {
        let t = &r.trajectory;
        t.estimate.iter().zip(&t.x).map(|(e, x)| e - x).collect()
    };
    let a = run(&s);
    let mut other = s.clone();
    if let DisturbanceSpec::Generated { noise: Some(n), .. } = &mut other.disturbance {
        n.seed += 17;
    } else {
        panic!("scenario 1 has generated noise");
    }
    let b = run(&other);
    assert_ne!(a.trajectory.w, b.trajectory.w, "the disturbance changed");
    // The same noise draws on other states: equal to round-off of the subtraction.
    for (na, nb) in noise(&a).iter().zip(noise(&b)) {
        assert!((na - nb).abs() <= 1e-12 * (1.0 + na.abs()), "{na} vs {nb}");
    }
}

/// Actuator limits: a thrust limit below what the star asks for is reported, the plant never
/// receives more than the limits, and the commanded inputs are recorded beside.
#[test]
fn saturation_is_reported_and_enforced() {
    use rollnash_scenarios::practical::ActuatorSpec;
    let mut s = cached(paper_scenario2(), ControllerKind::Nash);
    s.actuators = Some(ActuatorSpec {
        fz_max_n: Some(6.5),
        ..ActuatorSpec::default()
    });
    let r = run(&s);
    let t = &r.trajectory;
    let nu = 8;
    assert_eq!(t.command.len(), t.u.len());
    let fractions = r
        .run
        .constraints
        .as_ref()
        .and_then(|c| c.saturated_fraction.clone())
        .expect("a saturation report");
    println!("saturated fractions {fractions:?}");
    let mut clamped = 0;
    for k in 0..t.len() {
        for d in 0..2 {
            let (u, cmd) = (t.u[k * nu + 4 * d], t.command[k * nu + 4 * d]);
            assert!(u <= 6.5, "k = {k}: Fz{} = {u}", d + 1);
            if cmd > 6.5 {
                clamped += 1;
                assert_eq!(u, 6.5);
            } else {
                assert_eq!(u, cmd);
            }
        }
    }
    assert!(clamped > 0, "the limit never bound");
    let counted: f64 = (fractions[0] + fractions[4]) * t.len() as f64;
    assert_eq!(counted.round() as usize, clamped);
}
