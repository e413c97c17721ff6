//! Property tests of the spec parser, its validation and its expansion (the matrix is never
//! run): random and mutated spec TOML, starting from the shipped validation/quick.toml,
//! validation/default.toml, validation/time-varying.toml, docs/examples/multi-drone-matrix.toml,
//! validation/robustness.toml and validation/robustness-quick.toml,
//! with keys deleted, duplicated, retyped and renamed, huge numbers and
//! huge seed ranges, and raw byte edits. No input may panic, and an accepted spec's run count is
//! bounded by [`MAX_RUNS`] before its run list is built (so nothing huge is allocated).

use proptest::prelude::*;
use rollnash_validate::Spec;
use rollnash_validate::limits::MAX_RUNS;
use toml::Value;

#[derive(Clone, Debug)]
enum Step {
    Key(String),
    Index(usize),
}

fn collect(v: &Value, prefix: &mut Vec<Step>, out: &mut Vec<Vec<Step>>) {
    match v {
        Value::Table(t) => {
            for (k, c) in t {
                prefix.push(Step::Key(k.clone()));
                out.push(prefix.clone());
                collect(c, prefix, out);
                prefix.pop();
            }
        }
        Value::Array(a) => {
            for (i, c) in a.iter().enumerate() {
                prefix.push(Step::Index(i));
                out.push(prefix.clone());
                collect(c, prefix, out);
                prefix.pop();
            }
        }
        _ => {}
    }
}

fn get_mut<'a>(v: &'a mut Value, path: &[Step]) -> Option<&'a mut Value> {
    let Some((first, rest)) = path.split_first() else {
        return Some(v);
    };
    let child = match (first, v) {
        (Step::Key(k), Value::Table(t)) => t.get_mut(k)?,
        (Step::Index(i), Value::Array(a)) => a.get_mut(*i)?,
        _ => return None,
    };
    get_mut(child, rest)
}

/// Replacement values: wrong types, huge and tiny numbers, huge seed ranges, empty grids.
fn odd_value(i: usize) -> Value {
    let range = |from: i64, to: i64| {
        let mut t = toml::Table::new();
        t.insert("from".into(), Value::Integer(from));
        t.insert("to".into(), Value::Integer(to));
        Value::Table(t)
    };
    match i % 18 {
        0 => Value::String("big".into()),
        1 => Value::Integer(-1),
        2 => Value::Integer(i64::MAX),
        3 => Value::Float(1e300),
        4 => Value::Float(-1e300),
        5 => Value::Float(f64::NAN),
        6 => Value::Float(f64::INFINITY),
        7 => Value::Boolean(true),
        8 => Value::Array(Vec::new()),
        9 => Value::Array(vec![Value::Integer(i64::MAX), Value::Integer(-1)]),
        10 => range(0, i64::MAX),
        11 => range(5, 1),
        12 => range(1, 2_000_000),
        13 => Value::Integer(0),
        14 => Value::Float(5e-324),
        15 => Value::Array((0..2000).map(Value::Integer).collect()),
        16 => Value::Table(toml::Table::new()),
        _ => Value::Integer(1_000_000_000_000),
    }
}

const NAMES: [&str; 16] = [
    "name",
    "seed",
    "rho_w1",
    "rho_w3",
    "block",
    "criterion",
    "where",
    "bootstrap_resamples",
    "max_duration_s",
    "scenarios",
    "Name",
    "disturbance_n",
    "drones",
    "coalitions",
    "adaptation",
    "schedule",
];

/// One mutation: (kind, which path, which value or name).
type Mutation = (u8, usize, usize);

fn mutate(v: &mut Value, (kind, at, what): Mutation) {
    let mut paths = Vec::new();
    collect(v, &mut Vec::new(), &mut paths);
    if paths.is_empty() {
        return;
    }
    let path = &paths[at % paths.len()];
    let (last, parent) = match path.split_last() {
        Some(x) => x,
        None => return,
    };
    let Some(parent) = get_mut(v, parent) else {
        return;
    };
    match (kind % 4, last, parent) {
        // Delete.
        (0, Step::Key(k), Value::Table(t)) => {
            t.remove(k);
        }
        (0, Step::Index(i), Value::Array(a)) if *i < a.len() => {
            a.remove(*i);
        }
        // Duplicate: an array element twice, or a value copied under another key.
        (1, Step::Index(i), Value::Array(a)) => {
            if let Some(e) = a.get(*i).cloned() {
                a.push(e);
            }
        }
        (1, Step::Key(k), Value::Table(t)) => {
            if let Some(e) = t.get(k).cloned() {
                t.insert(NAMES[what % NAMES.len()].into(), e);
            }
        }
        // Rename.
        (2, Step::Key(k), Value::Table(t)) => {
            if let Some(e) = t.remove(k) {
                t.insert(NAMES[what % NAMES.len()].into(), e);
            }
        }
        // Retype / huge values.
        (_, Step::Key(k), Value::Table(t)) => {
            t.insert(k.clone(), odd_value(what));
        }
        (_, Step::Index(i), Value::Array(a)) => {
            if let Some(e) = a.get_mut(*i) {
                *e = odd_value(what);
            }
        }
        _ => {}
    }
}

fn shipped(name: &str) -> String {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    std::fs::read_to_string(root.join(name)).unwrap_or_default()
}

/// Parses, validates and (when small) expands: never panics, never builds a list over the limit.
fn check(text: &str) {
    match Spec::from_toml_str(text, "prop.toml") {
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.starts_with("spec prop.toml"), "{msg}");
            assert!(msg.len() < 4000, "message of {} bytes", msg.len());
        }
        Ok(spec) => {
            let bound = spec.run_bound().expect("a validated spec's bound fits");
            assert!(bound <= MAX_RUNS as u128, "accepted {bound} runs");
            let _ = spec.fingerprint();
            let _ = rollnash_validate::manifest::output_files(&spec, true, true);
            if bound <= 20_000 {
                let runs = spec.expand();
                assert!(runs.len() as u128 <= bound);
                for (i, r) in runs.iter().enumerate() {
                    assert_eq!(r.id, i);
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn mutated_shipped_specs_never_panic(
        which in 0usize..6,
        muts in proptest::collection::vec((any::<u8>(), any::<usize>(), any::<usize>()), 1..6),
    ) {
        let text = shipped(
            [
                "validation/default.toml",
                "validation/quick.toml",
                "docs/examples/multi-drone-matrix.toml",
                "validation/time-varying.toml",
                "validation/robustness.toml",
                "validation/robustness-quick.toml",
            ][which],
        );
        let mut v: Value = toml::from_str(&text).expect("shipped spec is TOML");
        for m in muts {
            mutate(&mut v, m);
        }
        if let Ok(t) = toml::to_string(&v) {
            check(&t);
        }
    }

    #[test]
    fn byte_edited_specs_never_panic(
        edits in proptest::collection::vec((any::<usize>(), any::<u8>(), 0u8..3), 1..8),
    ) {
        let mut b = shipped("validation/quick.toml").into_bytes();
        for (at, byte, op) in edits {
            let i = at % (b.len() + 1);
            match op {
                0 if i < b.len() => { b.remove(i); }
                1 => b.insert(i, byte),
                _ if i < b.len() => b[i] = byte,
                _ => {}
            }
        }
        check(&String::from_utf8_lossy(&b));
    }

    #[test]
    fn random_specs_never_panic(
        seeds in proptest::collection::vec(any::<i64>(), 0..4),
        from in any::<i64>(), to in any::<i64>(),
        reals in proptest::collection::vec(any::<f64>(), 0..4),
        resamples in any::<i64>(),
        duration in any::<f64>(),
    ) {
        let list = |v: &[String]| v.join(", ");
        let seeds: Vec<String> = seeds.iter().map(|s| s.to_string()).collect();
        let reals: Vec<String> = reals.iter().map(|r| match r {
            r if r.is_nan() => "nan".to_string(),
            r if r.is_infinite() => if *r > 0.0 { "inf".into() } else { "-inf".into() },
            r => format!("{r:e}"),
        }).collect();
        let text = format!(
            "name = \"r\"\nmax_duration_s = {}\n[summary]\nbootstrap_resamples = {resamples}\n[[block]]\nname = \"a\"\nseed = [{}]\nrho_w1 = [{}]\n[[block]]\nname = \"b\"\nseed = {{ from = {from}, to = {to} }}\ndisturbance_n = [{}]\n",
            if duration.is_finite() { format!("{duration:e}") } else { "1.0".into() },
            list(&seeds),
            list(&reals),
            list(&reals),
        );
        check(&text);
    }
}
