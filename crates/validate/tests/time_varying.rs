//! The `adaptation` and `schedule` axes (issue 13): expansion (keys and JSON only when a block
//! lists them, dedupe, criteria), the errors of the spec and of the runs' combinations, and short
//! real runs of the payload pickup on the N-drone model (`fixed` and `frozen` agree bit for bit on
//! a constant schedule; with the step, `frozen` differs between a known and an unknown schedule;
//! records independent of the thread count).

use rollnash_scenarios::ControllerChoice;
use rollnash_validate::exec::{NoProgress, execute};
use rollnash_validate::record::{Record, Status};
use rollnash_validate::spec::{Adaptation, AxisValue, ScheduleKnowledge};
use rollnash_validate::{Axis, RunConfig, Spec, SpecError, backend, summary};
use std::path::{Path, PathBuf};

fn repo_path(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "rollnash-validate-tv-{}-{name}",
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
fn expansion_keys_json_dedupe_and_criteria() {
    let s = spec(
        r#"
name = "t"
[[block]]
name = "plain"
controller = ["nash", "lqr"]
[[block]]
name = "tv"
controller = ["nash", "lqr"]
drones = [3]
adaptation = ["fixed", "frozen", "ltv"]
[[block]]
name = "again"
drones = [3]
adaptation = ["ltv"]
seed = [1, 2]
[[block]]
name = "sched"
drones = [3]
schedule = ["known", "unknown"]
[[criterion]]
name = "c"
require = ["stable"]
[criterion.where]
adaptation = ["ltv"]
"#,
    );
    let runs = s.expand();
    let keys: Vec<&str> = runs.iter().map(|r| r.key.as_str()).collect();
    // A block without the axes: the keys every spec always had, and no field in the JSON.
    assert_eq!(keys[0], NOMINAL_KEY);
    assert_eq!(runs[0].config.adaptation, None);
    assert_eq!(runs[0].config.schedule, None);
    let json = serde_json::to_string(&runs[0].config).unwrap();
    assert!(
        !json.contains("adaptation") && !json.contains("schedule"),
        "{json}"
    );
    // The axes come after the coalitions (none here) and before the reals.
    let with = |extra: &str| {
        NOMINAL_KEY.replace(
            "scenario=paper-scenario1,",
            &format!("scenario=paper-scenario1,drones=3,{extra}"),
        )
    };
    for a in ["fixed", "frozen", "ltv"] {
        for c in ["nash", "lqr"] {
            let k = with(&format!("adaptation={a},"))
                .replace("controller=nash", &format!("controller={c}"));
            assert!(keys.contains(&k.as_str()), "{k} not in {keys:#?}");
        }
    }
    assert!(keys.contains(&with("schedule=known,").as_str()));
    assert!(keys.contains(&with("schedule=unknown,").as_str()));
    // plain 2 + tv 6 + again: its seed 1 is tv's (nash, ltv) run, seed 2 is new + sched 2.
    assert_eq!(runs.len(), 2 + 6 + 1 + 2, "{keys:#?}");
    let shared = runs
        .iter()
        .find(|r| r.key == with("adaptation=ltv,"))
        .unwrap();
    assert_eq!(shared.blocks, vec!["tv", "again"]);
    for r in &runs {
        assert_eq!(r.key, r.config.key());
    }
    // JSON: the fields only when set, read back equal.
    let c: &RunConfig = &shared.config;
    let json = serde_json::to_string(c).unwrap();
    assert!(
        json.contains("\"drones\":3,\"adaptation\":\"ltv\","),
        "{json}"
    );
    let back: RunConfig = serde_json::from_str(&json).unwrap();
    assert_eq!(&back, c);
    let k = &runs
        .iter()
        .find(|r| r.key == with("schedule=unknown,"))
        .unwrap()
        .config;
    assert!(
        serde_json::to_string(k)
            .unwrap()
            .contains("\"schedule\":\"unknown\"")
    );
    // Order, names, varied axes and shown values.
    let pos = |a: Axis| Axis::ALL.iter().position(|x| *x == a).unwrap();
    assert!(pos(Axis::Coalitions) < pos(Axis::Adaptation));
    assert!(pos(Axis::Adaptation) < pos(Axis::Schedule));
    assert!(pos(Axis::Schedule) < pos(Axis::RhoW1));
    assert_eq!(Axis::from_name("adaptation"), Some(Axis::Adaptation));
    assert_eq!(Axis::from_name("schedule"), Some(Axis::Schedule));
    assert_eq!(
        s.varied_axes("tv"),
        vec![Axis::Controller, Axis::Adaptation]
    );
    assert_eq!(s.varied_axes("sched"), vec![Axis::Schedule]);
    let shown: Vec<String> = s
        .block_values("tv", Axis::Adaptation)
        .iter()
        .map(|v| v.to_string())
        .collect();
    assert_eq!(shown, vec!["fixed", "frozen", "ltv"]);
    assert_eq!(
        s.block_values("plain", Axis::Schedule),
        vec![AxisValue::Schedule(None)]
    );
    assert_eq!(AxisValue::Adaptation(None).to_string(), "");
    assert_eq!(
        ScheduleKnowledge::Unknown.design_schedule(),
        rollnash_scenarios::schedule::DesignSchedule::None
    );
    // A criterion selects by the axes; a run at the scenario's own adaptation is not selected.
    let sel: Vec<&str> = runs
        .iter()
        .filter(|r| s.criteria[0].filter.matches(&r.config))
        .map(|r| r.key.as_str())
        .collect();
    assert_eq!(sel.len(), 3, "{sel:?}"); // nash and lqr of tv, seed 2 of again
    assert!(sel.iter().all(|k| k.contains("adaptation=ltv")));
}

#[test]
fn spec_errors_name_block_axis_and_value() {
    let block = |axis: &str| format!("name = \"t\"\n[[block]]\nname = \"b\"\n{axis}\n");
    for (text, want) in [
        (
            block("adaptation = [\"fixed\", \"adaptive\"]"),
            &[
                "line 4",
                "`block[0].adaptation[1]`",
                "unknown variant `adaptive`",
                "`fixed`, `frozen`, `ltv`",
            ][..],
        ),
        (
            block("adaptation = [\"ltv\", \"ltv\"]"),
            &[
                "`block[0].adaptation[1]`",
                "(block \"b\")",
                "value `ltv` is listed twice",
            ],
        ),
        (block("adaptation = []"), &["block[0].adaptation", "empty"]),
        (
            block("schedule = [\"known\", \"maybe\"]"),
            &[
                "`block[0].schedule[1]`",
                "unknown variant `maybe`",
                "expected `known` or `unknown`",
            ],
        ),
        (
            block("schedule = [\"unknown\", \"unknown\"]"),
            &["`block[0].schedule[1]`", "value `unknown` is listed twice"],
        ),
        (
            block("schedule = \"known\""),
            &["block[0].schedule", "invalid type"],
        ),
        (
            format!(
                "{}[[criterion]]\nname = \"c\"\nrequire = [\"stable\"]\n[criterion.where]\nadaptation = [\"frozen\", \"frozen\"]\n",
                block("")
            ),
            &[
                "criterion[0].where.adaptation[1]",
                "(criterion \"c\")",
                "listed twice",
            ],
        ),
        (
            "name = \"t\"\n[nominal]\nadaptation = \"ltv\"\n[[block]]\nname = \"b\"\n".to_string(),
            &["nominal.adaptation", "unknown field `adaptation`"],
        ),
        (
            "name = \"t\"\n[nominal]\nschedule = \"known\"\n[[block]]\nname = \"b\"\n".to_string(),
            &["nominal.schedule", "unknown field `schedule`"],
        ),
    ] {
        let e = err(&text);
        for w in want {
            assert!(e.contains(w), "`{w}` not in: {e}\n{text}");
        }
        assert!(e.starts_with("spec t.toml"), "{e}");
    }
}

/// A spec text with the shipped payload pickup as `pickup` (absolute path) and `extra`.
fn with_pickup(extra: &str) -> String {
    format!(
        "name = \"t\"\nmode = \"cached\"\n[scenarios]\npickup = {:?}\n{extra}",
        repo_path("scenarios/payload-pickup.toml")
            .display()
            .to_string()
    )
}

/// The error of [`backend::check_blocks`] for spec `text`, which `execute` gives too.
fn block_err(text: &str) -> String {
    let s = spec(text);
    let bases = backend::load_scenarios(&s).unwrap_or_else(|e| panic!("{e}"));
    let e = backend::check_blocks(&s, &bases)
        .map(|()| panic!("accepted:\n{text}"))
        .unwrap_err();
    let exec = execute(&s, &s.expand(), &NoProgress).unwrap_err();
    assert_eq!(exec.to_string(), e.to_string());
    assert!(matches!(e, SpecError::Field { .. }), "{e:?}");
    e.in_origin("t.toml").to_string()
}

#[test]
fn combinations_the_scenarios_cannot_run_are_refused_before_any_run() {
    // `schedule` on a scenario without [schedule]: the block, the axis, the value, the scenario.
    let e = block_err(&with_pickup(
        "[[block]]\nname = \"s\"\nscenario = [\"pickup\", \"paper-scenario2\"]\nschedule = [\"known\", \"unknown\"]\n",
    ));
    for w in [
        "spec t.toml: `block[0].schedule[0]` (block \"s\")",
        "`known` on scenario `paper-scenario2`",
        "has no [schedule] table",
    ] {
        assert!(e.contains(w), "`{w}` not in: {e}");
    }
    // An N-drone scenario without a schedule is refused too (nothing to know).
    let e = block_err(&format!(
        "name = \"t\"\n[scenarios]\nstar = {:?}\n[[block]]\nname = \"s\"\nscenario = [\"star\"]\nschedule = [\"unknown\"]\n",
        repo_path("scenarios/three-drone-star.toml")
            .display()
            .to_string()
    ));
    assert!(
        e.contains("`block[0].schedule[0]`") && e.contains("`unknown` on scenario `star`"),
        "{e}"
    );
    // An adaptation other than `fixed` needs no `drones`: on a two-drone scenario (and with
    // `drones = [2]`) it runs on the N-drone loop with two drones, checked like any other run.
    for text in [
        "name = \"t\"\n[[block]]\nname = \"a\"\ncontroller = [\"nash\", \"lqr\"]\nadaptation = [\"fixed\", \"frozen\"]\n",
        "name = \"t\"\n[[block]]\nname = \"a\"\ndrones = [3, 2]\nadaptation = [\"ltv\"]\n",
    ] {
        let s = spec(text);
        let bases = backend::load_scenarios(&s).unwrap();
        backend::check_blocks(&s, &bases).unwrap_or_else(|e| panic!("{e}\n{text}"));
        for run in s.expand() {
            let sc = backend::scenario_for(&s, &bases, &run.config).unwrap();
            let adaptive = sc.controller.adaptation.name() != "fixed";
            assert!(!adaptive || backend::is_fleet(&sc), "{:?}", run.config);
        }
    }
    // ... and accepted on the N-drone model (three drones; the pickup has `drones = 2`).
    for text in [
        "name = \"t\"\n[[block]]\nname = \"a\"\ndrones = [3]\nadaptation = [\"fixed\", \"frozen\", \"ltv\"]\n"
            .to_string(),
        with_pickup(
            "[[block]]\nname = \"p\"\nscenario = [\"pickup\"]\nadaptation = [\"fixed\", \"frozen\", \"ltv\"]\nschedule = [\"known\", \"unknown\"]\n",
        ),
    ] {
        let s = spec(&text);
        let bases = backend::load_scenarios(&s).unwrap();
        backend::check_blocks(&s, &bases).unwrap_or_else(|e| panic!("{e}\n{text}"));
    }
}

/// The pickup with a constant payload schedule (0.2 kg throughout), written into `dir`.
fn flat_pickup(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(repo_path("scenarios/payload-pickup.toml")).unwrap();
    let path_csv = repo_path("scenarios/payload-pickup-path.csv");
    let flat = text
        .replace(
            "payload_kg = [[0.0, 0.2], [5.0, 0.2], [5.0, 0.35]]",
            "payload_kg = [[0.0, 0.2]]",
        )
        .replace(
            "file = \"payload-pickup-path.csv\"",
            &format!("file = {:?}", path_csv.display().to_string()),
        );
    assert_ne!(flat, text);
    assert!(flat.contains("payload_kg = [[0.0, 0.2]]\n"), "{flat}");
    let p = dir.join("flat-pickup.toml");
    std::fs::write(&p, flat).unwrap();
    p
}

/// 7 s runs: past the step at t = 5 s.
fn run_spec(dir: &Path) -> String {
    format!(
        r#"name = "tv"
mode = "cached"
max_duration_s = 7.0
[scenarios]
pickup = {:?}
flat = {:?}
[[block]]
name = "flat"
controller = ["nash", "lqr"]
scenario = ["flat"]
adaptation = ["fixed", "frozen"]
[[block]]
name = "pickup"
controller = ["nash", "lqr"]
scenario = ["pickup"]
adaptation = ["fixed", "frozen", "ltv"]
schedule = ["known", "unknown"]
[[criterion]]
name = "stable"
require = ["stable"]
"#,
        repo_path("scenarios/payload-pickup.toml")
            .display()
            .to_string(),
        flat_pickup(dir).display().to_string()
    )
}

fn records(threads: usize, text: &str) -> (Spec, Vec<Record>) {
    let s = spec(text);
    let runs = s.expand();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let (recs, stats) = pool.install(|| execute(&s, &runs, &NoProgress)).unwrap();
    // The pickup has `drones = 2`: every run is on the N-drone model.
    assert_eq!((stats.designs, stats.fleet_runs), (0, recs.len()));
    (s, recs)
}

#[test]
fn pickup_runs_follow_the_axes_and_do_not_depend_on_the_thread_count() {
    let dir = tmp("runs");
    let text = run_spec(&dir);
    let (s, one) = records(1, &text);
    let (_, two) = records(2, &text);
    assert_eq!(one.len(), 4 + 12);
    for (a, b) in one.iter().zip(&two) {
        assert_eq!(
            a.deterministic_line(),
            b.deterministic_line(),
            "run {}",
            a.id
        );
    }
    let find =
        |scenario: &str, c: ControllerChoice, a: Adaptation, k: Option<ScheduleKnowledge>| {
            one.iter()
                .find(|r| {
                    r.config.scenario == scenario
                        && r.config.controller == c
                        && r.config.adaptation == Some(a)
                        && r.config.schedule == k
                })
                .unwrap_or_else(|| panic!("no run {scenario} {c} {a:?} {k:?}"))
        };
    let metrics = |r: &Record| {
        r.check()
            .unwrap_or_else(|p| panic!("run {} [{}]: {p:?}", r.id, r.key));
        assert_eq!(
            r.status,
            Status::Ok,
            "run {} [{}]: {:?}",
            r.id,
            r.key,
            r.error
        );
        let m = r.metrics.clone().unwrap();
        assert_eq!(m.flags.samples, 350, "{}", r.key);
        m
    };
    let (known, unknown) = (
        Some(ScheduleKnowledge::Known),
        Some(ScheduleKnowledge::Unknown),
    );
    for c in [ControllerChoice::NASH, ControllerChoice::Lqr] {
        // A constant schedule: `frozen` is the `fixed` design at every sample, bit for bit.
        let fixed = metrics(find("flat", c, Adaptation::Fixed, None));
        let frozen = metrics(find("flat", c, Adaptation::Frozen, None));
        assert_eq!(fixed, frozen, "{c}");
        // With the step: `fixed` is designed at m_P(0), which the two schedules share...
        let f_known = metrics(find("pickup", c, Adaptation::Fixed, known));
        let f_unknown = metrics(find("pickup", c, Adaptation::Fixed, unknown));
        assert_eq!(f_known, f_unknown, "{c}");
        // ... and the plant's step shows in its metrics (the flat scenario has none).
        assert_ne!(f_known.pos_rmse_m, fixed.pos_rmse_m, "{c}");
        // `frozen` follows a known step and has nothing to follow in an unknown one.
        let z_known = metrics(find("pickup", c, Adaptation::Frozen, known));
        let z_unknown = metrics(find("pickup", c, Adaptation::Frozen, unknown));
        assert_ne!(z_known.pos_rmse_m, z_unknown.pos_rmse_m, "{c}");
        assert_ne!(z_known.swing_rmse_deg, z_unknown.swing_rmse_deg, "{c}");
        assert_eq!(z_unknown, f_unknown, "{c}");
        // `ltv` with the step known completes too.
        let l_known = metrics(find("pickup", c, Adaptation::Ltv, known));
        assert!(l_known.pos_rmse_m.is_finite() && l_known.pos_rmse_m > 0.0);
    }
    // The summary groups by both axes: one group per configuration, the Nash/LQR ratio of each.
    let sum = summary::summarize(&s, &one);
    let groups: Vec<&str> = sum
        .groups
        .iter()
        .filter(|g| g.block == "pickup")
        .map(|g| g.key.as_str())
        .collect();
    assert_eq!(groups.len(), 12, "{groups:#?}");
    assert!(
        groups
            .iter()
            .any(|k| k.contains("adaptation=ltv,schedule=unknown,"))
    );
    let ratios = sum
        .groups
        .iter()
        .filter(|g| g.block == "pickup" && g.ratios.as_ref().is_some_and(|r| r[0].n == 1))
        .count();
    assert_eq!(ratios, 6);
    let md = summary::markdown(&sum, &s);
    assert!(md.contains("### By configuration"), "{md}");
    assert!(
        md.contains(
            "| scenario | adaptation | schedule | controller | runs | stable | pos_rmse_m |"
        ),
        "{md}"
    );
    assert!(
        md.contains("| pickup | ltv | unknown | lqr | 1 | 100 % |"),
        "{md}"
    );
    assert!(md.contains("min_tension_n | flags |"), "{md}");
    // The flat block varies one axis besides the controller: no configuration table of its own.
    let flat_section = md.split("## Block `flat`").nth(1).unwrap();
    let flat_section = flat_section.split("## Block `pickup`").next().unwrap();
    assert!(!flat_section.contains("### By configuration"), "{md}");
    let csv = summary::csv(&sum).unwrap();
    assert!(
        csv.starts_with("block,controller,scenario,drones,coalitions,adaptation,schedule,rho_w1"),
        "{csv}"
    );
    assert!(
        csv.contains("\npickup,nash,pickup,,none,frozen,known,1,"),
        "{csv}"
    );
    assert!(csv.contains("\nflat,lqr,flat,,none,frozen,,1,"), "{csv}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_shipped_spec_expands_to_every_combination() {
    let path = repo_path("validation/time-varying.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut s = spec(&text);
    s.base_dir = path.parent().map(Path::to_path_buf);
    let bases = backend::load_scenarios(&s).unwrap_or_else(|e| panic!("{e}"));
    backend::check_blocks(&s, &bases).unwrap_or_else(|e| panic!("{e}"));
    let runs = s.expand();
    // Two scenarios x nash, lqr x fixed, frozen, ltv x known, unknown x 10 seeds.
    assert_eq!(runs.len(), 2 * 2 * 3 * 2 * 10);
    assert_eq!(s.mode, rollnash_scenarios::ControllerMode::Cached);
    assert!(s.max_duration_s.is_none());
    for c in ["nash", "lqr"] {
        for a in ["fixed", "frozen", "ltv"] {
            for k in ["known", "unknown"] {
                for scenario in ["payload-pickup", "turning-formation-star"] {
                    let want =
                        format!("controller={c},scenario={scenario},adaptation={a},schedule={k},");
                    let n = runs.iter().filter(|r| r.key.starts_with(&want)).count();
                    assert_eq!(n, 10, "{want}");
                }
            }
        }
    }
    let seeds: Vec<u64> = runs.iter().take(10).map(|r| r.config.seed).collect();
    assert_eq!(seeds, (1..=10).collect::<Vec<_>>());
    assert_eq!(
        s.summary.ratio,
        [ControllerChoice::NASH, ControllerChoice::Lqr]
    );
}
