//! The files by which a run directory describes itself, beside its trajectory.csv and
//! metrics.json:
//!
//! - `scenario.json` ([`resolved_scenario`]): the scenario as the run used it, every field with a
//!   default written out, the settings in effect that the file leaves to a default (the
//!   execution, the station, the samples), what each absent optional table means, and the
//!   set-up lines that `cargo xtask simulate` printed;
//! - `datapackage.json` ([`data_package`]): a Frictionless Data package descriptor
//!   (<https://specs.frictionlessdata.io/data-package/>, profile `data-package`: its JSON files are
//!   not tables) naming the three files; trajectory.csv is a `tabular-data-resource` with every
//!   column's type, unit and meaning (Table Schema fields; `unit` is an added property, allowed by
//!   the specification), which the Frictionless validator (`frictionless validate
//!   DIR/datapackage.json`) accepts.
//!
//! Units: SI throughout; angles in radians and angular rates in rad/s (the metrics' `_deg` keys are
//! the only degrees of a run directory).

use crate::config::Scenario;
use crate::output::{Extras, trajectory_columns};

/// The names of the two description files, in the order above.
pub const DESCRIPTION_FILES: [&str; 2] = ["scenario.json", "datapackage.json"];

/// A coordinate's unit and meaning from its name in `rollnash_model::FleetLayout::coord_names`
/// (`x1`, `phi2`, `alpha3`, ...), or `None` for another name.
fn coordinate(name: &str) -> Option<(&'static str, String)> {
    let split = name.find(|c: char| c.is_ascii_digit())?;
    let (base, drone) = name.split_at(split);
    let drone: usize = drone.parse().ok()?;
    Some(match base {
        "x" | "y" | "z" if drone == 1 => {
            ("m", format!("Drone 1's position {base} in the world frame"))
        }
        "phi" => ("rad", format!("Drone {drone}'s roll angle (Z-Y-X Euler)")),
        "theta" => ("rad", format!("Drone {drone}'s pitch angle (Z-Y-X Euler)")),
        "psi" => ("rad", format!("Drone {drone}'s yaw angle (Z-Y-X Euler)")),
        "alpha" => (
            "rad",
            format!("cable {drone}'s azimuth angle alpha_{drone}"),
        ),
        "beta" => (
            "rad",
            format!("cable {drone}'s elevation angle beta_{drone}"),
        ),
        _ => return None,
    })
}

/// A state's unit and meaning: a coordinate or its rate `d<coordinate>`.
fn state(name: &str) -> Option<(&'static str, String)> {
    if let Some(c) = coordinate(name) {
        return Some(c);
    }
    let (unit, what) = coordinate(name.strip_prefix('d')?)?;
    let unit = if unit == "m" { "m/s" } else { "rad/s" };
    Some((unit, format!("rate of change of {what}")))
}

/// An input's unit and meaning (`Fz1`, `Mx2`, ...).
fn input(name: &str) -> Option<(&'static str, String)> {
    let split = name.find(|c: char| c.is_ascii_digit())?;
    let (base, drone) = name.split_at(split);
    let drone: usize = drone.parse().ok()?;
    Some(match base {
        "Fz" => ("N", format!("Drone {drone}'s total thrust")),
        "Mx" | "My" | "Mz" => (
            "N m",
            format!("Drone {drone}'s body moment about its {} axis", &base[1..]),
        ),
        _ => return None,
    })
}

/// The unit and meaning of a trajectory.csv column (see
/// [`crate::output::trajectory_columns`]); `None` for a name that is none of its columns.
pub fn column_meaning(name: &str) -> Option<(&'static str, String)> {
    if name == "t" {
        return Some(("s", "time of the sample, t_j = j / f_s".to_string()));
    }
    if let Some(s) = name.strip_prefix("ref_") {
        let (unit, what) = state(s)?;
        return Some((unit, format!("reference of {what}")));
    }
    if let Some(s) = name.strip_prefix("est_") {
        let (unit, what) = state(s)?;
        return Some((
            unit,
            format!("{what} as the controllers received it (sensors and estimator)"),
        ));
    }
    if let Some(s) = name.strip_prefix("cmd_") {
        let (unit, what) = input(s)?;
        return Some((
            unit,
            format!("{what} as commanded, before the actuator limits"),
        ));
    }
    if let Some(a) = name.strip_prefix("wind_") {
        return matches!(a, "x" | "y" | "z")
            .then(|| ("m/s", format!("wind velocity along the world {a} axis")));
    }
    if let Some(rest) = name.strip_prefix("Fd") {
        let (body, axis) = rest.split_once('_')?;
        let body = match body {
            "P" => "the payload".to_string(),
            b => format!("Drone {}", b.strip_prefix('Q')?.parse::<usize>().ok()?),
        };
        return Some((
            "N",
            format!("aerodynamic drag on {body} along the world {axis} axis"),
        ));
    }
    if let Some(a) = name.strip_suffix('P')
        && matches!(a, "Fx" | "Fy" | "Fz")
    {
        let axis = &a[1..];
        return Some((
            "N",
            format!("disturbance force on the payload along the world {axis} axis"),
        ));
    }
    if let Some(axis) = name
        .strip_suffix('P')
        .filter(|a| matches!(*a, "x" | "y" | "z"))
    {
        return Some(("m", format!("payload position {axis} in the world frame")));
    }
    if let Some(j) = name.strip_prefix('T').and_then(|j| j.parse::<usize>().ok()) {
        return Some(("N", format!("tension of cable {j} (<= 0: slack)")));
    }
    if let Some((axis, j)) = name
        .split_once('Q')
        .filter(|(a, _)| matches!(*a, "x" | "y" | "z"))
    {
        let j: usize = j.parse().ok()?;
        return Some((
            "m",
            format!("Drone {j}'s position {axis} in the world frame"),
        ));
    }
    if let Some(m) = input(name) {
        return Some(m);
    }
    state(name)
}

/// A data package name: lowercase, `[a-z0-9._-]` (the specification's pattern), other characters
/// as `-`.
fn package_name(s: &str) -> String {
    s.chars()
        .map(|c| {
            let c = c.to_ascii_lowercase();
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-') {
                c
            } else {
                '-'
            }
        })
        .collect()
}

/// The datapackage.json of a run of `scenario` with `controller` and `drones` drones whose
/// trajectory.csv has the column groups `extras`.
pub fn data_package(
    scenario: &str,
    controller: &str,
    drones: usize,
    extras: Extras,
) -> serde_json::Value {
    let fields: Vec<serde_json::Value> = trajectory_columns(drones, extras)
        .iter()
        .map(|name| {
            let (unit, description) = column_meaning(name)
                .unwrap_or(("", "see docs/scenarios.md, \"Outputs\"".to_string()));
            serde_json::json!({
                "name": name,
                "type": "number",
                "unit": unit,
                "description": description,
            })
        })
        .collect();
    serde_json::json!({
        "profile": "data-package",
        "name": package_name(&format!("{scenario}-{controller}")),
        "title": format!("rollnash run: {scenario} with {controller} ({drones} drones)"),
        "description": "One closed-loop run of rollnash (cargo xtask simulate): the sampled \
            trajectory, its metrics and the scenario as run. SI units; angles in radians.",
        "resources": [
            {
                "name": "trajectory",
                "path": crate::output::OUTPUT_FILES[0],
                "profile": "tabular-data-resource",
                "format": "csv",
                "mediatype": "text/csv",
                "encoding": "utf-8",
                "dialect": {"delimiter": ",", "header": true},
                "schema": {"fields": fields},
            },
            {
                "name": "metrics",
                "path": crate::output::OUTPUT_FILES[1],
                "format": "json",
                "mediatype": "application/json",
                "description": "the run's metrics (Table 2's keys; the _deg keys in degrees) and \
                    flags (docs/scenarios.md)",
            },
            {
                "name": "scenario",
                "path": DESCRIPTION_FILES[0],
                "format": "json",
                "mediatype": "application/json",
                "description": "the scenario as run, every default filled in",
            },
        ],
    })
}

/// What each absent optional table of `s` means (only the absent ones).
fn absent_tables(s: &Scenario) -> serde_json::Map<String, serde_json::Value> {
    let mut m = serde_json::Map::new();
    let mut absent = |present: bool, table: &str, meaning: &str| {
        if !present {
            m.insert(table.into(), meaning.into());
        }
    };
    absent(
        s.communication.is_some(),
        "communication",
        "ideal: no delay, no loss",
    );
    absent(
        s.sensors.is_some(),
        "sensors",
        "the controllers see the true state",
    );
    absent(
        s.actuators.is_some(),
        "actuators",
        "no thrust or moment limits",
    );
    absent(s.wind.is_some(), "wind", "still air, no drag");
    absent(s.plant.is_some(), "plant", "the plant is the design");
    absent(
        s.schedule.is_some(),
        "schedule",
        "nothing changes along the run",
    );
    m
}

/// The scenario.json of a run of `s`: `scenario` (the scenario as run, serialized with every
/// field that has a default), `in_effect` (the execution and station with whether they are the
/// defaults, f_s and the samples M, the drones N), `absent_tables` (what each absent optional
/// table means) and `said` (`said`'s lines: what was printed before the run, with its delay
/// warning if any).
pub fn resolved_scenario(s: &Scenario, said: &crate::setup::Said) -> serde_json::Value {
    let c = &s.controller;
    let said = said.lines();
    serde_json::json!({
        "scenario": s,
        "in_effect": {
            "controller": c.output_name(),
            "execution": c.execution().name(),
            "execution_is_default": c.execution.is_none(),
            "station": c.station.name(),
            "f_s_hz": s.f_s(),
            "samples": s.samples(),
            "drones": crate::fleet_scenario::fleet_drones(s).unwrap_or(2),
        },
        "absent_tables": absent_tables(s),
        "said": said,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every column of every layout has a unit and a meaning, for two and four drones with every
    /// optional group; a few are checked word for word.
    #[test]
    fn every_trajectory_column_has_a_unit_and_a_meaning() {
        let all = Extras {
            estimate: true,
            command: true,
            wind: true,
        };
        for drones in [2, 4] {
            for name in trajectory_columns(drones, all) {
                let (unit, what) = column_meaning(&name).unwrap_or_else(|| panic!("{name}"));
                assert!(!unit.is_empty() && !what.is_empty(), "{name}");
            }
        }
        let m = |n: &str| column_meaning(n).unwrap();
        assert_eq!(m("t").0, "s");
        assert_eq!(
            m("phi2"),
            ("rad", "Drone 2's roll angle (Z-Y-X Euler)".into())
        );
        assert_eq!(m("dbeta1").0, "rad/s");
        assert_eq!(m("dx1").0, "m/s");
        assert_eq!(
            m("Mz3"),
            ("N m", "Drone 3's body moment about its z axis".into())
        );
        assert_eq!(m("FyP").0, "N");
        assert_eq!(
            m("yP"),
            ("m", "payload position y in the world frame".into())
        );
        assert_eq!(
            m("zQ4"),
            ("m", "Drone 4's position z in the world frame".into())
        );
        assert_eq!(m("T2"), ("N", "tension of cable 2 (<= 0: slack)".into()));
        assert!(m("ref_psi1").1.starts_with("reference of Drone 1's yaw"));
        assert_eq!(m("cmd_Fz2").0, "N");
        assert_eq!(m("FdQ3_x").0, "N");
        assert_eq!(column_meaning("nonsense"), None);
        assert_eq!(column_meaning("x2"), None);
    }

    /// The descriptor is a tabular data package whose trajectory schema lists the CSV's header in
    /// order, and the resolved scenario says the defaults in effect.
    #[test]
    fn the_descriptor_lists_the_header_and_the_scenario_its_defaults() {
        let p = data_package("Paper scenario 1", "lqr", 2, Extras::default());
        assert_eq!(p["profile"], "data-package");
        assert_eq!(p["name"], "paper-scenario-1-lqr");
        let fields = p["resources"][0]["schema"]["fields"].as_array().unwrap();
        let names: Vec<&str> = fields.iter().map(|f| f["name"].as_str().unwrap()).collect();
        assert_eq!(names, trajectory_columns(2, Extras::default()));
        assert_eq!(p["resources"][0]["path"], "trajectory.csv");
        let mut s = crate::paper_scenario1();
        s.controller.kind = crate::config::ControllerKind::Lqr;
        let r = resolved_scenario(&s, &crate::setup::Said::of(&s));
        assert_eq!(r["in_effect"]["execution"], "central");
        assert_eq!(r["in_effect"]["execution_is_default"], true);
        assert_eq!(r["in_effect"]["samples"], 400);
        assert_eq!(
            r["absent_tables"]["communication"],
            "ideal: no delay, no loss"
        );
        assert_eq!(r["scenario"]["name"], "paper-scenario1");
        assert!(r["said"][0].as_str().unwrap().starts_with("set-up: "));
        // Read back, the scenario is the one run.
        let back: Scenario = serde_json::from_value(r["scenario"].clone()).unwrap();
        assert_eq!(back, s);
    }
}
