//! The records of a tune output directory on disk: reading back the records of `--out` and of
//! `--from DIR` (checked before any output is written), the checkpoint that every new evaluation is
//! appended to as soon as its batch is done ([`Checkpoint`]), and the committed evaluations.jsonl.
//!
//! A later run with the same spec and budget into the same directory (or with `--from` naming
//! other directories, e.g. the shards of one search) preloads those records and evaluates only what
//! they lack, so an interrupted search resumes and shards merge by re-running the whole spec.

use crate::report::{self, Method, Record, RecordError};
use crate::search::{Archive, Evaluated};
use rollnash_infile::ReadError;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// The committed records of a run (every evaluation, one JSON line each).
pub const RECORDS: &str = "evaluations.jsonl";

/// The records appended in place while the searches run (removed once [`RECORDS`] is committed).
pub const CHECKPOINT: &str = "checkpoint.jsonl";

/// Why records could not be read back, or the checkpoint not opened or appended to.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordsError {
    /// A records file could not be read (too large, not UTF-8, an IO error).
    #[error(transparent)]
    Read(#[from] ReadError),
    /// A records file holds a bad line.
    #[error(transparent)]
    Parse(#[from] RecordError),
    /// A record of `--out`'s files belongs to another spec or budget.
    #[error(
        "{}: records of another spec or budget (fingerprint {theirs}, this run {ours}); use another --out or remove the file",
        file.display()
    )]
    OtherFingerprint {
        /// The records file.
        file: PathBuf,
        /// The record's fingerprint.
        theirs: String,
        /// This run's fingerprint.
        ours: String,
    },
    /// `--from DIR` holds records (or the manifest) of another budget or another spec.
    #[error("{}", foreign_records("--from", dir, file, theirs, ours))]
    FromForeign {
        /// The directory given.
        dir: PathBuf,
        /// The file holding the foreign fingerprint.
        file: PathBuf,
        /// Its fingerprint.
        theirs: String,
        /// This run's fingerprint.
        ours: String,
    },
    /// `--from DIR` does not exist.
    #[error("--from {}: no such file or directory: {}", dir.display(), wanted())]
    FromMissing {
        /// The path given.
        dir: PathBuf,
    },
    /// `--from DIR` could not be looked at.
    #[error("--from {}: cannot read it ({error}): {}", dir.display(), wanted())]
    FromUnreadable {
        /// The path given.
        dir: PathBuf,
        /// The IO error (part of the message).
        error: std::io::Error,
    },
    /// `--from DIR` is a file or a special file.
    #[error("--from {}: is {what}, not a directory{hint}", dir.display())]
    FromNotDir {
        /// The path given.
        dir: PathBuf,
        /// `a file` or `a special file`.
        what: &'static str,
        /// What to give instead (starts with `: `).
        hint: String,
    },
    /// `--from DIR` holds neither records file.
    #[error(
        "--from {}: holds no records (neither {RECORDS} nor {CHECKPOINT}): {}",
        dir.display(),
        wanted()
    )]
    FromNoRecords {
        /// The directory given.
        dir: PathBuf,
    },
    /// `--from DIR`'s records files are empty.
    #[error(
        "--from {}: holds no records ({} empty): {}",
        dir.display(),
        found.iter().map(|n| format!("{n} is")).collect::<Vec<_>>().join(", "),
        wanted()
    )]
    FromEmpty {
        /// The directory given.
        dir: PathBuf,
        /// The (empty) records files it holds.
        found: Vec<&'static str>,
    },
    /// A records file of `--from DIR` could not be read.
    #[error("--from {}", dir.display())]
    FromRead {
        /// The directory given.
        dir: PathBuf,
        /// Why.
        #[source]
        source: ReadError,
    },
    /// A records file of `--from DIR` holds a bad line.
    #[error("--from {}", dir.display())]
    FromParse {
        /// The directory given.
        dir: PathBuf,
        /// Which line and why.
        #[source]
        source: RecordError,
    },
    /// The checkpoint path is refused (a link or a special file).
    #[error(transparent)]
    OutDir(#[from] rollnash_outdir::OutDirError),
    /// The partial last line of the checkpoint could not be cut off.
    #[error("cannot cut the partial last line of {}", path.display())]
    Cut {
        /// The checkpoint.
        path: PathBuf,
        /// The IO error.
        #[source]
        source: std::io::Error,
    },
    /// The checkpoint could not be opened.
    #[error("cannot open {}", path.display())]
    Open {
        /// The checkpoint.
        path: PathBuf,
        /// The IO error.
        #[source]
        source: std::io::Error,
    },
    /// The checkpoint could not be appended to.
    #[error("cannot append to {}", path.display())]
    Append {
        /// The checkpoint.
        path: PathBuf,
        /// The IO error.
        #[source]
        source: std::io::Error,
    },
    /// A record could not be written as JSON.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
}

fn wanted() -> String {
    format!(
        "give the --out directory of an earlier run of this spec (it holds {RECORDS} or {CHECKPOINT})"
    )
}

/// The records a run starts from: those of its own `out` (when it is a directory already;
/// anything else is for the output directory's checks to judge), then those of each `from`
/// directory, all of this fingerprint. Every one is read before any output is written.
///
/// # Errors
/// As [`read_dir_records`] and [`read_from_records`].
pub fn preload(
    out: &Path,
    from: &[PathBuf],
    fingerprint: &str,
) -> Result<Vec<Record>, RecordsError> {
    let mut pre = if std::fs::symlink_metadata(out).is_ok_and(|m| m.is_dir()) {
        read_dir_records(out, fingerprint)?
    } else {
        Vec::new()
    };
    for d in from {
        pre.extend(read_from_records(d, fingerprint)?);
    }
    Ok(pre)
}

/// Reads the records of `dir` (both files, when present) for this fingerprint: the records of a
/// run's own `--out` to resume from.
///
/// # Errors
/// [`RecordsError::Read`], [`RecordsError::Parse`], and [`RecordsError::OtherFingerprint`] for a
/// record of another spec or budget.
pub fn read_dir_records(dir: &Path, fingerprint: &str) -> Result<Vec<Record>, RecordsError> {
    let mut out = Vec::new();
    for name in [RECORDS, CHECKPOINT] {
        let f = dir.join(name);
        if !f.exists() {
            continue;
        }
        let text = rollnash_infile::read_text_lines(&f, rollnash_infile::DATA_LIMIT)?;
        for r in report::parse_records(&text, &f.display().to_string())? {
            if r.fingerprint != fingerprint {
                return Err(RecordsError::OtherFingerprint {
                    file: f,
                    theirs: r.fingerprint,
                    ours: fingerprint.to_string(),
                });
            }
            out.push(r);
        }
    }
    Ok(out)
}

/// Why records of `theirs` (a record's fingerprint) cannot be used by this run (`ours`): another
/// budget of this spec (the fingerprints differ only in their `-quick` / `-full` ending), or
/// another spec (or this spec over edited scenario files).
fn foreign_records(flag: &str, dir: &Path, file: &Path, theirs: &str, ours: &str) -> String {
    let (their_spec, their_budget) = theirs.rsplit_once('-').unwrap_or((theirs, ""));
    let (our_spec, our_budget) = ours.rsplit_once('-').unwrap_or((ours, ""));
    if their_spec == our_spec && their_budget != our_budget {
        let hint = if their_budget == "quick" {
            "run with --quick to use them"
        } else {
            "run without --quick to use them"
        };
        format!(
            "{flag} {}: {} holds records of this spec's {their_budget} budget, and this run is of its {our_budget} budget (fingerprint {theirs}, this run {ours}): {hint}, or give another {flag}",
            dir.display(),
            file.display()
        )
    } else {
        format!(
            "{flag} {}: {} holds records of another spec, or of this spec over edited scenario files (fingerprint {theirs}, this run {ours}): give the --out directory of a run of this spec",
            dir.display(),
            file.display()
        )
    }
}

/// The fingerprint in `dir/manifest.json` when it is the manifest of a `tune` run.
fn manifest_fingerprint(dir: &Path) -> Option<String> {
    let text = rollnash_infile::read_text(
        &dir.join(rollnash_outdir::MANIFEST),
        rollnash_infile::TEXT_LIMIT,
    )
    .ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    if v["kind"].as_str() != Some("tune") {
        return None;
    }
    v["fingerprint"].as_str().map(str::to_string)
}

/// The records of `--from DIR`, checked before any output is written: DIR must be a directory
/// holding records of this spec and budget (evaluations.jsonl, checkpoint.jsonl), or the output
/// of a shard of this spec that searched no controller (empty evaluations.jsonl, a manifest of this
/// fingerprint).
///
/// # Errors
/// A missing path, a file, a directory without records and records of another spec or budget are
/// refused, each with its own [`RecordsError`] (`From*`) naming `--from` and the path.
pub fn read_from_records(dir: &Path, fingerprint: &str) -> Result<Vec<Record>, RecordsError> {
    let owned = || dir.to_path_buf();
    let meta = match std::fs::metadata(dir) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(RecordsError::FromMissing { dir: owned() });
        }
        Err(error) => {
            return Err(RecordsError::FromUnreadable {
                dir: owned(),
                error,
            });
        }
    };
    if !meta.is_dir() {
        let what = if meta.is_file() {
            "a file"
        } else {
            "a special file"
        };
        let records_file = dir
            .file_name()
            .is_some_and(|n| n == RECORDS || n == CHECKPOINT);
        let hint = match dir.parent() {
            Some(p) if records_file => format!(
                ": give the directory that holds it, --from {}",
                if p.as_os_str().is_empty() {
                    Path::new(".").display()
                } else {
                    p.display()
                }
            ),
            _ => format!(": {}", wanted()),
        };
        return Err(RecordsError::FromNotDir {
            dir: owned(),
            what,
            hint,
        });
    }
    let mut out = Vec::new();
    let mut found: Vec<&'static str> = Vec::new();
    for name in [RECORDS, CHECKPOINT] {
        let f = dir.join(name);
        if !f.exists() {
            continue;
        }
        found.push(name);
        let text = rollnash_infile::read_text_lines(&f, rollnash_infile::DATA_LIMIT).map_err(
            |source| RecordsError::FromRead {
                dir: owned(),
                source,
            },
        )?;
        let records = report::parse_records(&text, &f.display().to_string()).map_err(|source| {
            RecordsError::FromParse {
                dir: owned(),
                source,
            }
        })?;
        for r in records {
            if r.fingerprint != fingerprint {
                return Err(RecordsError::FromForeign {
                    dir: owned(),
                    file: f,
                    theirs: r.fingerprint,
                    ours: fingerprint.to_string(),
                });
            }
            out.push(r);
        }
    }
    if !out.is_empty() {
        return Ok(out);
    }
    match manifest_fingerprint(dir) {
        // A shard that searched no controller (more shards than controllers): nothing to merge.
        Some(fp) if fp == fingerprint && found.contains(&RECORDS) => return Ok(out),
        Some(fp) if fp != fingerprint => {
            return Err(RecordsError::FromForeign {
                dir: owned(),
                file: dir.join(rollnash_outdir::MANIFEST),
                theirs: fp,
                ours: fingerprint.to_string(),
            });
        }
        _ => {}
    }
    if found.is_empty() {
        return Err(RecordsError::FromNoRecords { dir: owned() });
    }
    Err(RecordsError::FromEmpty {
        dir: owned(),
        found,
    })
}

/// The checkpoint of a run (`DIR/checkpoint.jsonl`), open for appending: records are appended as
/// their batch is done, so that an interrupted run keeps them.
pub struct Checkpoint {
    file: std::fs::File,
    path: PathBuf,
    fingerprint: String,
}

impl Checkpoint {
    /// Opens `out/checkpoint.jsonl` for appending records of `fingerprint`, creating it when
    /// missing. It is appended in place, not staged, so never through a link or a special file
    /// (checked as an output of `--out`). A run killed mid-write leaves a cut last line: it is cut
    /// off first, so that the next record starts a line of its own (the reader forgives only a
    /// bad last line).
    ///
    /// # Errors
    /// [`RecordsError::OutDir`] for a refused path, [`RecordsError::Cut`], [`RecordsError::Open`].
    pub fn open(out: &Path, fingerprint: &str) -> Result<Self, RecordsError> {
        let path = out.join(CHECKPOINT);
        rollnash_outdir::check_file("--out", &path)?;
        let mut bytes = Vec::new();
        let read = rollnash_infile::open_lines(&path, rollnash_infile::DATA_LIMIT)
            .map(|mut r| std::io::Read::read_to_end(&mut r, &mut bytes).is_ok());
        if read.unwrap_or(false) {
            let keep = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
            if keep < bytes.len() {
                std::fs::OpenOptions::new()
                    .write(true)
                    .open(&path)
                    .and_then(|f| f.set_len(keep as u64))
                    .map_err(|source| RecordsError::Cut {
                        path: path.clone(),
                        source,
                    })?;
            }
        }
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .map_err(|source| RecordsError::Open {
                path: path.clone(),
                source,
            })?;
        Ok(Self {
            file,
            path,
            fingerprint: fingerprint.to_string(),
        })
    }

    /// The checkpoint's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// A search's sink: appends each batch as the records of (`controller`, `search`) from index
    /// `next` on, then calls `done` with the batch's size (e.g. to advance a progress bar).
    pub fn sink<'s>(
        &'s mut self,
        controller: &'s str,
        search: Method,
        mut next: usize,
        done: &'s (dyn Fn(usize) + Sync),
    ) -> impl FnMut(&[Evaluated]) -> Result<(), String> + Send + 's {
        move |batch| {
            self.append(controller, search, next, batch)
                .map_err(|e| e.to_string())?;
            next += batch.len();
            done(batch.len());
            Ok(())
        }
    }

    /// Appends `batch` as the records of (`controller`, `search`) from index `first_index` on,
    /// and flushes.
    ///
    /// # Errors
    /// [`RecordsError::Append`], [`RecordsError::Json`].
    pub fn append(
        &mut self,
        controller: &str,
        search: Method,
        first_index: usize,
        batch: &[Evaluated],
    ) -> Result<(), RecordsError> {
        let mut text = String::new();
        for (k, e) in batch.iter().enumerate() {
            let r = Record {
                fingerprint: self.fingerprint.clone(),
                controller: controller.to_string(),
                search,
                index: first_index + k,
                evaluated: e.clone(),
            };
            let _ = writeln!(text, "{}", serde_json::to_string(&r)?);
        }
        self.file
            .write_all(text.as_bytes())
            .and_then(|()| self.file.flush())
            .map_err(|source| RecordsError::Append {
                path: self.path.clone(),
                source,
            })
    }
}

/// The text of evaluations.jsonl: every item of each (controller, search, archive), in the order
/// given, as a [`Record`] of `fingerprint` numbered within its archive.
///
/// # Errors
/// A record that cannot be written as JSON.
pub fn records_jsonl(
    fingerprint: &str,
    archives: &[(&str, Method, &Archive)],
) -> Result<String, serde_json::Error> {
    let mut lines = String::new();
    for (name, method, arch) in archives {
        for (index, e) in arch.items().iter().enumerate() {
            let r = Record {
                fingerprint: fingerprint.to_string(),
                controller: name.to_string(),
                search: *method,
                index,
                evaluated: e.clone(),
            };
            let _ = writeln!(lines, "{}", serde_json::to_string(&r)?);
        }
    }
    Ok(lines)
}

/// The archive of the preloaded records of (`controller`, `method`), in index order.
pub fn preloaded(records: &[Record], controller: &str, method: Method) -> Archive {
    let mut mine: Vec<&Record> = records
        .iter()
        .filter(|r| r.controller == controller && r.search == method)
        .collect();
    mine.sort_by_key(|r| r.index);
    Archive::preloaded(mine.iter().map(|r| r.evaluated.clone()).collect())
}
