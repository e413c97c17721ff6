//! The plots of a validation summary (`rollnash_viz::matrix`): short real runs on the N-drone
//! closed loop with a delay, a loss and a noise scale (the spec of rollnash-validate's
//! tests/robustness.rs), whose line plots are drawn under the names
//! `rollnash_validate::plot_names` plans, with their titles, legends and axis descriptions.

use rollnash_validate::exec::{NoProgress, execute};
use rollnash_validate::{Spec, plot_names, summary};
use rollnash_viz::matrix::{draw_all, plot_files};

/// Scenario 1 cut to 1.5 s (75 samples; the square wave turns on at 1 s): the spec of
/// rollnash-validate's tests/robustness.rs.
const RUN_SPEC: &str = include_str!("../../validate/tests/data/robustness-runs.toml");

#[test]
fn line_plots_are_drawn_under_the_planned_names() {
    let s = Spec::from_toml_str(RUN_SPEC, "t.toml").unwrap_or_else(|e| panic!("{e}"));
    let runs = s.expand();
    let (recs, _) = execute(&s, &runs, &NoProgress).unwrap();
    let sum = summary::summarize(&s, &recs);
    let names = plot_names::file_names(&s);
    let dir = tempfile::tempdir().unwrap();
    let drawn = draw_all(&sum, &s, dir.path()).unwrap();
    let drawn: Vec<String> = drawn
        .iter()
        .filter_map(|p| p.file_name()?.to_str().map(String::from))
        .collect();
    assert!(!drawn.is_empty());
    for d in &drawn {
        assert!(names.contains(d), "{d} drawn but not named");
    }
    let svg = std::fs::read_to_string(dir.path().join("line_delay_paper-scenario1_pos_rmse_m.svg"))
        .unwrap();
    for w in [
        "pos_rmse_m vs delay (paper-scenario1)",
        "nash distributed",
        "lqr central@drone1",
        "lqr distributed",
        "k/n: runs not ok",
        "delay (control samples)",
    ] {
        assert!(svg.contains(w), "`{w}` not in the delay plot");
    }
    // In memory: the same files, the same bytes, named relative to the run directory.
    let files = plot_files(&sum, &s).unwrap();
    let in_memory: Vec<String> = files
        .iter()
        .map(|(name, _)| name.to_string_lossy().into_owned())
        .collect();
    assert_eq!(in_memory, drawn);
    for (name, bytes) in &files {
        assert_eq!(
            bytes,
            &std::fs::read(dir.path().join(name)).unwrap(),
            "{name:?}"
        );
    }
}
