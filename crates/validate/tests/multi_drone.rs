//! The `drones` and `coalitions` axes: expansion (keys, dedupe, nominal values), the errors of the
//! spec and of the runs' combinations, and short real runs on the N-drone model (two drones on the
//! N-drone path equal the paper's two-drone pipeline; three drones and coalitions complete).

use rollnash_scenarios::ControllerChoice;
use rollnash_validate::exec::{NoProgress, execute};
use rollnash_validate::manifest::{self, Manifest, deterministic_part, merge_dirs};
use rollnash_validate::record::Record;
use rollnash_validate::spec::{AxisValue, canonical_coalitions, coalitions_text};
use rollnash_validate::{Axis, RunConfig, Shard, Spec, SpecError, backend, summary};
use std::path::{Path, PathBuf};

fn repo_path(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "rollnash-validate-nd-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn spec(text: &str) -> Spec {
    Spec::from_toml_str(text, "t.toml").unwrap_or_else(|e| panic!("{e}\n{text}"))
}

fn err(text: &str) -> String {
    match Spec::from_toml_str(text, "t.toml") {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

/// The key of a spec's nominal run: the key every existing spec had before these axes.
const NOMINAL_KEY: &str = "controller=nash,scenario=paper-scenario1,rho_w1=1,rho_w2=1,alpha_f_deg=0,disturbance_n=0.5,payload_mass_factor=1,cable_length_factor=1,seed=1";

#[test]
fn canonical_structures_and_their_text() {
    assert_eq!(coalitions_text(&[]), "none");
    assert_eq!(coalitions_text(&[vec![1], vec![2], vec![3]]), "none");
    assert_eq!(coalitions_text(&[vec![2, 1], vec![3]]), "{1,2}");
    assert_eq!(coalitions_text(&[vec![4, 3], vec![2, 1]]), "{1,2}{3,4}");
    assert_eq!(coalitions_text(&[vec![3, 1, 2]]), "{1,2,3}");
    assert_eq!(
        canonical_coalitions(&[vec![3], vec![4, 2]]),
        vec![vec![2, 4]]
    );
}

#[test]
fn expansion_keys_dedupe_and_nominal() {
    let s = spec(
        r#"
name = "t"
[[block]]
name = "plain"
controller = ["nash", "lqr"]
[[block]]
name = "drones"
controller = ["nash", "lqr"]
drones = [2, 3]
[[block]]
name = "coal"
controller = ["nash", "lqr"]
drones = [3]
coalitions = [[], [[2, 1]], [[1, 3], [2]], [[1, 2, 3]]]
"#,
    );
    let runs = s.expand();
    let keys: Vec<&str> = runs.iter().map(|r| r.key.as_str()).collect();
    // A block without the axes: the keys every spec always had (no `drones=`, no `coalitions=`).
    assert_eq!(keys[0], NOMINAL_KEY);
    assert_eq!(runs[0].config.drones, None);
    assert!(runs[0].config.coalitions.is_empty());
    // The axes come after the scenario in the key; `drones=2` is a run that sets the count (the
    // nominal run leaves it to the base scenario), so it is a run of its own.
    let with = |d: &str, c: &str| {
        NOMINAL_KEY.replace(
            "scenario=paper-scenario1,",
            &format!("scenario=paper-scenario1,{d}{c}"),
        )
    };
    assert!(keys.contains(&with("drones=2,", "").as_str()), "{keys:#?}");
    assert!(keys.contains(&with("drones=3,", "coalitions={1,2},").as_str()));
    assert!(keys.contains(&with("drones=3,", "coalitions={1,3},").as_str()));
    assert!(keys.contains(&with("drones=3,", "coalitions={1,2,3},").as_str()));
    // plain 2 + drones 4 + coal: nash 4 structures ([] is drones block's drones=3 run) and the LQR
    // once (it ignores coalitions), already in block "drones": 2 + 4 + 3 new nash runs.
    assert_eq!(runs.len(), 2 + 4 + 3, "{keys:#?}");
    let three_nash = runs
        .iter()
        .find(|r| r.key == with("drones=3,", ""))
        .unwrap();
    assert_eq!(three_nash.blocks, vec!["drones", "coal"]);
    let three_lqr = runs
        .iter()
        .find(|r| r.key == with("drones=3,", "").replace("controller=nash", "controller=lqr"))
        .unwrap();
    assert_eq!(three_lqr.blocks, vec!["drones", "coal"]);
    assert!(three_lqr.config.coalitions.is_empty());
    for r in &runs {
        assert_eq!(r.key, r.config.key());
        if r.config.controller == ControllerChoice::Lqr {
            assert!(r.config.coalitions.is_empty(), "{}", r.key);
        }
    }
    // Order: drones before coalitions before the reals, in Axis::ALL.
    let pos = |a: Axis| Axis::ALL.iter().position(|x| *x == a).unwrap();
    assert!(pos(Axis::Scenario) < pos(Axis::Drones));
    assert!(pos(Axis::Drones) < pos(Axis::Coalitions));
    assert!(pos(Axis::Coalitions) < pos(Axis::RhoW1));
    assert_eq!(Axis::from_name("drones"), Some(Axis::Drones));
    assert_eq!(Axis::from_name("coalitions"), Some(Axis::Coalitions));
    // Varied axes and the values a block shows.
    assert_eq!(
        s.varied_axes("drones"),
        vec![Axis::Controller, Axis::Drones]
    );
    assert_eq!(
        s.varied_axes("coal"),
        vec![Axis::Controller, Axis::Coalitions]
    );
    let shown: Vec<String> = s
        .block_values("coal", Axis::Coalitions)
        .iter()
        .map(|v| v.to_string())
        .collect();
    assert_eq!(shown, vec!["none", "{1,2}", "{1,3}", "{1,2,3}"]);
    assert_eq!(
        s.block_values("plain", Axis::Drones),
        vec![AxisValue::Drones(None)]
    );
    assert_eq!(AxisValue::Drones(None).to_string(), "");
    // The configuration as JSON: the new fields only when set.
    let json = serde_json::to_string(&runs[0].config).unwrap();
    assert!(
        !json.contains("drones") && !json.contains("coalitions"),
        "{json}"
    );
    let c: &RunConfig = &runs
        .iter()
        .find(|r| r.key.contains("{1,3}"))
        .unwrap()
        .config;
    let json = serde_json::to_string(c).unwrap();
    assert!(
        json.contains("\"drones\":3,\"coalitions\":[[1,3]]"),
        "{json}"
    );
    let back: RunConfig = serde_json::from_str(&json).unwrap();
    assert_eq!(&back, c);
    // Criteria select by the axes.
    let w = spec(
        r#"
name = "t"
[[block]]
name = "coal"
controller = ["nash", "lqr"]
drones = [3]
coalitions = [[], [[1, 2]]]
[[criterion]]
name = "c"
require = ["stable"]
[criterion.where]
drones = [3]
coalitions = [[[2, 1], [3]]]
"#,
    );
    let sel: Vec<String> = w
        .expand()
        .into_iter()
        .filter(|r| w.criteria[0].filter.matches(&r.config))
        .map(|r| r.key)
        .collect();
    assert_eq!(sel.len(), 1, "{sel:?}");
    assert!(sel[0].contains("coalitions={1,2}"), "{sel:?}");
}

#[test]
fn spec_errors_name_block_axis_value_and_limit() {
    let block = |axis: &str| format!("name = \"t\"\n[[block]]\nname = \"b\"\n{axis}\n");
    for (text, want) in [
        (
            block("drones = [3, 1]"),
            &[
                "`block[0].drones[1]`",
                "(block \"b\")",
                "1 drones",
                "2..=16",
                "MAX_DRONES",
            ][..],
        ),
        (
            block("drones = [17]"),
            &["block[0].drones[0]", "17 drones", "2..=16"],
        ),
        (
            block("drones = [3, 3]"),
            &["block[0].drones[1]", "value 3 is listed twice"],
        ),
        (block("drones = []"), &["block[0].drones", "empty"]),
        (
            block("drones = [-1]"),
            &[
                "line 4",
                "block[0].drones[0]",
                "a drone count: an integer in 2..=16",
            ],
        ),
        (
            block("drones = [\"three\"]"),
            &["block[0].drones[0]", "a drone count"],
        ),
        (
            block("coalitions = [[[1, 2], []]]"),
            &["`block[0].coalitions[0][1]`", "(block \"b\")", "empty"],
        ),
        (
            block("coalitions = [[[0, 1]]]"),
            &[
                "block[0].coalitions[0][0]",
                "[0, 1] names drone 0",
                "numbered from 1",
            ],
        ),
        (
            block("coalitions = [[], [[1, 17]]]"),
            &[
                "block[0].coalitions[1][0]",
                "names drone 17",
                "16 (rollnash_model::MAX_DRONES)",
            ],
        ),
        (
            block("coalitions = [[[1, 2], [2, 3]]]"),
            &[
                "block[0].coalitions[0][1]",
                "[2, 3] names drone 2",
                "already in block[0].coalitions[0][0]",
            ],
        ),
        (
            block("coalitions = [[[1, 1]]]"),
            &["block[0].coalitions[0][0]", "twice in this coalition"],
        ),
        (
            block("coalitions = [[[1, 2]], [[2, 1], [3]]]"),
            &["block[0].coalitions[1]", "`{1,2}` is listed twice"],
        ),
        (block("coalitions = []"), &["block[0].coalitions", "empty"]),
        (
            block("coalitions = [[[-1]]]"),
            &["block[0].coalitions[0][0][0]", "a drone number"],
        ),
        (
            block("coalitions = [[1, 2]]"),
            &["block[0].coalitions[0][0]", "invalid type"],
        ),
        (
            format!(
                "{}[[criterion]]\nname = \"c\"\nrequire = [\"stable\"]\n[criterion.where]\ndrones = [1]\n",
                block("")
            ),
            &[
                "criterion[0].where.drones[0]",
                "(criterion \"c\")",
                "1 drones",
            ],
        ),
        (
            "name = \"t\"\n[nominal]\ndrones = 3\n[[block]]\nname = \"b\"\n".to_string(),
            &["nominal.drones", "unknown field `drones`"],
        ),
    ] {
        let e = err(&text);
        for w in want {
            assert!(e.contains(w), "`{w}` not in: {e}\n{text}");
        }
        assert!(e.starts_with("spec t.toml"), "{e}");
    }
}

/// The error of [`backend::check_blocks`] for spec `text` (with `base_dir` for `[scenarios]`).
fn block_err(text: &str, base: Option<&Path>) -> String {
    let mut s = spec(text);
    s.base_dir = base.map(Path::to_path_buf);
    let bases = match backend::load_scenarios(&s) {
        Ok(b) => b,
        Err(e) => return e.in_origin("t.toml").to_string(),
    };
    let e = backend::check_blocks(&s, &bases)
        .map(|()| panic!("accepted:\n{text}"))
        .unwrap_err();
    // execute() refuses the same spec before any run.
    let exec = execute(&s, &s.expand(), &NoProgress).unwrap_err();
    assert_eq!(exec.to_string(), e.to_string());
    assert!(matches!(e, SpecError::Field { .. }), "{e:?}");
    e.in_origin("t.toml").to_string()
}

#[test]
fn combinations_that_do_not_fit_a_runs_drone_count_are_refused_before_any_run() {
    // A drone above the block's count, with the scenario's own words.
    let e = block_err(
        "name = \"t\"\n[[block]]\nname = \"c\"\ndrones = [3]\ncoalitions = [[], [[1, 4]]]\n",
        None,
    );
    for w in [
        "spec t.toml: `block[0].coalitions[1]` (block \"c\")",
        "`{1,4}` with 3 drones (`block[0].drones[0]`)",
        "names drone 4, but the drones are 1..3",
    ] {
        assert!(e.contains(w), "`{w}` not in: {e}");
    }
    // The pair that does not fit: {1,3} is fine with 3 drones, not with 2.
    let e = block_err(
        "name = \"t\"\n[[block]]\nname = \"c\"\ndrones = [3, 2]\ncoalitions = [[[1, 3]]]\n",
        None,
    );
    assert!(
        e.contains("`block[0].coalitions[0]`")
            && e.contains("with 2 drones (`block[0].drones[1]`)")
            && e.contains("names drone 3"),
        "{e}"
    );
    // Without a drones axis: the base scenario's own count (2 for the paper's scenarios; the LQR,
    // which ignores coalitions, does not make the structure valid).
    let e = block_err(
        "name = \"t\"\n[[block]]\nname = \"c\"\ncontroller = [\"lqr\"]\ncoalitions = [[[1, 3]]]\n",
        None,
    );
    assert!(
        e.contains("`block[0].coalitions[0]`")
            && e.contains("with 2 drones (scenario `paper-scenario1`'s own count)")
            && e.contains("names drone 3"),
        "{e}"
    );
    // A shipped three-drone scenario file: its own count is 3.
    let text = "name = \"t\"\n[scenarios]\nstar = \"../scenarios/three-drone-star.toml\"\n[[block]]\nname = \"c\"\nscenario = [\"star\"]\ncoalitions = [[[2, 3]], [[3, 4]]]\n";
    let e = block_err(text, Some(&repo_path("validation")));
    assert!(
        e.contains("`block[0].coalitions[1]`")
            && e.contains("with 3 drones (scenario `star`'s own count)"),
        "{e}"
    );
    // A scenario file with its own coalitions: refused (the matrix sets them).
    let d = tmp("own-coalitions");
    let src = std::fs::read_to_string(repo_path("scenarios/three-drone-star.toml")).unwrap();
    let with = src.replace("[controller]\n", "[controller]\ncoalitions = [[1, 2]]\n");
    assert_ne!(with, src);
    std::fs::write(d.join("c.toml"), with).unwrap();
    let e = block_err(
        "name = \"t\"\n[scenarios]\nc = \"c.toml\"\n[[block]]\nname = \"b\"\n",
        Some(&d),
    );
    assert!(
        e.contains("scenario `c`")
            && e.contains("must not list controller.coalitions")
            && e.contains("`{1,2}`"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// A scenario file: the paper's scenario 1 with `drones = 2`, so it runs on the N-drone model.
fn two_drone_fleet_file(dir: &Path) {
    let src = std::fs::read_to_string(repo_path("scenarios/paper-scenario1.toml")).unwrap();
    let with = src.replacen(
        "name = \"paper-scenario1\"\n",
        "name = \"paper-scenario1\"\ndrones = 2\n",
        1,
    );
    assert_ne!(with, src);
    std::fs::write(dir.join("fleet2.toml"), with).unwrap();
}

const RUN_SPEC: &str = r#"
name = "nd"
mode = "cached"
max_duration_s = 2.0
[scenarios]
fleet2 = "fleet2.toml"
[[block]]
name = "pair"
controller = ["nash", "lqr"]
scenario = ["paper-scenario1", "fleet2"]
payload_mass_factor = [1.0, 1.5]
seed = [1, 2]
[[block]]
name = "three"
controller = ["nash", "lqr"]
drones = [3]
coalitions = [[], [[1, 2]], [[1, 2, 3]]]
[[block]]
name = "grand-two"
drones = [2]
coalitions = [[[1, 2]]]
[[criterion]]
name = "stable"
require = ["stable", "no_slack"]
"#;

fn records(threads: usize, dir: &Path) -> (Spec, Vec<Record>) {
    let mut s = spec(RUN_SPEC);
    s.base_dir = Some(dir.to_path_buf());
    let runs = s.expand();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let (recs, stats) = pool.install(|| execute(&s, &runs, &NoProgress)).unwrap();
    // Two-drone designs: nash and lqr at the nominal plant (the mass factor reuses them); every
    // N-drone run designs its own.
    assert_eq!(stats.designs, 2);
    let fleet = recs
        .iter()
        .filter(|r| r.config.scenario == "fleet2" || r.config.drones.is_some())
        .count();
    assert_eq!(stats.fleet_runs, fleet);
    (s, recs)
}

fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

#[test]
fn n_drone_runs_complete_and_two_drones_match_the_paper_pipeline() {
    let dir = tmp("runs");
    two_drone_fleet_file(&dir);
    let (s, one) = records(1, &dir);
    let (_, two) = records(2, &dir);
    // Same bits whatever the thread count, N-drone runs included.
    assert_eq!(one.len(), two.len());
    for (a, b) in one.iter().zip(&two) {
        assert_eq!(
            a.deterministic_line(),
            b.deterministic_line(),
            "run {}",
            a.id
        );
    }
    for r in &one {
        r.check()
            .unwrap_or_else(|p| panic!("run {} [{}]: {p:?}", r.id, r.key));
        let m = r
            .metrics
            .as_ref()
            .unwrap_or_else(|| panic!("run {} [{}]: {:?}", r.id, r.key, r.error));
        assert!(r.stable && m.flags.completed, "run {} [{}]", r.id, r.key);
        assert_eq!(m.flags.samples, 100, "run {}", r.id);
        assert!(m.pos_rmse_m > 0.0 && m.pos_rmse_m.is_finite());
        let e = r.extra.as_ref().unwrap();
        assert!(e.max_swing_deg >= e.final_swing_deg && e.max_swing_deg > 0.0);
        assert!(e.max_pos_error_m >= e.final_pos_error_m && e.max_pos_error_m > 0.0);
        assert!(r.design.as_ref().is_some_and(|d| d.spectral_radius < 1.0));
        // A record read back is the record.
        let back: Record = serde_json::from_str(&r.to_line()).unwrap();
        assert_eq!(back.to_line(), r.to_line());
    }
    // Two drones: the N-drone model (a base scenario with `drones = 2`) gives the paper
    // pipeline's numbers, for both controllers, every seed and a mismatched plant.
    let mut pairs = 0;
    for a in one
        .iter()
        .filter(|r| r.config.scenario == "paper-scenario1" && r.config.drones.is_none())
    {
        let Some(b) = one.iter().find(|b| {
            b.config.scenario == "fleet2" && {
                let mut c = b.config.clone();
                c.scenario = a.config.scenario.clone();
                c == a.config
            }
        }) else {
            continue;
        };
        pairs += 1;
        let (ma, mb) = (a.metrics.as_ref().unwrap(), b.metrics.as_ref().unwrap());
        for metric in rollnash_scenarios::Metric::ALL {
            let (x, y) = (metric.value(ma), metric.value(mb));
            assert!(close(x, y), "{} {metric}: {x} vs {y}", a.key);
        }
        let (ea, eb) = (a.extra.as_ref().unwrap(), b.extra.as_ref().unwrap());
        for (x, y) in [
            (ea.final_pos_error_m, eb.final_pos_error_m),
            (ea.max_pos_error_m, eb.max_pos_error_m),
            (ea.max_swing_deg, eb.max_swing_deg),
            (ea.final_swing_deg, eb.final_swing_deg),
        ] {
            assert!(close(x, y), "{} extra: {x} vs {y}", a.key);
        }
        assert!(close(
            a.design.as_ref().unwrap().spectral_radius,
            b.design.as_ref().unwrap().spectral_radius
        ));
        assert_eq!(ma.flags.samples, mb.flags.samples);
    }
    assert_eq!(
        pairs,
        2 * 2 * 2,
        "nash and lqr, two mass factors, two seeds"
    );
    // Three drones: the structures change the Nash runs; the grand coalition is close to (not
    // equal to) the LQR, a finite horizon against an infinite one.
    let three = |c: ControllerChoice, coal: &str| {
        one.iter()
            .find(|r| {
                r.config.drones == Some(3)
                    && r.config.controller == c
                    && coalitions_text(&r.config.coalitions) == coal
            })
            .unwrap()
            .metrics
            .clone()
            .unwrap()
    };
    let alone = three(ControllerChoice::NASH, "none");
    let pair = three(ControllerChoice::NASH, "{1,2}");
    let grand = three(ControllerChoice::NASH, "{1,2,3}");
    let lqr = three(ControllerChoice::Lqr, "none");
    assert_ne!(alone.pos_rmse_m, pair.pos_rmse_m);
    assert!((grand.pos_rmse_m / lqr.pos_rmse_m - 1.0).abs() < 0.05);
    // Two drones as one coalition run on the N-drone model too.
    assert!(one.iter().any(|r| r.config.drones == Some(2)
        && r.config.coalitions == vec![vec![1, 2]]
        && r.stable));
    // The summary: the three-drone block's ratios pair every structure with the one LQR run.
    let sum = summary::summarize(&s, &one);
    let ratio_rows: Vec<&str> = sum
        .groups
        .iter()
        .filter(|g| g.block == "three" && g.ratios.as_ref().is_some_and(|r| r[0].n == 1))
        .map(|g| g.key.as_str())
        .collect();
    assert_eq!(ratio_rows.len(), 3, "{ratio_rows:?}");
    let md = summary::markdown(&sum, &s);
    assert!(md.contains("| coalitions | {1,2} | nash | 1 |"), "{md}");
    assert!(md.contains("| paper-scenario1 | {1,2,3} | 1 |"), "{md}");
    let csv = summary::csv(&sum).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header
            .starts_with("block,controller,scenario,drones,coalitions,adaptation,schedule,rho_w1,"),
        "{header}"
    );
    assert!(
        csv.contains("three,nash,paper-scenario1,3,\"{1,2}\",,,1,"),
        "{csv}"
    );
    assert!(csv.contains("pair,nash,fleet2,,none,,,1,"), "{csv}");
    assert!(summary::criteria_report(&sum).contains("PASS stable"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Writes shard `shard` of spec `text` as the command line does.
fn write_shard(text: &str, dir: &Path, shard: Shard) -> Vec<String> {
    let s = spec(text);
    let all = s.expand();
    let runs: Vec<_> = all
        .iter()
        .filter(|r| shard.contains(r.id))
        .cloned()
        .collect();
    let recs = execute(&s, &runs, &NoProgress).unwrap().0;
    let lines: Vec<String> = recs.iter().map(Record::to_line).collect();
    std::fs::create_dir_all(dir).unwrap();
    let body = manifest::jsonl(&lines);
    std::fs::write(dir.join(manifest::RUNS_FILE), &body).unwrap();
    let mut m = Manifest::new(&s, text, all.len(), shard, lines.len()).to_json();
    m["files"] = serde_json::json!([{"name": manifest::RUNS_FILE, "bytes": body.len()}]);
    std::fs::write(dir.join(manifest::MANIFEST_FILE), m.to_string()).unwrap();
    lines
}

#[test]
fn n_drone_shards_merge_and_a_rewritten_structure_is_refused() {
    let text = "name = \"m\"\nmax_duration_s = 0.5\n[[block]]\nname = \"c\"\ncontroller = [\"nash\", \"lqr\"]\ndrones = [3]\ncoalitions = [[], [[1, 2]]]\n";
    let whole = tmp("m-whole");
    let a = write_shard(text, &whole, Shard::ALL);
    let dirs: Vec<PathBuf> = (1..=2)
        .map(|k| {
            let d = tmp(&format!("m-shard{k}"));
            write_shard(text, &d, Shard { k, n: 2 });
            d
        })
        .collect();
    let merged = merge_dirs(&dirs).unwrap();
    assert_eq!(a.len(), 3);
    for (x, y) in a.iter().zip(&merged.lines) {
        assert_eq!(deterministic_part(x), deterministic_part(y));
    }
    // The structure written in another order: same key, but not the spec's configuration.
    let lines = std::fs::read_to_string(dirs[0].join(manifest::RUNS_FILE)).unwrap();
    let (target, other) = if lines.contains("[[1,2]]") {
        (&dirs[0], &dirs[1])
    } else {
        (&dirs[1], &dirs[0])
    };
    let td = tmp("m-tampered");
    let body = std::fs::read_to_string(target.join(manifest::RUNS_FILE))
        .unwrap()
        .replace("\"coalitions\":[[1,2]]", "\"coalitions\":[[2,1]]");
    std::fs::write(td.join(manifest::RUNS_FILE), &body).unwrap();
    let mut m: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(target.join(manifest::MANIFEST_FILE)).unwrap(),
    )
    .unwrap();
    m.as_object_mut().unwrap().remove("files");
    std::fs::write(td.join(manifest::MANIFEST_FILE), m.to_string()).unwrap();
    let e = merge_dirs(&[td.clone(), other.clone()])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`config`") && e.contains("canonical form"),
        "{e}"
    );
    for d in dirs.iter().chain([&whole, &td]) {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn the_example_spec_is_valid() {
    let p = repo_path("docs/examples/multi-drone-matrix.toml");
    let text = std::fs::read_to_string(&p).unwrap();
    let mut s = Spec::from_toml_str(&text, "multi-drone-matrix.toml").unwrap();
    s.base_dir = p.parent().map(Path::to_path_buf);
    let bases = backend::load_scenarios(&s).unwrap();
    backend::check_blocks(&s, &bases).unwrap();
    let runs = s.expand();
    let drones: std::collections::BTreeSet<Option<usize>> =
        runs.iter().map(|r| r.config.drones).collect();
    assert_eq!(
        drones,
        [None, Some(2), Some(3), Some(4)].into_iter().collect()
    );
    assert!(s.max_duration_s.is_some_and(|d| d <= 4.0));
}
