//! # rollnash-outdir
//!
//! Output directories that are replaced as a set: what every `cargo xtask` subcommand that writes
//! files (`--out DIR`) does with its directory, as a small library.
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
//! - [`check_file`] and [`write_file`] do the same for a single output file (checked first, then
//!   written by a temporary name and a rename).
//!
//! What it does NOT do: it knows nothing of the files' contents or of any command line. The
//! caller passes the flag that named the directory (for the messages, [`OutDirError`]) and the
//! command line recorded in the manifest; it does not lock the directory against a concurrent
//! writer, and a rename is atomic per file, not for the set (a crash between two renames leaves a
//! mixed set, which the manifest, written last, does not yet describe).
//!
//! ```
//! use rollnash_outdir::{MANIFEST, OutDir};
//!
//! let tmp = tempfile::tempdir()?;
//! let mut out = OutDir::prepare("--out", tmp.path(), &[], &["a.txt"])?;
//! out.write("a.txt", "one\n")?;
//! assert!(!tmp.path().join("a.txt").exists()); // nothing visible before the commit
//! let written = out.commit(serde_json::json!({"kind": "doc"}), &["doc".to_string()])?;
//! assert_eq!(written.last(), Some(&tmp.path().join(MANIFEST)));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![cfg_attr(not(test), warn(unused_crate_dependencies))]

mod error;

pub use error::OutDirError;

use serde_json::{Map, Value, json};
use std::path::{Path, PathBuf};

/// Short for `Result<T, OutDirError>`.
pub type Result<T> = std::result::Result<T, OutDirError>;

/// The name of the manifest that [`OutDir::commit`] writes.
pub const MANIFEST: &str = "manifest.json";

struct Staged {
    name: PathBuf,
    tmp: tempfile::TempPath,
}

/// A checked output directory whose files are replaced as a set (crate docs).
pub struct OutDir {
    dir: PathBuf,
    /// The flag that named the directory, for the messages.
    flag: String,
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
    /// `flag` is the command-line flag that named `dir` (`--out`): the errors begin with it.
    /// `inputs` are the files and directories the command reads: `dir` may not be one of them,
    /// and no planned output may overwrite one. `planned` are the file names (relative to `dir`,
    /// possibly with sub-directories) the command will write; each must not be an existing
    /// directory.
    pub fn prepare(flag: &str, dir: &Path, inputs: &[&Path], planned: &[&str]) -> Result<Self> {
        let flag = flag.to_string();
        if dir.as_os_str().is_empty() {
            return Err(OutDirError::EmptyPath { flag });
        }
        if dir.exists() && !dir.is_dir() {
            let dir = dir.to_path_buf();
            return Err(OutDirError::NotADirectory { flag, dir });
        }
        let inputs: Vec<PathBuf> = inputs.iter().map(|p| resolved(p)).collect();
        let abs = resolved(dir);
        if let Some(input) = inputs.iter().find(|i| **i == abs) {
            let (dir, input) = (dir.to_path_buf(), input.clone());
            return Err(OutDirError::IsAnInput { flag, dir, input });
        }
        if let Err(source) = std::fs::create_dir_all(dir) {
            let dir = dir.to_path_buf();
            return Err(OutDirError::CreateDir { flag, dir, source });
        }
        // Writable: a probe file in the directory itself, removed at once (dropped).
        if let Err(source) = tempfile::Builder::new()
            .prefix(".tmp-probe-")
            .tempfile_in(dir)
        {
            let dir = dir.to_path_buf();
            return Err(OutDirError::NotWritable { flag, dir, source });
        }
        let out = Self {
            dir: dir.to_path_buf(),
            flag,
            inputs,
            staged: Vec::new(),
        };
        for name in planned {
            out.check_target(Path::new(name))?;
        }
        Ok(out)
    }

    /// The directory as given to [`OutDir::prepare`].
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// Checks that the output file `name` (relative to the directory) is not an existing
    /// directory: the check [`OutDir::prepare`] makes of every planned name, for a name known only
    /// after preparing (a merge learns its plots' names from the shards it reads).
    pub fn check_not_directory(&self, name: impl AsRef<Path>) -> Result<()> {
        let target = self.dir.join(name);
        if target.is_dir() {
            return Err(self.target_is_directory(target));
        }
        Ok(())
    }

    fn target_is_directory(&self, target: PathBuf) -> OutDirError {
        OutDirError::TargetIsDirectory {
            flag: self.flag.clone(),
            dir: self.dir.clone(),
            target,
        }
    }

    fn check_target(&self, name: &Path) -> Result<PathBuf> {
        if name.is_absolute()
            || name
                .components()
                .any(|c| !matches!(c, std::path::Component::Normal(_)))
        {
            let name = name.to_path_buf();
            return Err(OutDirError::NotPlainName { name });
        }
        let target = self.dir.join(name);
        if target.is_dir() {
            return Err(self.target_is_directory(target));
        }
        let abs = resolved(&target);
        if self.inputs.contains(&abs) {
            return Err(OutDirError::OverwritesInput {
                flag: self.flag.clone(),
                dir: self.dir.clone(),
                target,
            });
        }
        // A path component that exists as a file makes the target unreachable.
        let mut p = self.dir.clone();
        for c in name.parent().into_iter().flat_map(|p| p.components()) {
            p.push(c);
            if p.exists() && !p.is_dir() {
                return Err(OutDirError::ComponentIsFile {
                    flag: self.flag.clone(),
                    dir: self.dir.clone(),
                    path: p,
                });
            }
        }
        Ok(target)
    }

    /// A temporary path for the output file `name` (relative to the directory): write the file's
    /// content there; [`OutDir::commit`] renames it to `name`. The temporary name keeps `name`'s
    /// extension, so writers that pick a format from it (PNG, SVG) work unchanged.
    pub fn stage(&mut self, name: impl AsRef<Path>) -> Result<PathBuf> {
        let name = name.as_ref();
        let target = self.check_target(name)?;
        if self.staged.iter().any(|s| s.name == name) {
            let name = name.to_path_buf();
            return Err(OutDirError::StagedTwice { name });
        }
        let parent = target.parent().unwrap_or(&self.dir).to_path_buf();
        if let Err(source) = std::fs::create_dir_all(&parent) {
            return Err(OutDirError::CreateSubdir {
                path: parent,
                source,
            });
        }
        let file_name = name
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default();
        let tmp = temp_in(&parent, &file_name)?;
        let path = tmp.to_path_buf();
        self.staged.push(Staged {
            name: name.to_path_buf(),
            tmp,
        });
        Ok(path)
    }

    /// Stages `name` with `content` written at once.
    pub fn write(&mut self, name: impl AsRef<Path>, content: impl AsRef<[u8]>) -> Result<()> {
        let name = name.as_ref().to_path_buf();
        let path = self.stage(&name)?;
        std::fs::write(&path, content).map_err(|source| OutDirError::Write {
            path: self.dir.join(&name),
            source,
        })
    }

    /// Renames every staged file into place, writes `manifest.json` (the fields of `extra`, which
    /// must be a JSON object or null, plus `files`, `written_at_unix_s` and `command`, the
    /// caller's command line) and removes the files the previous manifest listed that this set
    /// does not hold. Returns the files written, manifest last.
    pub fn commit(mut self, extra: Value, command: &[String]) -> Result<Vec<PathBuf>> {
        let mut manifest = match extra {
            Value::Object(m) => m,
            Value::Null => Map::new(),
            other => {
                let value = other.to_string();
                return Err(OutDirError::ManifestFields { value });
            }
        };
        let previous = previous_files(&self.dir);
        let mut files = Vec::new();
        let mut written = Vec::new();
        let staged = std::mem::take(&mut self.staged);
        for s in staged {
            let target = self.dir.join(&s.name);
            let bytes = std::fs::metadata(&s.tmp).map(|m| m.len()).unwrap_or(0);
            persist(s.tmp, &target)?;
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
                if p.is_file()
                    && self.check_target(Path::new(&old)).is_ok()
                    && let Err(source) = std::fs::remove_file(&p)
                {
                    return Err(OutDirError::RemoveStale { path: p, source });
                }
            }
        }
        let when = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_secs())
            .unwrap_or(0);
        manifest.insert("files".into(), Value::Array(files));
        manifest.insert("written_at_unix_s".into(), json!(when));
        manifest.insert("command".into(), json!(command));
        let target = self.dir.join(MANIFEST);
        let text = serde_json::to_string_pretty(&Value::Object(manifest)).map_err(|source| {
            OutDirError::Serialize {
                path: target.clone(),
                source,
            }
        })? + "\n";
        let tmp = match builder("-manifest.json").tempfile_in(&self.dir) {
            Ok(f) => f.into_temp_path(),
            Err(source) => {
                let dir = self.dir.clone();
                return Err(OutDirError::ManifestTemp { dir, source });
            }
        };
        if let Err(source) = std::fs::write(&tmp, text) {
            return Err(OutDirError::Write {
                path: target,
                source,
            });
        }
        persist(tmp, &target)?;
        written.push(target);
        Ok(written)
    }
}

/// Checks, before any work, that a single output file (a `--export-game FILE`, say) can be
/// written at `path`: not a directory, and its directory exists or can be created.
/// `flag` is the command-line flag that named the file, for the messages.
pub fn check_file(flag: &str, path: &Path) -> Result<()> {
    let (flag, file) = (flag.to_string(), path.to_path_buf());
    if path.is_dir() {
        return Err(OutDirError::FileIsDirectory { flag, path: file });
    }
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if parent.exists() && !parent.is_dir() {
        return Err(OutDirError::ParentNotDirectory {
            flag,
            path: file,
            parent: parent.to_path_buf(),
        });
    }
    if let Err(source) = std::fs::create_dir_all(parent) {
        return Err(OutDirError::CreateParent {
            flag,
            path: file,
            parent: parent.to_path_buf(),
            source,
        });
    }
    Ok(())
}

/// Writes one file by a temporary name in its directory and a rename, so a reader never sees
/// it half-written and a failure leaves the previous file intact.
pub fn write_file(path: &Path, content: impl AsRef<[u8]>) -> Result<()> {
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let tmp = temp_in(parent, &name)?;
    if let Err(source) = std::fs::write(&tmp, content) {
        let path = path.to_path_buf();
        return Err(OutDirError::Write { path, source });
    }
    persist(tmp, path)
}

/// A temporary file `.tmp-XXXXXX-<name>` in `dir` (see [`builder`]).
fn temp_in(dir: &Path, name: &str) -> Result<tempfile::TempPath> {
    match builder(&format!("-{name}")).tempfile_in(dir) {
        Ok(f) => Ok(f.into_temp_path()),
        Err(source) => Err(OutDirError::CreateTemp {
            dir: dir.to_path_buf(),
            source,
        }),
    }
}

/// Renames a temporary file to `target` (replacing it).
fn persist(tmp: tempfile::TempPath, target: &Path) -> Result<()> {
    tmp.persist(target).map_err(|source| OutDirError::Persist {
        path: target.to_path_buf(),
        source,
    })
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

    fn cmd() -> Vec<String> {
        vec!["test".into(), "--out".into()]
    }

    #[test]
    fn nothing_changes_until_commit_and_stale_files_go() {
        let d = tempfile::tempdir().unwrap();
        let mut o = OutDir::prepare("--out", d.path(), &[], &["a.txt", "sub/b.csv"]).unwrap();
        o.write("a.txt", "one").unwrap();
        o.write("sub/b.csv", "x\n1\n").unwrap();
        assert!(!d.path().join("a.txt").exists());
        o.commit(json!({"kind": "test"}), &cmd()).unwrap();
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
        let mut o = OutDir::prepare("--out", d.path(), &[], &[]).unwrap();
        o.write("a.txt", "two").unwrap();
        o.commit(Value::Null, &cmd()).unwrap();
        assert!(!d.path().join("sub/b.csv").exists());
        let mut o = OutDir::prepare("--out", d.path(), &[], &[]).unwrap();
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
        let e = OutDir::prepare("--out", &file, &[], &[])
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("not a directory"), "{e}");
        std::fs::create_dir(d.path().join("table2.json")).unwrap();
        let e = OutDir::prepare("--out", d.path(), &[], &["table2.json"])
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("is a directory"), "{e}");
        let input = d.path().join("in");
        std::fs::create_dir(&input).unwrap();
        let e = OutDir::prepare("--out", &input, &[input.as_path()], &[])
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("is an input"), "{e}");
        let e = OutDir::prepare("--out", d.path(), &[file.as_path()], &["f"])
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("overwrite an input"), "{e}");
    }

    #[test]
    fn the_manifest_records_the_command_and_the_messages_name_the_flag() {
        let d = tempfile::tempdir().unwrap();
        let mut o = OutDir::prepare("--dest", d.path(), &[], &[]).unwrap();
        assert_eq!(o.path(), d.path());
        o.write("x.txt", "1").unwrap();
        let e = o.write("x.txt", "2").unwrap_err();
        assert!(matches!(e, OutDirError::StagedTwice { .. }), "{e}");
        let e = o.stage("../escape.txt").unwrap_err();
        assert!(matches!(e, OutDirError::NotPlainName { .. }), "{e}");
        std::fs::create_dir(d.path().join("late")).unwrap();
        let e = o.check_not_directory("late").unwrap_err().to_string();
        assert!(
            e.starts_with("--dest ") && e.contains("late is a directory"),
            "{e}"
        );
        o.check_not_directory("x.txt").unwrap();
        let written = o.commit(Value::Null, &cmd()).unwrap();
        assert_eq!(written.len(), 2);
        let m: Value =
            serde_json::from_str(&std::fs::read_to_string(d.path().join(MANIFEST)).unwrap())
                .unwrap();
        assert_eq!(m["command"], json!(["test", "--out"]));
        assert_eq!(m["files"][0], json!({"name": "x.txt", "bytes": 1}));

        let o = OutDir::prepare("--dest", d.path(), &[], &[]).unwrap();
        let e = o.commit(json!([1]), &cmd()).unwrap_err();
        assert!(matches!(e, OutDirError::ManifestFields { .. }), "{e}");
        let e = OutDir::prepare("--dest", Path::new(""), &[], &[])
            .err()
            .unwrap();
        assert_eq!(
            e.to_string(),
            "--dest: the output directory is an empty path"
        );
        // A sub-directory in the way of a file of the set.
        std::fs::write(d.path().join("sub"), "file").unwrap();
        let e = OutDir::prepare("--dest", d.path(), &[], &["sub/y.csv"])
            .err()
            .unwrap();
        assert!(matches!(e, OutDirError::ComponentIsFile { .. }), "{e}");
    }

    #[test]
    fn single_files_are_checked_then_replaced() {
        let d = tempfile::tempdir().unwrap();
        let e = check_file("--export-game", d.path())
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("--export-game ") && e.ends_with("is a directory, not a file"),
            "{e}"
        );
        let blocker = d.path().join("blocker");
        std::fs::write(&blocker, "x").unwrap();
        let e = check_file("--bless", &blocker.join("g.json")).unwrap_err();
        assert!(matches!(e, OutDirError::ParentNotDirectory { .. }), "{e}");
        let file = d.path().join("new/g.json");
        check_file("--bless", &file).unwrap();
        assert!(d.path().join("new").is_dir());
        write_file(&file, "one").unwrap();
        write_file(&file, "two").unwrap();
        assert_eq!(std::fs::read_to_string(&file).unwrap(), "two");
        let left = std::fs::read_dir(d.path().join("new")).unwrap().count();
        assert_eq!(left, 1, "only the file itself, no temporary file");
        let e = write_file(&blocker.join("g.json"), "x").unwrap_err();
        assert!(matches!(e, OutDirError::CreateTemp { .. }), "{e}");
    }
}
