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

/// [`OutDir::commit`] recording this process's arguments (after the program name) as `command`.
/// An argument that is not UTF-8 (a path the OS allows) is recorded lossily, with U+FFFD in
/// place of each bad byte, and the manifest says so in `command_lossy`.
pub fn commit(dir: OutDir, mut extra: serde_json::Value) -> anyhow::Result<()> {
    let args: Vec<std::ffi::OsString> = std::env::args_os().skip(1).collect();
    let command: Vec<String> = args
        .iter()
        .map(|a| a.to_string_lossy().into_owned())
        .collect();
    if args.iter().any(|a| a.to_str().is_none()) {
        if extra.is_null() {
            extra = serde_json::json!({});
        }
        if let Some(m) = extra.as_object_mut() {
            m.insert(
                "command_lossy".into(),
                "some arguments are not UTF-8: `command` shows U+FFFD in place of their bad bytes"
                    .into(),
            );
        }
    }
    dir.commit(extra, &command)?;
    Ok(())
}
