//! The crate on synthetic runs: 2, 3 and 4 drones, a slack cable and a divergence (marked, not a
//! crash), bad input (named errors), the report (valid HTML, every reference present) and the
//! animation's bytes independent of the thread count.

use plotters::prelude::*;
use rollnash_viz::animate::{self, Options, Views};
use rollnash_viz::plot::{self, Figure};
use rollnash_viz::report;
use rollnash_viz::{Run, VizError};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// How a synthetic run behaves.
#[derive(Clone, Copy)]
struct Spec {
    drones: usize,
    samples: usize,
    /// Cable 2 is slack (T2 = -0.2 N) from this time on.
    slack_from: Option<f64>,
    /// The run diverged at this time: the rows after it are NaN and the run stops 3 samples later.
    diverge_at: Option<f64>,
}

const F_S: f64 = 50.0;

/// Writes trajectory.csv and metrics.json of a synthetic run (a formation circling at 1 m radius,
/// drones in a regular polygon 0.7 m around the payload, 0.7 m above it) into `dir`.
fn write_run(dir: &Path, s: Spec) {
    std::fs::create_dir_all(dir).unwrap();
    let n = s.drones;
    let mut h = vec!["t".to_string()];
    for (a, j) in [("x", 1), ("y", 1), ("z", 1)] {
        h.push(format!("{a}{j}"));
    }
    for j in 1..=n {
        for a in ["phi", "theta", "psi", "alpha", "beta"] {
            h.push(format!("{a}{j}"));
        }
    }
    for j in 1..=n {
        for a in ["Fz", "Mx", "My", "Mz"] {
            h.push(format!("{a}{j}"));
        }
    }
    h.extend(["FxP", "FyP", "FzP", "ref_x1", "ref_y1", "ref_z1"].map(String::from));
    h.extend((1..=n).map(|j| format!("T{j}")));
    h.extend(["xP", "yP", "zP"].map(String::from));
    for j in 2..=n {
        h.extend(["x", "y", "z"].map(|a| format!("{a}Q{j}")));
    }
    let mut csv = h.join(",") + "\n";
    let stop = s
        .diverge_at
        .map(|t| (t * F_S) as usize + 3)
        .unwrap_or(s.samples);
    for k in 0..stop.min(s.samples) {
        let t = k as f64 / F_S;
        let bad = s.diverge_at.is_some_and(|d| t > d);
        let c = [t.cos() * 1.0, t.sin() * 1.0, 0.0];
        let payload = [c[0], c[1], c[2] - 0.7];
        let drone = |j: usize| {
            let g = std::f64::consts::TAU * j as f64 / n as f64;
            [payload[0] + 0.7 * g.cos(), payload[1] + 0.7 * g.sin(), c[2]]
        };
        let mut row: Vec<f64> = vec![t];
        row.extend(drone(0));
        for j in 0..n {
            row.extend([0.05 * (t + j as f64).sin(), 0.1, 0.0, 0.0, 0.785]);
        }
        for _ in 0..n {
            row.extend([5.4, 0.0, 0.001, 0.0]);
        }
        row.extend([0.0, 0.5 * (t * 2.0).sin(), 0.0, c[0], c[1] + 0.05, c[2]]);
        for j in 0..n {
            let slack = j == 1 && s.slack_from.is_some_and(|ts| t >= ts);
            row.push(if slack { -0.2 } else { 1.0 });
        }
        row.extend(payload);
        for j in 1..n {
            row.extend(drone(j));
        }
        if bad {
            for v in row.iter_mut().skip(1) {
                *v = f64::NAN;
            }
        }
        let cells: Vec<String> = row.iter().map(|v| format!("{v}")).collect();
        let _ = writeln!(csv, "{}", cells.join(","));
    }
    std::fs::write(dir.join("trajectory.csv"), csv).unwrap();
    let rows = stop.min(s.samples);
    let slack = match s.slack_from {
        Some(t) => format!(
            r#"{{"first_t_s": {t}, "first_sample": {}, "first_cable": 2, "count": 10}}"#,
            (t * F_S) as usize
        ),
        None => "null".into(),
    };
    let diverged = match s.diverge_at {
        Some(t) => format!(
            r#"{{"t_s": {t}, "sample": {}, "reason": "state not finite"}}"#,
            (t * F_S) as usize
        ),
        None => "null".into(),
    };
    let metrics = format!(
        r#"{{"scenario": "synthetic-{n}", "controller": "nash", "f_s": 50.0, "drones": {n},
  "pos_rmse_m": 0.05, "swing_rmse_deg": 1.5, "min_tension_n": 0.9,
  "flags": {{"completed": {}, "samples": {rows}, "slack": {slack}, "diverged": {diverged},
  "controller_error": null}}}}"#,
        s.diverge_at.is_none()
    );
    std::fs::write(dir.join("metrics.json"), metrics).unwrap();
}

fn spec(drones: usize) -> Spec {
    Spec {
        drones,
        samples: 150,
        slack_from: None,
        diverge_at: None,
    }
}

/// Pixels of exactly the alarm red (255, 0, 0) of a frame drawn at `t`.
fn red_pixels(runs: &[Run], t: f64) -> usize {
    let views = Views::new(runs);
    let (w, h) = views.size();
    let mut buf = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        animate::draw_frame(&root, &views, runs, t).unwrap();
        root.present().unwrap();
    }
    buf.chunks_exact(3).filter(|p| p == &[255, 0, 0]).count()
}

#[test]
fn plots_and_animations_of_2_3_and_4_drones() {
    let tmp = tempfile::tempdir().unwrap();
    for n in 2..=4 {
        let dir = tmp.path().join(format!("run{n}"));
        write_run(&dir, spec(n));
        let run = Run::load(&dir).unwrap();
        assert_eq!((run.drones, run.len()), (n, 150));
        assert_eq!(run.drone.len(), n);
        // Drone n's position comes from its own columns xQn.
        let g = std::f64::consts::TAU * (n - 1) as f64 / n as f64;
        assert!((run.drone[n - 1][0][0] - (1.0 + 0.7 * g.cos())).abs() < 1e-12);
        let files = plot::write_all(std::slice::from_ref(&run), &dir.join("plots")).unwrap();
        assert_eq!(files.len(), 2 * Figure::ALL.len());
        for f in &files {
            assert!(
                std::fs::metadata(f).unwrap().len() > 1000,
                "{}",
                f.display()
            );
        }
        // Every drone is in the legend of the tensions.
        let svg = plot::svg(Figure::Tensions, std::slice::from_ref(&run)).unwrap();
        for j in 1..=n {
            // plotters writes each text on its own line.
            assert!(
                svg.contains(&format!("\nT{j}\n")),
                "T{j} missing from the legend"
            );
        }
        let opts = Options {
            fps: 10.0,
            speed: 1.0,
        };
        // 149 samples at 50 Hz: 2.98 s at 10 fps -> frames at 0, 0.1, ..., 2.9 s.
        assert_eq!(animate::frame_count(std::slice::from_ref(&run), &opts), 30);
        let gif = animate::gif(std::slice::from_ref(&run), &opts).unwrap();
        assert_eq!(&gif[..6], b"GIF89a");
        assert_eq!(*gif.last().unwrap(), 0x3B, "GIF trailer");
    }
    // Two runs side by side, and two overlaid in one figure.
    let a = Run::load(&tmp.path().join("run2")).unwrap();
    let b = Run::load(&tmp.path().join("run4")).unwrap();
    let both = [a, b];
    let svg = plot::svg(Figure::Paths, &both).unwrap();
    assert!(svg.contains("synthetic-2 / nash") && svg.contains("synthetic-4 / nash"));
    assert_eq!(Views::new(&both).size(), (800, 720));
    assert!(animate::gif(&both, &Options::default()).is_ok());
}

#[test]
fn a_slack_cable_is_red_only_while_it_is_slack() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("slack");
    write_run(
        &dir,
        Spec {
            slack_from: Some(1.0),
            ..spec(4)
        },
    );
    let run = [Run::load(&dir).unwrap()];
    assert_eq!(
        red_pixels(&run, 0.5),
        0,
        "nothing is red while every cable is taut"
    );
    // A 3 px red cable 2 in both views, and the "SLACK cable 2" line.
    let red = red_pixels(&run, 1.5);
    assert!(red > 200, "only {red} red pixels while cable 2 is slack");
    // The plots mark it: the slack line and the event's time line (red) and the title's note.
    let svg = plot::svg(Figure::Tensions, &run).unwrap();
    assert!(svg.contains("slack cable 2 from t = 1.00 s"));
    assert!(
        svg.contains("#FF0000"),
        "no red line in the tensions figure"
    );
}

#[test]
fn a_diverged_run_is_drawn_up_to_its_end_and_marked() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("div");
    write_run(
        &dir,
        Spec {
            diverge_at: Some(1.0),
            ..spec(3)
        },
    );
    let run = [Run::load(&dir).unwrap()];
    assert_eq!(run[0].len(), 53);
    assert_eq!(run[0].stop_time(), Some(1.0));
    for f in Figure::ALL {
        plot::svg(f, &run).unwrap();
    }
    assert_eq!(red_pixels(&run, 0.5), 0);
    // After the divergence the last (NaN) state is not drawn, the red "DIVERGED" line is.
    assert!(red_pixels(&run, 2.0) > 20);
    assert!(animate::gif(&run, &Options::default()).is_ok());
    let svg = plot::svg(Figure::Errors, &run).unwrap();
    assert!(svg.contains("diverged at t = 1.00 s"));
}

fn err_of(dir: &Path) -> String {
    match Run::load(dir) {
        Ok(_) => panic!("{} loaded", dir.display()),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_input_gives_an_error_naming_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let empty = tmp.path().join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let e = err_of(&empty);
    assert!(
        e.contains("empty") && e.contains("no trajectory.csv"),
        "{e}"
    );
    let e = err_of(&tmp.path().join("missing"));
    assert!(
        e.contains("missing") && e.contains("not a run directory"),
        "{e}"
    );

    let foreign = tmp.path().join("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("trajectory.csv"), "a,b\n1,2\n").unwrap();
    std::fs::write(
        foreign.join("metrics.json"),
        r#"{"scenario":"x","controller":"y","flags":{}}"#,
    )
    .unwrap();
    let e = err_of(&foreign);
    assert!(
        e.contains("trajectory.csv") && e.contains("no column `t`"),
        "{e}"
    );

    // Truncated in the middle of a row: the row is short.
    let good = tmp.path().join("good");
    write_run(&good, spec(2));
    let text = std::fs::read_to_string(good.join("trajectory.csv")).unwrap();
    let cut = tmp.path().join("cut");
    std::fs::create_dir_all(&cut).unwrap();
    std::fs::copy(good.join("metrics.json"), cut.join("metrics.json")).unwrap();
    std::fs::write(cut.join("trajectory.csv"), &text[..text.len() / 2]).unwrap();
    let e = err_of(&cut);
    assert!(
        e.contains("cut/trajectory.csv") && e.contains("line"),
        "{e}"
    );
    // Truncated at a row's end: fewer samples than metrics.json says.
    let lines: Vec<&str> = text.lines().take(40).collect();
    std::fs::write(cut.join("trajectory.csv"), lines.join("\n") + "\n").unwrap();
    let e = err_of(&cut);
    assert!(e.contains("39 samples") && e.contains("150"), "{e}");
    // A field that is not a number names its line and column.
    let bad = text.replacen("\n0,", "\n0,oops", 1);
    std::fs::write(cut.join("trajectory.csv"), bad).unwrap();
    let e = err_of(&cut);
    assert!(
        e.contains("line 2") && e.contains("`x1`") && e.contains("oops"),
        "{e}"
    );
    // A header only.
    std::fs::write(cut.join("trajectory.csv"), text.lines().next().unwrap()).unwrap();
    assert!(err_of(&cut).contains("no samples"));
    // metrics.json missing or not JSON.
    std::fs::write(cut.join("trajectory.csv"), &text).unwrap();
    std::fs::remove_file(cut.join("metrics.json")).unwrap();
    assert!(err_of(&cut).contains("cut/metrics.json"));
    std::fs::write(cut.join("metrics.json"), "{").unwrap();
    let e = err_of(&cut);
    assert!(
        e.contains("metrics.json") && e.contains("not valid JSON"),
        "{e}"
    );
    // Out-of-range options are refused before any drawing.
    let run = [Run::load(&good).unwrap()];
    for (fps, speed) in [(0.0, 1.0), (60.0, 1.0), (25.0, -1.0), (f64::NAN, 1.0)] {
        let r = animate::gif(&run, &Options { fps, speed });
        assert!(
            matches!(r, Err(VizError::BadArgument { .. })),
            "{fps} {speed}"
        );
    }
    let three = [run[0].clone(), run[0].clone(), run[0].clone()];
    assert!(matches!(
        animate::gif(&three, &Options::default()),
        Err(VizError::Limit { .. })
    ));
}

/// Parses `html` (an HTML5 parser: html5ever through scraper) and checks that it has no parse
/// error and that every local href and src names a file below `dir`; returns the references.
pub fn check_page(html: &str, dir: &Path) -> Vec<String> {
    let doc = scraper::Html::parse_document(html);
    assert!(doc.errors.is_empty(), "HTML parse errors: {:?}", doc.errors);
    let sel = scraper::Selector::parse("[href], [src]").unwrap();
    let mut refs = Vec::new();
    for el in doc.select(&sel) {
        for attr in ["href", "src"] {
            if let Some(r) = el.value().attr(attr) {
                assert!(
                    !r.contains("://"),
                    "{r}: the report must not use the network"
                );
                assert!(
                    dir.join(r).is_file(),
                    "{r} does not exist in {}",
                    dir.display()
                );
                refs.push(r.to_string());
            }
        }
    }
    refs
}

#[test]
fn a_run_report_is_valid_html_and_every_file_it_names_exists() {
    let tmp = tempfile::tempdir().unwrap();
    let src = tmp.path().join("src");
    write_run(
        &src,
        Spec {
            slack_from: Some(1.0),
            ..spec(3)
        },
    );
    let out_dir = tmp.path().join("out");
    let mut out = rollnash_outdir::OutDir::prepare("--out", &out_dir, &[], &[]).unwrap();
    let (csv, json, scenario, package) = (
        out.stage("trajectory.csv").unwrap(),
        out.stage("metrics.json").unwrap(),
        out.stage("scenario.json").unwrap(),
        out.stage("datapackage.json").unwrap(),
    );
    std::fs::copy(src.join("trajectory.csv"), &csv).unwrap();
    std::fs::copy(src.join("metrics.json"), &json).unwrap();
    let said = [
        "set-up: s, 3 s",
        "warning: lqr with execution central <and> more",
    ];
    std::fs::write(&scenario, serde_json::json!({ "said": said }).to_string()).unwrap();
    std::fs::write(&package, "{}").unwrap();
    report::stage_run_report(&mut out, &csv, &json, Some(&scenario)).unwrap();
    out.commit(serde_json::Value::Null, &[]).unwrap();
    let html = std::fs::read_to_string(out_dir.join("index.html")).unwrap();
    let refs = check_page(&html, &out_dir);
    for f in [
        "trajectory.csv",
        "metrics.json",
        "scenario.json",
        "datapackage.json",
        "manifest.json",
        "animation.gif",
    ] {
        assert!(refs.iter().any(|r| r == f), "{f} not referenced");
    }
    // The page names the set-up lines the terminal printed (escaped).
    assert!(
        html.contains("<h2>Set-up</h2>")
            && html.contains("set-up: s, 3 s")
            && html.contains("warning: lqr with execution central &lt;and&gt; more"),
        "{html}"
    );
    assert_eq!(html.matches("<svg").count(), Figure::ALL.len());
    assert!(html.contains("class=\"alert\"") && html.contains("slack cable 2"));
    assert!(!html.contains("<script"));
    // Text is escaped: a scenario name with markup stays text.
    let mut p = report::Page::new("a <b> & \"c\"");
    p.markdown("| a | b |\n|---|---|\n| <i>x</i> | 2 |\n")
        .text("<script>");
    let html = p.html();
    assert!(!html.contains("<script>") && !html.contains("<i>"));
    check_page(&html, tmp.path());
}

#[test]
fn the_animation_does_not_depend_on_the_thread_count() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("r");
    write_run(
        &dir,
        Spec {
            slack_from: Some(1.0),
            ..spec(3)
        },
    );
    let run = [Run::load(&dir).unwrap()];
    let opts = Options {
        fps: 25.0,
        speed: 1.0,
    };
    let on = |threads: usize| -> Vec<u8> {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| animate::gif(&run, &opts).unwrap())
    };
    assert_eq!(on(1), on(3));
    let _: PathBuf = dir;
}

/// Markdown that reaches a report (scenario names from user files end up in summary.md and
/// table2.md) cannot add a script or a network request: raw HTML is shown as text and only
/// relative link and image targets survive.
#[test]
fn report_markdown_keeps_only_relative_targets() {
    let mut p = report::Page::new("t");
    p.markdown(
        "[a](javascript:alert(1)) [b](https://example.org/x) [c](//host/y) \
         ![d](http://host/z.png) [e](runs/metrics.json) [f](#top) <script>x</script>",
    );
    let html = p.html();
    for bad in [
        "javascript:",
        "https://example.org",
        "//host/y",
        "http://host",
        "<script>",
    ] {
        assert!(!html.contains(bad), "{bad} survived: {html}");
    }
    assert!(
        html.contains("href=\"runs/metrics.json\"") && html.contains("href=\"#top\""),
        "{html}"
    );
}
