//! `cargo xtask tune` as a user runs it, on a tiny budget of real runs: the same records and fronts
//! for 1 and 2 threads, a resumed search equal to an uninterrupted one, shards merged by `--from`,
//! errors that name the file and field, records of another spec refused. The search itself is
//! tested in crates/tune/tests.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn repo(rel: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(rel)
        .display()
        .to_string()
}

/// Both paper scenarios cut to 1 s, two seeds, three parameters, 4 + 4 NSGA-II designs and 4
/// Bayesian-optimization designs per controller.
fn spec() -> String {
    format!(
        r#"name = "tiny"
seed = 5
scenarios = ["{}", "{}"]
noise_seeds = [1, 2]
objectives = ["pos_rmse_m", "swing_rmse_deg", "effort_delta"]
[[parameter]]
name = "rho_w1"
min = 0.1
max = 10.0
[[parameter]]
name = "q1.position"
min = 0.3
max = 3.0
[[parameter]]
name = "q2.cables"
min = 0.3
max = 3.0
[bayes]
scale = "base-lqr"
[search]
population = 4
generations = 1
max_duration_s = 1.0
bayes = {{ evaluations = 4, initial = 3 }}
[quick]
population = 4
generations = 1
max_duration_s = 0.5
bayes = {{ evaluations = 3, initial = 2 }}
"#,
        repo("scenarios/paper-scenario1.toml"),
        repo("scenarios/paper-scenario2.toml")
    )
}

fn xtask(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .current_dir(repo(""))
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
        "{args:?}\nstderr: {}",
        String::from_utf8_lossy(&r.stderr)
    );
    r
}

fn read(d: &Path, f: &str) -> String {
    std::fs::read_to_string(d.join(f)).unwrap_or_else(|e| panic!("{}: {e}", d.join(f).display()))
}

fn setup() -> (tempfile::TempDir, PathBuf) {
    let tmp = tempfile::tempdir().unwrap();
    let s = tmp.path().join("tiny.toml");
    std::fs::write(&s, spec()).unwrap();
    (tmp, s)
}

#[test]
fn threads_resume_and_shards_give_the_same_records() {
    let (tmp, s) = setup();
    let s = s.to_str().unwrap();
    let dir = |n: &str| tmp.path().join(n);
    let d = |n: &str| dir(n).display().to_string();
    ok(&["tune", s, "--threads", "1", "--out", &d("t1")]);
    ok(&["tune", s, "--threads", "2", "--out", &d("t2")]);
    let rec = read(&dir("t1"), "evaluations.jsonl");
    assert!(rec.lines().count() >= 8, "{rec}");
    assert_eq!(rec, read(&dir("t2"), "evaluations.jsonl"));
    assert!(rec.contains("\"search\":\"bayes\"") && rec.contains("\"search\":\"baseline\""));
    assert!(read(&dir("t1"), "summary.md").contains("## Bayesian optimization"));
    for f in [
        "front_nash.csv",
        "front_lqr.csv",
        "summary.json",
        "bayes_nash.csv",
        "bayes_lqr.csv",
    ] {
        assert_eq!(read(&dir("t1"), f), read(&dir("t2"), f), "{f}");
    }
    for f in [
        "fronts_pairs.png",
        "fronts_parallel.svg",
        "tuned-lqr-paper-scenario2.toml",
        "bayes_convergence.png",
        "bayes-nash-paper-scenario1.toml",
    ] {
        assert!(dir("t1").join(f).metadata().unwrap().len() > 0, "{f}");
    }

    // Interrupted: only the first 5 records reached the checkpoint (the last one half-written).
    std::fs::create_dir_all(dir("r")).unwrap();
    let lines: Vec<&str> = rec.lines().collect();
    let mut part = lines[..5].join("\n");
    part.push('\n');
    part.push_str(&lines[5][..20]);
    std::fs::write(dir("r").join("checkpoint.jsonl"), part).unwrap();
    let r = ok(&["tune", s, "--out", &d("r")]);
    assert!(String::from_utf8_lossy(&r.stderr).contains("5 records preloaded"));
    assert_eq!(read(&dir("r"), "evaluations.jsonl"), rec);
    assert!(!dir("r").join("checkpoint.jsonl").exists());
    // Again into the same directory: everything preloaded, nothing changes.
    let r = ok(&["tune", s, "--out", &d("r")]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains(&format!("{} records preloaded", lines.len())),
        "{err}"
    );
    assert_eq!(read(&dir("r"), "evaluations.jsonl"), rec);

    // Shards, then the whole spec from their records: the same records, nothing re-run.
    ok(&["tune", s, "--shard", "1/2", "--out", &d("s1")]);
    ok(&["tune", s, "--shard", "2/2", "--out", &d("s2")]);
    assert!(!dir("s1").join("summary.md").exists());
    ok(&[
        "tune",
        s,
        "--from",
        &d("s1"),
        "--from",
        &d("s2"),
        "--out",
        &d("m"),
    ]);
    assert_eq!(read(&dir("m"), "evaluations.jsonl"), rec);

    // The quick budget is another fingerprint: its records are refused in t1.
    let r = xtask(&["tune", s, "--quick", "--out", &d("t1")]);
    assert_eq!(r.status.code(), Some(1));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("records of another spec or budget"), "{err}");
}

#[test]
fn bad_specs_name_the_file_and_field() {
    let (tmp, s) = setup();
    let text = spec();
    for (from, to, expect) in [
        (
            "name = \"q2.cables\"",
            "name = \"q3.cables\"",
            "parameter[2].name",
        ),
        ("min = 0.1", "min = 0.0", "parameter[0].min"),
        ("\"effort_delta\"]", "\"min_tension_n\"]", "objectives[2]"),
        (
            "population = 4\ngenerations = 1\nmax_duration_s = 1.0",
            "population = 2\ngenerations = 1",
            "search.population",
        ),
        (
            "bayes = { evaluations = 4, initial = 3 }",
            "bayes = { evaluations = 4, initial = 4 }",
            "search.bayes.initial",
        ),
        (
            "bayes = { evaluations = 3, initial = 2 }\n",
            "\n",
            "quick.bayes",
        ),
        ("scale = \"base-lqr\"", "scale = \"paper\"", "bayes.scale"),
        (
            "scale = \"base-lqr\"",
            "scale = [1.0, 0.0, 1.0]",
            "bayes.scale[1]",
        ),
        (
            "scale = \"base-lqr\"",
            "weights = [1.0, 2.0]",
            "bayes.weights",
        ),
        (
            "bayes = { evaluations = 4, initial = 3 }",
            "bayes = { evaluations = 6, initial = 2, batch = 3 }",
            "search.bayes.batch = 3: must divide evaluations - initial = 4",
        ),
        (
            "scale = \"base-lqr\"",
            "scale = 1.5",
            "bayes.scale = 1.5: must be \"base-lqr\" or a list",
        ),
    ] {
        let bad = text.replacen(from, to, 1);
        assert_ne!(bad, text, "{from}");
        std::fs::write(&s, &bad).unwrap();
        let r = xtask(&[
            "tune",
            s.to_str().unwrap(),
            "--out",
            &tmp.path().join("o").display().to_string(),
        ]);
        assert_eq!(r.status.code(), Some(1), "{to}");
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(
            err.contains("tiny.toml") && err.contains(expect),
            "{expect}: {err}"
        );
        assert!(!tmp.path().join("o").join("evaluations.jsonl").exists());
    }
}

#[test]
fn shipped_tuned_designs_parse_with_their_weights() {
    use rollnash_scenarios::config::{ControllerKind, Scenario};
    for (file, kind) in [
        (
            "scenarios/tuned-nash-paper-scenario1.toml",
            ControllerKind::Nash,
        ),
        (
            "scenarios/tuned-nash-paper-scenario2.toml",
            ControllerKind::Nash,
        ),
        (
            "scenarios/tuned-lqr-paper-scenario1.toml",
            ControllerKind::Lqr,
        ),
        (
            "scenarios/tuned-lqr-paper-scenario2.toml",
            ControllerKind::Lqr,
        ),
    ] {
        let s =
            Scenario::from_path(Path::new(&repo(file))).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(s.controller.kind, kind, "{file}");
        assert!(!s.controller.q_scaling.is_identity(), "{file}");
        assert!(s.name.starts_with("tuned-"), "{file}");
    }
}

/// A base scenario that sets the controller's equilibrium or its own Q scalings is refused
/// before any run (the search sets the weights, and tunes the open-loop rolling Nash), naming
/// the scenario file.
#[test]
fn base_scenarios_with_their_own_equilibrium_or_scalings_are_refused() {
    let (tmp, s) = setup();
    let base = std::fs::read_to_string(repo("scenarios/paper-scenario1.toml")).unwrap();
    for (extra, expect) in [
        ("equilibrium = \"feedback\"\n", "controller.equilibrium"),
        (
            "[controller.q_scaling.q1]\ncables = 2.0\n",
            "controller.q_scaling",
        ),
    ] {
        let text = if extra.starts_with('[') {
            format!("{base}\n{extra}")
        } else {
            base.replace("[controller]\n", &format!("[controller]\n{extra}"))
        };
        let file = tmp.path().join("own.toml");
        std::fs::write(&file, text).unwrap();
        let spec_text = spec().replacen(
            &repo("scenarios/paper-scenario1.toml").replace('\\', "/"),
            &file.display().to_string(),
            1,
        );
        std::fs::write(&s, &spec_text).unwrap();
        let out = tmp.path().join("o2");
        let r = xtask(&[
            "tune",
            s.to_str().unwrap(),
            "--out",
            &out.display().to_string(),
        ]);
        assert_eq!(r.status.code(), Some(1), "{expect}");
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(
            err.contains("own.toml") && err.contains(expect),
            "{expect}: {err}"
        );
        assert!(!out.join("evaluations.jsonl").exists());
    }
}

/// `--from` must name a directory holding this spec's records: an empty directory, an empty
/// checkpoint and the records of this spec's other budget are refused before any output is
/// written, each with its own message naming `--from` and the path; the output of a shard that
/// searched no controller (more shards than controllers) is accepted. (The missing path, a file
/// and another spec's records are cases of tests/bad-inputs/tune-from-*.toml.)
#[test]
fn from_must_name_a_directory_of_this_specs_records() {
    let (tmp, s) = setup();
    let sp = s.to_str().unwrap();
    let dir = |n: &str| tmp.path().join(n);
    let d = |n: &str| dir(n).display().to_string();
    let fp = rollnash_tune::spec::TuneSpec::from_path(&s)
        .unwrap()
        .fingerprint();
    let record = |budget: &str| {
        format!(
            "{{\"fingerprint\":\"{fp}-{budget}\",\"controller\":\"nash\",\"search\":\"nsga2\",\"index\":0,\"x\":[0.5,0.5,0.5],\"outcome\":{{\"feasible\":false,\"reason\":\"r\",\"objectives\":[null,null,null],\"detail\":null}}}}\n"
        )
    };
    for (name, file, text) in [
        ("empty", None, String::new()),
        ("cut", Some("checkpoint.jsonl"), String::new()),
        ("q", Some("evaluations.jsonl"), record("quick")),
        ("f", Some("checkpoint.jsonl"), record("full")),
    ] {
        std::fs::create_dir(dir(name)).unwrap();
        if let Some(f) = file {
            std::fs::write(dir(name).join(f), text).unwrap();
        }
    }
    let from_q = format!("--from {}: ", d("q"));
    let from_f = format!("--from {}: ", d("f"));
    let empty = format!(
        "--from {}: holds no records (neither evaluations.jsonl nor checkpoint.jsonl)",
        d("empty")
    );
    let cut = format!(
        "--from {}: holds no records (checkpoint.jsonl is empty)",
        d("cut")
    );
    for (from, quick, expect) in [
        ("empty", false, vec![empty.as_str()]),
        ("cut", false, vec![cut.as_str()]),
        (
            "q",
            false,
            vec![
                from_q.as_str(),
                "holds records of this spec's quick budget, and this run is of its full budget",
                "run with --quick to use them",
            ],
        ),
        (
            "f",
            true,
            vec![
                from_f.as_str(),
                "holds records of this spec's full budget, and this run is of its quick budget",
                "run without --quick to use them",
            ],
        ),
    ] {
        let out = d("o");
        let from = d(from);
        let mut args = vec!["tune", sp, "--from", &from, "--out", &out];
        if quick {
            args.push("--quick");
        }
        let r = xtask(&args);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "{args:?}: {err}");
        for e in expect {
            assert!(err.contains(e), "{args:?}: lacks {e:?}: {err}");
        }
        assert!(
            !dir("o").exists(),
            "{args:?}: the output directory was created"
        );
    }
    // Shard 3 of 3 has no controller of the two: its empty records merge.
    ok(&["tune", sp, "--shard", "3/3", "--out", &d("s3")]);
    assert_eq!(read(&dir("s3"), "evaluations.jsonl"), "");
    ok(&[
        "tune",
        sp,
        "--shard",
        "3/3",
        "--from",
        &d("s3"),
        "--out",
        &d("s3b"),
    ]);
}

/// A quick search says so in every file it writes (summary.md, summary.json, each front's
/// `budget` column, each design file's header) and names no design file `tuned-*` or `bayes-*`;
/// reproduce-paper's `--design DIR` takes its quick-tuned-* files.
#[test]
fn a_quick_search_says_so_in_every_file() {
    let (tmp, s) = setup();
    let s = s.to_str().unwrap();
    let dir = tmp.path().join("q");
    ok(&["tune", s, "--quick", "--out", dir.to_str().unwrap()]);
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        !names
            .iter()
            .any(|n| n.starts_with("tuned-") || n.starts_with("bayes-")),
        "{names:?}"
    );
    for f in [
        "quick-tuned-nash-paper-scenario1.toml",
        "quick-tuned-lqr-paper-scenario2.toml",
        "quick-bayes-nash-paper-scenario2.toml",
    ] {
        let text = read(&dir, f);
        assert!(
            text.contains("# QUICK budget (`--quick`): NSGA-II population 4, 1 generations"),
            "{f}: {text}"
        );
        assert!(text.contains("every scenario cut to 0.5 s"), "{f}");
    }
    assert!(read(&dir, "summary.md").contains("QUICK budget"));
    let json: serde_json::Value = serde_json::from_str(&read(&dir, "summary.json")).unwrap();
    assert_eq!(json["budget"], "quick");
    assert!(
        json["note"]
            .as_str()
            .unwrap()
            .contains("not a tuning result")
    );
    for c in ["nash", "lqr"] {
        let csv = read(&dir, &format!("front_{c}.csv"));
        let mut lines = csv.lines();
        assert!(lines.next().unwrap().starts_with("index,budget,"), "{csv}");
        assert!(lines.all(|l| l.split(',').nth(1) == Some("quick")), "{csv}");
    }
    rollnash_scenarios::paper::DesignSet::from_flag(
        dir.to_str().unwrap(),
        Path::new(&repo("scenarios")),
    )
    .expect("--design DIR reads a quick search's quick-tuned-* files");
}
