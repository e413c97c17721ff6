//! The rolling feedback Nash controller on the paper's pipeline: the scenario field, its checks,
//! the design's gain against dgame's feedback solver, resolve == cached on the nonlinear closed
//! loop, the N-drone design for two drones, and a grand-coalition game, whose feedback and
//! open-loop equilibria are both the finite-horizon LQR.

use rollnash::dgame::{Solver, SolverSettings};
use rollnash::scenarios::Scenario;
use rollnash::scenarios::builtin::paper_scenario1;
use rollnash::scenarios::config::{ControllerMode, InformationStructure};
use rollnash::scenarios::controllers::Design;
use rollnash::scenarios::fleet_design::{FleetDesignSpec, fleet_gains};
use rollnash::scenarios::run::run_with;
use rollnash::scenarios::sim::SimOptions;

fn feedback_scenario(mode: ControllerMode) -> Scenario {
    let mut s = paper_scenario1();
    s.controller.equilibrium = InformationStructure::Feedback;
    s.controller.mode = mode;
    s
}

fn max_abs(g: &[[f64; 26]; 8]) -> f64 {
    g.iter().flatten().fold(0.0_f64, |m, v| m.max(v.abs()))
}

#[test]
fn the_scenario_field_parses_and_is_checked_before_any_work() {
    let base = "name = \"t\"\nduration_s = 1.0\n[start]\nposition_m = [0.0, 0.0, 0.0]\n\
                [reference]\nkind = \"hover\"\n[disturbance]\nkind = \"generated\"\n";
    let s = Scenario::from_toml_str(
        &format!("{base}[controller]\nequilibrium = \"feedback\"\n"),
        None,
    )
    .unwrap();
    assert_eq!(s.controller.equilibrium, InformationStructure::Feedback);
    assert_eq!(s.controller.output_name(), "nash_feedback");
    let s = Scenario::from_toml_str(base, None).unwrap();
    assert_eq!(s.controller.equilibrium, InformationStructure::OpenLoop);
    // Open-loop is the default and is not written out (scenario files stay as they were).
    assert!(!s.to_toml_string().unwrap().contains("equilibrium"));
    let e = Scenario::from_toml_str(
        &format!("{base}[controller]\nequilibrium = \"closed\"\n"),
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("equilibrium") && e.contains("open-loop"), "{e}");
    for (extra, needle) in [
        (
            "kind = \"lqr\"\nequilibrium = \"feedback\"\n",
            "applies to kind = \"nash\" only",
        ),
        (
            "equilibrium = \"feedback\"\nadaptation = \"ltv\"\n",
            "not available with controller.adaptation = \"ltv\"",
        ),
    ] {
        let e = Scenario::from_toml_str(&format!("drones = 2\n{base}[controller]\n{extra}"), None)
            .and_then(|s| s.validate().map(|_| s))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("controller.equilibrium") && e.contains(needle),
            "{e}"
        );
    }
}

#[test]
fn the_design_gain_is_the_first_stage_of_the_feedback_solution() {
    let s = feedback_scenario(ControllerMode::Cached);
    let d = Design::for_scenario(&s).unwrap();
    let game = d.weights.nash_game(d.discrete(), d.horizon, false).unwrap();
    let mut fb = Solver::new(game, SolverSettings::feedback()).unwrap();
    fb.solve().unwrap();
    let k0 = fb.first_stage_gain().unwrap();
    for r in 0..8 {
        for c in 0..26 {
            assert_eq!(d.gain()[r][c], k0[(r, c)], "({r}, {c})");
        }
    }
    // It is not the open-loop gain: the information structure changes the law.
    let mut ol = paper_scenario1();
    ol.controller.mode = ControllerMode::Cached;
    let dol = Design::for_scenario(&ol).unwrap();
    let diff = (0..8)
        .flat_map(|r| (0..26).map(move |c| (r, c)))
        .map(|(r, c)| (d.gain()[r][c] - dol.gain()[r][c]).abs())
        .fold(0.0_f64, f64::max);
    println!(
        "paper game: max |K_fb[0] - H_ol[0]| = {diff:.3e} (largest |H_ol[0]| entry {:.3e}); spectral radii {:.9} / {:.9}",
        max_abs(dol.gain()),
        d.spectral_radius(),
        dol.spectral_radius()
    );
    assert!(diff > 1e-3 * max_abs(dol.gain()), "{diff:e}");
}

#[test]
fn resolve_and_cached_feedback_give_the_same_controls_on_scenario_1() {
    let mut runs = Vec::new();
    for mode in [ControllerMode::Resolve, ControllerMode::Cached] {
        let s = feedback_scenario(mode);
        let r = run_with(
            &s,
            &Design::for_scenario(&s).unwrap(),
            &SimOptions::default(),
        )
        .unwrap();
        assert!(r.metrics.flags.ok(), "{:?}", r.metrics.flags);
        assert_eq!(r.controller, "nash_feedback");
        runs.push(r);
    }
    let mut worst = 0.0f64;
    assert_eq!(runs[0].trajectory.u.len(), runs[1].trajectory.u.len());
    for (a, b) in runs[0].trajectory.u.iter().zip(&runs[1].trajectory.u) {
        worst = worst.max((a - b).abs() / (1.0 + a.abs()));
    }
    println!("feedback Nash, max relative control difference resolve vs cached: {worst:e}");
    // The same bound as the open-loop test (tests/rolling_nash_modes.rs): rounding of two
    // evaluations of the same time-invariant law.
    assert!(worst <= 1e-10, "controls differ by {worst:e}");
}

#[test]
fn the_n_drone_design_for_two_drones_gives_the_two_drone_feedback_gain() {
    let p = rollnash::model::Params::default();
    let spec = FleetDesignSpec {
        equilibrium: InformationStructure::Feedback,
        ..FleetDesignSpec::paper(2)
    };
    let g = fleet_gains(&rollnash::model::FleetParams::regular(2, &p), &spec).unwrap();
    let d = Design::for_scenario(&feedback_scenario(ControllerMode::Cached)).unwrap();
    let scale = max_abs(d.gain());
    let mut worst = 0.0_f64;
    for r in 0..8 {
        for c in 0..26 {
            worst = worst.max((g.nash[r / 4][(r % 4, c)] - d.gain()[r][c]).abs() / scale);
        }
    }
    println!("N = 2 from the N-drone model, feedback Nash gain: {worst:.1e} relative");
    // The open-loop counterpart (crates/scenarios/tests/fleet_design.rs) holds to 1e-9: two
    // models built by different code, equal up to the rounding of their linearizations.
    assert!(worst < 1e-9, "{worst:e}");
    assert!((g.nash_spectral_radius - d.spectral_radius()).abs() < 1e-12);
}

#[test]
fn the_grand_coalition_plays_the_lqr_in_both_equilibria() {
    // One player owning every drone: both equilibria are the finite-horizon LQR of the summed
    // cost, so the feedback and open-loop gains agree.
    let p = rollnash::model::Params::default();
    let gain = |equilibrium| {
        let spec = FleetDesignSpec {
            equilibrium,
            coalitions: vec![vec![1, 2, 3]],
            ..FleetDesignSpec::paper(3)
        };
        fleet_gains(&rollnash::model::FleetParams::regular(3, &p), &spec).unwrap()
    };
    let (fb, ol) = (
        gain(InformationStructure::Feedback),
        gain(InformationStructure::OpenLoop),
    );
    let scale = ol.nash[0].amax();
    let diff = (&fb.nash[0] - &ol.nash[0]).amax() / scale;
    println!("grand coalition of 3: feedback vs open-loop gain {diff:.1e} relative");
    // Two Riccati recursions in different algebraic forms over 100 stages: rounding.
    assert!(diff < 1e-9, "{diff:e}");
}
