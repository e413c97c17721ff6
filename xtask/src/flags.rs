//! The readers of `--params` shared by several subcommands, so that every subcommand names a bad
//! file the same way (the checks of `--drones`, the weights and angles are
//! `rollnash_scenarios::limits`').

use anyhow::Context;
use rollnash_model::ModelParams;
use std::path::Path;

/// `--drones` checked (2..=16), then the `--params` file read ([`read_params`]), or Table 1.
pub(crate) fn model_params(
    drones: Option<usize>,
    path: Option<&Path>,
) -> anyhow::Result<ModelParams> {
    if let Some(n) = drones {
        rollnash_scenarios::limits::check_drones(n)?;
    }
    path.map_or_else(|| Ok(ModelParams::default()), read_params)
}

/// Reads and validates a `--params` file of either form; the error names the file.
pub(crate) fn read_params(path: &Path) -> anyhow::Result<ModelParams> {
    ModelParams::from_path(path).with_context(|| format!("reading --params {}", path.display()))
}

/// The N-drone parameters of `params` for `--drones` (checked first), naming the file and both
/// numbers when a `drones` array disagrees with the flag.
pub(crate) fn fleet_params(
    params: &ModelParams,
    drones: Option<usize>,
    path: Option<&Path>,
) -> anyhow::Result<rollnash_model::FleetParams> {
    // Only a `drones` array can disagree, and it comes from a file.
    params.fleet(drones).with_context(|| {
        format!(
            "--drones {} disagrees with --params {}",
            drones.unwrap_or_default(),
            path.map_or_else(String::new, |p| p.display().to_string())
        )
    })
}
