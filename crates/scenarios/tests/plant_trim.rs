//! Mismatch-aware metrics: formation and swing against the plant's own trim
//! (`formation_rmse_plant_trim_m`, `swing_rmse_plant_trim_deg`) beside the Table 2 keys (design
//! trim), and the plant loop's spectral radius.

use rollnash_model::ModelParams;
use rollnash_scenarios::config::{ControllerKind, DisturbanceSpec};
use rollnash_scenarios::{Scenario, controllers};
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

/// Paper scenario 1 cut to `secs`, run by the LQR (cheap to design; the metrics do not depend
/// on the controller's kind).
fn scenario(secs: f64) -> Scenario {
    let mut s = Scenario::from_path(&repo().join("scenarios/paper-scenario1.toml")).unwrap();
    s.duration_s = secs;
    s.controller.kind = ControllerKind::Lqr;
    s
}

#[test]
fn plant_equal_to_design_gives_equal_bits() {
    for plant in [None, Some(scenario(1.0).design.clone())] {
        let mut s = scenario(2.0);
        s.plant = plant;
        let (design, r) = rollnash_scenarios::run::run(&s).unwrap();
        let pt = r.plant_trim.as_ref().expect("scenario runs compute them");
        assert_eq!(
            pt.formation_rmse_plant_trim_m.to_bits(),
            r.metrics.formation_rmse_m.to_bits()
        );
        assert_eq!(
            pt.swing_rmse_plant_trim_deg.to_bits(),
            r.metrics.swing_rmse_deg.to_bits()
        );
        // The disturbed run moves: the equality is not of two zeros.
        assert!(r.metrics.formation_rmse_m > 0.0 && r.metrics.swing_rmse_deg > 0.0);
        // The plant loop of a plant equal to the design is the design loop (same computation).
        let rho = controllers::plant_loop_spectral_radius(&s, &design).unwrap();
        assert_eq!(rho.to_bits(), design.spectral_radius().to_bits());
    }
}

#[test]
fn long_cables_in_the_plant_separate_the_two_formation_metrics() {
    // At rest (hover, no disturbance), 1.5 m cables in the plant, 1 m in the design.
    let mut s = scenario(2.0);
    s.disturbance = DisturbanceSpec::None;
    let mut plant = s.design.clone();
    match &mut plant {
        ModelParams::TwoDrone(p) => p.l_r = 1.5,
        other => panic!("paper scenario 1 is a two-drone scenario: {other:?}"),
    }
    s.plant = Some(plant);
    let (design, r) = rollnash_scenarios::run::run(&s).unwrap();
    assert!(r.metrics.flags.ok(), "{:?}", r.metrics.flags);
    let pt = r.plant_trim.as_ref().unwrap();
    println!(
        "formation: design trim {:.6} m, plant trim {:.6} m; swing: design trim {:.6} deg, plant trim {:.6} deg",
        r.metrics.formation_rmse_m,
        pt.formation_rmse_plant_trim_m,
        r.metrics.swing_rmse_deg,
        pt.swing_rmse_plant_trim_deg
    );
    // Against the design's trim the metric measures the geometry: the trim separations are
    // 1.5 sqrt(2) = 2.12 m and sqrt(2) = 1.41 m at beta = 45 deg, 0.71 m apart.
    assert!(
        (r.metrics.formation_rmse_m - 0.5 * 2f64.sqrt()).abs() < 0.05,
        "{}",
        r.metrics.formation_rmse_m
    );
    // Against the plant's own trim the formation at rest is a small transient: the plant starts
    // at its trim and the design gain sees an offset only in the inputs (u_eq of the design) and
    // the reference's trim state; 1 cm is 70 times below the geometric 0.71 m.
    assert!(
        pt.formation_rmse_plant_trim_m < 0.01,
        "{}",
        pt.formation_rmse_plant_trim_m
    );
    assert_ne!(
        pt.formation_rmse_plant_trim_m.to_bits(),
        r.metrics.formation_rmse_m.to_bits()
    );
    // The design controller stays stable on the longer-cable plant's linearization, and that
    // loop is not the design loop.
    let rho = controllers::plant_loop_spectral_radius(&s, &design).unwrap();
    println!(
        "spectral radius: design loop {:.6}, plant loop {rho:.6}",
        design.spectral_radius()
    );
    assert!(rho < 1.0, "{rho}");
    assert_ne!(rho.to_bits(), design.spectral_radius().to_bits());
}
