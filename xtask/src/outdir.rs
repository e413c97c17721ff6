//! The output directories of the subcommands: [`rollnash_outdir`] with this command line's flag
//! (`--out`) and arguments (recorded in manifest.json).

pub use rollnash_outdir::{MANIFEST, OutDir, check_file, write_file};
use std::path::Path;

/// [`OutDir::prepare`] for the directory of `--out`.
pub fn prepare(dir: &Path, inputs: &[&Path], planned: &[&str]) -> anyhow::Result<OutDir> {
    Ok(OutDir::prepare("--out", dir, inputs, planned)?)
}

/// [`OutDir::commit`] recording this process's arguments (after the program name) as `command`.
pub fn commit(dir: OutDir, extra: serde_json::Value) -> anyhow::Result<()> {
    let command: Vec<String> = std::env::args().skip(1).collect();
    dir.commit(extra, &command)?;
    Ok(())
}
