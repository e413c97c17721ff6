//! The axes are declared once (the axis table of `spec/axes.rs`): every axis round-trips its
//! sample value through the spec (a block's list), the run list (one run whose key shows the
//! value), a criterion's `where` (which selects that run and not the nominal one) and the run's
//! scenario (which the value changes), and docs/validate.md names every axis.

use rollnash_validate::{Axis, Spec, backend};
use std::path::{Path, PathBuf};

fn repo_path(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

/// The spec of one block listing `axis` at its sample value, with what the axis needs around it
/// (a station applies to a central controller; a schedule value needs a base scenario with a
/// `[schedule]`), and a criterion whose `where` lists the same value.
fn spec_text(axis: Axis, listed: bool) -> String {
    let mut head = String::from("name = \"axes\"\n");
    let mut block = String::from("[[block]]\nname = \"b\"\n");
    if axis == Axis::Schedule {
        let pickup = repo_path("scenarios/payload-pickup.toml");
        head.push_str(&format!(
            "[scenarios]\npickup = {:?}\n[nominal]\nscenario = \"pickup\"\n",
            pickup.display().to_string()
        ));
    }
    if axis == Axis::Station {
        block.push_str("controller = [\"lqr\"]\n");
    }
    let (name, sample) = (axis.name(), axis.sample());
    if listed {
        block.push_str(&format!("{name} = [{sample}]\n"));
    }
    format!(
        "{head}{block}[[criterion]]\nname = \"c\"\nrequire = [\"completed\"]\n[criterion.where]\n{name} = [{sample}]\n"
    )
}

fn parse(text: &str) -> Spec {
    Spec::from_toml_str(text, "axes.toml").unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// Every row of the table: parse -> key -> `where` -> scenario.
#[test]
fn every_axis_round_trips_its_sample_value() {
    for axis in Axis::ALL {
        let spec = parse(&spec_text(axis, true));
        let nominal = parse(&spec_text(axis, false));
        let (runs, nominal_runs) = (spec.expand(), nominal.expand());
        assert_eq!(runs.len(), 1, "{axis}");
        assert_eq!(nominal_runs.len(), 1, "{axis}");
        let (run, nominal_run) = (&runs[0], &nominal_runs[0]);
        assert!(spec.lists_axis(axis), "{axis}");
        assert!(!nominal.lists_axis(axis), "{axis}");
        assert!(run.config.sets(axis), "{axis}");

        // The key shows the value, which is the sample's, and not the nominal one.
        let value = run.config.get(axis);
        let shown = format!("{axis}={value}");
        assert!(
            format!(",{},", run.key).contains(&format!(",{shown},")),
            "{axis}: {shown} not in {}",
            run.key
        );
        assert_ne!(value, nominal_run.config.get(axis), "{axis}");
        assert_eq!(spec.block_values("b", axis), vec![value.clone()], "{axis}");
        // The criterion's `where` selects the run and not the nominal one.
        let w = &spec.criteria[0].filter;
        assert!(w.matches(&run.config), "{axis}");
        assert!(!w.matches(&nominal_run.config), "{axis}");

        // The value reaches the run's scenario.
        let bases = backend::load_scenarios(&spec).unwrap_or_else(|e| panic!("{axis}: {e}"));
        backend::check_blocks(&spec, &bases).unwrap_or_else(|e| panic!("{axis}: {e}"));
        let s = backend::scenario_for(&spec, &bases, &run.config)
            .unwrap_or_else(|e| panic!("{axis}: {e}"));
        let n = backend::scenario_for(&nominal, &bases, &nominal_run.config)
            .unwrap_or_else(|e| panic!("{axis}: {e}"));
        // `adaptation = "fixed"` is the base scenario's own: the run says so, the scenario is
        // the nominal one.
        if axis == Axis::Adaptation {
            assert_eq!(format!("{s:?}"), format!("{n:?}"), "{axis}");
        } else {
            assert_ne!(format!("{s:?}"), format!("{n:?}"), "{axis}");
        }
    }
}

/// The table and the public constants agree: `Axis::ALL` in expansion order, every name an axis
/// of its own, the practical and real groups in table order.
#[test]
fn the_axis_constants_follow_the_table() {
    for (i, a) in Axis::ALL.into_iter().enumerate() {
        assert_eq!(Axis::from_name(a.name()), Some(a));
        assert!(Axis::ALL[..i].iter().all(|b| b.name() != a.name()));
    }
    assert_eq!(Axis::ALL.last(), Some(&Axis::Seed));
    let position = |a: &Axis| Axis::ALL.iter().position(|b| b == a);
    for group in [&Axis::PRACTICAL[..], &Axis::REALS[..]] {
        let at: Vec<_> = group.iter().map(position).collect();
        assert!(at.windows(2).all(|w| w[0] < w[1]), "{group:?}");
    }
}

/// docs/validate.md names every axis (in backquotes, in its tables of axes).
#[test]
fn the_docs_name_every_axis() {
    let docs = std::fs::read_to_string(repo_path("docs/validate.md")).unwrap();
    for a in Axis::ALL {
        let named = format!("`{}`", a.name());
        assert!(
            docs.lines()
                .any(|l| l.starts_with("| ") && l.contains(&named)),
            "docs/validate.md has no table row naming {named}"
        );
    }
}

/// The positions of `"key":` in `json`, in the order of `keys` (None for a key it lacks).
fn key_positions(json: &str, keys: &[&str]) -> Vec<Option<usize>> {
    keys.iter()
        .map(|k| json.find(&format!("\"{k}\":")))
        .collect()
}

/// The serde fields of a block, a `where` and a run's configuration are the axes in table order
/// (the spec's fingerprint and runs.jsonl depend on that order; `declare_axes!` generates the
/// fields from the table's rows, so this guards the macro), and `[nominal]`'s fields keep their
/// own order (`seed` after `disturbance_n`, as the fingerprints of existing specs have it).
#[test]
fn serde_fields_are_in_table_order() {
    use rollnash_validate::spec::{Block, Nominal, Where};
    let names: Vec<&str> = Axis::ALL.iter().map(|a| a.name()).collect();
    let in_order = |json: &str, keys: &[&str]| {
        let at = key_positions(json, keys);
        assert!(at.iter().all(Option::is_some), "{json}");
        assert!(
            at.windows(2).all(|w| w[0] < w[1]),
            "{keys:?} not in order in {json}"
        );
    };
    let lists: String = Axis::ALL
        .iter()
        .map(|a| format!("{} = [{}]\n", a.name(), a.sample()))
        .collect();
    let block: Block = toml::from_str(&format!("name = \"b\"\n{lists}")).unwrap();
    let mut with_name = vec!["name"];
    with_name.extend(&names);
    in_order(&serde_json::to_string(&block).unwrap(), &with_name);
    let filter: Where = toml::from_str(&lists).unwrap();
    in_order(&serde_json::to_string(&filter).unwrap(), &names);
    // A configuration with every axis at its sample value (each taken from a one-axis matrix).
    let mut config = rollnash_validate::RunConfig::default();
    for axis in Axis::ALL {
        let run = parse(&spec_text(axis, true)).expand().swap_remove(0);
        config.set_value(axis, run.config.get(axis));
    }
    in_order(&serde_json::to_string(&config).unwrap(), &names);
    in_order(
        &serde_json::to_string(&Nominal::default()).unwrap(),
        &[
            "controller",
            "scenario",
            "rho_w1",
            "rho_w2",
            "alpha_f_deg",
            "disturbance_n",
            "seed",
            "payload_mass_factor",
            "cable_length_factor",
        ],
    );
}
