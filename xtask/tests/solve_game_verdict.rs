//! `cargo xtask solve-game`: the certificate's verdict and exit status (3 when the equilibrium is
//! not verified, e.g. a non-convex game), 1-based players in text and JSON, and the JSON layout
//! that docs/dgame.md shows, checked against the program's real output.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::Output;

mod common;
use common::{repo, xtask};

const GAME: &str = "docs/examples/two_player_game.json";

/// The example game with R_11 = -1: player 1's own problem is not convex.
fn non_convex_game() -> PathBuf {
    let mut g: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(repo().join(GAME)).unwrap()).unwrap();
    g["R"][0][0] = serde_json::json!([[-1.0]]);
    let p = std::env::temp_dir().join(format!("rollnash-nonconvex-{}.json", std::process::id()));
    std::fs::write(&p, g.to_string()).unwrap();
    p
}

fn out(o: &Output) -> String {
    format!(
        "status {:?}\n{}\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[test]
fn a_verified_game_prints_the_verdict_and_exits_0() {
    for eq in ["open-loop", "feedback"] {
        let o = xtask(&["solve-game", GAME, "--equilibrium", eq]);
        assert_eq!(o.status.code(), Some(0), "{}", out(&o));
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(
            text.contains("Nash equilibrium: verified (gap ") && text.contains("<= tol 1e-8)"),
            "{text}"
        );
        let j = xtask(&["solve-game", GAME, "--equilibrium", eq, "--json"]);
        assert_eq!(j.status.code(), Some(0), "{}", out(&j));
        let v: serde_json::Value = serde_json::from_slice(&j.stdout).unwrap();
        let cert = if eq == "open-loop" {
            &v["diagnostics"]["certificate"]
        } else {
            &v["certificate"]
        };
        assert_eq!(cert["verified"], true, "{cert}");
        // The CLI's default (given to clap as text) is dgame's.
        assert_eq!(
            cert["tolerance"],
            dgame::DEFAULT_CERTIFICATE_TOLERANCE,
            "{cert}"
        );
        assert!(cert["gap"].as_f64().unwrap() <= 1e-8, "{cert}");
        // Players 1..P, as in the text ("certificate player 1: ...").
        let players: Vec<u64> = cert["players"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p["player"].as_u64().unwrap())
            .collect();
        assert_eq!(players, [1, 2], "{cert}");
    }
    let o = xtask(&["solve-game", GAME]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("certificate player 1:") && text.contains("certificate player 2:"));
}

#[test]
fn a_tolerance_below_the_gap_fails_with_status_3() {
    // A negative gap never occurs (gaps are absolute values), so tol 0 fails unless every gap is
    // exactly 0; the example's are round-off (about 1e-15), not 0.
    let o = xtask(&["solve-game", GAME, "--certificate-tol", "0"]);
    assert_eq!(o.status.code(), Some(3), "{}", out(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("Nash equilibrium: NOT verified (certificate gap "),
        "{text}"
    );
    assert!(String::from_utf8_lossy(&o.stderr).starts_with("flagged: "));
    // A negative or non-finite tolerance is a usage error.
    for bad in ["-1", "nan", "inf"] {
        let o = xtask(&["solve-game", GAME, &format!("--certificate-tol={bad}")]);
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", out(&o));
    }
}

#[test]
fn a_non_convex_game_is_not_verified_and_exits_3() {
    let game = non_convex_game();
    let g = game.to_str().unwrap();
    let o = xtask(&["solve-game", g]);
    assert_eq!(o.status.code(), Some(3), "{}", out(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("Nash equilibrium: NOT verified (certificate unavailable: "),
        "{text}"
    );
    let j = xtask(&["solve-game", g, "--json"]);
    assert_eq!(j.status.code(), Some(3), "{}", out(&j));
    let v: serde_json::Value = serde_json::from_slice(&j.stdout).unwrap();
    let cert = &v["diagnostics"]["certificate"];
    assert_eq!(cert["available"], false, "{cert}");
    assert_eq!(cert["verified"], false, "{cert}");
    assert!(
        cert["reason"].as_str().unwrap().contains("convex"),
        "{cert}"
    );
    let _ = std::fs::remove_file(&game);
}

/// The key structure of a JSON value: objects by key, arrays by their first entry, scalars by
/// type (numbers are one type: the doc's values are examples).
fn shape(v: &serde_json::Value) -> serde_json::Value {
    use serde_json::Value;
    match v {
        Value::Object(m) => Value::Object(m.iter().map(|(k, x)| (k.clone(), shape(x))).collect()),
        Value::Array(a) => Value::Array(a.first().map(shape).into_iter().collect()),
        Value::Number(_) => Value::String("number".into()),
        Value::String(_) => Value::String("string".into()),
        Value::Bool(_) => Value::String("bool".into()),
        Value::Null => Value::String("null".into()),
    }
}

/// The fenced ```json blocks of docs/dgame.md that follow a `<!-- solve-game: ARGS -->` line,
/// by ARGS.
fn doc_blocks() -> BTreeMap<String, serde_json::Value> {
    let doc = std::fs::read_to_string(repo().join("docs/dgame.md")).unwrap();
    let mut out = BTreeMap::new();
    let mut lines = doc.lines();
    while let Some(l) = lines.next() {
        let Some(args) = l
            .strip_prefix("<!-- solve-game: ")
            .and_then(|r| r.strip_suffix(" -->"))
        else {
            continue;
        };
        assert_eq!(lines.next(), Some("```json"), "block after {l}");
        let body: Vec<&str> = lines.by_ref().take_while(|l| *l != "```").collect();
        let v: serde_json::Value = serde_json::from_str(&body.join("\n"))
            .unwrap_or_else(|e| panic!("docs/dgame.md block {args}: {e}"));
        out.insert(args.to_string(), v);
    }
    out
}

#[test]
fn docs_dgame_md_shows_the_real_json_layout() {
    let blocks = doc_blocks();
    assert!(blocks.len() >= 3, "{:?}", blocks.keys());
    for (args, doc) in &blocks {
        let argv: Vec<&str> = std::iter::once("solve-game")
            .chain(args.split_whitespace())
            .collect();
        let o = xtask(&argv);
        assert!(
            matches!(o.status.code(), Some(0 | 3)),
            "{args}: {}",
            out(&o)
        );
        let real: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(
            shape(doc),
            shape(&real),
            "docs/dgame.md's block for `solve-game {args}` differs from the real output's layout"
        );
    }
}
