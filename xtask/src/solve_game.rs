//! `cargo xtask solve-game` (arrives with its issue; until then it reports that it is not available).

/// Arguments (none yet).
#[derive(clap::Args)]
pub struct Args {}

/// Runs the subcommand.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`cargo xtask solve-game` is not available in this build yet")
}
