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
//! - Nothing is written through what is not a regular file: an output path (the directory, a file
//!   of the set, a single output file) that exists as a symbolic link, a FIFO, a socket or a
//!   device is refused before any work, naming the path and what it is ([`OutDirError`]); it is
//!   neither replaced nor followed.
//! - Interrupted runs leave nothing behind: [`OutDir::prepare`] removes the stale temporary files
//!   of an earlier, killed run that this scheme recognises (`.tmp-XXXXXX-<name>` for a file of the
//!   set or of the manifest, `.tmp-probe-XXXXXX`, `.tmp-figures-XXXXXX`), and
//!   [`remove_temporaries`] removes every temporary file this process has open, for a Ctrl-C
//!   handler that then exits.
//!
//! What it does NOT do: it knows nothing of the files' contents or of any command line. The
//! caller passes the flag that named the directory (for the messages, [`OutDirError`]) and the
//! command line recorded in the manifest (as text, or as the OS gave it,
//! [`OutDir::commit_os_args`]); it does not lock the directory against a concurrent
//! writer (a second command started into the same directory removes the first one's temporary
//! files as stale), and a rename is atomic per file, not for the set (a crash between two renames leaves a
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

/// The temporary files and directories this process has created and not yet renamed into place
/// or removed: what [`remove_temporaries`] removes.
static LIVE: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

fn live() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    // A panic while the lock was held leaves the list itself intact.
    LIVE.lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn track(path: &Path) {
    live().push(path.to_path_buf());
}

fn untrack(path: &Path) {
    let mut l = live();
    if let Some(i) = l.iter().rposition(|p| p == path) {
        l.swap_remove(i);
    }
}

/// Removes every temporary file and directory this process has created through this crate and not
/// yet renamed into place (the staged files of every [`OutDir`], the files of [`write_file`], the
/// directories of [`scratch_dir`]); returns how many it removed.
///
/// For a Ctrl-C (SIGINT) handler that exits at once, so that no destructor runs: after it the
/// output directories hold their previous sets and no `.tmp-*` file. It takes a lock that is held
/// only for list updates, never across IO.
pub fn remove_temporaries() -> usize {
    let paths = std::mem::take(&mut *live());
    let mut removed = 0;
    for p in paths {
        let gone = match std::fs::symlink_metadata(&p) {
            Ok(m) if m.is_dir() => std::fs::remove_dir_all(&p).is_ok(),
            Ok(_) => std::fs::remove_file(&p).is_ok(),
            Err(_) => false,
        };
        removed += usize::from(gone);
    }
    removed
}

/// A temporary file of this crate: removed when dropped, listed for [`remove_temporaries`] while
/// it lives.
struct Temp(Option<tempfile::TempPath>);

impl Temp {
    fn new(tmp: tempfile::TempPath) -> Self {
        track(&tmp);
        Self(Some(tmp))
    }

    fn path(&self) -> &Path {
        self.0.as_deref().unwrap_or(Path::new(""))
    }

    /// Renames the file to `target` (replacing a regular file there).
    fn persist(mut self, target: &Path) -> Result<()> {
        let Some(tmp) = self.0.take() else {
            return Ok(());
        };
        untrack(&tmp);
        tmp.persist(target).map_err(|source| OutDirError::Persist {
            path: target.to_path_buf(),
            source,
        })
    }
}

impl Drop for Temp {
    fn drop(&mut self) {
        if let Some(tmp) = self.0.take() {
            untrack(&tmp);
            drop(tmp); // tempfile removes the file
        }
    }
}

/// A scratch directory `.tmp-figures-XXXXXX` inside an output directory, for writers that produce
/// several files at once (the figures); removed when dropped, and by [`remove_temporaries`].
pub struct ScratchDir(Option<tempfile::TempDir>);

impl ScratchDir {
    /// The directory's path.
    pub fn path(&self) -> &Path {
        self.0.as_ref().map_or(Path::new(""), |d| d.path())
    }
}

impl Drop for ScratchDir {
    fn drop(&mut self) {
        if let Some(d) = self.0.take() {
            untrack(d.path());
            drop(d);
        }
    }
}

/// Creates a [`ScratchDir`] in `dir` (an output directory already prepared).
pub fn scratch_dir(dir: &Path) -> Result<ScratchDir> {
    match tempfile::Builder::new()
        .prefix(FIGURES_PREFIX)
        .tempdir_in(dir)
    {
        Ok(d) => {
            track(d.path());
            Ok(ScratchDir(Some(d)))
        }
        Err(source) => Err(OutDirError::CreateTemp {
            dir: dir.to_path_buf(),
            source,
        }),
    }
}

const PROBE_PREFIX: &str = ".tmp-probe-";
const FIGURES_PREFIX: &str = ".tmp-figures-";
/// The random part of tempfile's names (its default length).
const RANDOM_CHARS: usize = 6;

/// What a path that is not a regular file is, for the messages (`None`: a regular file).
fn special_kind(meta: &std::fs::Metadata) -> Option<&'static str> {
    let t = meta.file_type();
    if t.is_file() {
        return None;
    }
    if t.is_symlink() {
        return Some("a symbolic link");
    }
    if t.is_dir() {
        return Some("a directory");
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return Some("a FIFO (named pipe)");
        }
        if t.is_socket() {
            return Some("a socket");
        }
        if t.is_char_device() {
            return Some("a character device");
        }
        if t.is_block_device() {
            return Some("a block device");
        }
    }
    Some("not a regular file")
}

/// Whether `name` is `<prefix><6 random characters><rest>` with `rest` accepted by `rest_ok`.
fn is_temp_name(name: &str, prefix: &str, rest_ok: impl Fn(&str) -> bool) -> bool {
    let Some(tail) = name.strip_prefix(prefix) else {
        return false;
    };
    let Some(random) = tail.get(..RANDOM_CHARS) else {
        return false;
    };
    random.chars().all(|c| c.is_ascii_alphanumeric()) && rest_ok(&tail[RANDOM_CHARS..])
}

/// Removes, in `dir`, the temporary files an interrupted run of this scheme left: staged files of
/// the names in `names` (file names, no directories), of the manifest, probes, and (with
/// `figures`) figure scratch directories. Only regular files and real directories are removed;
/// what cannot be removed is left (the next commit does not depend on it).
fn remove_stale_temporaries(dir: &Path, names: &[String], figures: bool) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(name) = name.to_str() else {
            continue;
        };
        let Ok(meta) = std::fs::symlink_metadata(e.path()) else {
            continue;
        };
        let staged = |rest: &str| {
            rest.strip_prefix('-')
                .is_some_and(|n| n == MANIFEST || names.iter().any(|m| m == n))
        };
        if meta.is_file()
            && (is_temp_name(name, ".tmp-", staged)
                || is_temp_name(name, PROBE_PREFIX, str::is_empty))
        {
            let _ = std::fs::remove_file(e.path());
        } else if figures && meta.is_dir() && is_temp_name(name, FIGURES_PREFIX, str::is_empty) {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

struct Staged {
    name: PathBuf,
    tmp: Temp,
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
        if let Ok(meta) = std::fs::symlink_metadata(dir) {
            if meta.file_type().is_symlink() {
                let target = std::fs::read_link(dir).unwrap_or_default();
                let dir = dir.to_path_buf();
                return Err(OutDirError::DirIsSymlink { flag, dir, target });
            }
            if !meta.is_dir() {
                let dir = dir.to_path_buf();
                let kind = special_kind(&meta).unwrap_or("a regular file");
                return Err(OutDirError::NotADirectory { flag, dir, kind });
            }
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
            .prefix(PROBE_PREFIX)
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
        out.remove_stale(planned);
        Ok(out)
    }

    /// Removes the temporary files that an interrupted earlier run left beside the files of this
    /// set (`planned`) and of the previous manifest, in the directory and in the sub-directories
    /// those files live in.
    fn remove_stale(&self, planned: &[&str]) {
        let mut all: Vec<String> = planned.iter().map(|s| s.to_string()).collect();
        all.extend(previous_files(&self.dir));
        let mut dirs: Vec<(PathBuf, Vec<String>)> = vec![(PathBuf::new(), Vec::new())];
        for name in &all {
            let p = Path::new(name);
            let (Some(file), parent) = (p.file_name(), p.parent().unwrap_or(Path::new(""))) else {
                continue;
            };
            if self.check_plain(p).is_err() {
                continue;
            }
            let file = file.to_string_lossy().to_string();
            match dirs.iter_mut().find(|(d, _)| d == parent) {
                Some((_, names)) => names.push(file),
                None => dirs.push((parent.to_path_buf(), vec![file])),
            }
        }
        for (sub, names) in &dirs {
            let top = sub.as_os_str().is_empty();
            let d = self.dir.join(sub);
            // Only real directories below the output directory (no link is followed).
            if top || std::fs::symlink_metadata(&d).is_ok_and(|m| m.is_dir()) {
                remove_stale_temporaries(&d, names, top);
            }
        }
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
        self.check_regular(target).map(|_| ())
    }

    /// `target` is missing or a regular file; a directory, link, FIFO, socket or device is refused.
    fn check_regular(&self, target: PathBuf) -> Result<PathBuf> {
        if let Ok(meta) = std::fs::symlink_metadata(&target) {
            if meta.is_dir() {
                return Err(self.target_is_directory(target));
            }
            if let Some(kind) = special_kind(&meta) {
                return Err(OutDirError::TargetNotRegular {
                    flag: self.flag.clone(),
                    dir: self.dir.clone(),
                    target,
                    kind,
                });
            }
        }
        Ok(target)
    }

    fn check_plain(&self, name: &Path) -> Result<()> {
        if name.is_absolute()
            || name.as_os_str().is_empty()
            || name
                .components()
                .any(|c| !matches!(c, std::path::Component::Normal(_)))
        {
            let name = name.to_path_buf();
            return Err(OutDirError::NotPlainName { name });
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
        self.check_plain(name)?;
        let target = self.check_regular(self.dir.join(name))?;
        let abs = resolved(&target);
        if self.inputs.contains(&abs) {
            return Err(OutDirError::OverwritesInput {
                flag: self.flag.clone(),
                dir: self.dir.clone(),
                target,
            });
        }
        // A path component that exists as a file makes the target unreachable; one that is a
        // link would be followed out of the directory.
        let mut p = self.dir.clone();
        for c in name.parent().into_iter().flat_map(|p| p.components()) {
            p.push(c);
            let Ok(meta) = std::fs::symlink_metadata(&p) else {
                continue;
            };
            if !meta.is_dir() {
                let kind = special_kind(&meta).unwrap_or("a file");
                return Err(OutDirError::ComponentIsFile {
                    flag: self.flag.clone(),
                    dir: self.dir.clone(),
                    path: p,
                    kind,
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
        let path = tmp.path().to_path_buf();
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

    /// [`OutDir::commit`] with the command line as the OS gave it (`std::env::args_os()` after
    /// the program name). An argument that is not UTF-8 (a path the OS allows) is recorded
    /// lossily, with U+FFFD in place of each bad byte, and the manifest says so in
    /// `command_lossy`.
    pub fn commit_os_args(
        self,
        mut extra: Value,
        args: &[std::ffi::OsString],
    ) -> Result<Vec<PathBuf>> {
        let command: Vec<String> = args
            .iter()
            .map(|a| a.to_string_lossy().into_owned())
            .collect();
        if args.iter().any(|a| a.to_str().is_none()) {
            if extra.is_null() {
                extra = json!({});
            }
            if let Some(m) = extra.as_object_mut() {
                m.insert(
                    "command_lossy".into(),
                    "some arguments are not UTF-8: `command` shows U+FFFD in place of their bad \
                     bytes"
                        .into(),
                );
            }
        }
        self.commit(extra, &command)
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
            // Checked again: the path may have become a link or a FIFO during the run.
            let target = self.check_regular(self.dir.join(&s.name))?;
            let bytes = std::fs::metadata(s.tmp.path())
                .map(|m| m.len())
                .unwrap_or(0);
            s.tmp.persist(&target)?;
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
                // Only regular files this command wrote before (never a link, a FIFO or what a
                // link points to); a missing one is already gone.
                if std::fs::symlink_metadata(&p).is_ok_and(|m| m.is_file())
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
        let target = self.check_regular(self.dir.join(MANIFEST))?;
        let text = serde_json::to_string_pretty(&Value::Object(manifest)).map_err(|source| {
            OutDirError::Serialize {
                path: target.clone(),
                source,
            }
        })? + "\n";
        let tmp = match builder("-manifest.json").tempfile_in(&self.dir) {
            Ok(f) => Temp::new(f.into_temp_path()),
            Err(source) => {
                let dir = self.dir.clone();
                return Err(OutDirError::ManifestTemp { dir, source });
            }
        };
        if let Err(source) = std::fs::write(tmp.path(), text) {
            return Err(OutDirError::Write {
                path: target,
                source,
            });
        }
        tmp.persist(&target)?;
        written.push(target);
        Ok(written)
    }
}

/// Checks, before any work, that a single output file (a `--export-game FILE`, say) can be
/// written at `path`: missing or a regular file (not a directory, a symbolic link, a FIFO, a
/// socket or a device, which are refused naming what they are), and its directory exists or can be
/// created. `flag` is the command-line flag that named the file, for the messages.
pub fn check_file(flag: &str, path: &Path) -> Result<()> {
    let (flag, file) = (flag.to_string(), path.to_path_buf());
    if path.as_os_str().is_empty() {
        return Err(OutDirError::EmptyFile { flag });
    }
    if let Ok(meta) = std::fs::symlink_metadata(path) {
        if meta.is_dir() {
            return Err(OutDirError::FileIsDirectory { flag, path: file });
        }
        if let Some(kind) = special_kind(&meta) {
            return Err(OutDirError::FileNotRegular {
                flag,
                path: file,
                kind,
            });
        }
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
/// it half-written and a failure leaves the previous file intact. A path that exists and is not a
/// regular file is refused as by [`check_file`] (named by the flag `"output"`), never replaced.
pub fn write_file(path: &Path, content: impl AsRef<[u8]>) -> Result<()> {
    if let Ok(meta) = std::fs::symlink_metadata(path)
        && let Some(kind) = special_kind(&meta)
    {
        let (flag, path) = ("output".to_string(), path.to_path_buf());
        return Err(OutDirError::FileNotRegular { flag, path, kind });
    }
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let tmp = temp_in(parent, &name)?;
    if let Err(source) = std::fs::write(tmp.path(), content) {
        let path = path.to_path_buf();
        return Err(OutDirError::Write { path, source });
    }
    tmp.persist(path)
}

/// A temporary file `.tmp-XXXXXX-<name>` in `dir` (see [`builder`]).
fn temp_in(dir: &Path, name: &str) -> Result<Temp> {
    match builder(&format!("-{name}")).tempfile_in(dir) {
        Ok(f) => Ok(Temp::new(f.into_temp_path())),
        Err(source) => Err(OutDirError::CreateTemp {
            dir: dir.to_path_buf(),
            source,
        }),
    }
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

/// The file names the directory's current manifest lists (none if it has no readable manifest,
/// or one over 16 MiB: a manifest of this crate is a few kilobytes).
fn previous_files(dir: &Path) -> Vec<String> {
    use std::io::Read as _;
    let path = dir.join(MANIFEST);
    if !std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_file()) {
        return Vec::new();
    }
    let mut text = String::new();
    let Ok(f) = std::fs::File::open(&path) else {
        return Vec::new();
    };
    const LIMIT: u64 = 16 << 20;
    if f.take(LIMIT + 1).read_to_string(&mut text).is_err() || text.len() as u64 > LIMIT {
        return Vec::new();
    }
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
