//! `cargo xtask solve-game --equilibrium feedback [--stationary] [--json]` on the shipped example
//! game: the keys the issue names, a certificate that holds, and refused flag combinations.

mod common;
use common::xtask;

fn json(args: &[&str]) -> serde_json::Value {
    let o = xtask(args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).expect("one JSON object")
}

const GAME: &str = "docs/examples/two_player_game.json";

#[test]
fn feedback_json_has_the_open_loop_keys_and_a_certificate() {
    let o = json(&["solve-game", GAME, "--equilibrium", "feedback", "--json"]);
    for k in ["H0", "u", "x", "costs", "certificate"] {
        assert!(o.get(k).is_some(), "missing {k}");
    }
    assert_eq!(o["equilibrium"], "feedback");
    let c = &o["certificate"];
    assert_eq!(c["available"], true, "{c}");
    // Every player's best response to the others' laws is its own law (round-off).
    for p in c["players"].as_array().expect("players") {
        let gap = p["gain_gap_rel"].as_f64().expect("gain_gap_rel");
        assert!(gap < 1e-9, "{p}");
    }
    // The open-loop solve of the same game has the same keys (the default equilibrium).
    let ol = json(&["solve-game", GAME, "--json"]);
    assert!(ol.get("H0").is_some() && ol.get("costs").is_some());
}

#[test]
fn stationary_json_has_the_gains_and_the_iteration() {
    let o = json(&[
        "solve-game",
        GAME,
        "--equilibrium",
        "feedback",
        "--stationary",
        "--json",
    ]);
    for k in ["H", "method", "iterations", "residual", "spectral_radius"] {
        assert!(o.get(k).is_some(), "missing {k}");
    }
    let rho = o["spectral_radius"].as_f64().unwrap();
    assert!(rho > 0.0 && rho < 1.0, "{rho}");
    assert!(o["residual"].as_f64().unwrap() < 1e-9);
    assert_eq!(o["H"].as_array().unwrap().len(), 2);
}

#[test]
fn refused_flag_combinations_name_the_flag() {
    for (args, word) in [
        (vec!["solve-game", GAME, "--stationary"], "--stationary"),
        (
            vec!["solve-game", GAME, "--equilibrium", "nash"],
            "--equilibrium",
        ),
    ] {
        let o = xtask(&args);
        assert!(!o.status.success(), "{args:?} succeeded");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(word), "{args:?}: {err}");
    }
}

/// The exported paper game splits for the feedback solver as for the open-loop one, and
/// `--no-decouple` gives the same equilibrium from the dense solve.
#[test]
fn feedback_splits_the_paper_game_and_no_decouple_agrees() {
    let game = "crates/dgame/benches/data/paper_game.json";
    let o = xtask(&["solve-game", game, "--equilibrium", "feedback"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains(
            "decouples into 2 independent sub-games: 12 states + 4 inputs, 14 states + 4 inputs"
        ),
        "{text}"
    );
    let split = json(&["solve-game", game, "--equilibrium", "feedback", "--json"]);
    let dense = json(&[
        "solve-game",
        game,
        "--equilibrium",
        "feedback",
        "--no-decouple",
        "--json",
    ]);
    let flat = |v: &serde_json::Value| -> Vec<f64> {
        // Any nesting (per player, rows): every number in order.
        fn walk(v: &serde_json::Value, out: &mut Vec<f64>) {
            match v {
                serde_json::Value::Array(a) => a.iter().for_each(|x| walk(x, out)),
                x => out.push(x.as_f64().expect("a number")),
            }
        }
        let mut out = Vec::new();
        walk(&v["H0"], &mut out);
        out
    };
    let (a, b) = (flat(&split), flat(&dense));
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let diff = a
        .iter()
        .zip(&b)
        .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()));
    // The split changes only the order of the additions (dgame's decoupling tests: 0 to 1e-15).
    assert!(
        diff <= 1e-12 * scale,
        "split vs dense H0 differ by {diff:e}"
    );
}

/// The stationary solve splits the paper game too: split and `--no-decouple` (dense) give the same
/// gains, both by Lyapunov iterations.
#[test]
fn stationary_splits_the_paper_game_and_no_decouple_agrees() {
    let game = "crates/dgame/benches/data/paper_game.json";
    let args = [
        "solve-game",
        game,
        "--equilibrium",
        "feedback",
        "--stationary",
        "--json",
    ];
    let split = json(&args);
    let mut dense_args = args.to_vec();
    dense_args.push("--no-decouple");
    let dense = json(&dense_args);
    for v in [&split, &dense] {
        assert_eq!(v["method"], "lyapunov", "{}", v["method"]);
        assert!(v["residual"].as_f64().unwrap() <= 1e-12);
    }
    let flat = |v: &serde_json::Value| -> Vec<f64> {
        let mut out = Vec::new();
        for player in v["H"].as_array().unwrap() {
            for row in player.as_array().unwrap() {
                out.extend(row.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()));
            }
        }
        out
    };
    let (a, b) = (flat(&split), flat(&dense));
    assert_eq!(a.len(), 8 * 26);
    let scale = b.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let diff = a
        .iter()
        .zip(&b)
        .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()));
    // Both stop at a relative residual of 1e-12 of a contraction with rho = 0.989: their distance
    // to the fixed point is below about 1e-12 / (1 - rho^2) = 5e-11, relative.
    assert!(
        diff <= 1e-9 * scale,
        "split vs dense H differ by {diff:e} (scale {scale})"
    );
}
