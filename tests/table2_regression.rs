//! CI regression of Table 2: recompute the metrics of both paper scenarios with the rolling Nash
//! controller (resolve mode, as `cargo xtask reproduce-paper`) and the LQR baseline on the nonlinear
//! plant, and compare them with the committed golden file tests/golden/table2.json to 1e-6 relative.
//!
//! An intended change of the numbers is blessed with `cargo xtask reproduce-paper --bless` (which
//! rewrites the golden file); say why in the commit.

use rollnash::scenarios::config::ControllerMode;
use rollnash::scenarios::paper::{Table2, compare_with_golden, run_table2};

const GOLDEN: &str = include_str!("golden/table2.json");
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
