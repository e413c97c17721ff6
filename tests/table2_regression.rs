//! CI regression of Table 2: recompute the metrics of both paper scenarios with the rolling Nash
//! controller (resolve mode, as `cargo xtask reproduce-paper`) and the LQR baseline on the nonlinear
//! plant, and compare them with the committed golden file tests/golden/table2.json to 1e-6 relative;
//! the same with the tuned weights (scenarios/tuned-*.toml, `reproduce-paper --design tuned`)
//! against tests/golden/table2-tuned.json.
//!
//! An intended change of the numbers is blessed with `cargo xtask reproduce-paper --bless` (or
//! `--design tuned --bless`), which rewrites the golden file; say why in the commit.

use rollnash::scenarios::config::ControllerMode;
use rollnash::scenarios::paper::{
    DesignSet, DesignSetError, Table2, compare_with_golden, run_table2, run_table2_with,
};
use std::path::Path;

const GOLDEN: &str = include_str!("golden/table2.json");
const GOLDEN_TUNED: &str = include_str!("golden/table2-tuned.json");
const REL_TOL: f64 = 1e-6;

#[test]
fn table2_matches_the_golden_file() {
    let golden: Table2 = serde_json::from_str(GOLDEN).expect("tests/golden/table2.json parses");
    let (table, _) = run_table2(ControllerMode::Resolve, Default::default(), |_| {})
        .expect("the paper's runs set up");
    assert_eq!(table.entries.len(), 4);
    let diffs = compare_with_golden(&table, &golden, REL_TOL);
    assert!(
        diffs.is_empty(),
        "Table 2 differs from tests/golden/table2.json (rerun `cargo xtask reproduce-paper --bless` if intended):\n{}",
        diffs.join("\n")
    );
}

#[test]
fn the_comparison_detects_a_change_beyond_the_tolerance() {
    let golden: Table2 = serde_json::from_str(GOLDEN).expect("tests/golden/table2.json parses");
    let mut changed = golden.clone();
    changed.entries[1].metrics.swing_rmse_deg *= 1.0 + 5.0 * REL_TOL;
    let diffs = compare_with_golden(&changed, &golden, REL_TOL);
    assert_eq!(diffs.len(), 1, "{diffs:?}");
    assert!(diffs[0].contains("swing_rmse_deg"));
    let mut within = golden.clone();
    within.entries[2].metrics.pos_rmse_m *= 1.0 + 0.1 * REL_TOL;
    assert!(compare_with_golden(&within, &golden, REL_TOL).is_empty());
}

fn scenarios_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios")
}

#[test]
fn tuned_table2_matches_its_golden_file() {
    let golden: Table2 =
        serde_json::from_str(GOLDEN_TUNED).expect("tests/golden/table2-tuned.json parses");
    let designs = DesignSet::from_files("tuned", &scenarios_dir(), "tuned").expect("tuned files");
    assert_ne!(designs.weights, DesignSet::paper().weights);
    let (table, _) = run_table2_with(
        &designs,
        ControllerMode::Resolve,
        Default::default(),
        |_| {},
    )
    .expect("the tuned runs set up");
    assert_eq!(table.design, "tuned");
    let diffs = compare_with_golden(&table, &golden, REL_TOL);
    assert!(
        diffs.is_empty(),
        "Table 2 with the tuned weights differs from tests/golden/table2-tuned.json (rerun `cargo xtask reproduce-paper --design tuned --bless` if intended):\n{}",
        diffs.join("\n")
    );
    // Other weights give other numbers: the tuned golden file is not the paper's.
    let paper: Table2 = serde_json::from_str(GOLDEN).unwrap();
    assert!(!compare_with_golden(&table, &paper, REL_TOL).is_empty());
}

#[test]
fn design_files_may_change_only_the_weights() {
    let tmp = tempfile::tempdir().unwrap();
    for f in DesignSet::file_names("x").iter().flatten() {
        let from = f.replacen("x-", "tuned-", 1);
        std::fs::copy(scenarios_dir().join(&from), tmp.path().join(f)).unwrap();
    }
    assert!(DesignSet::from_files("x", tmp.path(), "x").is_ok());
    let edit = |file: &str, from: &str, to: &str| {
        let p = tmp.path().join(file);
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(text.contains(from), "{from}");
        std::fs::write(&p, text.replacen(from, to, 1)).unwrap();
    };
    edit("x-lqr-paper-scenario2.toml", "lap_s = 30.0", "lap_s = 20.0");
    let e = DesignSet::from_files("x", tmp.path(), "x").unwrap_err();
    assert!(matches!(e, DesignSetError::Differs { .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("x-lqr-paper-scenario2.toml") && msg.contains("`reference.lap_s`"),
        "{msg}"
    );
    edit("x-lqr-paper-scenario2.toml", "lap_s = 20.0", "lap_s = 30.0");
    edit(
        "x-nash-paper-scenario1.toml",
        "kind = \"nash\"",
        "kind = \"lqr\"",
    );
    let e = DesignSet::from_files("x", tmp.path(), "x").unwrap_err();
    assert!(matches!(e, DesignSetError::Kind { .. }), "{e}");
    std::fs::remove_file(tmp.path().join("x-nash-paper-scenario1.toml")).unwrap();
    let e = DesignSet::from_files("x", tmp.path(), "x").unwrap_err();
    assert!(e.to_string().contains("x-nash-paper-scenario1.toml"), "{e}");
}
