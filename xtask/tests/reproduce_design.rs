//! `cargo xtask reproduce-paper --design`: the tuned and Bayesian-optimization designs shipped in
//! scenarios/ run as Table 2 (the tuned one against its golden file), and a design that is not
//! the paper's scenarios with other weights is refused before any run, naming the file and field.

mod common;
use common::{repo, xtask};

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn tuned_design_runs_against_its_golden_file() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    let r = xtask(&[
        "reproduce-paper",
        "--design",
        "tuned",
        "--no-figures",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (so, se) = (text(&r.stdout), text(&r.stderr));
    assert_eq!(r.status.code(), Some(0), "{so}\n{se}");
    assert!(
        so.contains(
            "golden check: all metrics within 1e-6 relative of tests/golden/table2-tuned.json"
        ),
        "{so}"
    );
    let t: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("table2.json")).unwrap()).unwrap();
    assert_eq!(t["design"], "tuned");
    assert!(
        t["produced_by"]
            .as_str()
            .unwrap()
            .contains("tuned-nash-paper-scenario2.toml")
    );
}

#[test]
fn a_prefix_runs_the_bayes_designs_without_a_golden_check() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    let prefix = repo().join("scenarios").join("bayes");
    let r = xtask(&[
        "reproduce-paper",
        "--design",
        prefix.to_str().unwrap(),
        "--mode",
        "cached",
        "--no-figures",
        "--out",
        out.to_str().unwrap(),
    ]);
    let so = text(&r.stdout);
    assert_eq!(r.status.code(), Some(0), "{so}\n{}", text(&r.stderr));
    assert!(
        so.contains("golden check: not run (no golden file for --design"),
        "{so}"
    );
    assert!(so.contains("bayes-lqr-paper-scenario1.toml"), "{so}");
    // --bless has nothing to rewrite for such a design.
    let r = xtask(&[
        "reproduce-paper",
        "--design",
        prefix.to_str().unwrap(),
        "--bless",
        "--out",
        tmp.path().join("b").to_str().unwrap(),
    ]);
    assert_eq!(r.status.code(), Some(1));
    assert!(
        text(&r.stderr).contains("has no golden file"),
        "{}",
        text(&r.stderr)
    );
    assert!(!tmp.path().join("b").exists());
}

#[test]
fn bad_designs_are_refused_before_any_run() {
    let tmp = tempfile::tempdir().unwrap();
    let src = repo().join("scenarios");
    for c in ["nash", "lqr"] {
        for i in [1, 2] {
            let f = format!("tuned-{c}-paper-scenario{i}.toml");
            std::fs::copy(src.join(&f), tmp.path().join(&f)).unwrap();
        }
    }
    let bad = tmp.path().join("tuned-nash-paper-scenario2.toml");
    let t = std::fs::read_to_string(&bad).unwrap();
    std::fs::write(&bad, t.replacen("sigma_n = 0.1", "sigma_n = 0.2", 1)).unwrap();
    let out = tmp.path().join("r");
    for (design, expect) in [
        (
            tmp.path().display().to_string(),
            "tuned-nash-paper-scenario2.toml: `disturbance.noise.sigma_n` differs from paper-scenario2".to_string(),
        ),
        (
            tmp.path().join("nothing").display().to_string(),
            "nothing-nash-paper-scenario1.toml".to_string(),
        ),
        (
            "/no/such/dir/x".to_string(),
            "is not a directory".to_string(),
        ),
    ] {
        let r = xtask(&[
            "reproduce-paper",
            "--design",
            &design,
            "--out",
            out.to_str().unwrap(),
        ]);
        let se = text(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "{design}: {se}");
        assert!(se.contains("--design") && se.contains(&expect), "{expect}: {se}");
        assert!(!out.exists(), "{design}: nothing may be written");
    }
}
