//! `cargo xtask time-varying --out DIR` as a user meets it: the four files and the manifest, and a
//! table whose numbers are those of the 12 runs made one by one with `run_fleet_scenario`; for a
//! turning formation, its figure and exit status 3 after every file is written when runs diverge.
//!
//! The scenarios are scenarios/payload-pickup.toml cut to 8 s (the step at 5 s and 3 s of the
//! star) and scenarios/turning-formation-star.toml cut to 12 s (the turn to 90 deg over 5-10 s),
//! so that the runs stay quick.

use rollnash_scenarios::Scenario;
use rollnash_scenarios::config::{Adaptation, ControllerKind};
use rollnash_scenarios::fleet_scenario::run_fleet_scenario;
use rollnash_scenarios::schedule::DesignSchedule;
use rollnash_scenarios::time_varying::{
    Knowledge, TimeVaryingRow, design_model, time_varying_markdown,
};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask/ has a parent")
        .to_path_buf()
}

/// The table without its last column (the control call's wall time, which no two runs share).
fn without_times(table: &str) -> Vec<String> {
    table
        .lines()
        .map(|l| {
            let l = l.trim_end().trim_end_matches('|');
            let (rest, _) = l.rsplit_once('|').expect("a table line");
            rest.to_string()
        })
        .collect()
}

/// A row of rows.json without its timing statistics, through JSON text either way (so that both
/// sides are parsed from the same shortest round-trip digits).
fn without_solve_time(v: &serde_json::Value) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_str(&v.to_string()).unwrap();
    v["run"]
        .as_object_mut()
        .expect("a row has a run")
        .remove("solve_time")
        .expect("a run has solve_time");
    v
}

#[test]
fn time_varying_out_writes_the_set_and_the_numbers_of_single_runs() {
    let repo = repo();
    let root = std::env::temp_dir().join(format!("rollnash-time-varying-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).unwrap();
    let text = std::fs::read_to_string(repo.join("scenarios/payload-pickup.toml")).unwrap();
    let path_csv = repo.join("scenarios/payload-pickup-path.csv");
    let short = text
        .replace("duration_s = 35.0", "duration_s = 8.0")
        .replace(
            "file = \"payload-pickup-path.csv\"",
            &format!("file = {:?}", path_csv.display().to_string()),
        );
    assert!(
        short.contains("duration_s = 8.0") && short.contains(&*path_csv.display().to_string()),
        "scenarios/payload-pickup.toml changed: update this test's edits"
    );
    let file = root.join("pickup-8s.toml");
    std::fs::write(&file, short).unwrap();
    let out = root.join("out");
    let r = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(["time-varying", file.to_str().unwrap(), "--out"])
        .arg(&out)
        .current_dir(&repo)
        .env_remove("RUST_BACKTRACE")
        .stdin(Stdio::null())
        .output()
        .expect("run xtask");
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert_eq!(
        r.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );

    // The set: four files and the manifest listing them.
    let names = [
        "table.md",
        "rows.json",
        "fig_payload_pickup.svg",
        "fig_payload_pickup.png",
    ];
    for n in names.iter().chain(&["manifest.json"]) {
        let len = std::fs::metadata(out.join(n))
            .unwrap_or_else(|e| panic!("{n}: {e}"))
            .len();
        assert!(len > 100, "{n} has {len} bytes");
    }
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    let listed: Vec<&str> = manifest["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["name"].as_str().unwrap())
        .collect();
    assert_eq!(listed, names);
    assert_eq!(manifest["table"], "time-varying");
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
    let table = std::fs::read_to_string(out.join("table.md")).unwrap();
    assert_eq!(stdout, table, "stdout is the table written");

    // The 12 runs one by one, as a user would make them with `simulate`.
    let scenario = Scenario::from_path(&file).unwrap();
    let files = scenario.load_files().unwrap();
    let plant = scenario.schedule.as_ref().map(|s| &s.plant);
    let model = design_model(&scenario).unwrap();
    let mut expected = Vec::new();
    for (knowledge, design) in [
        (Knowledge::Known, DesignSchedule::Plant),
        (Knowledge::Unknown, DesignSchedule::None),
    ] {
        for kind in [ControllerKind::Nash, ControllerKind::Lqr] {
            for adaptation in [Adaptation::Fixed, Adaptation::Frozen, Adaptation::Ltv] {
                let mut s = scenario.clone();
                s.controller.kind = kind;
                s.controller.adaptation = adaptation;
                s.schedule.as_mut().unwrap().design = design;
                let result = run_fleet_scenario(&s, &files).unwrap();
                assert!(
                    result.run.metrics.flags.ok(),
                    "{knowledge:?} {kind:?} {adaptation:?}"
                );
                expected.push(
                    TimeVaryingRow::from_result(knowledge, adaptation, plant, &model, result)
                        .unwrap(),
                );
            }
        }
    }
    assert_eq!(
        without_times(&table),
        without_times(&time_varying_markdown(&expected))
    );
    let rows: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("rows.json")).unwrap()).unwrap();
    let rows = rows.as_array().expect("rows.json is an array");
    assert_eq!(rows.len(), 12);
    for (got, want) in rows.iter().zip(&expected) {
        let want = serde_json::to_value(want).unwrap();
        assert_eq!(without_solve_time(got), without_solve_time(&want));
    }
    // The known schedule changes what frozen and ltv do; the unknown one leaves the rolling Nash
    // adaptations nothing to follow.
    let pos = |i: usize| expected[i].run.metrics.pos_rmse_m;
    assert!(pos(1) < pos(0) && pos(2) < pos(0));
    assert_eq!(pos(6), pos(0));
    std::fs::remove_dir_all(&root).ok();
}

/// The names of the files a manifest lists.
fn listed(out: &Path) -> Vec<String> {
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    manifest["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["name"].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn a_turning_formation_draws_its_figure_and_flags_its_diverged_runs() {
    let repo = repo();
    let root = std::env::temp_dir().join(format!("rollnash-turning-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).unwrap();
    let text = std::fs::read_to_string(repo.join("scenarios/turning-formation-star.toml")).unwrap();
    let short = text.replace("duration_s = 30.0", "duration_s = 12.5");
    assert!(
        short.contains("duration_s = 12.5"),
        "scenarios/turning-formation-star.toml changed: update this test's edit"
    );
    let file = root.join("turning-12.5s.toml");
    std::fs::write(&file, short).unwrap();
    let out = root.join("out");
    let r = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(["time-varying", file.to_str().unwrap(), "--out"])
        .arg(&out)
        .current_dir(&repo)
        .env_remove("RUST_BACKTRACE")
        .stdin(Stdio::null())
        .output()
        .expect("run xtask");
    let stderr = String::from_utf8_lossy(&r.stderr);
    // The LQR designs that do not follow the turn (`fixed`, and every adaptation when the turn is
    // unknown) diverge at 12.24-12.34 s, before the end; the rolling Nash ones would at 13.94 s,
    // after it. Status 3, after every file.
    assert_eq!(r.status.code(), Some(3), "{stderr}");
    assert!(
        stderr.contains("4 of 12 runs")
            && stderr.contains("known lqr fixed (diverged at t = 12.24 s"),
        "{stderr}"
    );
    let names = [
        "table.md",
        "rows.json",
        "fig_turning_star.svg",
        "fig_turning_star.png",
    ];
    for n in names.iter().chain(&["manifest.json"]) {
        let len = std::fs::metadata(out.join(n))
            .unwrap_or_else(|e| panic!("{n}: {e}"))
            .len();
        assert!(len > 100, "{n} has {len} bytes");
    }
    assert_eq!(listed(&out), names);
    assert!(!out.join("fig_payload_pickup.svg").exists());
    let table = std::fs::read_to_string(out.join("table.md")).unwrap();
    assert_eq!(String::from_utf8_lossy(&r.stdout), table);
    let svg = std::fs::read_to_string(out.join("fig_turning_star.svg")).unwrap();
    assert!(svg.contains("alpha_F 0 → 90 deg"), "the turn is not marked");
    let rows: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("rows.json")).unwrap()).unwrap();
    let rows = rows.as_array().expect("rows.json is an array");
    assert_eq!(rows.len(), 12);
    let flagged: Vec<String> = rows
        .iter()
        .filter(|r| r["run"]["flags"]["diverged"].is_object())
        .map(|r| format!("{} {} {}", r["schedule"], r["controller"], r["adaptation"]))
        .collect();
    assert_eq!(
        flagged,
        [
            "\"known\" \"lqr\" \"fixed\"",
            "\"unknown\" \"lqr\" \"fixed\"",
            "\"unknown\" \"lqr\" \"frozen\"",
            "\"unknown\" \"lqr\" \"ltv\""
        ]
    );
    for r in rows {
        let f = &r["run"]["flags"];
        let diverged = f["diverged"].is_object();
        assert_eq!(f["completed"], !diverged, "{r}");
        assert!(f["slack"].is_null(), "{r}");
    }
    // The known schedule: ltv keeps the formation better than frozen, for both controllers.
    let form = |i: usize| rows[i]["run"]["formation_rmse_m"].as_f64().unwrap();
    assert!(form(2) < form(1) && form(5) < form(4), "{table}");
    std::fs::remove_dir_all(&root).ok();
}
