//! Unit tests of the spec: expansion order, de-duplication, shards, messages, filters.

use super::*;
use rollnash_scenarios::ControllerChoice;

const SMALL: &str = r#"
name = "t"
[[block]]
name = "a"
controller = ["nash", "lqr"]
rho_w1 = [1, 2.5]
seed = { from = 1, to = 3 }
[[block]]
name = "b"
controller = ["nash"]
alpha_f_deg = [0, 90]
seed = [1, 2]
"#;

/// `summary.ratio` names two different controllers that the matrix runs; the error names the
/// spec, the field and the controllers the blocks run.
#[test]
fn ratio_names_two_controllers_the_matrix_runs() {
    let spec = |summary: &str, blocks: &str| {
        Spec::from_toml_str(
            &format!("name = \"t\"\n{summary}{blocks}"),
            "validation/r.toml",
        )
    };
    let two = "[[block]]\nname = \"a\"\ncontroller = [\"nash\", \"lqr\"]\n";
    // Given and both run; the controllers of several blocks count together.
    assert!(spec("[summary]\nratio = [\"lqr\", \"nash\"]\n", two).is_ok());
    let split =
        "[[block]]\nname = \"a\"\ncontroller = [\"nash_feedback\"]\n[[block]]\nname = \"b\"\n";
    let s = spec("[summary]\nratio = [\"nash_feedback\", \"nash\"]\n", split).unwrap();
    assert_eq!(
        s.controllers_run(),
        [ControllerChoice::NASH, ControllerChoice::NASH_FEEDBACK]
    );
    // The default ratio is not checked: a one-controller matrix needs no [summary].
    let lqr_only = "[[block]]\nname = \"a\"\ncontroller = [\"lqr\"]\n";
    assert!(spec("", lqr_only).is_ok());
    assert!(spec("[summary]\nbootstrap_resamples = 500\n", lqr_only).is_ok());
    // A controller no block runs: the numerator, then the denominator (the nominal controller
    // of a block without a list is what it runs).
    for (summary, blocks, named, runs) in [
        (
            "[summary]\nratio = [\"nash_feedback\", \"lqr\"]\n",
            two,
            "numerator `nash_feedback`",
            "`nash`, `lqr`",
        ),
        (
            "[summary]\nratio = [\"nash\", \"lqr\"]\n",
            "[[block]]\nname = \"a\"\n",
            "denominator `lqr`",
            "its blocks run `nash`)",
        ),
        (
            "[summary]\nratio = [\"nash\", \"lqr\"]\n",
            "[nominal]\ncontroller = \"lqr\"\n[[block]]\nname = \"a\"\ncontroller = [\"nash_feedback\", \"lqr\"]\n",
            "numerator `nash`",
            "`lqr`, `nash_feedback`",
        ),
    ] {
        let e = spec(summary, blocks).unwrap_err().to_string();
        assert!(
            e.starts_with("spec validation/r.toml: `summary.ratio`: ")
                && e.contains(named)
                && e.contains("the matrix does not run")
                && e.contains(runs),
            "{e}"
        );
    }
    // The same controller twice.
    let e = spec("[summary]\nratio = [\"lqr\", \"lqr\"]\n", two)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("spec validation/r.toml: `summary.ratio`: ")
            && e.contains("both `lqr`")
            && e.contains("must differ")
            && e.contains("the matrix runs `nash`, `lqr`"),
        "{e}"
    );
}

#[test]
fn expansion_order_dedup_and_ids() {
    let spec = Spec::from_toml_str(SMALL, "t").unwrap();
    let runs = spec.expand();
    // block a: 2 x 2 x 3 = 12; block b: 2 x 2 = 4 of which (nash, alpha 0, seeds 1, 2) already in a.
    assert_eq!(runs.len(), 12 + 2);
    for (i, r) in runs.iter().enumerate() {
        assert_eq!(r.id, i);
        assert_eq!(r.key, r.config.key());
    }
    // seed fastest, then rho_w1, then controller.
    assert_eq!(runs[0].config.seed, 1);
    assert_eq!(runs[1].config.seed, 2);
    assert_eq!(runs[3].config.rho_w1, 2.5);
    assert_eq!(runs[6].config.controller, ControllerChoice::Lqr);
    assert_eq!(runs[0].blocks, vec!["a".to_string(), "b".to_string()]);
    assert_eq!(runs[2].blocks, vec!["a".to_string()]); // seed 3 is not in block b
    assert_eq!(runs[12].config.alpha_f_deg, 90.0);
    assert_eq!(runs[12].blocks, vec!["b".to_string()]);
    // Deterministic: the same text expands to the same list.
    assert_eq!(runs, Spec::from_toml_str(SMALL, "t").unwrap().expand());
    assert_eq!(
        spec.varied_axes("a"),
        vec![Axis::Controller, Axis::RhoW1, Axis::Seed]
    );
}

#[test]
fn shards_partition_the_run_list() {
    let runs = Spec::from_toml_str(SMALL, "t").unwrap().expand();
    for n in 1..=5 {
        let mut seen = vec![0; runs.len()];
        for k in 1..=n {
            let sh = Shard { k, n };
            for r in runs.iter().filter(|r| sh.contains(r.id)) {
                seen[r.id] += 1;
            }
        }
        assert!(seen.iter().all(|&c| c == 1), "n = {n}: {seen:?}");
    }
    assert_eq!(Shard::parse("2/3").unwrap(), Shard { k: 2, n: 3 });
    for bad in ["0/3", "4/3", "1/0", "x/2", "3", "1/-2", ""] {
        assert!(Shard::parse(bad).is_err(), "{bad} accepted");
    }
}

fn err(text: &str) -> String {
    match Spec::from_toml_str(text, "t") {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_specs_name_the_axis_and_value() {
    let e = err("name = \"t\"\n[[block]]\nname = \"a\"\nrho_w3 = [1]\n");
    assert!(e.contains("rho_w3"), "{e}");
    let e = err("name = \"t\"\n[[block]]\nname = \"a\"\nrho_w1 = []\n");
    assert!(
        e.contains("rho_w1") && e.contains("empty") && e.contains("\"a\""),
        "{e}"
    );
    let e = err("name = \"t\"\n[[block]]\nname = \"m\"\npayload_mass_factor = [1, -0.5]\n");
    assert!(
        e.contains("payload_mass_factor") && e.contains("-0.5") && e.contains("> 0"),
        "{e}"
    );
    let e = err("name = \"t\"\n[[block]]\nname = \"m\"\ncable_length_factor = [0]\n");
    assert!(
        e.contains("cable_length_factor") && e.contains("> 0"),
        "{e}"
    );
    let e = err("name = \"t\"\n[[block]]\nname = \"a\"\ncontroller = [\"pid\"]\n");
    assert!(e.contains("controller") && e.contains("pid"), "{e}");
    let e = err("name = \"t\"\n[[block]]\nname = \"a\"\nscenario = [\"paper-scenario3\"]\n");
    assert!(
        e.contains("paper-scenario3") && e.contains("paper-scenario1"),
        "{e}"
    );
    let e = err("name = \"t\"\n[[block]]\nname = \"a\"\nseed = { from = 5, to = 1 }\n");
    assert!(e.contains("seed") && e.contains("empty"), "{e}");
    let e = err("name = \"t\"\n[[block]]\nname = \"a\"\ndisturbance_n = [0.5, 0.5]\n");
    assert!(e.contains("twice"), "{e}");
    let e = err("name = \"t\"\n[[block]]\nname = \"a\"\ndisturbance_n = [-1]\n");
    assert!(e.contains("disturbance_n"), "{e}");
    let e = err("name = \"t\"\n");
    assert!(e.contains("block"), "{e}");
    let e = err("name = \"t\"\n[[block]]\nname = \"a\"\n[[block]]\nname = \"a\"\n");
    assert!(e.contains("twice"), "{e}");
    let e = err("name = \"t\"\n[nominal]\nrho_w1 = 0\n[[block]]\nname = \"a\"\n");
    assert!(e.contains("nominal") && e.contains("rho_w1"), "{e}");
    let e = err(
        "name = \"t\"\n[[block]]\nname = \"a\"\n[[criterion]]\nname = \"c\"\nrequire = [\"stable\"]\nblocks = [\"zz\"]\n",
    );
    assert!(e.contains("zz"), "{e}");
    let e = err(
        "name = \"t\"\n[[block]]\nname = \"a\"\n[[criterion]]\nname = \"c\"\nrequire = [\"fast\"]\n",
    );
    assert!(e.contains("fast"), "{e}");
    let e = err(
        "name = \"t\"\n[[block]]\nname = \"a\"\n[[criterion]]\nname = \"c\"\nrequire = [\"stable\"]\n[criterion.where]\nmass = [1]\n",
    );
    assert!(e.contains("mass"), "{e}");
    let e = err("name = \"t\"\n[[block]]\nname = \"a\"\nseed = { from = 1, to = 100000000000 }\n");
    assert!(e.contains("more than"), "{e}");
}

#[test]
fn where_filters() {
    let spec = Spec::from_toml_str(SMALL, "t").unwrap();
    let runs = spec.expand();
    let w = Where {
        controller: Some(vec![ControllerChoice::Lqr]),
        seed: Some(SeedAxis::Range { from: 2, to: 3 }),
        ..Where::default()
    };
    let n = runs.iter().filter(|r| w.matches(&r.config)).count();
    assert_eq!(n, 2 * 2); // lqr x rho_w1 {1, 2.5} x seeds {2, 3}
}

#[test]
fn fingerprint_changes_with_the_spec() {
    let a = Spec::from_toml_str(SMALL, "t").unwrap();
    let b = Spec::from_toml_str(&SMALL.replace("2.5", "3"), "t").unwrap();
    assert_ne!(a.fingerprint(), b.fingerprint());
    assert_eq!(a.fingerprint(), a.clone().fingerprint());
}
