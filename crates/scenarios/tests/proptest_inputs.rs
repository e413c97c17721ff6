//! Property tests: random and mutated scenario TOML (from the shipped scenarios), and random waypoint
//! and disturbance CSV text, fed to the parsers and to `validate()`/`prepare()`. Errors are fine; a
//! panic, an abort or an accepted scenario outside the documented limits is a failure.

use proptest::prelude::*;
use rollnash_scenarios::Scenario;
use rollnash_scenarios::inputs::{read_disturbance_csv, read_waypoints_csv};
use rollnash_scenarios::limits::{MAX_HORIZON_STEPS, MAX_SAMPLES};
use std::path::PathBuf;

const SHIPPED: [&str; 2] = [
    include_str!("../../../scenarios/paper-scenario1.toml"),
    include_str!("../../../scenarios/paper-scenario2.toml"),
];

/// Values that break types, ranges and limits.
const WEIRD: &[&str] = &[
    "1e300",
    "-1e300",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "0",
    "-1",
    "1e7",
    "1e9",
    "9223372036854775807",
    "-9223372036854775808",
    "\"big\"",
    "\"\"",
    "[]",
    "[1.0, 2.0]",
    "[[1.0]]",
    "{}",
    "true",
    "\"hover\"",
    "\"pentagram\"",
    "\"waypoints\"",
    "\"none\"",
    "\"generated\"",
    "\"csv\"",
    "\"w\"",
    "\"wp.csv\"",
    "{ kind = \"none\" }",
    "2.5",
    "100",
];

/// Keys of every table (some inserted where they do not belong).
const KEYS: &[&str] = &[
    "kind",
    "file",
    "axis",
    "square",
    "noise",
    "circumradius_m",
    "lap_s",
    "amplitude_n",
    "period_s",
    "duty",
    "dutty",
    "start_s",
    "sigma_n",
    "seed",
    "duration_s",
    "f_s",
    "horizon_steps",
    "rho_w1",
    "beta_deg",
    "position_m",
    "m_p",
    "inertia_q1",
    "unknown_key",
];

const HEADERS: &[&str] = &[
    "[reference]",
    "[disturbance]",
    "[disturbance.square]",
    "[disturbance.noise]",
    "[controller]",
    "[design]",
    "[plant]",
    "[start]",
    "[nowhere]",
];

#[derive(Clone, Debug)]
enum Mutation {
    Delete(usize),
    Duplicate(usize),
    Retype(usize, usize),
    RenameKey(usize, String),
    Insert(usize, usize, usize),
    InsertHeader(usize, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        any::<usize>().prop_map(Mutation::Delete),
        any::<usize>().prop_map(Mutation::Duplicate),
        (any::<usize>(), 0..WEIRD.len()).prop_map(|(l, v)| Mutation::Retype(l, v)),
        (any::<usize>(), "[a-z_]{1,12}").prop_map(|(l, k)| Mutation::RenameKey(l, k)),
        (any::<usize>(), 0..KEYS.len(), 0..WEIRD.len())
            .prop_map(|(l, k, v)| Mutation::Insert(l, k, v)),
        (any::<usize>(), 0..HEADERS.len()).prop_map(|(l, h)| Mutation::InsertHeader(l, h)),
    ]
}

fn apply(text: &str, muts: &[Mutation]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for m in muts {
        if lines.is_empty() {
            break;
        }
        let n = lines.len();
        match m {
            Mutation::Delete(l) => {
                lines.remove(l % n);
            }
            Mutation::Duplicate(l) => {
                let line = lines[l % n].clone();
                lines.insert(l % n, line);
            }
            Mutation::Retype(l, v) => {
                let line = &mut lines[l % n];
                if let Some((k, _)) = line.split_once('=') {
                    *line = format!("{k}= {}", WEIRD[*v]);
                }
            }
            Mutation::RenameKey(l, key) => {
                let line = &mut lines[l % n];
                if let Some((_, v)) = line.split_once('=') {
                    *line = format!("{key} ={v}");
                } else if line.starts_with('[') {
                    *line = format!("[{key}]");
                }
            }
            Mutation::Insert(l, k, v) => {
                lines.insert(l % (n + 1), format!("{} = {}", KEYS[*k], WEIRD[*v]));
            }
            Mutation::InsertHeader(l, h) => {
                lines.insert(l % (n + 1), HEADERS[*h].to_string());
            }
        }
    }
    lines.join("\n") + "\n"
}

fn tmp_dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("rollnash-proptest-inputs-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

fn check_accepted(s: &Scenario) {
    let m = s.samples();
    assert!((1..=MAX_SAMPLES).contains(&m), "accepted M = {m}");
    assert!((1..=MAX_HORIZON_STEPS).contains(&s.controller.horizon_steps));
    // Realizing allocates M + N reference states: only for small accepted scenarios (run time).
    if m <= 2_000 && s.controller.horizon_steps <= 200 {
        let _ = s.prepare();
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 384, ..ProptestConfig::default() })]

    #[test]
    fn mutated_shipped_scenarios_never_panic(
        which in 0..2usize,
        muts in prop::collection::vec(mutation(), 1..5),
    ) {
        let text = apply(SHIPPED[which], &muts);
        let dir = tmp_dir();
        if let Ok(s) = Scenario::from_toml_str(&text, Some(&dir)) {
            check_accepted(&s);
        }
    }

    #[test]
    fn random_toml_text_never_panics(text in "[a-z_\\[\\]=\" .0-9\n{},-]{0,200}") {
        if let Ok(s) = Scenario::from_toml_str(&text, None) {
            check_accepted(&s);
        }
    }
}

const CELLS: &[&str] = &[
    "0", "1", "-1", "0.02", "0.04", "nan", "NaN", "inf", "-inf", "abc", "", "1e300", "\"q\"",
    " 2 ", "1e-300",
];

fn csv_text() -> impl Strategy<Value = String> {
    let header = prop_oneof![
        Just("t,x,y,z".to_string()),
        Just("t,Fx,Fy,Fz".to_string()),
        Just("t,x,y".to_string()),
        Just("".to_string()),
        "[a-zA-Z,]{0,12}",
    ];
    let row = prop::collection::vec(0..CELLS.len(), 0..6).prop_map(|cells| {
        cells
            .iter()
            .map(|&c| CELLS[c])
            .collect::<Vec<_>>()
            .join(",")
    });
    (header, prop::collection::vec(row, 0..8)).prop_map(|(h, rows)| {
        std::iter::once(h)
            .chain(rows)
            .collect::<Vec<_>>()
            .join("\n")
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn random_csv_files_never_panic(text in csv_text(), m in 0..10usize, raw in prop::collection::vec(any::<u8>(), 0..64)) {
        let path = tmp_dir().join("random.csv");
        for bytes in [text.as_bytes(), &raw[..]] {
            std::fs::write(&path, bytes).expect("write");
            if let Ok(wp) = read_waypoints_csv(&path) {
                prop_assert!(!wp.times().is_empty());
                prop_assert!(wp.times().windows(2).all(|w| w[0] < w[1]));
            }
            if let Ok(w) = read_disturbance_csv(&path, m, 50.0) {
                prop_assert_eq!(w.len(), m);
                prop_assert!(w.iter().flatten().all(|v| v.is_finite()));
            }
        }
    }
}
