//! Checks and readers shared by several subcommands' flags (`--drones`, `--params`, the rho and
//! angle flags), so that every subcommand names a bad value the same way.

use anyhow::Context;
use rollnash_model::ModelParams;
use std::path::Path;

/// Checks `--drones N` against 2..=[`rollnash_model::MAX_DRONES`].
pub(crate) fn check_drones(n: usize) -> anyhow::Result<()> {
    if !(2..=rollnash_model::MAX_DRONES).contains(&n) {
        anyhow::bail!(
            "--drones = {n}: must be in 2..={} (rollnash_model::MAX_DRONES)",
            rollnash_model::MAX_DRONES
        );
    }
    Ok(())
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

/// Checks a weight given on the command line (`--rho-w1`, `--rho-w2`, also used by `simulate`):
/// the error names the flag, not the scenario field it overrides.
pub(crate) fn check_rho(flag: &str, v: f64) -> anyhow::Result<()> {
    use rollnash_scenarios::limits::{WEIGHT_FACTOR_MAX, WEIGHT_FACTOR_MIN};
    if v.is_finite() && (WEIGHT_FACTOR_MIN..=WEIGHT_FACTOR_MAX).contains(&v) {
        Ok(())
    } else {
        use rollnash_model::fmt_num;
        anyhow::bail!(
            "{flag} = {}: must be in [{}, {}] (it scales a control weight R_ii; WEIGHT_FACTOR_MIN, WEIGHT_FACTOR_MAX)",
            fmt_num(v),
            fmt_num(WEIGHT_FACTOR_MIN),
            fmt_num(WEIGHT_FACTOR_MAX)
        )
    }
}

/// Checks an angle given on the command line (degrees): finite.
pub(crate) fn check_finite_flag(flag: &str, v: f64) -> anyhow::Result<()> {
    if v.is_finite() {
        Ok(())
    } else {
        anyhow::bail!("{flag} = {}: must be finite", rollnash_model::fmt_num(v))
    }
}
