//! `cargo xtask simulate FILE --controller nash,lqr`: each run in its own subdirectory and one
//! comparison table (comparison.md, comparison.csv) whose numbers are the runs' metrics.json.

use std::path::{Path, PathBuf};

mod common;
use common::{repo, xtask};

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rollnash-compare-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Paper scenario 1 cut to 1 s (50 samples) so that a debug build runs it quickly.
fn short_scenario(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(repo().join("scenarios/paper-scenario1.toml")).unwrap();
    let text = text.replace("duration_s = 8.0", "duration_s = 1.0");
    assert!(text.contains("duration_s = 1.0"));
    let p = dir.join("short.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn metrics(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn the_comparison_table_holds_each_runs_metrics() {
    let root = temp_dir("table");
    let scen = short_scenario(&root);
    let out = root.join("out");
    let o = xtask(&[
        "simulate",
        scen.to_str().unwrap(),
        "--controller",
        "nash,lqr",
        "--mode",
        "cached",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for f in [
        "nash/metrics.json",
        "nash/trajectory.csv",
        "lqr/metrics.json",
        "lqr/trajectory.csv",
        "comparison.md",
        "comparison.csv",
        "manifest.json",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    assert!(
        !out.join("metrics.json").exists(),
        "a list writes no top-level run"
    );
    let runs = [
        ("nash", metrics(&out.join("nash/metrics.json"))),
        ("lqr", metrics(&out.join("lqr/metrics.json"))),
    ];
    assert_eq!(runs[0].1["controller"], "nash");
    assert_eq!(runs[1].1["controller"], "lqr");
    // comparison.csv: values exactly metrics.json's, ratios to the lqr run (Table 2's direction).
    let csv = std::fs::read_to_string(out.join("comparison.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("metric,controller,value,baseline,ratio_to_baseline,samples,flagged")
    );
    let mut seen = 0;
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells.len(), 7, "{line}");
        assert_eq!((cells[3], cells[6]), ("lqr", "false"), "{line}");
        let (key, controller) = (cells[0], cells[1]);
        let run = &runs.iter().find(|(c, _)| *c == controller).expect(line).1;
        let want = run[key]
            .as_f64()
            .unwrap_or_else(|| panic!("{key} in metrics.json"));
        let got: f64 = cells[2].parse().unwrap();
        assert_eq!(got.to_bits(), want.to_bits(), "{line}");
        assert_eq!(cells[5], run["flags"]["samples"].to_string(), "{line}");
        let base = runs[1].1[key].as_f64().unwrap();
        let ratio: f64 = cells[4].parse().unwrap();
        assert_eq!(ratio.to_bits(), (want / base).to_bits(), "{line}");
        // The markdown table prints the same number to four decimals.
        let md = std::fs::read_to_string(out.join("comparison.md")).unwrap();
        let row = md
            .lines()
            .find(|l| l.contains(&format!("`{key}`")))
            .unwrap_or_else(|| panic!("{key} row in comparison.md"));
        assert!(row.contains(&format!(" {want:.4} |")), "{row} / {want}");
        seen += 1;
    }
    // Seven Table 2 metrics and the two plant-trim metrics, for both controllers.
    assert_eq!(seen, 2 * 9, "{csv}");
    // The printed table is comparison.md.
    let md = std::fs::read_to_string(out.join("comparison.md")).unwrap();
    assert!(stdout.contains(md.trim()), "{stdout}");
    assert!(
        md.contains("| nash / lqr |") && !md.contains("| lqr / nash |"),
        "{md}"
    );
    assert!(md.contains("Table 2's direction: controller / LQR"), "{md}");
    assert!(md.contains("| Run | flags | complete, "), "{md}");
    let manifest = metrics(&out.join("manifest.json"));
    assert_eq!(
        manifest["controllers"],
        serde_json::json!(["nash", "lqr"]),
        "{manifest}"
    );
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn one_controller_keeps_the_old_layout_and_a_repeated_one_is_refused() {
    let root = temp_dir("layout");
    let scen = short_scenario(&root);
    let out = root.join("one");
    let o = xtask(&[
        "simulate",
        scen.to_str().unwrap(),
        "--controller",
        "lqr",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(out.join("metrics.json").is_file() && !out.join("comparison.csv").exists());
    let stdout = String::from_utf8_lossy(&o.stdout);
    // The set-up says what the absent tables mean; the spectral radius says whose loop it is.
    assert!(
        stdout.contains("disturbance: along y: square wave 0.5 N"),
        "{stdout}"
    );
    assert!(stdout.contains("plant: = design"), "{stdout}");
    assert!(
        stdout.contains("(design loop; the plant is the design)"),
        "{stdout}"
    );

    let twice = root.join("twice");
    let o = xtask(&[
        "simulate",
        scen.to_str().unwrap(),
        "--controller",
        "lqr,lqr",
        "--out",
        twice.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("lists lqr twice"), "{err}");
    assert!(!twice.exists(), "nothing is written before the check");
    // --equilibrium needs a `nash` entry.
    let o = xtask(&[
        "simulate",
        scen.to_str().unwrap(),
        "--controller",
        "lqr,nash_feedback",
        "--equilibrium",
        "feedback",
        "--out",
        twice.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&o.stderr)
            .contains("applies to the Nash controller only, the `nash` entries"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let _ = std::fs::remove_dir_all(&root);
}
