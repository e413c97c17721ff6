//! Output discipline shared by every subcommand that writes files (`--out DIR`).
//!
//! - [`OutDir::prepare`] checks the directory before any work: it is created if missing, must be a
//!   writable directory, must not be one of the command's input directories, and none of the files
//!   the command will write may be an existing directory or one of its input files.
//! - Files are written to temporary names in their own directory ([`OutDir::stage`]); nothing
//!   visible changes until [`OutDir::commit`] renames the whole set into place. A command that fails
//!   half-way (or is interrupted) leaves the previous set intact; dropping an uncommitted `OutDir`
//!   removes its temporary files.
//! - [`OutDir::commit`] writes `manifest.json` last: which files this set holds, their sizes, when
//!   and by which command they were written. Files that the previous manifest listed and this set
//!   does not hold are removed, so no stale file from an earlier run stays beside the new ones.

use anyhow::{Context, bail};
use serde_json::{Map, Value, json};
use std::path::{Path, PathBuf};

/// The name of the manifest that [`OutDir::commit`] writes.
pub const MANIFEST: &str = "manifest.json";

struct Staged {
    name: PathBuf,
    tmp: tempfile::TempPath,
}

/// A checked output directory whose files are replaced as a set (module docs).
pub struct OutDir {
    dir: PathBuf,
    inputs: Vec<PathBuf>,
    staged: Vec<Staged>,
}

/// `path` made absolute and, where it exists, canonical (so `a/../b` and links compare equal).
fn resolved(path: &Path) -> PathBuf {
    if let Ok(p) = path.canonicalize() {
        return p;
    }
    match (path.parent(), path.file_name()) {
        (Some(parent), Some(name)) if !parent.as_os_str().is_empty() => resolved(parent).join(name),
        _ => std::env::current_dir()
            .map(|d| d.join(path))
            .unwrap_or_else(|_| path.to_path_buf()),
    }
}

impl OutDir {
    /// Checks and creates the output directory `dir` before any work is done.
    ///
    /// `inputs` are the files and directories the command reads: `dir` may not be one of them,
    /// and no planned output may overwrite one. `planned` are the file names (relative to `dir`,
    /// possibly with sub-directories) the command will write; each must not be an existing
    /// directory.
    pub fn prepare(dir: &Path, inputs: &[&Path], planned: &[&str]) -> anyhow::Result<Self> {
        if dir.as_os_str().is_empty() {
            bail!("--out: the output directory is an empty path");
        }
        if dir.exists() && !dir.is_dir() {
            bail!("--out {}: exists and is not a directory", dir.display());
        }
        let inputs: Vec<PathBuf> = inputs.iter().map(|p| resolved(p)).collect();
        let abs = resolved(dir);
        if let Some(input) = inputs.iter().find(|i| **i == abs) {
            bail!(
                "--out {}: is an input of this command ({}); choose another output directory so the input is not overwritten",
                dir.display(),
                input.display()
            );
        }
        std::fs::create_dir_all(dir)
            .with_context(|| format!("--out {}: cannot create the directory", dir.display()))?;
        // Writable: a probe file in the directory itself, removed at once (dropped).
        tempfile::Builder::new()
            .prefix(".tmp-probe-")
            .tempfile_in(dir)
            .with_context(|| format!("--out {}: the directory is not writable", dir.display()))?;
        let out = Self {
            dir: dir.to_path_buf(),
            inputs,
            staged: Vec::new(),
        };
        for name in planned {
            out.check_target(Path::new(name))?;
        }
        Ok(out)
    }

    fn check_target(&self, name: &Path) -> anyhow::Result<PathBuf> {
        if name.is_absolute()
            || name
                .components()
                .any(|c| !matches!(c, std::path::Component::Normal(_)))
        {
            bail!(
                "output file name {} must be a plain relative path",
                name.display()
            );
        }
        let target = self.dir.join(name);
        if target.is_dir() {
            bail!(
                "--out {}: {} is a directory, where this command writes a file; remove or rename it",
                self.dir.display(),
                target.display()
            );
        }
        let abs = resolved(&target);
        if self.inputs.contains(&abs) {
            bail!(
                "--out {}: writing {} would overwrite an input of this command",
                self.dir.display(),
                target.display()
            );
        }
        // A path component that exists as a file makes the target unreachable.
        let mut p = self.dir.clone();
        for c in name.parent().into_iter().flat_map(|p| p.components()) {
            p.push(c);
            if p.exists() && !p.is_dir() {
                bail!(
                    "--out {}: {} is a file, where this command needs a directory",
                    self.dir.display(),
                    p.display()
                );
            }
        }
        Ok(target)
    }

    /// A temporary path for the output file `name` (relative to the directory): write the file's
    /// content there; [`OutDir::commit`] renames it to `name`. The temporary name keeps `name`'s
    /// extension, so writers that pick a format from it (PNG, SVG) work unchanged.
    pub fn stage(&mut self, name: impl AsRef<Path>) -> anyhow::Result<PathBuf> {
        let name = name.as_ref();
        let target = self.check_target(name)?;
        if self.staged.iter().any(|s| s.name == name) {
            bail!("output file {} staged twice", name.display());
        }
        let parent = target.parent().unwrap_or(&self.dir).to_path_buf();
        std::fs::create_dir_all(&parent)
            .with_context(|| format!("cannot create {}", parent.display()))?;
        let file_name = name
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default();
        let tmp = builder(&format!("-{file_name}"))
            .tempfile_in(&parent)
            .with_context(|| format!("cannot create a temporary file in {}", parent.display()))?
            .into_temp_path();
        let path = tmp.to_path_buf();
        self.staged.push(Staged {
            name: name.to_path_buf(),
            tmp,
        });
        Ok(path)
    }

    /// Stages `name` with `content` written at once.
    pub fn write(
        &mut self,
        name: impl AsRef<Path>,
        content: impl AsRef<[u8]>,
    ) -> anyhow::Result<()> {
        let name = name.as_ref().to_path_buf();
        let path = self.stage(&name)?;
        std::fs::write(&path, content)
            .with_context(|| format!("cannot write {}", self.dir.join(&name).display()))
    }

    /// Renames every staged file into place, writes `manifest.json` (the fields of `extra`, which
    /// must be a JSON object or null, plus `files`, `written_at_unix_s` and `command`) and removes
    /// the files the previous manifest listed that this set does not hold. Returns the files
    /// written, manifest last.
    pub fn commit(mut self, extra: Value) -> anyhow::Result<Vec<PathBuf>> {
        let mut manifest = match extra {
            Value::Object(m) => m,
            Value::Null => Map::new(),
            other => bail!("manifest fields must be a JSON object, not {other}"),
        };
        let previous = previous_files(&self.dir);
        let mut files = Vec::new();
        let mut written = Vec::new();
        let staged = std::mem::take(&mut self.staged);
        for s in staged {
            let target = self.dir.join(&s.name);
            let bytes = std::fs::metadata(&s.tmp).map(|m| m.len()).unwrap_or(0);
            s.tmp
                .persist(&target)
                .with_context(|| format!("cannot move the new {} into place", target.display()))?;
            files.push(json!({"name": path_str(&s.name), "bytes": bytes}));
            written.push(target);
        }
        let names: Vec<String> = files
            .iter()
            .filter_map(|f| f["name"].as_str().map(str::to_string))
            .collect();
        for old in previous {
            if old != MANIFEST && !names.contains(&old) {
                let p = self.dir.join(&old);
                // Only plain files this command wrote before; a missing one is already gone.
                if p.is_file() && self.check_target(Path::new(&old)).is_ok() {
                    std::fs::remove_file(&p)
                        .with_context(|| format!("cannot remove the stale {}", p.display()))?;
                }
            }
        }
        let when = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_secs())
            .unwrap_or(0);
        manifest.insert("files".into(), Value::Array(files));
        manifest.insert("written_at_unix_s".into(), json!(when));
        manifest.insert(
            "command".into(),
            json!(std::env::args().skip(1).collect::<Vec<_>>()),
        );
        let text = serde_json::to_string_pretty(&Value::Object(manifest))? + "\n";
        let tmp = builder("-manifest.json")
            .tempfile_in(&self.dir)
            .with_context(|| format!("cannot write in {}", self.dir.display()))?
            .into_temp_path();
        std::fs::write(&tmp, text)
            .with_context(|| format!("cannot write {}", self.dir.join(MANIFEST).display()))?;
        let target = self.dir.join(MANIFEST);
        tmp.persist(&target)
            .with_context(|| format!("cannot move the new {} into place", target.display()))?;
        written.push(target);
        Ok(written)
    }
}

/// Checks, before any work, that a single output file (a `--export-game FILE`, say) can be
/// written at `path`: not a directory, and its directory exists or can be created.
pub fn check_file(flag: &str, path: &Path) -> anyhow::Result<()> {
    if path.is_dir() {
        bail!("{flag} {}: is a directory, not a file", path.display());
    }
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if parent.exists() && !parent.is_dir() {
        bail!(
            "{flag} {}: {} is not a directory",
            path.display(),
            parent.display()
        );
    }
    std::fs::create_dir_all(parent).with_context(|| {
        format!(
            "{flag} {}: cannot create {}",
            path.display(),
            parent.display()
        )
    })?;
    Ok(())
}

/// Writes one file by a temporary name in its directory and a rename, so a reader never sees
/// it half-written and a failure leaves the previous file intact.
pub fn write_file(path: &Path, content: impl AsRef<[u8]>) -> anyhow::Result<()> {
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let tmp = builder(&format!("-{name}"))
        .tempfile_in(parent)
        .with_context(|| format!("cannot create a temporary file in {}", parent.display()))?
        .into_temp_path();
    std::fs::write(&tmp, content).with_context(|| format!("cannot write {}", path.display()))?;
    tmp.persist(path)
        .with_context(|| format!("cannot move the new {} into place", path.display()))?;
    Ok(())
}

/// Temporary files named `.tmp-XXXXXX<suffix>`, created with the mode of an ordinary new file
/// (0644 before the umask) rather than tempfile's private 0600, since they become the outputs.
fn builder(suffix: &str) -> tempfile::Builder<'_, '_> {
    let mut b = tempfile::Builder::new();
    b.prefix(".tmp-").suffix(suffix);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        b.permissions(std::fs::Permissions::from_mode(0o644));
    }
    b
}

fn path_str(p: &Path) -> String {
    p.components()
        .map(|c| c.as_os_str().to_string_lossy().to_string())
        .collect::<Vec<_>>()
        .join("/")
}

/// The file names the directory's current manifest lists (none if it has no readable manifest).
fn previous_files(dir: &Path) -> Vec<String> {
    let Ok(text) = std::fs::read_to_string(dir.join(MANIFEST)) else {
        return Vec::new();
    };
    let Ok(v) = serde_json::from_str::<Value>(&text) else {
        return Vec::new();
    };
    v["files"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|f| f["name"].as_str().map(str::to_string))
                .collect()
        })
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nothing_changes_until_commit_and_stale_files_go() {
        let d = tempfile::tempdir().unwrap();
        let mut o = OutDir::prepare(d.path(), &[], &["a.txt", "sub/b.csv"]).unwrap();
        o.write("a.txt", "one").unwrap();
        o.write("sub/b.csv", "x\n1\n").unwrap();
        assert!(!d.path().join("a.txt").exists());
        o.commit(json!({"kind": "test"})).unwrap();
        assert_eq!(
            std::fs::read_to_string(d.path().join("a.txt")).unwrap(),
            "one"
        );
        let m: Value =
            serde_json::from_str(&std::fs::read_to_string(d.path().join(MANIFEST)).unwrap())
                .unwrap();
        assert_eq!(m["kind"], "test");
        assert_eq!(m["files"].as_array().unwrap().len(), 2);

        // A second set without sub/b.csv removes it; a failed (dropped) set changes nothing.
        let mut o = OutDir::prepare(d.path(), &[], &[]).unwrap();
        o.write("a.txt", "two").unwrap();
        o.commit(Value::Null).unwrap();
        assert!(!d.path().join("sub/b.csv").exists());
        let mut o = OutDir::prepare(d.path(), &[], &[]).unwrap();
        o.write("a.txt", "three").unwrap();
        drop(o);
        assert_eq!(
            std::fs::read_to_string(d.path().join("a.txt")).unwrap(),
            "two"
        );
        let left: Vec<_> = std::fs::read_dir(d.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
            .filter(|n| n.starts_with(".tmp-"))
            .collect();
        assert!(left.is_empty(), "temporary files left: {left:?}");
    }

    #[test]
    fn unusable_directories_are_refused_before_any_work() {
        let d = tempfile::tempdir().unwrap();
        let file = d.path().join("f");
        std::fs::write(&file, "x").unwrap();
        let e = OutDir::prepare(&file, &[], &[]).err().unwrap().to_string();
        assert!(e.contains("not a directory"), "{e}");
        std::fs::create_dir(d.path().join("table2.json")).unwrap();
        let e = OutDir::prepare(d.path(), &[], &["table2.json"])
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("is a directory"), "{e}");
        let input = d.path().join("in");
        std::fs::create_dir(&input).unwrap();
        let e = OutDir::prepare(&input, &[input.as_path()], &[])
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("is an input"), "{e}");
        let e = OutDir::prepare(d.path(), &[file.as_path()], &["f"])
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("overwrite an input"), "{e}");
    }
}
