//! The thin layer between the matrix and the scenarios crate: a run's [`Scenario`] from its
//! [`RunConfig`], the key that says which runs share a design, the design itself and one closed-loop
//! run.
//!
//! Designs and runs are the scenarios crate's (`rollnash_scenarios::controllers`): for `cached` Nash
//! (the first-stage gain of the regulation game, exact for the time-invariant design model) and LQR
//! the input is `u = u_eq - K (x - x_ref)`, so one design is an 8x26 gain and `u_eq` shared by every
//! run that uses it.

use crate::spec::{RunConfig, Spec, SpecError};
use rollnash_scenarios::{
    DisturbanceSpec, Scenario, SimOptions, SimResult, SquareWaveSpec, controllers,
};
use serde::Serialize;
use std::collections::BTreeMap;

/// The base scenarios by name, loaded once before any run: the built-ins the spec uses and every
/// entry of `[scenarios]`, used or not (a listed file that is missing or invalid is an error before
/// any run, not only once some block names it).
pub fn load_scenarios(spec: &Spec) -> Result<BTreeMap<String, Scenario>, SpecError> {
    let err = |name: &str, reason: String| SpecError::Scenario {
        origin: String::new(),
        name: name.to_string(),
        reason,
    };
    let mut names = spec.used_scenarios();
    names.extend(spec.scenarios.keys().cloned());
    let mut out = BTreeMap::new();
    for name in names {
        let s = match rollnash_scenarios::builtin::builtin(&name) {
            Some(s) => s,
            None => {
                let other = name.as_str();
                let path = spec.scenario_path(other).ok_or_else(|| {
                    err(other, "not built in and not listed in [scenarios]".into())
                })?;
                Scenario::from_path(&path)
                    .and_then(|s| s.check_files().map(|()| s))
                    .map_err(|e| {
                        err(
                            other,
                            format!(
                                "[scenarios] entry `scenarios.{other}` ({}): {e}",
                                path.display()
                            ),
                        )
                    })?
            }
        };
        if !matches!(s.disturbance, DisturbanceSpec::Generated { .. }) {
            return Err(err(
                &name,
                "the matrix sets the square-wave amplitude and the noise seed, so the \
                 scenario's disturbance must be kind = \"generated\""
                    .into(),
            ));
        }
        out.insert(name, s);
    }
    Ok(out)
}

/// The scenario of one run: the base scenario with the run's axis values applied.
///
/// - controller kind, rho_w1, rho_w2 and the spec's mode into `controller`;
/// - `alpha_f_deg` (the design is linearized at it, the path and disturbance rotate with it);
/// - the square-wave amplitude (a scenario without a square wave gets the conventions' one) and the
///   noise seed (when the scenario has noise);
/// - the plant: the design parameters (or the scenario's plant) with m_P and L_r scaled;
/// - the duration capped at `max_duration_s`.
pub fn scenario_for(
    spec: &Spec,
    bases: &BTreeMap<String, Scenario>,
    c: &RunConfig,
) -> Result<Scenario, String> {
    let mut s = bases
        .get(&c.scenario)
        .ok_or_else(|| format!("scenario `{}` not loaded", c.scenario))?
        .clone();
    s.controller.kind = c.controller.kind();
    s.controller.rho_w1 = c.rho_w1;
    s.controller.rho_w2 = c.rho_w2;
    s.controller.mode = spec.mode;
    s.alpha_f_deg = c.alpha_f_deg;
    if let DisturbanceSpec::Generated { square, noise, .. } = &mut s.disturbance {
        square
            .get_or_insert_with(SquareWaveSpec::default)
            .amplitude_n = c.disturbance_n;
        if let Some(n) = noise {
            n.seed = c.seed;
        }
    }
    if c.payload_mass_factor != 1.0 || c.cable_length_factor != 1.0 {
        s.scale_plant(c.payload_mass_factor, c.cable_length_factor);
    }
    if let Some(d) = spec.max_duration_s {
        s.duration_s = s.duration_s.min(d);
    }
    s.name = c.scenario.clone();
    s.validate().map_err(|e| e.to_string())?;
    Ok(s)
}

/// What determines a design (the scenarios crate's key: controller, weights, mode, horizon,
/// preview, alpha_F, beta, design parameters; not the plant, disturbance or reference).
pub type DesignKey = controllers::DesignKey;

/// A computed design (trim, discrete model, gain), shared read-only by the runs with its key.
pub type Design = controllers::Design;

/// The design key of a scenario.
pub fn design_key(s: &Scenario) -> DesignKey {
    DesignKey::of(s)
}

/// Design-time statistics recorded with every run that uses the design.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct DesignInfo {
    /// Spectral radius of the discrete closed loop A_d - B_ud K of the design model (< 1: the
    /// linearized nominal loop is stable).
    #[serde(deserialize_with = "f64_or_null")]
    pub spectral_radius: f64,
}

/// JSON writes NaN as `null`; read it back as NaN.
fn f64_or_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    use serde::Deserialize;
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// The statistics of a design.
pub fn design_info(d: &Design) -> DesignInfo {
    DesignInfo {
        spectral_radius: d.spectral_radius,
    }
}

/// Computes the design of a scenario (trim, linearization, ZOH, then the Nash first-stage gain or
/// the LQR gain).
pub fn design_for(s: &Scenario) -> Result<Design, String> {
    Design::for_scenario(s).map_err(|e| e.to_string())
}

/// Realizes the scenario (design trim for the reference, plant trim for the start) and runs the
/// closed loop with a fresh controller of the design.
pub fn run(s: &Scenario, d: &Design) -> Result<SimResult, String> {
    controllers::run_with(s, d, &SimOptions::default()).map_err(|e| e.to_string())
}
