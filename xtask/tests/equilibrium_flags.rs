//! `--equilibrium open-loop|feedback` on `gains`, `simulate` and `reproduce-paper`: the feedback
//! law is used and labelled, open-loop stays the default, and bad combinations are refused before
//! any work (nothing written).

use std::process::Output;

mod common;
use common::{repo, xtask};

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn gains(extra: &[&str]) -> serde_json::Value {
    let mut args = vec!["gains", "--json"];
    args.extend_from_slice(extra);
    let o = xtask(&args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    serde_json::from_slice(&o.stdout).expect("one JSON object")
}

fn max_diff(a: &serde_json::Value, b: &serde_json::Value) -> f64 {
    let flat = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .flat_map(|row| row.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
            .collect()
    };
    flat(a)
        .iter()
        .zip(flat(b))
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn gains_default_is_open_loop_and_feedback_changes_the_nash_gain_only() {
    let ol = gains(&[]);
    let explicit = gains(&["--equilibrium", "open-loop"]);
    let fb = gains(&["--equilibrium", "feedback"]);
    assert_eq!(ol, explicit);
    assert_eq!(ol["equilibrium"], "open-loop");
    assert_eq!(fb["equilibrium"], "feedback");
    assert_eq!(ol["lqr"], fb["lqr"]);
    let d = max_diff(&ol["nash"]["H_u1"], &fb["nash"]["H_u1"]);
    assert!(d > 1e-3, "H_u1 open-loop vs feedback differ by {d:e}");
    // Three drones through the N-drone design.
    let fb3 = gains(&["--drones", "3", "--equilibrium", "feedback"]);
    let ol3 = gains(&["--drones", "3"]);
    assert_eq!(fb3["equilibrium"], "feedback");
    assert!(max_diff(&ol3["nash"]["H"][0], &fb3["nash"]["H"][0]) > 1e-3);
}

#[test]
fn simulate_runs_the_feedback_controller_and_labels_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fb");
    let o = xtask(&[
        "simulate",
        "scenarios/paper-scenario1.toml",
        "--equilibrium",
        "feedback",
        "--mode",
        "cached",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m["controller"], "nash_feedback");
    assert!(String::from_utf8_lossy(&o.stdout).contains("with nash_feedback"));
    // Three drones.
    let out3 = dir.path().join("fb3");
    let o = xtask(&[
        "simulate",
        "scenarios/three-drone-disturbance.toml",
        "--equilibrium",
        "feedback",
        "--out",
        out3.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out3.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m["controller"], "nash_feedback");
    assert_eq!(m["drones"], 3);
}

#[test]
fn bad_combinations_are_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x");
    let o = xtask(&[
        "simulate",
        "scenarios/paper-scenario1.toml",
        "--controller",
        "lqr",
        "--equilibrium",
        "feedback",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("applies to the Nash controller only"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists(), "nothing is written");
    let o = xtask(&["gains", "--equilibrium", "closed-loop"]);
    assert_eq!(o.status.code(), Some(2), "a usage error");
    assert!(stderr(&o).contains("open-loop") && stderr(&o).contains("feedback"));
    let o = xtask(&[
        "reproduce-paper",
        "--equilibrium",
        "feedback",
        "--bless",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--bless"), "{}", stderr(&o));
    assert!(!out.exists(), "nothing is written");
}

/// A scenario file whose Nash controller plays feedback Nash still runs the LQR from
/// `--controller lqr` and in a list (the LQR has one equilibrium).
#[test]
fn a_feedback_scenario_file_still_runs_the_lqr() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(repo().join("scenarios/paper-scenario1.toml"))
        .unwrap()
        .replace("duration_s = 8.0", "duration_s = 1.0")
        .replace(
            "[controller]\n",
            "[controller]\nequilibrium = \"feedback\"\n",
        );
    assert!(text.contains("equilibrium = \"feedback\""));
    let file = dir.path().join("fb.toml");
    std::fs::write(&file, text).unwrap();
    let out = dir.path().join("lqr");
    let o = xtask(&[
        "simulate",
        file.to_str().unwrap(),
        "--controller",
        "lqr",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let both = dir.path().join("both");
    let o = xtask(&[
        "simulate",
        file.to_str().unwrap(),
        "--controller",
        "nash,lqr",
        "--out",
        both.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The file's `nash` is its feedback controller.
    assert!(
        both.join("nash_feedback/metrics.json").exists() && both.join("lqr/metrics.json").exists()
    );
}
