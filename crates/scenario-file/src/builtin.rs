//! The paper's two scenarios, built in. They are identical to the shipped files
//! `scenarios/paper-scenario1.toml` and `scenarios/paper-scenario2.toml` (a test parses the files and
//! compares).

use crate::config::{
    Axis, ControllerSpec, DisturbanceSpec, NoiseSpec, ReferenceSpec, Scenario, SquareWaveSpec,
    StartSpec,
};
use rollnash_model::ModelParams;

/// The paper's disturbance: 0.5 N square wave on the payload's y axis, period 4 s, duty 50 %, on from
/// t = 1 s, plus white Gaussian noise sigma 0.1 N with seed 1.
pub fn paper_disturbance() -> DisturbanceSpec {
    DisturbanceSpec::Generated {
        axis: Axis::Y,
        square: Some(SquareWaveSpec {
            amplitude_n: 0.5,
            period_s: 4.0,
            duty: 0.5,
            start_s: 1.0,
        }),
        noise: Some(NoiseSpec {
            sigma_n: 0.1,
            seed: 1,
        }),
    }
}

/// Scenario 1, disturbance rejection: 8 s (M = 400) at rest at trim with Drone 1 at the origin, the
/// reference is the start state, rolling Nash with rho_w1 = rho_w2 = 1.
pub fn paper_scenario1() -> Scenario {
    Scenario {
        drones: None,
        name: "paper-scenario1".to_string(),
        duration_s: 8.0,
        alpha_f_deg: 0.0,
        beta_deg: 45.0,
        rotate_with_formation: true,
        start: StartSpec {
            position_m: [0.0, 0.0, 0.0],
        },
        reference: ReferenceSpec::Hover,
        disturbance: paper_disturbance(),
        controller: ControllerSpec::default(),
        design: ModelParams::default(),
        schedule: None,
        plant: None,
        sensors: None,
        communication: None,
        actuators: None,
        wind: None,
    }
}

/// Scenario 2, star tracking: 30 s (M = 1500), Drone 1 starts at rest at V0 = (0, 1.5, 0) and follows
/// the pentagram (circumradius 1.5 m, one lap in 30 s) under the same disturbance.
pub fn paper_scenario2() -> Scenario {
    Scenario {
        drones: None,
        name: "paper-scenario2".to_string(),
        duration_s: 30.0,
        start: StartSpec {
            position_m: [0.0, 1.5, 0.0],
        },
        reference: ReferenceSpec::Pentagram {
            circumradius_m: 1.5,
            lap_s: 30.0,
        },
        ..paper_scenario1()
    }
}

/// A built-in scenario: its name and the function that builds it.
pub type Builtin = (&'static str, fn() -> Scenario);

/// The built-in scenarios by name, in their order: the one list every tool consults.
pub const BUILTIN: [Builtin; 2] = [
    ("paper-scenario1", paper_scenario1),
    ("paper-scenario2", paper_scenario2),
];

/// The names of the built-in scenarios, in [`BUILTIN`]'s order.
pub const BUILTIN_NAMES: [&str; 2] = [BUILTIN[0].0, BUILTIN[1].0];

/// The built-in scenario called `name`, if there is one.
pub fn builtin(name: &str) -> Option<Scenario> {
    BUILTIN.iter().find(|(n, _)| *n == name).map(|(_, f)| f())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_carries_its_own_name() {
        for (name, make) in BUILTIN {
            assert_eq!(make().name, name);
            assert_eq!(builtin(name).map(|s| s.name), Some(name.to_string()));
        }
        assert_eq!(BUILTIN_NAMES.len(), BUILTIN.len());
        assert!(builtin("paper-scenario3").is_none());
    }
}
