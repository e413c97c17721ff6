//! Tests of the validation matrix against the real scenarios and controllers (short runs):
//! determinism over thread counts, shards merged back into the whole matrix, criteria, scenario
//! files, records read back.

use rollnash_scenarios::ControllerChoice;
use rollnash_validate::exec::{NoProgress, execute};
use rollnash_validate::manifest::{self, Manifest, MergeError, deterministic_part, merge_dirs};
use rollnash_validate::record::{Record, Status};
use rollnash_validate::{Shard, Spec, backend, summary};
use std::path::{Path, PathBuf};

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
name = "mass"
controller = ["nash", "lqr"]
payload_mass_factor = [0.5, 1.0, 1.5]
seed = [1, 2]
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

fn repo_path(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rollnash-validate-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn spec() -> Spec {
    Spec::from_toml_str(SPEC, "test").unwrap()
}

fn records_with(threads: usize) -> Vec<Record> {
    let s = spec();
    let runs = s.expand();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| execute(&s, &runs, &NoProgress)).unwrap().0
}

#[test]
fn records_do_not_depend_on_the_thread_count() {
    let one = records_with(1);
    let two = records_with(2);
    assert_eq!(one.len(), spec().expand().len());
    assert_eq!(one.len(), two.len());
    for (a, b) in one.iter().zip(&two) {
        assert_eq!(
            a.deterministic_line(),
            b.deterministic_line(),
            "run {}",
            a.id
        );
    }
    // The runs really ran: metrics present and finite, and seeds give different noise.
    for r in &one {
        let m = r
            .metrics
            .as_ref()
            .unwrap_or_else(|| panic!("run {}: {:?}", r.id, r.error));
        assert_eq!(m.flags.samples, 50, "run {}", r.id);
        assert!(
            m.pos_rmse_m.is_finite() && m.pos_rmse_m > 0.0,
            "run {}",
            r.id
        );
        assert!(
            r.design.as_ref().is_some_and(|d| d.spectral_radius < 1.0),
            "run {}",
            r.id
        );
    }
    assert_ne!(
        one[0].metrics.as_ref().unwrap().pos_rmse_m,
        one[1].metrics.as_ref().unwrap().pos_rmse_m
    );
    // Plant mismatch changes the run, the nominal factor reproduces the nominal run bit for bit.
    let find = |c: ControllerChoice, f: f64, seed: u64| {
        one.iter()
            .find(|r| {
                r.config.controller == c
                    && r.config.scenario == "paper-scenario1"
                    && r.config.payload_mass_factor == f
                    && r.config.rho_w1 == 1.0
                    && r.config.rho_w2 == 1.0
                    && r.config.seed == seed
            })
            .unwrap()
    };
    let nominal = find(ControllerChoice::NASH, 1.0, 1);
    assert!(
        nominal.blocks.contains(&"base".to_string())
            && nominal.blocks.contains(&"mass".to_string())
    );
    assert_ne!(
        find(ControllerChoice::NASH, 1.5, 1)
            .metrics
            .as_ref()
            .unwrap()
            .pos_rmse_m,
        nominal.metrics.as_ref().unwrap().pos_rmse_m
    );
}

#[test]
fn criteria_name_the_failing_runs() {
    let s = Spec::from_toml_str(
        &format!("{SPEC}\n[[criterion]]\nname = \"no-slack\"\nrequire = [\"no_slack\"]\n"),
        "t",
    )
    .unwrap();
    let mut recs = records_with(2)[..4].to_vec();
    // Make run 2 look like a slack run and run 3 like a diverged one.
    let m = recs[2].metrics.as_mut().unwrap();
    m.flags.slack = Some(rollnash_scenarios::SlackFlag {
        first_t_s: 0.5,
        first_sample: 25,
        first_cable: 2,
        count: 3,
    });
    recs[2].status = Status::Slack;
    let m = recs[3].metrics.as_mut().unwrap();
    m.flags.diverged = Some(rollnash_scenarios::EventFlag {
        t_s: 0.7,
        sample: 35,
        reason: "test".into(),
    });
    m.flags.completed = false;
    recs[3].status = Status::Diverged;
    recs[3].stable = false;
    let sum = summary::summarize(&s, &recs);
    let c: Vec<_> = sum
        .criteria
        .iter()
        .map(|c| {
            (
                c.name.as_str(),
                c.failures.iter().map(|f| f.0).collect::<Vec<_>>(),
            )
        })
        .collect();
    assert_eq!(c, vec![("all-stable", vec![3]), ("no-slack", vec![2])]);
    let report = summary::criteria_report(&sum);
    assert!(
        report.contains("FAIL all-stable") && report.contains("diverged at t = 0.7 s"),
        "{report}"
    );
    assert!(
        report.contains("slack cable from t = 0.5 s (3 samples)"),
        "{report}"
    );
}

#[test]
fn shipped_specs_are_valid() {
    for f in [
        "validation/default.toml",
        "validation/quick.toml",
        "validation/delay-margins.toml",
    ] {
        let p = repo_path(f);
        let text = std::fs::read_to_string(&p).unwrap();
        let mut s = Spec::from_toml_str(&text, f).unwrap_or_else(|e| panic!("{f}: {e}"));
        s.base_dir = p.parent().map(Path::to_path_buf);
        let runs = s.expand();
        assert!(!runs.is_empty());
        if f.ends_with("delay-margins.toml") {
            // The count its header says.
            assert_eq!(runs.len(), 1590);
        }
        backend::load_scenarios(&s).unwrap();
        if f.ends_with("default.toml") {
            // The issue's axes, at least these values.
            let vals = |a: &str| -> Vec<String> {
                let mut v: Vec<String> = runs
                    .iter()
                    .map(|r| r.config.get(rollnash_validate::Axis::from_name(a).unwrap()))
                    .map(|x| x.to_string())
                    .collect();
                v.sort();
                v.dedup();
                v
            };
            assert_eq!(vals("controller"), vec!["lqr", "nash"]);
            assert_eq!(vals("scenario"), vec!["paper-scenario1", "paper-scenario2"]);
            for a in ["0", "30", "60", "90"] {
                assert!(vals("alpha_f_deg").contains(&a.to_string()));
            }
            for d in ["0", "0.25", "0.5", "1"] {
                assert!(vals("disturbance_n").contains(&d.to_string()));
            }
            for m in ["0.5", "1", "1.5"] {
                assert!(vals("payload_mass_factor").contains(&m.to_string()));
            }
            for l in ["0.8", "1", "1.2"] {
                assert!(vals("cable_length_factor").contains(&l.to_string()));
            }
            assert!(vals("seed").len() >= 10);
            assert!(
                s.max_duration_s.is_none(),
                "the default matrix runs full-length scenarios"
            );
            assert!(!s.criteria.is_empty());
        }
    }
}

#[test]
fn records_with_nan_round_trip_through_json() {
    let mut r = records_with(1).swap_remove(0);
    let e = r.extra.as_mut().unwrap();
    e.max_pos_error_m = f64::NAN;
    e.final_swing_deg = f64::NAN;
    r.metrics.as_mut().unwrap().pos_rmse_m = f64::NAN;
    r.design.as_mut().unwrap().spectral_radius = f64::NAN;
    let line = r.to_line();
    assert!(line.contains("\"max_pos_error_m\":null"), "{line}");
    let back: Record = serde_json::from_str(&line).unwrap();
    assert!(back.extra.as_ref().unwrap().max_pos_error_m.is_nan());
    assert!(back.extra.as_ref().unwrap().final_swing_deg.is_nan());
    assert!(back.metrics.as_ref().unwrap().pos_rmse_m.is_nan());
    assert!(back.design.as_ref().unwrap().spectral_radius.is_nan());
    // The workspace enables serde_json's `float_roundtrip`: records read back bit for bit.
    assert_eq!(back.to_line(), line);
}

#[test]
fn scenario_files_resolve_against_the_spec_and_match_the_built_ins() {
    let text = r#"
name = "files"
max_duration_s = 0.5
[scenarios]
from-file = "../scenarios/paper-scenario1.toml"
[[block]]
name = "b"
controller = ["nash", "lqr"]
scenario = ["paper-scenario1", "from-file"]
seed = [1, 2]
"#;
    let mut s = Spec::from_toml_str(text, "files").unwrap();
    s.base_dir = Some(repo_path("validation"));
    let runs = s.expand();
    let recs = execute(&s, &runs, &NoProgress).unwrap().0;
    let by = |c: ControllerChoice, sc: &str, seed: u64| {
        recs.iter()
            .find(|r| r.config.controller == c && r.config.scenario == sc && r.config.seed == seed)
            .unwrap()
    };
    for c in [ControllerChoice::NASH, ControllerChoice::Lqr] {
        for seed in [1, 2] {
            let a = by(c, "paper-scenario1", seed);
            let b = by(c, "from-file", seed);
            assert_eq!(
                serde_json::to_string(&a.metrics).unwrap(),
                serde_json::to_string(&b.metrics).unwrap(),
                "{c} seed {seed}"
            );
        }
    }
    // Without the base directory the relative path does not resolve: a set-up error before any run.
    s.base_dir = Some(std::env::temp_dir());
    let e = execute(&s, &runs, &NoProgress).unwrap_err().to_string();
    assert!(e.contains("from-file"), "{e}");
    // A scenario name that is neither built in nor in [scenarios] is rejected by validation.
    let e = Spec::from_toml_str(&text.replace("\"from-file\"]", "\"nope\"]"), "t")
        .unwrap_err()
        .to_string();
    assert!(e.contains("nope"), "{e}");
}

fn read_lines(p: &Path) -> Vec<String> {
    std::fs::read_to_string(p)
        .unwrap()
        .lines()
        .map(String::from)
        .collect()
}

/// Runs shard `shard` of spec `text` and writes `dir` as the command line does: runs.jsonl and
/// manifest.json (with the size of runs.jsonl in `files`). Returns the record lines.
fn write_shard(text: &str, dir: &Path, shard: Shard) -> Vec<String> {
    let s = Spec::from_toml_str(text, "test").unwrap();
    let all = s.expand();
    let runs: Vec<_> = all
        .iter()
        .filter(|r| shard.contains(r.id))
        .cloned()
        .collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let recs = pool.install(|| execute(&s, &runs, &NoProgress)).unwrap().0;
    let lines: Vec<String> = recs.iter().map(Record::to_line).collect();
    std::fs::create_dir_all(dir).unwrap();
    let body = manifest::jsonl(&lines);
    std::fs::write(dir.join(manifest::RUNS_FILE), &body).unwrap();
    let mut m = Manifest::new(&s, text, all.len(), shard, lines.len()).to_json();
    m["files"] = serde_json::json!([{"name": manifest::RUNS_FILE, "bytes": body.len()}]);
    std::fs::write(dir.join(manifest::MANIFEST_FILE), m.to_string()).unwrap();
    lines
}

fn summaries(spec: &Spec, lines: &[String]) -> (String, String) {
    let recs = manifest::parse_lines(lines, Path::new("runs.jsonl")).unwrap();
    let s = summary::summarize(spec, &recs);
    (summary::markdown(&s, spec), summary::csv(&s).unwrap())
}

fn merge_err(dirs: &[PathBuf]) -> String {
    match merge_dirs(dirs) {
        Ok(_) => panic!("merged {dirs:?}"),
        Err(e) => {
            // The message of the whole chain, as the command line prints it.
            let mut msg = e.to_string();
            let mut src = std::error::Error::source(&e);
            while let Some(s) = src {
                msg.push_str(&format!(": {s}"));
                src = s.source();
            }
            msg
        }
    }
}

#[test]
fn merged_shards_equal_the_unsharded_run() {
    let whole = tmp("whole");
    let a = write_shard(SPEC, &whole, Shard::ALL);
    let mut dirs = Vec::new();
    for k in 1..=3 {
        let d = tmp(&format!("shard{k}"));
        write_shard(SPEC, &d, Shard { k, n: 3 });
        dirs.push(d);
    }
    // Shards given in any order.
    let order = vec![dirs[2].clone(), dirs[0].clone(), dirs[1].clone()];
    let merged = merge_dirs(&order).unwrap();
    assert_eq!(merged.spec_toml, SPEC);
    let b = &merged.lines;
    assert_eq!(a.len(), spec().expand().len());
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert_eq!(deterministic_part(x), deterministic_part(y));
        assert!(
            deterministic_part(x).len() + 20 < x.len(),
            "timing is the last field"
        );
    }
    assert_eq!(summaries(&spec(), &a), summaries(&merged.spec, b));

    // Missing shard.
    let e = merge_err(&dirs[..2]);
    assert!(e.contains("missing"), "{e}");
    // Duplicate runs.
    let dup = vec![
        dirs[0].clone(),
        dirs[1].clone(),
        dirs[2].clone(),
        dirs[0].clone(),
    ];
    let e = merge_err(&dup);
    assert!(e.contains("duplicate run id"), "{e}");
    // Another spec.
    let other = SPEC.replace("seed = [1, 2, 3]", "seed = [1, 2, 4]");
    let od = tmp("other");
    write_shard(&other, &od, Shard { k: 3, n: 3 });
    let e = merge_err(&[dirs[0].clone(), dirs[1].clone(), od.clone()]);
    assert!(e.contains("spec mismatch"), "{e}");
    // A tampered record: its key edited, so it no longer is the key of its config.
    let td = tmp("tampered");
    std::fs::create_dir_all(&td).unwrap();
    let lines = read_lines(&dirs[0].join("runs.jsonl"));
    let tamper = |f: &dyn Fn(&str) -> String| {
        // The manifest without its `files` sizes (the edited file has another size).
        let mut m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dirs[0].join("manifest.json")).unwrap())
                .unwrap();
        m.as_object_mut().unwrap().remove("files");
        std::fs::write(td.join("manifest.json"), m.to_string()).unwrap();
        let bad: Vec<String> = lines.iter().map(|l| f(l)).collect();
        std::fs::write(td.join("runs.jsonl"), bad.join("\n")).unwrap();
        merge_err(&[td.clone(), dirs[1].clone(), dirs[2].clone()])
    };
    let e = tamper(&|l| l.replace("seed=1", "seed=9"));
    assert!(
        e.contains("line 1") && e.contains("`key`") && e.contains("is not the key"),
        "{e}"
    );
    // Key and config edited together: no longer the spec's configuration for its id.
    let e = tamper(&|l| {
        l.replace("seed=1", "seed=9")
            .replace("\"seed\":1}", "\"seed\":9}")
    });
    assert!(e.contains("the spec says"), "{e}");
    // An impossible metric.
    let e = tamper(&|l| l.replacen("\"pos_rmse_m\":", "\"pos_rmse_m\":-", 1));
    assert!(
        e.contains("metrics.pos_rmse_m") && e.contains("impossible"),
        "{e}"
    );
    // A controller that does not exist: not a record at all.
    let e = tamper(&|l| l.replacen("\"controller\":\"nash\"", "\"controller\":\"pid\"", 1));
    assert!(
        e.contains("line 1") && e.contains("not a run record") && e.contains("pid"),
        "{e}"
    );
    // The manifest's size of runs.jsonl catches an edit too.
    std::fs::copy(dirs[0].join("manifest.json"), td.join("manifest.json")).unwrap();
    let e = merge_dirs(&[td.clone(), dirs[1].clone(), dirs[2].clone()]).unwrap_err();
    assert!(matches!(e, MergeError::Manifest { .. }), "{e}");
    assert!(e.to_string().contains("bytes"), "{e}");
    assert!(matches!(merge_dirs(&[]), Err(MergeError::NoInput)));
    for d in dirs.iter().chain([&whole, &od, &td]) {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn the_spec_fingerprint_is_stable() {
    // Manifests written before the axes and controllers were typed (e.g. the merge cases of
    // tests/bad-inputs) must still merge: the canonical JSON of a spec is unchanged.
    let text = "name = \"tiny\"\nmax_duration_s = 0.1\n[[block]]\nname = \"b\"\ncontroller = [\"lqr\"]\nseed = [1, 2]\n";
    let s = Spec::from_toml_str(text, "tiny").unwrap();
    assert_eq!(s.fingerprint(), "a0e5d14275d65f94");
    assert_eq!(
        s.expand()[0].key,
        "controller=lqr,scenario=paper-scenario1,rho_w1=1,rho_w2=1,alpha_f_deg=0,disturbance_n=0.5,payload_mass_factor=1,cable_length_factor=1,seed=1"
    );
}

#[test]
fn unknown_controllers_are_parse_errors_naming_the_field_and_the_known_ones() {
    let e = Spec::from_toml_str(
        "name = \"t\"\n[[block]]\nname = \"a\"\ncontroller = [\"nash\", \"pid\"]\n",
        "t.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("t.toml line 4")
            && e.contains("block[0].controller[1]")
            && e.contains("`pid`")
            && e.contains("`nash`")
            && e.contains("`lqr`"),
        "{e}"
    );
    for (text, field) in [
        ("[nominal]\ncontroller = \"pid\"\n", "nominal.controller"),
        (
            "[summary]\nratio = [\"nash\", \"pid\"]\n",
            "summary.ratio[1]",
        ),
    ] {
        let e = Spec::from_toml_str(
            &format!("name = \"t\"\n{text}[[block]]\nname = \"a\"\n"),
            "t",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains(field) && e.contains("`pid`"), "{e}");
    }
    let e = Spec::from_toml_str(
        "name = \"t\"\n[[block]]\nname = \"a\"\ncontroller = [\"lqr\", \"lqr\"]\n",
        "t",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("block[0].controller[1]") && e.contains("`lqr` is listed twice"),
        "{e}"
    );
}
