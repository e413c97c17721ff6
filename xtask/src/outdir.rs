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
    let tmp = tempfile::Builder::new()
        .prefix(".tmp-figures-")
        .tempdir_in(dir)
        .with_context(|| format!("cannot create a temporary directory in {}", dir.display()))?;
    for f in draw(tmp.path())? {
        let name = f.file_name().context("figure without a file name")?;
        let staged = out.stage(name)?;
        std::fs::rename(&f, &staged)
            .with_context(|| format!("cannot move {} to {}", f.display(), staged.display()))?;
    }
    Ok(())
}
