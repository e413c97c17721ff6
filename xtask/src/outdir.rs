//! The output directories of the subcommands: [`rollnash_outdir`] with this command line's flag
//! (`--out`) and arguments (recorded in manifest.json).

pub use rollnash_outdir::{MANIFEST, OutDir, check_file, write_file};
use std::path::Path;

/// [`OutDir::prepare`] for the directory of `--out`.
pub fn prepare(dir: &Path, inputs: &[&Path], planned: &[&str]) -> anyhow::Result<OutDir> {
    Ok(OutDir::prepare("--out", dir, inputs, planned)?)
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

/// A scratch directory for figures inside the output directory (removed when dropped and on
/// Ctrl-C), its files then staged into the set.
pub fn scratch_dir(dir: &Path) -> anyhow::Result<rollnash_outdir::ScratchDir> {
    Ok(rollnash_outdir::scratch_dir(dir)?)
}

/// Draws figures with `draw` into a private directory beside the outputs in `dir` and joins the
/// files it returns to `out`'s staged set (so that a failed drawing leaves nothing half-written).
pub fn stage_figures<E>(
    out: &mut OutDir,
    dir: &Path,
    draw: impl FnOnce(&Path) -> Result<Vec<std::path::PathBuf>, E>,
) -> anyhow::Result<()>
where
    anyhow::Error: From<E>,
{
    use anyhow::Context as _;
    let tmp = scratch_dir(dir)?;
    for f in draw(tmp.path())? {
        let name = f.file_name().context("figure without a file name")?;
        let staged = out.stage(name)?;
        std::fs::rename(&f, &staged)
            .with_context(|| format!("cannot move {} to {}", f.display(), staged.display()))?;
    }
    Ok(())
}
