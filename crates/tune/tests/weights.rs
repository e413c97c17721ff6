//! The weight problem on the real closed loop: a weighting known to slacken a cable (LQR,
//! rho_w1 = 10, rho_w2 = 0.1 on scenario 2, docs/tuning.md's sweep) is infeasible with that
//! reason, and an archive holding it keeps it out of the front; the paper's weighting is
//! feasible.

use rollnash_scenarios::config::ControllerKind;
use rollnash_tune::eval::WeightProblem;
use rollnash_tune::search::{Archive, Evaluated, Problem};
use rollnash_tune::spec::TuneSpec;
use std::path::Path;

fn spec() -> TuneSpec {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let text = format!(
        r#"name = "slack"
scenarios = ["{}"]
noise_seeds = [1]
objectives = ["pos_rmse_m", "effort_delta"]
[[parameter]]
name = "rho_w1"
min = 1.0
max = 10.0
[[parameter]]
name = "rho_w2"
min = 0.1
max = 1.0
[search]
population = 4
generations = 1
[quick]
population = 4
generations = 1
"#,
        dir.join("scenarios/paper-scenario2.toml").display()
    );
    TuneSpec::from_toml_str(&text, &dir.join("slack.toml")).unwrap()
}

#[test]
fn a_slack_cable_is_infeasible_and_never_in_the_front() {
    let p = WeightProblem::new(&spec(), ControllerKind::Lqr, None);
    // x = (1, 0): rho_w1 = 10, rho_w2 = 0.1; x = (0, 1): the paper's rho_w1 = rho_w2 = 1.
    let slack = p.evaluate(&[1.0, 0.0]);
    assert!(!slack.feasible);
    let reason = slack.reason.clone().unwrap();
    assert!(reason.contains("slack cable"), "{reason}");
    assert_eq!(slack.objectives, vec![None, None]);
    let paper = p.evaluate(&[0.0, 1.0]);
    assert!(paper.feasible, "{:?}", paper.reason);
    let archive = Archive::preloaded(vec![
        Evaluated {
            x: vec![1.0, 0.0],
            outcome: slack,
        },
        Evaluated {
            x: vec![0.0, 1.0],
            outcome: paper,
        },
    ]);
    assert_eq!(archive.front(), vec![1]);
    println!("infeasible: {reason}");
}
