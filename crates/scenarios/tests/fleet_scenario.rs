//! Scenario files with `drones = N` (`rollnash_scenarios::fleet_scenario`): the shipped N-drone
//! scenarios, their controllers (resolve, cached, preview, LQR, coalitions), a plant unlike the
//! design, the outputs, and bad input.

use rollnash_scenarios::builtin::{paper_scenario1, paper_scenario2};
use rollnash_scenarios::config::{ControllerKind, ControllerMode};
use rollnash_scenarios::fleet_scenario::{FleetResult, run_fleet_scenario};
use rollnash_scenarios::output::{
    MetricsFile, trajectory_header, write_metrics_json, write_trajectory_csv,
};
use rollnash_scenarios::{Scenario, ScenarioError};
use std::path::PathBuf;

fn shipped(name: &str) -> Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    Scenario::from_path(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn run(s: &Scenario) -> FleetResult {
    run_fleet_scenario(s, &s.load_files().unwrap()).unwrap()
}

fn with(s: &Scenario, kind: ControllerKind, mode: ControllerMode) -> Scenario {
    let mut s = s.clone();
    s.controller.kind = kind;
    s.controller.mode = mode;
    s
}

/// The shipped three-drone scenarios complete with taut cables under rolling Nash (their own
/// `resolve` mode) and under the LQR.
#[test]
fn shipped_three_drone_scenarios_complete_taut() {
    for file in ["three-drone-star.toml", "three-drone-disturbance.toml"] {
        let s = shipped(file);
        assert_eq!(s.drones, Some(3));
        assert_eq!(s.controller.mode, ControllerMode::Resolve);
        for kind in [ControllerKind::Nash, ControllerKind::Lqr] {
            let r = run(&with(&s, kind, ControllerMode::Resolve));
            let m = &r.run.metrics;
            println!(
                "{file} {}: pos {:.4} m, min tension {:.3} N, control call p99 {:.2} ms",
                r.controller,
                m.pos_rmse_m,
                m.min_tension_n,
                r.run.solve_time.p99_s * 1e3
            );
            assert!(m.flags.ok(), "{file} {kind:?}: {:?}", m.flags);
            assert!(m.min_tension_n > 0.0);
            assert_eq!(m.flags.samples, s.samples());
            assert_eq!(r.trajectory.len(), s.samples());
        }
    }
}

/// The four-drone star at the paper's 30 s lap: rolling Nash drives a cable slack and the flag
/// says when and which; the LQR stays taut. The 120 s variant stays taut under rolling Nash.
#[test]
fn shipped_four_drone_stars() {
    let s = shipped("four-drone-star.toml");
    let nash = run(&with(&s, ControllerKind::Nash, ControllerMode::Cached));
    let sl = nash.run.metrics.flags.slack.clone().expect("a slack cable");
    println!("four-drone-star nash: {sl:?}");
    assert!(nash.run.metrics.flags.completed);
    // The flagged sample really has that cable at or below zero tension, and it is the first.
    let n = 4;
    let t = &nash.trajectory.tension;
    assert!(t[sl.first_sample * n + sl.first_cable - 1] <= 0.0);
    assert!(t[..sl.first_sample * n].iter().all(|&v| v > 0.0));
    assert_eq!(
        t.chunks(n).filter(|c| c.iter().any(|&v| v <= 0.0)).count(),
        sl.count
    );
    assert_eq!(sl.first_t_s, sl.first_sample as f64 / s.f_s());
    let lqr = run(&with(&s, ControllerKind::Lqr, ControllerMode::Cached));
    assert!(lqr.run.metrics.flags.ok(), "{:?}", lqr.run.metrics.flags);

    let slow = shipped("four-drone-star-lap120.toml");
    assert_eq!(slow.drones, Some(4));
    let nash = run(&with(&slow, ControllerKind::Nash, ControllerMode::Cached));
    println!(
        "four-drone-star-lap120 nash: min tension {:.3} N",
        nash.run.metrics.min_tension_n
    );
    assert!(nash.run.metrics.flags.ok(), "{:?}", nash.run.metrics.flags);
}

/// `resolve` re-solves the time-invariant game at every sample: the same controls as the cached
/// first-stage gain to round-off, and so the same metrics.
#[test]
fn resolve_and_cached_agree_for_three_drones() {
    let mut s = shipped("three-drone-star.toml");
    s.duration_s = 4.0;
    let resolve = run(&with(&s, ControllerKind::Nash, ControllerMode::Resolve));
    let cached = run(&with(&s, ControllerKind::Nash, ControllerMode::Cached));
    let (a, b) = (&resolve.trajectory.u, &cached.trajectory.u);
    assert_eq!(a.len(), b.len());
    let worst = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / y.abs().max(1.0))
        .fold(0.0_f64, f64::max);
    println!("resolve vs cached, 3 drones, 4 s: max relative input difference {worst:.1e}");
    assert!(worst < 1e-9, "{worst:e}");
}

/// Reference preview with a constant reference (hover) changes nothing: the previewed window is
/// the held reference.
#[test]
fn preview_of_a_constant_reference_changes_nothing() {
    let mut s = paper_scenario1();
    s.drones = Some(3);
    s.duration_s = 2.0;
    s.controller.mode = ControllerMode::Cached;
    let plain = run(&s);
    s.controller.reference_preview = true;
    let preview = run(&s);
    let worst = plain
        .trajectory
        .u
        .iter()
        .zip(&preview.trajectory.u)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0_f64, f64::max);
    println!("preview vs none, hover, 3 drones: max input difference {worst:.1e}");
    assert!(worst < 1e-9, "{worst:e}");
}

/// Reference preview of the star with two drones: the N-drone path gives the paper pipeline's
/// run (`run::run_with`, the rolling Nash with preview) to round-off.
#[test]
fn two_drone_preview_matches_the_paper_pipeline() {
    use rollnash_scenarios::controllers::Design;
    use rollnash_scenarios::run::run_with;
    use rollnash_scenarios::sim::SimOptions;
    let mut s = paper_scenario2();
    s.controller.mode = ControllerMode::Cached;
    s.controller.reference_preview = true;
    let paper = run_with(
        &s,
        &Design::for_scenario(&s).unwrap(),
        &SimOptions::default(),
    )
    .unwrap();
    s.drones = Some(2);
    let fleet = run(&s);
    let (a, b) = (&paper.metrics, &fleet.run.metrics);
    let pairs = [
        (a.pos_rmse_m, b.pos_rmse_m),
        (a.swing_rmse_deg, b.swing_rmse_deg),
        (a.effort_delta, b.effort_delta),
        (a.formation_rmse_m, b.formation_rmse_m),
        (a.min_tension_n, b.min_tension_n),
    ];
    let worst = pairs
        .iter()
        .map(|(x, y)| (x - y).abs() / x.abs())
        .fold(0.0_f64, f64::max);
    println!(
        "star with preview, 2 drones: pos_rmse_m {:.6} (paper pipeline) vs {:.6} (N-drone), max relative difference {worst:.1e}",
        a.pos_rmse_m, b.pos_rmse_m
    );
    assert!(worst < 1e-9, "{pairs:?}");
}

/// A plant unlike the design (a payload 50 % heavier): the plant is trimmed on its own (its
/// tensions carry the heavier payload) and simulated; the design-trim thrust no longer holds the
/// payload, so the run differs from the design plant's.
#[test]
fn a_plant_unlike_the_design_is_simulated() {
    use rollnash_scenarios::fleet_scenario::prepare_fleet;
    let mut s = paper_scenario1();
    s.drones = Some(3);
    s.duration_s = 2.0;
    s.controller.mode = ControllerMode::Cached;
    let design_run = run(&s);
    s.scale_plant(1.5, 1.0);
    let files = s.load_files().unwrap();
    let setup = prepare_fleet(&s, &files, 3, &[]).unwrap();
    for (tp, td) in setup
        .plant_trim
        .tensions
        .iter()
        .zip(&setup.design.trim.tensions)
    {
        assert!((tp / td - 1.5).abs() < 1e-12, "{tp} vs {td}");
    }
    let r = run(&s);
    let (a, b) = (design_run.run.metrics.pos_rmse_m, r.run.metrics.pos_rmse_m);
    println!("3 drones, scenario 1: pos_rmse_m {a:.5} on the design plant, {b:.5} with m_p x 1.5");
    assert!(r.run.metrics.flags.completed);
    assert!(b > a, "{b} <= {a}");
}

/// Coalitions from the scenario file: the players, and the same run as the multi-drone table's.
#[test]
fn coalitions_in_a_scenario_file() {
    let text = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios/three-drone-disturbance.toml"),
    )
    .unwrap()
    .replace(
        "reference_preview = false",
        "reference_preview = false\ncoalitions = [[3, 2]]",
    )
    .replace("mode = \"resolve\"", "mode = \"cached\"");
    let s = Scenario::from_toml_str(&text, None).unwrap();
    let r = run(&s);
    assert_eq!(r.players, vec![vec![1], vec![2, 3]]);
    let table = rollnash_scenarios::fleet_scenario::run_scenario_with_drones(
        &paper_scenario1(),
        3,
        &[vec![2, 3]],
        false,
    )
    .unwrap();
    assert_eq!(r.run.metrics, table.nash.metrics);
}

/// For two drones the one header has the paper's columns: the state and input names of
/// `rollnash_model::index` (the two-drone file as it has always been written).
#[test]
fn two_drone_header_is_the_paper_header() {
    use rollnash_model::index::{DISTURBANCE_NAMES, INPUT_NAMES, STATE_NAMES};
    let mut paper = vec!["t".to_string()];
    paper.extend(STATE_NAMES.iter().map(|s| s.to_string()));
    paper.extend(INPUT_NAMES.iter().map(|s| s.to_string()));
    paper.extend(DISTURBANCE_NAMES.iter().map(|s| s.to_string()));
    paper.extend(STATE_NAMES.iter().map(|s| format!("ref_{s}")));
    paper.extend(["T1", "T2", "xP", "yP", "zP", "xQ2", "yQ2", "zQ2"].map(String::from));
    assert_eq!(trajectory_header(2), paper);
    let h = trajectory_header(4);
    assert_eq!(h.len(), 1 + 46 + 16 + 3 + 46 + 4 + 3 + 9);
    assert_eq!(&h[h.len() - 3..], ["xQ4", "yQ4", "zQ4"]);
}

/// trajectory.csv and metrics.json of an N-drone run: sizes, exact round trip of the numbers,
/// and the keys.
#[test]
fn fleet_outputs_round_trip() {
    let mut s = paper_scenario2();
    s.drones = Some(3);
    s.duration_s = 1.0;
    s.controller.mode = ControllerMode::Cached;
    let r = run(&s);
    let dir = tempfile::tempdir().unwrap();
    let csv_path = dir.path().join("trajectory.csv");
    write_trajectory_csv(&csv_path, &r.trajectory).unwrap();
    let mut rdr = csv::Reader::from_path(&csv_path).unwrap();
    let header: Vec<String> = rdr.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(header, trajectory_header(3));
    let rows: Vec<Vec<f64>> = rdr
        .records()
        .map(|rec| rec.unwrap().iter().map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), s.samples());
    let nx = 36;
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    for (j, row) in rows.iter().enumerate() {
        assert_eq!(&row[1..1 + nx], &r.trajectory.x[j * nx..(j + 1) * nx]);
        assert_eq!(row[col("T3")], r.trajectory.tension[j * 3 + 2]);
        assert_eq!(row[col("zQ3")], r.trajectory.bodies[j * 4 + 3][2]);
    }
    let json_path = dir.path().join("metrics.json");
    write_metrics_json(&json_path, &MetricsFile::of_fleet(&r)).unwrap();
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json_path).unwrap()).unwrap();
    assert_eq!(v["drones"], 3);
    assert_eq!(v["players"], serde_json::json!([[1], [2], [3]]));
    assert_eq!(v["pos_rmse_m"].as_f64().unwrap(), r.run.metrics.pos_rmse_m);
    assert_eq!(v["flags"]["samples"], s.samples());
}

fn field_error(text: &str) -> (String, String) {
    match Scenario::from_toml_str(text, None).unwrap_err() {
        ScenarioError::InvalidField { field, reason, .. } => (field, reason),
        e => panic!("not a field error: {e}"),
    }
}

/// Bad drone counts and coalitions are refused before any work, naming the field and the limit.
#[test]
fn bad_drones_and_coalitions_are_refused() {
    let base = paper_scenario1().to_toml_string().unwrap();
    let with_top = |line: &str| format!("{line}\n{base}");
    let with_ctrl = |line: &str| base.replace("[controller]\n", &format!("[controller]\n{line}\n"));
    for (text, field, reason) in [
        (with_top("drones = 1"), "drones", "must be in 2..=16"),
        (with_top("drones = 17"), "drones", "must be in 2..=16"),
        (
            with_ctrl("coalitions = [[1, 3]]"),
            "controller.coalitions[0]",
            "names drone 3, but the drones are 1..2",
        ),
        (
            with_top("drones = 3")
                .replace("[controller]\n", "[controller]\ncoalitions = [[1, 4]]\n"),
            "controller.coalitions[0]",
            "names drone 4, but the drones are 1..3",
        ),
        (
            with_top("drones = 3").replace(
                "[controller]\n",
                "[controller]\ncoalitions = [[1, 2], [2]]\n",
            ),
            "controller.coalitions[1]",
            "already in controller.coalitions[0]",
        ),
        (
            with_top("drones = 3").replace("[controller]\n", "[controller]\ncoalitions = [[]]\n"),
            "controller.coalitions[0]",
            "at least one drone",
        ),
    ] {
        let (f, r) = field_error(&text);
        assert_eq!(f, field, "{text}");
        assert!(r.contains(reason), "{r}");
    }
    // A two-drone scenario is not run by the N-drone path.
    let s = paper_scenario2();
    let e = run_fleet_scenario(&s, &s.load_files().unwrap()).unwrap_err();
    assert!(e.to_string().contains("no `drones` field"), "{e}");
}

/// Per-drone parameters in `[design]`/`[plant]` (`[[design.drones]]` tables): the drone count
/// comes from the array, the tables' values reach the model, and the file round-trips.
#[test]
fn per_drone_tables_in_a_scenario_file() {
    use rollnash_model::ModelParams;
    let base = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios/three-drone-disturbance.toml"),
    )
    .unwrap();
    // Replace the two-drone [design] table by three drone tables (no `drones` key at the top).
    let head = &base[..base.find("[design]").unwrap()];
    let text = format!(
        "{}[design]\nm_p = 0.2\nf_s = 50.0\n\n[[design.drones]]\n\n[[design.drones]]\nm_q = 0.6\nazimuth_deg = 100.0\n\n[[design.drones]]\ninertia_q = [0.0025, 0.0028, 0.0046]\nazimuth_deg = 250.0\n",
        head.replace("drones = 3\n", "")
            .replace("mode = \"resolve\"", "mode = \"cached\"")
    );
    let s = Scenario::from_toml_str(&text, None).unwrap();
    assert_eq!(s.drones, None);
    assert_eq!(s.drone_count(), Some(3));
    let f = s.design_fleet(3).unwrap();
    assert_eq!(f.drones[1].m_q, 0.6);
    assert_eq!(f.drones[1].azimuth_deg, 100.0);
    assert_eq!(f.drones[2].inertia_q[0][0], 0.0025);
    assert_eq!(f.drones[0].azimuth_deg, 0.0);
    assert!(s.design_params().is_err(), "no two-drone parameters");
    let back = Scenario::from_toml_str(&s.to_toml_string().unwrap(), None).unwrap();
    assert_eq!(back, s);
    let r = run(&s);
    assert!(r.run.metrics.flags.completed, "{:?}", r.run.metrics.flags);
    // An irregular formation shares the payload unequally at the trim.
    let t = &r.trajectory.tension[..3];
    println!("irregular three-drone trim tensions at t = 0: {t:?}");
    assert!((t[0] - t[1]).abs() > 1e-3);

    // `drones` disagreeing with the array, and a plant array of another length.
    let e = Scenario::from_toml_str(&format!("drones = 4\n{text}"), None).unwrap_err();
    assert!(e.to_string().contains("design.drones"), "{e}");
    assert!(e.to_string().contains("`drones` = 4"), "{e}");
    let mut two = s.clone();
    two.plant = Some(ModelParams::Fleet(rollnash_model::FleetParams::regular(
        2,
        &rollnash_model::Params::default(),
    )));
    let e = two.validate().unwrap_err();
    assert!(e.to_string().contains("plant.drones"), "{e}");
    // A drone with a bad mass names the drone.
    let bad = text.replace("m_q = 0.6", "m_q = -0.6");
    let e = Scenario::from_toml_str(&bad, None).unwrap_err().to_string();
    assert!(
        e.contains("design") && e.contains("drone 2") && e.contains("m_q"),
        "{e}"
    );
}

/// A coalition that reorders the inputs ({1, 3} before {2}) with unequal followers: `resolve`
/// (the rolling controller, whose inputs and trim are in the game's order) and `cached` (the
/// first-stage gain in drone order) give the same controls.
#[test]
fn reordering_coalition_with_unequal_followers_resolve_equals_cached() {
    let base = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios/three-drone-disturbance.toml"),
    )
    .unwrap();
    let head = &base[..base.find("[design]").unwrap()];
    let text = format!(
        "{}[design]\nm_p = 0.2\nf_s = 50.0\n\n[[design.drones]]\n\n[[design.drones]]\nm_q = 0.7\n\n[[design.drones]]\nm_q = 0.5\n",
        head.replace("drones = 3\n", "").replace(
            "reference_preview = false",
            "reference_preview = false\ncoalitions = [[1, 3]]"
        )
    );
    let mut s = Scenario::from_toml_str(&text, None).unwrap();
    s.duration_s = 2.0;
    let resolve = run(&with(&s, ControllerKind::Nash, ControllerMode::Resolve));
    let cached = run(&with(&s, ControllerKind::Nash, ControllerMode::Cached));
    assert_eq!(resolve.players, vec![vec![1, 3], vec![2]]);
    let worst = resolve
        .trajectory
        .u
        .iter()
        .zip(&cached.trajectory.u)
        .map(|(x, y)| (x - y).abs() / y.abs().max(1.0))
        .fold(0.0_f64, f64::max);
    println!(
        "coalition {{1,3}}, unequal followers: resolve vs cached, max relative input difference {worst:.1e}"
    );
    assert!(worst < 1e-9, "{worst:e}");
}

/// A two-drone scenario reaches the N-drone loop's features without a `drones` field: `frozen` on
/// a scenario without a schedule runs with two drones (on the closed-form model) and gives the
/// paper pipeline's run to round-off, as `fixed` on the same loop does.
#[test]
fn adaptation_without_a_drones_field_runs_the_two_drone_loop() {
    use rollnash_scenarios::config::Adaptation;
    let mut s = with(
        &paper_scenario2(),
        ControllerKind::Nash,
        ControllerMode::Cached,
    );
    s.duration_s = 4.0;
    let (_, paper) = rollnash_scenarios::run::run(&s).unwrap();
    let mut frozen = s.clone();
    frozen.controller.adaptation = Adaptation::Frozen;
    frozen.validate().unwrap();
    assert_eq!(frozen.fleet_drone_count(), Some(2));
    let r = run(&frozen);
    let m = &r.run.metrics;
    assert!(m.flags.completed, "{:?}", m.flags);
    assert_eq!(m.flags.samples, paper.metrics.flags.samples);
    for (name, a, b) in [
        ("pos_rmse_m", m.pos_rmse_m, paper.metrics.pos_rmse_m),
        (
            "swing_rmse_deg",
            m.swing_rmse_deg,
            paper.metrics.swing_rmse_deg,
        ),
        ("effort", m.effort, paper.metrics.effort),
        ("effort_delta", m.effort_delta, paper.metrics.effort_delta),
        (
            "formation_rmse_m",
            m.formation_rmse_m,
            paper.metrics.formation_rmse_m,
        ),
    ] {
        assert!(
            (a - b).abs() <= 1e-9 * b.abs(),
            "{name}: frozen {a} paper {b}"
        );
    }
}
