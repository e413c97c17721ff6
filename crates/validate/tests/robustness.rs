//! The practical axes of issue 14 (`execution`, `station`, `delay`, `loss`, `noise_scale`,
//! `estimator`, `turbulence`, `saturation`): expansion (keys and JSON only when a block lists
//! them, the station of a distributed run, dedupe, criteria), the errors of the spec and of the
//! runs' combinations, what each axis sets in the run's scenario (the tables created, the path
//! table, the seeds of every stream), and short real runs on the N-drone closed loop with a delay
//! (delay 0 is the unconstrained loop bit for bit, a delay changes the run, the records do not
//! depend on the thread count, the summary's margin tables and the line plots' names).

use rollnash_scenarios::ControllerChoice;
use rollnash_validate::exec::{NoProgress, execute};
use rollnash_validate::record::{Record, Status};
use rollnash_validate::spec::{
    AxisValue, EstimatorKind, Execution, Saturation, Station, Stream, TurbulenceLevel, stream_seed,
};
use rollnash_validate::{Axis, RunConfig, Spec, SpecError, backend, summary};
use std::path::{Path, PathBuf};

fn repo_path(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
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

/// The practical fields of a run's JSON.
const FIELDS: [&str; 8] = [
    "\"execution\"",
    "\"station\"",
    "\"delay\"",
    "\"loss\"",
    "\"noise_scale\"",
    "\"estimator\"",
    "\"turbulence\"",
    "\"saturation\"",
];

#[test]
fn expansion_keys_json_dedupe_and_criteria() {
    let s = spec(
        r#"
name = "t"
[[block]]
name = "plain"
controller = ["nash", "lqr"]
[[block]]
name = "delay"
controller = ["nash", "lqr"]
execution = ["central", "distributed"]
station = ["drone1", "ground"]
delay = [0, 2]
[[block]]
name = "all"
loss = [0.1]
noise_scale = [1.5]
estimator = ["kalman"]
turbulence = ["severe"]
saturation = ["on"]
[[block]]
name = "station-only"
controller = ["nash", "lqr"]
station = ["ground"]
[[criterion]]
name = "c"
require = ["stable"]
[criterion.where]
delay = [2]
station = ["ground"]
"#,
    );
    let runs = s.expand();
    let keys: Vec<&str> = runs.iter().map(|r| r.key.as_str()).collect();
    // A block without the axes: the keys every spec always had, and no field in the JSON.
    assert_eq!(keys[0], NOMINAL_KEY);
    assert!(!runs[0].config.is_practical());
    let json = serde_json::to_string(&runs[0].config).unwrap();
    for f in FIELDS {
        assert!(!json.contains(f), "{json}");
    }
    // The practical axes come after the plant factors and before the seed, in Axis::ALL order.
    let with = |c: &str, extra: &str| {
        NOMINAL_KEY
            .replace("controller=nash", &format!("controller={c}"))
            .replace(
                "cable_length_factor=1,",
                &format!("cable_length_factor=1,{extra}"),
            )
    };
    // Central runs keep their station; a distributed run has none (and dedupes over stations).
    for c in ["nash", "lqr"] {
        for d in [0, 2] {
            for st in ["drone1", "ground"] {
                let k = with(c, &format!("execution=central,station={st},delay={d},"));
                assert!(keys.contains(&k.as_str()), "{k} not in {keys:#?}");
            }
            let k = with(c, &format!("execution=distributed,delay={d},"));
            assert!(keys.contains(&k.as_str()), "{k} not in {keys:#?}");
            assert!(
                !keys
                    .iter()
                    .any(|k| k.contains("execution=distributed,station"))
            );
        }
    }
    let all = with(
        "nash",
        "loss=0.1,noise_scale=1.5,estimator=kalman,turbulence=severe,saturation=on,",
    );
    assert!(keys.contains(&all.as_str()), "{all} not in {keys:#?}");
    // station-only: the LQR (central by default) keeps `station=ground`; rolling Nash
    // (distributed by default) has no station, its execution written out instead, so it still
    // has a practical axis and its block's path.
    let lqr_ground = with("lqr", "station=ground,");
    let nash_dist = with("nash", "execution=distributed,");
    assert!(keys.contains(&lqr_ground.as_str()), "{keys:#?}");
    assert!(keys.contains(&nash_dist.as_str()), "{keys:#?}");
    let nd = runs.iter().find(|r| r.key == nash_dist).unwrap();
    assert!(nd.config.is_practical());
    assert_eq!(nd.blocks, vec!["station-only"]);
    // plain 2 + delay (2 controllers x (2 stations central + 1 distributed) x 2 delays) + all 1 +
    // station-only 2.
    assert_eq!(runs.len(), 2 + 12 + 1 + 2, "{keys:#?}");
    for r in &runs {
        assert_eq!(r.key, r.config.key());
    }
    // JSON: the fields only when set, read back equal.
    let c: &RunConfig = &runs.iter().find(|r| r.key == all).unwrap().config;
    let json = serde_json::to_string(c).unwrap();
    assert!(
        json.contains("\"cable_length_factor\":1.0,\"loss\":0.1,\"noise_scale\":1.5,\"estimator\":\"kalman\",\"turbulence\":\"severe\",\"saturation\":\"on\",\"seed\":1"),
        "{json}"
    );
    let back: RunConfig = serde_json::from_str(&json).unwrap();
    assert_eq!(&back, c);
    assert_eq!(c.turbulence, Some(TurbulenceLevel::Severe));
    assert_eq!(c.saturation, Some(Saturation::On));
    assert_eq!(c.estimator, Some(EstimatorKind::Kalman));
    // Names, order, varied axes and shown values.
    let pos = |a: Axis| Axis::ALL.iter().position(|x| *x == a).unwrap();
    assert!(pos(Axis::CableLengthFactor) < pos(Axis::Execution));
    assert!(pos(Axis::Saturation) < pos(Axis::Seed));
    assert_eq!(pos(Axis::Seed), Axis::ALL.len() - 1);
    for a in Axis::PRACTICAL {
        assert_eq!(Axis::from_name(a.name()), Some(a));
    }
    assert_eq!(Axis::from_name("noise_scale"), Some(Axis::NoiseScale));
    assert_eq!(
        s.varied_axes("delay"),
        vec![
            Axis::Controller,
            Axis::Execution,
            Axis::Station,
            Axis::Delay
        ]
    );
    assert!(s.varied_axes("all").is_empty());
    assert_eq!(
        s.block_values("plain", Axis::Delay),
        vec![AxisValue::Delay(None)]
    );
    assert_eq!(
        s.block_values("all", Axis::Loss),
        vec![AxisValue::OptReal(Some(0.1))]
    );
    assert_eq!(AxisValue::Turbulence(None).to_string(), "");
    assert_eq!(
        AxisValue::Station(Some(Station::Ground)).to_string(),
        "ground"
    );
    assert!(s.lists_axis(Axis::Delay) && !s.lists_axis(Axis::Drones));
    // A criterion selects by the axes; a run at the scenario's own value is not selected.
    let sel: Vec<&str> = runs
        .iter()
        .filter(|r| s.criteria[0].filter.matches(&r.config))
        .map(|r| r.key.as_str())
        .collect();
    assert_eq!(sel.len(), 2, "{sel:?}"); // nash and lqr, central at the ground, delay 2
    assert!(sel.iter().all(|k| k.contains("station=ground,delay=2")));
}

#[test]
fn spec_errors_name_block_axis_and_value() {
    let block = |axis: &str| format!("name = \"t\"\n[[block]]\nname = \"b\"\n{axis}\n");
    for (text, want) in [
        (
            block("delay = [0, 501]"),
            &[
                "`block[0].delay[1]`",
                "(block \"b\")",
                "501 samples is more than the limit of 500 samples",
                "MAX_DELAY_SAMPLES",
            ][..],
        ),
        (
            block("delay = [-1]"),
            &[
                "line 4",
                "`block[0].delay[0]`",
                "a delay in control samples: an integer in 0..=500",
            ],
        ),
        (
            block("delay = [0.5]"),
            &["`block[0].delay[0]`", "an integer in 0..=500"],
        ),
        (
            block("delay = [2, 2]"),
            &["`block[0].delay[1]`", "value 2 is listed twice"],
        ),
        (block("delay = []"), &["block[0].delay", "empty"]),
        (
            block("loss = [0, 1.5]"),
            &[
                "`block[0].loss[1]`",
                "(block \"b\")",
                "1.5 must be a packet-loss probability in [0, 1]",
            ],
        ),
        (
            block("loss = [nan]"),
            &["`block[0].loss[0]`", "NaN is not finite"],
        ),
        (
            block("noise_scale = [1, -0.5]"),
            &["`block[0].noise_scale[1]`", "-0.5 must be >= 0"],
        ),
        (
            block("noise_scale = [inf]"),
            &["`block[0].noise_scale[0]`", "is not finite"],
        ),
        (
            block("noise_scale = [0, -0.0]"),
            &["`block[0].noise_scale[1]`", "listed twice"],
        ),
        (
            block("estimator = [\"none\", \"ekf\"]"),
            &[
                "`block[0].estimator[1]`",
                "unknown variant `ekf`",
                "expected `none` or `kalman`",
            ],
        ),
        (
            block("estimator = [\"kalman\", \"kalman\"]"),
            &["`block[0].estimator[1]`", "value `kalman` is listed twice"],
        ),
        (
            block("turbulence = [\"light\", \"extreme\"]"),
            &[
                "`block[0].turbulence[1]`",
                "unknown variant `extreme`",
                "`none`, `light`, `moderate`, `severe`",
            ],
        ),
        (
            block("saturation = [\"maybe\"]"),
            &["`block[0].saturation[0]`", "expected `off` or `on`"],
        ),
        (
            block("execution = [\"remote\"]"),
            &[
                "`block[0].execution[0]`",
                "expected `distributed` or `central`",
            ],
        ),
        (
            block("station = [\"drone1\", \"moon\"]"),
            &["`block[0].station[1]`", "expected `drone1` or `ground`"],
        ),
        (
            block("station = \"ground\""),
            &["block[0].station", "invalid type"],
        ),
        (
            format!(
                "{}[[criterion]]\nname = \"c\"\nrequire = [\"stable\"]\n[criterion.where]\ndelay = [600]\n",
                block("")
            ),
            &[
                "criterion[0].where.delay[0]",
                "(criterion \"c\")",
                "600 samples is more than the limit",
            ],
        ),
        (
            format!(
                "{}[[criterion]]\nname = \"c\"\nrequire = [\"stable\"]\n[criterion.where]\nloss = [2]\n",
                block("")
            ),
            &["criterion[0].where.loss[0]", "probability in [0, 1]"],
        ),
        (
            "name = \"t\"\n[nominal]\ndelay = 1\n[[block]]\nname = \"b\"\n".to_string(),
            &["nominal.delay", "unknown field `delay`"],
        ),
        // A station where every run is distributed would be dropped from every run.
        (
            block("station = [\"ground\"]"),
            &[
                "`block[0].station` (block \"b\")",
                "every run of the block is distributed",
                "list execution = [\"central\"]",
            ],
        ),
        (
            block(
                "controller = [\"nash\", \"lqr\"]\nexecution = [\"distributed\"]\nstation = [\"ground\"]",
            ),
            &[
                "`block[0].station`",
                "every run of the block is distributed",
            ],
        ),
    ] {
        let e = err(&text);
        for w in want {
            assert!(e.contains(w), "`{w}` not in: {e}\n{text}");
        }
        assert!(e.starts_with("spec t.toml"), "{e}");
    }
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
    // A Kalman filter without noise: its measurement covariance would be singular.
    let e = block_err(
        "name = \"t\"\n[[block]]\nname = \"k\"\nnoise_scale = [1, 0]\nestimator = [\"none\", \"kalman\"]\n",
    );
    for w in [
        "spec t.toml: `block[0].estimator[1]` (block \"k\")",
        "estimator `kalman` with noise_scale 0 and adaptation `the scenario's own` on scenario `paper-scenario1`",
        "`sensors.sigma.position_m`",
        "positive definite",
    ] {
        assert!(e.contains(w), "`{w}` not in: {e}");
    }
    // Exact measurements without a filter are fine; the block with the filter is named.
    let e = block_err(
        "name = \"t\"\n[[block]]\nname = \"k\"\nnoise_scale = [0]\n[[block]]\nname = \"z\"\nnoise_scale = [0]\nestimator = [\"kalman\"]\n",
    );
    assert!(e.contains("`block[1].estimator[0]` (block \"z\")"), "{e}");
    // A Kalman filter on an adaptive controller (three drones: the N-drone model).
    let e = block_err(
        "name = \"t\"\n[[block]]\nname = \"a\"\ndrones = [3]\nadaptation = [\"fixed\", \"frozen\"]\nestimator = [\"kalman\"]\n",
    );
    for w in [
        "`block[0].estimator[0]` (block \"a\")",
        "estimator `kalman` with noise_scale the scenario's own and adaptation `frozen`",
        "`sensors.estimator`",
    ] {
        assert!(e.contains(w), "`{w}` not in: {e}");
    }
    // A base scenario with its own execution and a block listing stations without executions.
    let dir = std::env::temp_dir().join(format!("rollnash-validate-rob-ex-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let text =
        std::fs::read_to_string(repo_path("scenarios/three-drone-disturbance.toml")).unwrap();
    let central = text.replace(
        "kind = \"nash\"\n",
        "kind = \"nash\"\nexecution = \"central\"\n",
    );
    assert_ne!(central, text);
    let file = dir.join("central.toml");
    std::fs::write(&file, central).unwrap();
    let with_file = |block: &str| {
        format!(
            "name = \"t\"\n[scenarios]\ncentral = {:?}\n[[block]]\nname = \"s\"\nscenario = [\"central\"]\ncontroller = [\"nash\", \"lqr\"]\n{block}\n",
            file.display().to_string()
        )
    };
    let e = block_err(&with_file("station = [\"drone1\", \"ground\"]"));
    for w in [
        "`block[0].station` (block \"s\")",
        "scenario `central` sets controller.execution = \"central\" itself",
        "list `execution` in the block too",
    ] {
        assert!(e.contains(w), "`{w}` not in: {e}");
    }
    let s = spec(&with_file(
        "execution = [\"central\"]\nstation = [\"drone1\", \"ground\"]",
    ));
    let bases = backend::load_scenarios(&s).unwrap();
    backend::check_blocks(&s, &bases).unwrap_or_else(|e| panic!("{e}"));
    std::fs::remove_dir_all(&dir).ok();
    // A practical axis puts a two-drone scenario on the N-drone model, where adaptations run.
    let s = spec(
        "name = \"t\"\n[[block]]\nname = \"a\"\nadaptation = [\"fixed\", \"frozen\"]\ndelay = [1]\nnoise_scale = [0, 1]\n",
    );
    let bases = backend::load_scenarios(&s).unwrap();
    backend::check_blocks(&s, &bases).unwrap_or_else(|e| panic!("{e}"));
}

/// The scenario of the run of `s` with key `key`.
fn scenario_of(s: &Spec, key: &str) -> rollnash_scenarios::Scenario {
    let bases = backend::load_scenarios(s).unwrap();
    let r = s
        .expand()
        .into_iter()
        .find(|r| r.key == key)
        .unwrap_or_else(|| panic!("no run {key}"));
    backend::scenario_for(s, &bases, &r.config).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn the_axes_set_the_scenario_tables_and_every_stream_seed() {
    let s = spec(
        r#"
name = "t"
[[block]]
name = "plain"
[[block]]
name = "sat"
saturation = ["off", "on"]
seed = [7]
[[block]]
name = "all"
controller = ["lqr"]
execution = ["central"]
station = ["ground"]
delay = [3]
loss = [0.2]
noise_scale = [2]
estimator = ["kalman"]
turbulence = ["moderate"]
seed = [5]
[[block]]
name = "calm"
turbulence = ["none"]
"#,
    );
    let key = |c: &str, extra: &str, seed: u64| {
        NOMINAL_KEY
            .replace("controller=nash", &format!("controller={c}"))
            .replace(
                "cable_length_factor=1,",
                &format!("cable_length_factor=1,{extra}"),
            )
            .replace("seed=1", &format!("seed={seed}"))
    };
    // No practical axis: the base scenario as it was, on the paper's two-drone pipeline.
    let plain = scenario_of(&s, NOMINAL_KEY);
    assert!(!plain.has_practical() && plain.drones.is_none());
    assert!(!backend::is_fleet(&plain));
    // saturation off: no table of its own, so the path table (an ideal channel); on: the rotor
    // model and no channel. Both on the N-drone model with two drones.
    let off = scenario_of(&s, &key("nash", "saturation=off,", 7));
    let on = scenario_of(&s, &key("nash", "saturation=on,", 7));
    assert_eq!(off.actuators, None);
    let comm = off.communication.as_ref().unwrap();
    assert!(comm.is_ideal(), "{comm:?}");
    assert_eq!(comm.seed, 7 + 2_000_000);
    assert_eq!(
        on.actuators,
        Some(rollnash_scenarios::practical::ActuatorSpec::default())
    );
    assert!(on.communication.is_none() && on.sensors.is_none() && on.wind.is_none());
    for x in [&off, &on] {
        assert_eq!(x.drones, Some(2));
        assert!(backend::is_fleet(x));
    }
    // Every axis at once: each table created at its defaults and set, the seeds derived.
    let all = scenario_of(
        &s,
        &key(
            "lqr",
            "execution=central,station=ground,delay=3,loss=0.2,noise_scale=2,estimator=kalman,turbulence=moderate,",
            5,
        ),
    );
    assert_eq!(all.controller.execution, Some(Execution::Central));
    assert_eq!(all.controller.station, Station::Ground);
    let comm = all.communication.as_ref().unwrap();
    assert_eq!(
        (comm.delay_samples, comm.loss, comm.seed),
        (3, 0.2, 2_000_005)
    );
    let sensors = all.sensors.as_ref().unwrap();
    assert_eq!(sensors.noise_scale, 2.0);
    assert_eq!(sensors.estimator, EstimatorKind::Kalman);
    assert_eq!(
        sensors.sigma,
        rollnash_scenarios::practical::SensorGroups::SUITE
    );
    assert_eq!(sensors.seed, 1_000_005);
    let wind = all.wind.as_ref().unwrap();
    let t = wind.turbulence.as_ref().unwrap();
    assert_eq!(
        t.intensity,
        Some(rollnash_scenarios::practical::Intensity::Moderate)
    );
    assert_eq!(t.seed, 3_000_005);
    assert_eq!(wind.steady_m_s, [0.0; 3]);
    assert_eq!(
        wind.drag,
        rollnash_scenarios::practical::DragSpec::default()
    );
    assert_eq!(all.actuators, None);
    // The disturbance keeps the run's seed itself: four distinct streams.
    if let rollnash_scenarios::DisturbanceSpec::Generated { noise, .. } = &all.disturbance {
        assert_eq!(noise.as_ref().unwrap().seed, 5);
    } else {
        panic!("scenario 1's disturbance is generated");
    }
    assert_eq!(stream_seed(5, Stream::Sensors), 1_000_005);
    assert_eq!(stream_seed(u64::MAX, Stream::Turbulence), 2_999_999);
    // turbulence none: a still-air [wind] table (the drag stays), no turbulence.
    let calm = scenario_of(&s, &key("nash", "turbulence=none,", 1));
    let w = calm.wind.as_ref().unwrap();
    assert!(w.turbulence.is_none() && w.gust.is_none());
    assert!(calm.communication.is_none());
}

/// Scenario 1 cut to 1.5 s (75 samples; the square wave turns on at 1 s); also read by
/// rollnash-viz's tests/matrix.rs, which draws its plots.
const RUN_SPEC: &str = include_str!("data/robustness-runs.toml");

fn records(threads: usize) -> (Spec, Vec<Record>) {
    let s = spec(RUN_SPEC);
    let runs = s.expand();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let (recs, stats) = pool.install(|| execute(&s, &runs, &NoProgress)).unwrap();
    // Every run sets a practical axis: every run is on the N-drone closed loop.
    assert_eq!((stats.designs, stats.fleet_runs), (0, recs.len()));
    (s, recs)
}

#[test]
fn delayed_runs_follow_the_axes_and_do_not_depend_on_the_thread_count() {
    let (s, one) = records(1);
    let (_, two) = records(2);
    // nash 2 delays x 2 seeds + lqr 2 executions x 2 x 2 + loss 2 x 2 + noise 2 x 2.
    assert_eq!(one.len(), 4 + 8 + 4 + 4);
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
        assert!(
            r.error.is_none() && r.metrics.is_some(),
            "run {} [{}]: {:?}",
            r.id,
            r.key,
            r.error
        );
    }
    let find = |f: &dyn Fn(&RunConfig) -> bool| {
        one.iter()
            .find(|r| f(&r.config))
            .unwrap_or_else(|| panic!("no such run"))
    };
    // Delay 0 (an ideal channel: the path table) is the unconstrained N-drone loop bit for bit,
    // for each execution: the same scenario without [communication], run by the same backend.
    let bases = backend::load_scenarios(&s).unwrap();
    for (c, e) in [
        (ControllerChoice::NASH, None),
        (ControllerChoice::Lqr, Some(Execution::Central)),
        (ControllerChoice::Lqr, Some(Execution::Distributed)),
    ] {
        let r =
            find(&|x| x.controller == c && x.execution == e && x.delay == Some(0) && x.seed == 1);
        assert_eq!(r.status, Status::Ok, "{}", r.key);
        let mut sc = backend::scenario_for(&s, &bases, &r.config).unwrap();
        assert!(sc.communication.as_ref().unwrap().is_ideal());
        sc.communication = None;
        sc.drones = Some(2);
        let bare = backend::run_fleet(&sc).result.unwrap();
        assert_eq!(r.metrics.as_ref().unwrap(), &bare.run.metrics, "{}", r.key);
        // A delay changes the run.
        let late =
            find(&|x| x.controller == c && x.execution == e && x.delay == Some(4) && x.seed == 1);
        let (m0, m4) = (r.metrics.as_ref().unwrap(), late.metrics.as_ref().unwrap());
        assert_ne!(m0.pos_rmse_m, m4.pos_rmse_m, "{}", late.key);
    }
    // The seed moves the sensor noise: with noise 3 two seeds differ, and the noise changes the
    // run against exact measurements.
    let noisy = |seed| {
        find(&|x| x.noise_scale == Some(3.0) && x.seed == seed)
            .metrics
            .clone()
            .unwrap()
    };
    let exact = find(&|x| x.noise_scale == Some(0.0) && x.seed == 1)
        .metrics
        .clone()
        .unwrap();
    assert_ne!(noisy(1).effort_delta, noisy(2).effort_delta);
    assert_ne!(noisy(1).effort_delta, exact.effort_delta);
    // Loss 0.5 at delay 1 differs from loss 0 at delay 1.
    let lossy = |p| {
        find(&|x| x.loss == Some(p) && x.seed == 1)
            .metrics
            .clone()
            .unwrap()
    };
    assert_ne!(lossy(0.0).pos_rmse_m, lossy(0.5).pos_rmse_m);
    // The summary: a delay-margin table per variant, a loss-margin table, the axes in the
    // configuration table and the CSV.
    let sum = summary::summarize(&s, &one);
    let md = summary::markdown(&sum, &s);
    let delay = md
        .split("## Delay margin")
        .nth(1)
        .unwrap_or_else(|| panic!("{md}"));
    let delay = delay.split("## Loss margin").next().unwrap();
    let rows: Vec<&str> = delay
        .lines()
        .filter(|l| l.starts_with("| paper-scenario1"))
        .collect();
    // nash (default execution), lqr central, lqr distributed; the loss block's groups test one
    // delay and are left out.
    assert_eq!(rows.len(), 3, "{delay}");
    assert!(rows[0].starts_with("| paper-scenario1 | nash | distributed (default) | - | 0, 4 |"));
    assert!(rows[1].starts_with("| paper-scenario1 | lqr | central | drone1 (default) | 0, 4 |"));
    assert!(rows[2].starts_with("| paper-scenario1 | lqr | distributed | - | 0, 4 |"));
    assert!(
        delay.contains("2 group(s) of runs test a single `delay` value"),
        "{delay}"
    );
    // Each row's margin is the margin function's.
    let ms = summary::margins(&one, Axis::Delay);
    for (row, m) in rows.iter().zip(ms.iter().filter(|m| m.levels.len() > 1)) {
        let want = m.margin.map_or("none".to_string(), |v| v.to_string());
        assert!(
            row.contains(&format!("| 0, 4 | {want} |")),
            "{row} vs {m:?}"
        );
    }
    assert!(md.contains("## Loss margin"), "{md}");
    assert!(
        md.contains("| paper-scenario1 | nash | distributed (default) | - | 0, 0.5 |"),
        "{md}"
    );
    let csv = summary::csv(&sum).unwrap();
    assert!(
        csv.starts_with("block,controller,scenario,drones,coalitions,adaptation,schedule,rho_w1,rho_w2,alpha_f_deg,disturbance_n,payload_mass_factor,cable_length_factor,execution,station,delay,loss,noise_scale,estimator,turbulence,saturation,seeds,"),
        "{csv}"
    );
    assert!(
        csv.contains("\ndelay-lqr,lqr,paper-scenario1,,none,,,1,1,0,0.5,1,1,central,,4,,,,,,2,"),
        "{csv}"
    );
    // The line plots: one per axis the blocks vary, scenario and metric (rollnash-viz's
    // tests/matrix.rs draws them under these names).
    let names = rollnash_validate::plot_names::file_names(&s);
    for axis in ["delay", "loss", "noise_scale"] {
        for m in [
            "pos_rmse_m",
            "swing_rmse_deg",
            "formation_rmse_m",
            "effort_delta",
        ] {
            for ext in ["svg", "png"] {
                let f = format!("line_{axis}_paper-scenario1_{m}.{ext}");
                assert!(names.contains(&f), "{f} not in {names:?}");
            }
        }
    }
    assert!(!names.iter().any(|n| n.starts_with("line_turbulence")));
}

#[test]
fn the_shipped_specs_expand_as_documented() {
    let path = repo_path("validation/robustness.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut s = spec(&text);
    s.base_dir = path.parent().map(Path::to_path_buf);
    let bases = backend::load_scenarios(&s).unwrap_or_else(|e| panic!("{e}"));
    backend::check_blocks(&s, &bases).unwrap_or_else(|e| panic!("{e}"));
    let runs = s.expand();
    // 3 scenarios x 10 seeds x (delay: 3 variants x 8 + loss: 3 x 3 + noise: 2 x 3 + Kalman: 2 x 2
    // + turbulence: 2 x 4 + saturation: 2 x 2).
    assert_eq!(runs.len(), 3 * 10 * (24 + 9 + 6 + 4 + 8 + 4));
    assert_eq!(s.mode, rollnash_scenarios::ControllerMode::Cached);
    assert!(s.max_duration_s.is_none());
    let variants = |block: &str| {
        let mut v: Vec<String> = runs
            .iter()
            .filter(|r| r.blocks.contains(&block.to_string()))
            .map(|r| summary::variant_text(&r.config))
            .collect();
        v.sort();
        v.dedup();
        v
    };
    let three = vec![
        "lqr central@drone1".to_string(),
        "lqr distributed".into(),
        "nash distributed".into(),
    ];
    for b in ["delay-nash", "delay-lqr"] {
        assert!(variants(b).iter().all(|v| three.contains(v)), "{b}");
    }
    let mut both = variants("delay-nash");
    both.extend(variants("delay-lqr"));
    both.sort();
    assert_eq!(both, three);
    let values = |axis: Axis| {
        let mut v: Vec<String> = runs
            .iter()
            .filter(|r| r.config.sets(axis))
            .map(|r| r.config.get(axis).to_string())
            .collect();
        v.sort();
        v.dedup();
        v
    };
    assert_eq!(
        values(Axis::Delay),
        ["0", "1", "10", "15", "2", "20", "30", "5"]
    );
    assert_eq!(values(Axis::Loss), ["0", "0.1", "0.3"]);
    assert_eq!(values(Axis::NoiseScale), ["0", "1", "3"]);
    assert_eq!(values(Axis::Estimator), ["kalman", "none"]);
    assert_eq!(
        values(Axis::Turbulence),
        ["light", "moderate", "none", "severe"]
    );
    assert_eq!(values(Axis::Saturation), ["off", "on"]);
    assert_eq!(
        values(Axis::Scenario),
        [
            "paper-scenario1",
            "paper-scenario2",
            "three-drone-disturbance"
        ]
    );
    // The loss blocks run at one sample of delay.
    assert!(
        runs.iter()
            .filter(|r| r.config.loss.is_some())
            .all(|r| r.config.delay == Some(1))
    );
    let seeds: Vec<u64> = runs.iter().take(10).map(|r| r.config.seed).collect();
    assert_eq!(seeds, (1..=10).collect::<Vec<_>>());
    assert!(runs.iter().all(|r| r.config.is_practical()));

    // The quick subset: scenario 1, two seeds, 3 s.
    let path = repo_path("validation/robustness-quick.toml");
    let mut q = spec(&std::fs::read_to_string(&path).unwrap());
    q.base_dir = path.parent().map(Path::to_path_buf);
    let bases = backend::load_scenarios(&q).unwrap();
    backend::check_blocks(&q, &bases).unwrap_or_else(|e| panic!("{e}"));
    let runs = q.expand();
    assert!(runs.len() <= 50, "{}", runs.len());
    assert!(q.max_duration_s.is_some_and(|d| d <= 3.0));
    assert!(runs.iter().all(|r| r.config.scenario == "paper-scenario1"));
    let mut seeds: Vec<u64> = runs.iter().map(|r| r.config.seed).collect();
    seeds.sort_unstable();
    seeds.dedup();
    assert_eq!(seeds, [1, 2]);
    for a in Axis::PRACTICAL {
        if a != Axis::Station {
            assert!(runs.iter().any(|r| r.config.sets(a)), "{a}");
        }
    }
}

#[test]
fn specs_without_the_axes_keep_their_keys() {
    for f in [
        "validation/default.toml",
        "validation/quick.toml",
        "validation/time-varying.toml",
        "docs/examples/multi-drone-matrix.toml",
    ] {
        let s = spec(&std::fs::read_to_string(repo_path(f)).unwrap());
        for r in s.expand() {
            assert!(!r.config.is_practical(), "{f}: {}", r.key);
            for a in Axis::PRACTICAL {
                assert!(!r.key.contains(&format!("{a}=")), "{f}: {}", r.key);
            }
            let json = serde_json::to_string(&r.config).unwrap();
            for field in FIELDS {
                assert!(!json.contains(field), "{f}: {json}");
            }
        }
    }
}
