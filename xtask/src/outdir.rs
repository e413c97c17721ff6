//! The output directories of the subcommands: [`rollnash_outdir`] with this command line's flag
//! (`--out`) and arguments (recorded in manifest.json).

pub use rollnash_outdir::{MANIFEST, OutDir, check_file, write_file};
use std::path::Path;

/// [`OutDir::prepare`] for the directory of `--out` (inputs and planned names of any string
/// type, so that callers need not borrow their lists).
pub fn prepare<P, S>(dir: &Path, inputs: &[P], planned: &[S]) -> anyhow::Result<OutDir>
where
    P: AsRef<Path>,
    S: AsRef<str>,
{
    let inputs: Vec<&Path> = inputs.iter().map(AsRef::as_ref).collect();
    let planned: Vec<&str> = planned.iter().map(AsRef::as_ref).collect();
    Ok(OutDir::prepare("--out", dir, &inputs, &planned)?)
}

/// [`OutDir::commit_os_args`] recording this process's arguments (after the program name).
pub fn commit(dir: OutDir, extra: serde_json::Value) -> anyhow::Result<()> {
    let args: Vec<std::ffi::OsString> = std::env::args_os().skip(1).collect();
    dir.commit_os_args(extra, &args)?;
    Ok(())
}
