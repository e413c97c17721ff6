//! `cargo xtask validate` as a user runs it: shards and their merge through the binary (the
//! summary of the merge is the summary of the unsharded run), `--out` refused when it is an input,
//! one manifest per directory listing the set, and failed criteria as exit status 3 with every
//! file written. The matrix itself is tested in crates/validate/tests.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// A small matrix of real runs (1 s of scenario 1 and 2, so that debug builds stay fast).
const SPEC: &str = r#"
name = "test"
max_duration_s = 1.0
[[block]]
name = "base"
controller = ["nash", "lqr"]
scenario = ["paper-scenario1", "paper-scenario2"]
seed = [1, 2, 3]
[[block]]
name = "rho"
controller = ["nash", "lqr"]
rho_w1 = [0.5, 1]
rho_w2 = [1, 2]
seed = [1, 2]
[[criterion]]
name = "all-stable"
require = ["stable", "no_divergence"]
"#;

fn xtask(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .env_remove("RUST_BACKTRACE")
        .stdin(Stdio::null())
        .output()
        .expect("run xtask")
}

fn ok(args: &[&str]) -> Output {
    let r = xtask(args);
    assert_eq!(
        r.status.code(),
        Some(0),
        "{args:?}: {}",
        String::from_utf8_lossy(&r.stderr)
    );
    r
}

fn root(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "rollnash-validate-cli-{tag}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap()
}

/// The part of a runs.jsonl line that must not depend on the machine.
fn deterministic_part(line: &str) -> &str {
    line.rfind(",\"timing\":").map_or(line, |i| &line[..i])
}

#[test]
fn merged_shards_equal_the_unsharded_run() {
    let r = root("merge");
    let spec = r.join("test.toml");
    std::fs::write(&spec, SPEC).unwrap();
    let whole = r.join("whole");
    ok(&[
        "validate",
        s(&spec),
        "--out",
        s(&whole),
        "--threads",
        "2",
        "--no-plots",
    ]);
    let mut dirs = Vec::new();
    for k in 1..=3 {
        let d = r.join(format!("shard{k}"));
        let shard = format!("{k}/3");
        ok(&[
            "validate",
            s(&spec),
            "--shard",
            &shard,
            "--out",
            s(&d),
            "--threads",
            "2",
        ]);
        assert!(!d.join("summary.md").exists(), "a shard writes no summary");
        dirs.push(d);
    }
    let merged = r.join("merged");
    // Shards given in any order.
    ok(&[
        "validate",
        "merge",
        s(&dirs[2]),
        s(&dirs[0]),
        s(&dirs[1]),
        "--out",
        s(&merged),
        "--no-plots",
    ]);
    let a = read(&whole.join("runs.jsonl"));
    let b = read(&merged.join("runs.jsonl"));
    assert_eq!(a.lines().count(), b.lines().count());
    for (x, y) in a.lines().zip(b.lines()) {
        assert_eq!(deterministic_part(x), deterministic_part(y));
    }
    for f in ["summary.md", "summary.csv"] {
        assert_eq!(read(&whole.join(f)), read(&merged.join(f)), "{f}");
    }
    // --out one of the inputs: refused, the shard untouched.
    let before = read(&dirs[0].join("runs.jsonl"));
    let e = xtask(&[
        "validate",
        "merge",
        s(&dirs[0]),
        s(&dirs[1]),
        s(&dirs[2]),
        "--out",
        s(&dirs[0]),
    ]);
    assert_eq!(e.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&e.stderr).contains("is an input"));
    assert_eq!(read(&dirs[0].join("runs.jsonl")), before);
    assert!(!dirs[0].join("summary.md").exists());
    // A missing shard: an error, nothing written.
    let e = xtask(&[
        "validate",
        "merge",
        s(&dirs[0]),
        s(&dirs[1]),
        "--out",
        s(&r.join("m2")),
    ]);
    assert_eq!(e.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&e.stderr).contains("missing"));
    assert!(!r.join("m2/runs.jsonl").exists());
    // One manifest per directory, with validate's fields and the written set.
    let m: serde_json::Value = serde_json::from_str(&read(&merged.join("manifest.json"))).unwrap();
    assert_eq!(m["format"], 1);
    assert_eq!(m["merged_from"].as_array().unwrap().len(), 3);
    let names: Vec<&str> = m["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        vec!["runs.jsonl", "summary.md", "summary.csv", "index.html"]
    );
    let m: serde_json::Value = serde_json::from_str(&read(&dirs[1].join("manifest.json"))).unwrap();
    assert_eq!(m["shard"], serde_json::json!({"k": 2, "n": 3}));
    assert_eq!(m["spec_toml"], SPEC);
    std::fs::remove_dir_all(&r).ok();
}

#[test]
fn a_failing_criterion_is_status_3_naming_it_with_every_file_written() {
    // A criterion that selects no run fails (a typo in its filter must not pass vacuously); the
    // other one passes and must not be named in the error.
    let text = r#"
name = "crit"
max_duration_s = 0.2
[[block]]
name = "b"
controller = ["nash"]
seed = [1]
[[criterion]]
name = "nothing-selected"
require = ["stable"]
[criterion.where]
seed = [99]
[[criterion]]
name = "fine"
require = ["stable", "no_divergence", "no_controller_error", "completed", "design_ok"]
"#;
    let r = root("crit");
    let spec = r.join("c.toml");
    std::fs::write(&spec, text).unwrap();
    let out = r.join("out");
    let e = xtask(&["validate", s(&spec), "--out", s(&out), "--no-plots"]);
    assert_eq!(
        e.status.code(),
        Some(3),
        "failed criteria are a flagged result"
    );
    let err = String::from_utf8_lossy(&e.stderr);
    let line = err
        .lines()
        .find(|l| l.starts_with("flagged:"))
        .unwrap_or_else(|| panic!("{err}"));
    assert!(
        line.contains("nothing-selected") && !line.contains("fine"),
        "{line}"
    );
    let md = read(&out.join("summary.md"));
    assert!(md.contains("selects no run"), "{md}");
    assert!(out.join("manifest.json").exists() && out.join("summary.csv").exists());
    std::fs::remove_dir_all(&r).ok();
}

#[test]
fn the_multi_drone_example_runs_with_its_axes_in_keys_and_summaries() {
    // docs/examples/multi-drone-matrix.toml: drones 2, 3, 4 x nash, lqr; the coalition structures
    // of three drones; a shipped three-drone scenario file through [scenarios].
    let spec =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/examples/multi-drone-matrix.toml");
    let r = root("multi-drone");
    let out = r.join("out");
    let run = ok(&["validate", s(&spec), "--out", s(&out), "--threads", "2"]);
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(
        err.contains("12 runs in the matrix") && err.contains("10 N-drone runs"),
        "{err}"
    );
    assert!(String::from_utf8_lossy(&run.stdout).contains("criterion PASS stable-taut"));
    let lines: Vec<String> = read(&out.join("runs.jsonl"))
        .lines()
        .map(String::from)
        .collect();
    assert_eq!(lines.len(), 12);
    let recs: Vec<serde_json::Value> = lines
        .iter()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let keys: Vec<&str> = recs.iter().map(|r| r["key"].as_str().unwrap()).collect();
    assert!(
        keys.iter()
            .any(|k| k.contains("scenario=paper-scenario1,drones=4,rho_w1=1"))
    );
    assert!(
        keys.iter()
            .any(|k| k.contains("drones=3,coalitions={1,2,3},"))
    );
    assert!(
        keys.iter()
            .any(|k| k.starts_with("controller=lqr,scenario=three-drone-star,rho_w1"))
    );
    for r in &recs {
        assert_eq!(r["status"], "ok", "{r}");
        assert_eq!(r["metrics"]["flags"]["samples"], 100, "{r}");
    }
    let csv = read(&out.join("summary.csv"));
    assert!(
        csv.starts_with("block,controller,scenario,drones,coalitions,adaptation,schedule,rho_w1"),
        "{csv}"
    );
    let md = read(&out.join("summary.md"));
    assert!(
        md.contains("| drones | 4 | lqr | 1 |") && md.contains("| coalitions | {2,3} | nash | 1 |"),
        "{md}"
    );
    for f in [
        "box_drones_paper-scenario1_pos_rmse_m.svg",
        "box_coalitions_paper-scenario1_swing_rmse_deg.png",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    // The dry run lists the same keys.
    let dry = ok(&["validate", s(&spec), "--dry-run"]);
    let listed = String::from_utf8_lossy(&dry.stdout);
    for k in &keys {
        assert!(listed.contains(k), "{k}");
    }
    std::fs::remove_dir_all(&r).ok();
}

#[test]
fn a_tiny_time_varying_spec_runs_with_its_axes_in_keys_and_summaries() {
    // The shipped payload pickup (two drones on the N-drone model), cut to 6 s (past the step at
    // t = 5 s): nash, lqr x fixed, frozen, ltv x known, unknown, one seed.
    let pickup = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/payload-pickup.toml");
    let r = root("time-varying");
    let spec = r.join("tv.toml");
    std::fs::write(
        &spec,
        format!(
            r#"name = "tv"
mode = "cached"
max_duration_s = 6.0
[scenarios]
pickup = {:?}
[nominal]
scenario = "pickup"
[[block]]
name = "pickup"
controller = ["nash", "lqr"]
adaptation = ["fixed", "frozen", "ltv"]
schedule = ["known", "unknown"]
[[criterion]]
name = "stable-taut"
require = ["stable", "no_slack"]
"#,
            s(&pickup)
        ),
    )
    .unwrap();
    let out = r.join("out");
    let run = ok(&["validate", s(&spec), "--out", s(&out), "--threads", "2"]);
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(
        err.contains("12 runs in the matrix") && err.contains("12 N-drone runs"),
        "{err}"
    );
    assert!(String::from_utf8_lossy(&run.stdout).contains("criterion PASS stable-taut"));
    let recs: Vec<serde_json::Value> = read(&out.join("runs.jsonl"))
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(recs.len(), 12);
    // Run order: controller, then adaptation, then schedule.
    let keys: Vec<&str> = recs.iter().map(|r| r["key"].as_str().unwrap()).collect();
    assert!(
        keys[0].starts_with(
            "controller=nash,scenario=pickup,adaptation=fixed,schedule=known,rho_w1=1,"
        ),
        "{keys:#?}"
    );
    assert!(
        keys[11].starts_with("controller=lqr,scenario=pickup,adaptation=ltv,schedule=unknown,"),
        "{keys:#?}"
    );
    for r in &recs {
        assert_eq!(r["status"], "ok", "{r}");
        assert_eq!(r["metrics"]["flags"]["samples"], 300, "{r}");
        assert!(r["config"]["adaptation"].is_string() && r["config"]["schedule"].is_string());
    }
    // frozen follows the step when it is known, not when it is unknown.
    let pos = |i: usize| recs[i]["metrics"]["pos_rmse_m"].as_f64().unwrap();
    assert_ne!(pos(2), pos(3), "{} / {}", keys[2], keys[3]);
    let csv = read(&out.join("summary.csv"));
    assert!(
        csv.contains("\npickup,nash,pickup,,none,ltv,unknown,1,"),
        "{csv}"
    );
    let md = read(&out.join("summary.md"));
    assert!(
        md.contains("### By configuration")
            && md.contains("| pickup | frozen | known | nash | 1 | 100 % |")
            && md.contains("| adaptation | ltv | lqr | 2 |")
            && md.contains("| schedule | unknown | nash | 3 |"),
        "{md}"
    );
    // The dry run lists the same keys, and --dry-run of the shipped spec its 240 runs.
    let dry = ok(&["validate", s(&spec), "--dry-run"]);
    let listed = String::from_utf8_lossy(&dry.stdout);
    for k in &keys {
        assert!(listed.contains(k), "{k}");
    }
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../validation/time-varying.toml");
    let dry = ok(&["validate", s(&shipped), "--dry-run"]);
    assert_eq!(String::from_utf8_lossy(&dry.stdout).lines().count(), 240);
    std::fs::remove_dir_all(&r).ok();
}
