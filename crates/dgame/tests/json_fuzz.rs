//! Property test: random and mutated game JSON (random shapes, wrong sizes, huge and tiny
//! numbers, non-JSON NaN/inf tokens, horizons up to u64::MAX, truncated text) fed to the parser and
//! `to_game()`; whatever is accepted is solved, and nothing may panic (errors are fine).
#![cfg(feature = "serde")]

use dgame::json::GameFile;
use dgame::{Solver, SolverSettings};
use proptest::prelude::*;
use serde_json::{Value, json};

fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        60 => -2.0f64..2.0,
        10 => Just(0.0),
        1 => Just(1e308),
        1 => Just(-1e308),
        1 => Just(1e-308),
        1 => Just(1e154),
        1 => Just(f64::MAX),
    ]
}

/// A rows x cols matrix, sometimes ragged (a row one entry short); symmetrized when square
/// unless `ragged` (an asymmetric weight is one more error case).
fn matrix(rows: usize, cols: usize, ragged: bool) -> impl Strategy<Value = Value> {
    prop::collection::vec(number(), rows * cols).prop_map(move |v| {
        let mut m: Vec<Vec<f64>> = v.chunks(cols.max(1)).map(<[f64]>::to_vec).collect();
        m.resize(rows, Vec::new());
        if rows == cols && !ragged {
            for i in 0..rows {
                for j in 0..i {
                    let x = 0.5 * m[i][j] + 0.5 * m[j][i];
                    (m[i][j], m[j][i]) = (x, x);
                }
                // A positive diagonal, so that many generated games are solvable.
                m[i][i] = m[i][i].abs() + 1.0;
            }
        }
        if ragged && let Some(r) = m.last_mut() {
            r.pop();
        }
        json!(m)
    })
}

fn horizon() -> impl Strategy<Value = u64> {
    prop_oneof![
        40 => 0u64..12,
        1 => Just(1_000_001),
        1 => Just(1_000_000_000_000),
        1 => Just(u64::MAX),
        1 => Just(u64::MAX - 1),
        1 => Just(1u64 << 63),
    ]
}

/// A game with random (often inconsistent) sizes: n, each m_i and the sizes of x0 and r are drawn
/// independently around a base size.
fn game() -> impl Strategy<Value = Value> {
    let size = || prop_oneof![1 => Just(0usize), 6 => 1usize..4];
    let flag = || prop::bool::weighted(0.15);
    (
        horizon(),
        size(),
        size(),
        size(),
        prop::array::uniform8(flag()),
    )
        .prop_flat_map(|(h, n, np, m, flags)| {
            let nn = |d: usize| if flags[0] { n + d } else { n };
            (
                Just(h),
                matrix(nn(0), nn(0), flags[1]),
                prop::collection::vec(matrix(n, m, false), np),
                prop::collection::vec(matrix(n, n, flags[2]), np),
                prop::collection::vec(matrix(n, n, false), np),
                prop::collection::vec(matrix(m, m, false), np * np),
                prop::collection::vec(number(), if flags[3] { n + 1 } else { n }),
                Just(flags),
                prop::collection::vec(number(), n),
            )
        })
        .prop_map(|(h, a, b, q, s, r, x0, flags, c)| {
            let np = b.len();
            let r_table: Vec<Vec<Value>> = (0..np)
                .map(|i| {
                    (0..np)
                        .map(|j| {
                            if i == j || flags[4] {
                                r[i * np + j].clone()
                            } else {
                                Value::Null
                            }
                        })
                        .collect()
                })
                .collect();
            let mut g =
                json!({"horizon": h, "A": a, "B": b, "Q": q, "S": s, "R": r_table, "x0": x0});
            if flags[5] {
                g["c"] = json!(c);
            }
            if flags[6] {
                g["r"] = json!(vec![json!(c); np]);
            }
            if flags[7] {
                // Time-varying A with a (probably wrong) number of stages.
                let a = g["A"].clone();
                g["A"] = json!({"stages": vec![a; 3]});
            }
            g
        })
}

#[derive(Debug, Clone)]
enum Mutation {
    None,
    Truncate(usize),
    /// Replace the k-th number token by this text.
    Token(usize, &'static str),
    /// Drop a key.
    Drop(&'static str),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        8 => Just(Mutation::None),
        2 => (0usize..2000).prop_map(Mutation::Truncate),
        2 => (0usize..40, prop::sample::select(vec![
            "NaN", "Infinity", "-inf", "1e400", "-1e999", "18446744073709551616", "\"x\"", "null",
            "[]", "{}", "1.5", "-1",
        ]))
            .prop_map(|(k, t)| Mutation::Token(k, t)),
        1 => prop::sample::select(vec!["horizon", "A", "B", "Q", "S", "R", "x0"]).prop_map(Mutation::Drop),
    ]
}

fn apply(mut g: Value, m: &Mutation) -> String {
    if let Mutation::Drop(k) = m
        && let Some(o) = g.as_object_mut()
    {
        o.remove(*k);
    }
    let text = g.to_string();
    match m {
        Mutation::Truncate(n) => {
            let cut = (*n).min(text.len());
            text.char_indices()
                .map(|(i, _)| i)
                .take_while(|&i| i <= cut)
                .last()
                .map_or(String::new(), |i| text[..i].to_string())
        }
        Mutation::Token(k, t) => {
            // The k-th maximal run of number characters.
            let bytes = text.as_bytes();
            let is_num = |b: u8| b.is_ascii_digit() || b == b'.' || b == b'-' || b == b'e';
            let mut starts = Vec::new();
            for i in 0..bytes.len() {
                if is_num(bytes[i]) && (i == 0 || !is_num(bytes[i - 1])) {
                    starts.push(i);
                }
            }
            match starts.get(*k % starts.len().max(1)) {
                Some(&s) => {
                    let e = (s..bytes.len())
                        .find(|&i| !is_num(bytes[i]))
                        .unwrap_or(bytes.len());
                    format!("{}{}{}", &text[..s], t, &text[e..])
                }
                None => text,
            }
        }
        _ => text,
    }
}

/// How far an input got.
#[derive(Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Reached {
    Parser,
    Game,
    Equilibrium,
}

/// Parses, validates and (when accepted) solves; every error is fine, a panic fails the test.
fn exercise(text: &str) -> Reached {
    let Ok(file) = serde_json::from_str::<GameFile>(text) else {
        return Reached::Parser;
    };
    let Ok((game, x0)) = file.to_game() else {
        return Reached::Game;
    };
    let mut reached = Reached::Game;
    let x0 = x0.unwrap_or_else(|| vec![0.0; game.state_dim()]);
    for decouple in [true, false] {
        let settings = SolverSettings::default().with_decouple(decouple);
        let Ok(mut solver) = Solver::new(game.clone(), settings) else {
            continue;
        };
        if solver.solve().is_err() {
            continue;
        }
        let eq = solver.equilibrium(&x0).cloned();
        let cert = solver.certificate(&x0);
        if let (Ok(eq), Ok(sol)) = (&eq, solver.solution()) {
            // An accepted equilibrium is finite: nothing of it would print as null.
            assert!(eq.states().is_all_finite() && eq.inputs().is_all_finite());
            assert!(eq.costs().iter().all(|c| c.is_finite()));
            assert!((0..sol.players()).all(|i| sol.gain(i, 0).is_all_finite()));
            // A certificate is either finite or a typed error.
            if let Ok(c) = &cert {
                assert!(c.max_gap_rel().is_finite());
            }
            reached = Reached::Equilibrium;
        }
    }
    reached
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 384, max_shrink_iters: 200, ..ProptestConfig::default() })]

    #[test]
    fn random_and_mutated_game_json_never_panics(g in game(), m in mutation()) {
        exercise(&apply(g, &m));
    }
}

/// The generator is not vacuous: with a fixed seed, a fair share of its games get through
/// `to_game()` and to a finite equilibrium, and many are rejected.
#[test]
fn the_generator_reaches_every_stage() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::{TestRng, TestRunner};
    let mut runner = TestRunner::new_with_rng(
        ProptestConfig::default(),
        TestRng::deterministic_rng(proptest::test_runner::RngAlgorithm::ChaCha),
    );
    let strategy = (game(), mutation());
    let mut counts = [0usize; 3];
    for _ in 0..600 {
        let (g, m) = strategy.new_tree(&mut runner).unwrap().current();
        counts[exercise(&apply(g, &m)) as usize] += 1;
    }
    assert!(
        counts.iter().all(|&c| c >= 15),
        "parser/game/equilibrium: {counts:?}"
    );
}

#[test]
fn the_example_game_mutated_never_panics() {
    let text = include_str!("../../../docs/examples/two_player_game.json");
    assert_eq!(exercise(text), Reached::Equilibrium);
    for cut in (0..text.len()).step_by(37) {
        if text.is_char_boundary(cut) {
            assert_eq!(exercise(&text[..cut]), Reached::Parser);
        }
    }
    for h in ["0", "18446744073709551615", "1000001"] {
        let t = text.replace("\"horizon\": 50", &format!("\"horizon\": {h}"));
        assert_eq!(exercise(&t), Reached::Game, "horizon {h}");
    }
    for h in ["1e7", "-3", "null"] {
        let t = text.replace("\"horizon\": 50", &format!("\"horizon\": {h}"));
        assert_eq!(exercise(&t), Reached::Parser, "horizon {h}");
    }
    // x0 = [0, 0, 1e308, 1e308]: accepted by to_game(), but the equilibrium overflows.
    assert_eq!(
        exercise(&text.replace("0.5, 0.0]", "1e308, 1e308]")),
        Reached::Game
    );
}
