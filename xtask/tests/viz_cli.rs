//! `cargo xtask plot`, `animate` and the reports on real runs (issue 17): two drones
//! (scenario 1, LQR), three (three-drone-disturbance), four with a slack cable (four-drone-star,
//! cut to 7 s: the cable goes slack at 6.10 s), a diverged run (a real run cut short and flagged);
//! bad input; the simulate and reproduce-paper reports parse as HTML and name only files that
//! exist.

use std::path::Path;
use std::process::Output;

mod common;
use common::{repo, xtask};

fn text(o: &Output) -> String {
    format!(
        "status {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// `cargo xtask simulate scenarios/paper-scenario1.toml --controller lqr --out DIR`.
fn simulate_lqr(dir: &Path) -> Output {
    xtask(&[
        "simulate",
        "scenarios/paper-scenario1.toml",
        "--controller",
        "lqr",
        "--out",
        s(dir),
    ])
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// Parses `dir/index.html` with an HTML5 parser (html5ever through scraper): no parse error, and
/// every local href and src is a file below `dir`. Returns the references.
fn check_report(dir: &Path) -> Vec<String> {
    let html = std::fs::read_to_string(dir.join("index.html")).expect("index.html");
    let doc = scraper::Html::parse_document(&html);
    assert!(doc.errors.is_empty(), "{}: {:?}", dir.display(), doc.errors);
    let sel = scraper::Selector::parse("[href], [src]").unwrap();
    let mut refs = Vec::new();
    for el in doc.select(&sel) {
        for attr in ["href", "src"] {
            if let Some(r) = el.value().attr(attr) {
                assert!(
                    !r.contains("://"),
                    "{r}: the report must not use the network"
                );
                assert!(dir.join(r).is_file(), "{r} missing in {}", dir.display());
                refs.push(r.to_string());
            }
        }
    }
    assert!(!html.contains("<script"), "the report needs no script");
    refs
}

fn plot_and_animate(run: &Path, frames: usize) {
    let o = xtask(&["plot", s(run)]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    for stem in [
        "paths",
        "errors",
        "cables",
        "tensions",
        "inputs",
        "disturbance",
    ] {
        for ext in ["svg", "png"] {
            let f = run.join("plots").join(format!("{stem}.{ext}"));
            assert!(
                std::fs::metadata(&f)
                    .map(|m| m.len() > 1000)
                    .unwrap_or(false),
                "{}",
                f.display()
            );
        }
    }
    let gif = run.join("flight.gif");
    let o = xtask(&["animate", s(run), "--out", s(&gif), "--fps", "25"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(
        text(&o).contains(&format!("{frames} frames")),
        "{}",
        text(&o)
    );
    let bytes = std::fs::read(&gif).unwrap();
    assert_eq!(&bytes[..6], b"GIF89a");
    let png = run.join("frame.png");
    let o = xtask(&["animate", s(run), "--out", s(&png), "--at", "1.5"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");
}

#[test]
fn plot_animate_and_the_run_report_for_2_3_and_4_drones_and_a_slack_cable() {
    let tmp = tempfile::tempdir().unwrap();
    let two = tmp.path().join("two");
    let o = simulate_lqr(&two);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let refs = check_report(&two);
    assert!(refs.contains(&"animation.gif".to_string()), "{refs:?}");
    // 8 s at 50 Hz: 400 samples, the last at 7.98 s: 200 frames at 25 fps.
    plot_and_animate(&two, 200);

    let three = tmp.path().join("three");
    let o = xtask(&[
        "simulate",
        "scenarios/three-drone-disturbance.toml",
        "--out",
        s(&three),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    check_report(&three);
    plot_and_animate(&three, 200);

    // Four drones, slack at 6.10 s: simulate is flagged (status 3) and writes everything.
    let toml = std::fs::read_to_string(repo().join("scenarios/four-drone-star.toml")).unwrap();
    let short = tmp.path().join("four-7s.toml");
    std::fs::write(
        &short,
        toml.replace("duration_s = 30.0", "duration_s = 7.0"),
    )
    .unwrap();
    let four = tmp.path().join("four");
    let o = xtask(&["simulate", s(&short), "--out", s(&four)]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    check_report(&four);
    let html = std::fs::read_to_string(four.join("index.html")).unwrap();
    assert!(
        html.contains("slack cable 2 from t = 6.10 s"),
        "slack not in the report"
    );
    plot_and_animate(&four, 175);
    // Two runs: overlaid plots, side-by-side animation.
    let both = tmp.path().join("both");
    let o = xtask(&["plot", s(&two), s(&three), "--out", s(&both)]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let svg = std::fs::read_to_string(both.join("paths.svg")).unwrap();
    assert!(svg.contains("paper-scenario1 / lqr") && svg.contains("three-drone-disturbance"));
    let o = xtask(&[
        "animate",
        s(&two),
        s(&four),
        "--out",
        s(&both.join("a.gif")),
        "--fps",
        "5",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));

    // A diverged run: the two-drone run cut after 2 s and flagged as diverged there.
    let div = tmp.path().join("diverged");
    std::fs::create_dir_all(&div).unwrap();
    let csv = std::fs::read_to_string(two.join("trajectory.csv")).unwrap();
    let mut lines: Vec<String> = csv.lines().take(102).map(String::from).collect();
    let width = lines[0].split(',').count();
    lines.push(format!("2.02,{}", vec!["NaN"; width - 1].join(",")));
    std::fs::write(div.join("trajectory.csv"), lines.join("\n") + "\n").unwrap();
    let mut m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(two.join("metrics.json")).unwrap()).unwrap();
    m["flags"]["completed"] = false.into();
    m["flags"]["samples"] = 102.into();
    m["flags"]["diverged"] =
        serde_json::json!({"t_s": 2.02, "sample": 101, "reason": "state not finite"});
    std::fs::write(div.join("metrics.json"), m.to_string()).unwrap();
    // 102 samples, the last at 2.02 s: 51 frames at 25 fps.
    plot_and_animate(&div, 51);
}

#[test]
fn bad_run_directories_give_a_clear_error() {
    let tmp = tempfile::tempdir().unwrap();
    let empty = tmp.path().join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    for cmd in ["plot", "animate"] {
        let o = xtask(&[cmd, s(&empty)]);
        assert_eq!(o.status.code(), Some(1), "{}", text(&o));
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(
            e.contains("empty: not a run directory: it has no trajectory.csv"),
            "{e}"
        );
    }
    let foreign = tmp.path().join("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("trajectory.csv"), "time,value\n0,1\n").unwrap();
    std::fs::write(foreign.join("metrics.json"), "{}").unwrap();
    let o = xtask(&["plot", s(&foreign)]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("foreign/metrics.json"),
        "{}",
        text(&o)
    );
    // Nothing was written for a run that could not be read.
    assert!(!foreign.join("plots").exists());
    let o = xtask(&[
        "animate",
        s(&foreign),
        "--out",
        s(&tmp.path().join("x.mp4")),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains(".gif"),
        "{}",
        text(&o)
    );
    let o = xtask(&["animate", s(&empty), "--fps", "0"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("fps = 0"),
        "{}",
        text(&o)
    );
}

#[test]
fn the_reproduce_paper_report_is_valid_html_with_the_star_animation() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("results");
    let o = xtask(&["reproduce-paper", "--mode", "cached", "--out", s(&out)]);
    // Status 3 would be a golden mismatch of the cached mode; the files are written either way.
    assert!(matches!(o.status.code(), Some(0) | Some(3)), "{}", text(&o));
    let refs = check_report(&out);
    for f in [
        "star.gif",
        "table2.md",
        "figures/fig6_star.png",
        "paper-scenario2-nash/trajectory.csv",
    ] {
        assert!(refs.iter().any(|r| r == f), "{f} not referenced: {refs:?}");
    }
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(html.matches("<svg").count() >= 4, "the four figures inline");
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    let names: Vec<&str> = m["files"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|f| f["name"].as_str())
        .collect();
    assert!(
        names.contains(&"index.html") && names.contains(&"star.gif"),
        "{names:?}"
    );
}

#[test]
fn animate_at_outside_the_run_is_refused_before_any_frame_is_drawn() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    let o = simulate_lqr(&run);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let png = tmp.path().join("frame.png");
    let o = xtask(&["animate", s(&run), "--out", s(&png), "--at", "100"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        text(&o).contains("--at 100: outside the run"),
        "{}",
        text(&o)
    );
    assert!(text(&o).contains("(0 s to "), "{}", text(&o));
    let o = xtask(&["animate", s(&run), "--out", s(&png), "--at", "1e300"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        text(&o).contains("--at 1e300: outside the run"),
        "{}",
        text(&o)
    );
    let o = xtask(&["animate", s(&run), "--out", s(&png), "--at=-1"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        text(&o).contains("--at -1: must be a time >= 0 s"),
        "{}",
        text(&o)
    );
    // --at belongs to a single frame: a usage error with a .gif.
    let gif = tmp.path().join("a.gif");
    let o = xtask(&["animate", s(&run), "--out", s(&gif), "--at", "1"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(!png.exists() && !gif.exists());
}
