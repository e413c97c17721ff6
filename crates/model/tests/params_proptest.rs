//! Property tests: mutated and random parameter files (TOML and JSON) never panic; an accepted file
//! is valid (every field in its documented range).

use proptest::prelude::*;
use rollnash_model::Params;

const WEIRD: &[&str] = &[
    "1e300",
    "-1e300",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "0",
    "-1",
    "1e9",
    "0.5",
    "\"big\"",
    "[]",
    "[1.0, 2.0, 3.0]",
    "[[1.0, 0.0], [0.0, 1.0]]",
    "{}",
    "true",
    "9223372036854775807",
];

fn mutate(text: &str, ops: &[(u8, usize, usize)]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for &(op, l, v) in ops {
        if lines.is_empty() {
            break;
        }
        let i = l % lines.len();
        match op % 4 {
            0 => {
                lines.remove(i);
            }
            1 => {
                let line = lines[i].clone();
                lines.insert(i, line);
            }
            2 => {
                if let Some((k, _)) = lines[i].clone().split_once('=') {
                    lines[i] = format!("{k}= {}", WEIRD[v % WEIRD.len()]);
                }
            }
            _ => {
                if let Some((_, val)) = lines[i].clone().split_once('=') {
                    lines[i] = format!("m_x{v} ={val}");
                }
            }
        }
    }
    lines.join("\n") + "\n"
}

fn check(p: &Params) {
    p.validate().expect("an accepted file is valid");
    assert!((Params::F_S_MIN_HZ..=Params::F_S_MAX_HZ).contains(&p.f_s));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 384, ..ProptestConfig::default() })]

    #[test]
    fn mutated_toml_params_never_panic(ops in prop::collection::vec((any::<u8>(), any::<usize>(), any::<usize>()), 1..5)) {
        let text = mutate(&Params::default().to_toml_string(), &ops);
        if let Ok(p) = Params::from_toml_str(&text) {
            check(&p);
        }
    }

    #[test]
    fn mutated_json_params_never_panic(ops in prop::collection::vec((any::<u8>(), any::<usize>(), any::<usize>()), 1..5)) {
        // One field a line, so that the line mutations hit fields.
        let text = Params::default().to_json_string().replace(": ", " = ");
        let text = mutate(&text, &ops).replace(" = ", ": ");
        if let Ok(p) = Params::from_json_str(&text) {
            check(&p);
        }
    }

    #[test]
    fn random_text_never_panics(text in "[a-z_\\[\\]=\":{} .0-9\n,-]{0,120}") {
        if let Ok(p) = Params::from_toml_str(&text) {
            check(&p);
        }
        if let Ok(p) = Params::from_json_str(&text) {
            check(&p);
        }
    }
}
