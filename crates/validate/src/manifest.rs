//! What a run directory holds besides its records (the [`Manifest`]), the record lines of
//! runs.jsonl, and the merge of shard directories back into the whole matrix ([`merge_dirs`]).
//!
//! The library reads directories but never writes one: the caller stages runs.jsonl and the
//! summaries and writes the manifest (the `xtask` binary's output directory adds `files`,
//! `written_at_unix_s` and `command` to the fields here).

use crate::record::Record;
use crate::spec::{PlannedRun, Shard, Spec, SpecError};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Format version of runs.jsonl / manifest.json.
pub const FORMAT: u32 = 1;

/// The records' file in a run directory.
pub const RUNS_FILE: &str = "runs.jsonl";

/// The manifest's file in a run directory (the name the writer gives it).
pub const MANIFEST_FILE: &str = "manifest.json";

/// The summaries a run directory of the whole matrix holds.
pub const SUMMARY_FILES: [&str; 2] = ["summary.md", "summary.csv"];

/// Why shard directories cannot be merged. Every message names the file (and for a record the
/// line and the field).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MergeError {
    /// A file is larger than its limit (an endless input such as /dev/zero) or is not UTF-8.
    #[error(transparent)]
    Read(rollnash_infile::ReadError),
    /// A file could not be read.
    #[error("cannot read {}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The IO error.
        #[source]
        source: std::io::Error,
    },
    /// A manifest or a record line is not valid JSON of its type.
    #[error("{what}")]
    Json {
        /// The file (and line) and what it should be.
        what: String,
        /// The parser's error.
        #[source]
        source: serde_json::Error,
    },
    /// The spec text stored in a manifest is rejected.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// A manifest, or the runs.jsonl it describes, contradicts itself or this build.
    #[error("{}: {reason}", path.display())]
    Manifest {
        /// The manifest or runs.jsonl.
        path: PathBuf,
        /// What does not agree.
        reason: String,
    },
    /// Two directories hold different specs.
    #[error("spec mismatch: {} holds spec {spec}, {} holds {first_spec}", dir.display(), first.display())]
    SpecMismatch {
        /// The directory that differs.
        dir: PathBuf,
        /// Its spec: name and fingerprint, `` `name` (fingerprint) ``.
        spec: String,
        /// The first directory.
        first: PathBuf,
        /// The first directory's spec, as `spec`.
        first_spec: String,
    },
    /// A record is impossible or not the spec's record for its id.
    #[error("{at}: field `{field}`: {reason}")]
    Record {
        /// File and line.
        at: String,
        /// The dotted field.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// A run id appears in two directories (or twice in one).
    #[error("duplicate run id {id} ({key}): in {} and in {}", first.display(), second.display())]
    Duplicate {
        /// The run id.
        id: usize,
        /// Its configuration key.
        key: String,
        /// Where it was first seen.
        first: PathBuf,
        /// Where it was seen again.
        second: PathBuf,
    },
    /// Runs of the matrix are in none of the directories.
    #[error("{count} of {total} runs are missing (ids {ids}); merge every shard")]
    Missing {
        /// How many.
        count: usize,
        /// Runs in the matrix.
        total: usize,
        /// The first missing ids, comma-separated.
        ids: String,
    },
    /// No directory was given.
    #[error("nothing to merge")]
    NoInput,
}

/// A file of the set, as the writer lists it in manifest.json.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WrittenFile {
    /// Name relative to the directory.
    pub name: String,
    /// Size in bytes when written.
    pub bytes: u64,
}

/// What a run directory holds besides the records: enough to merge and summarize it. Written as
/// the extra fields of the directory's one manifest.json (the writer adds `files`,
/// `written_at_unix_s` and `command`, which are read back here and never written from here).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Format version of runs.jsonl / manifest.json ([`FORMAT`]).
    pub format: u32,
    /// The spec's name.
    pub spec_name: String,
    /// [`Spec::fingerprint`].
    pub spec_fingerprint: String,
    /// The spec's TOML text, verbatim (merge re-parses it).
    pub spec_toml: String,
    /// Runs in the whole matrix.
    pub total_runs: usize,
    /// The shard this directory holds (1/1: all; a merge writes 1/1).
    pub shard: Shard,
    /// Runs in this directory.
    pub runs: usize,
    /// For a merge: the merged directories.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub merged_from: Vec<String>,
    /// The files of the set with their sizes (added by the writer).
    #[serde(default, skip_serializing)]
    pub files: Vec<WrittenFile>,
    /// When the set was written (added by the writer).
    #[serde(default, skip_serializing)]
    pub written_at_unix_s: Option<u64>,
    /// The command line that wrote the set (added by the writer).
    #[serde(default, skip_serializing)]
    pub command: Vec<String>,
}

impl Manifest {
    /// The manifest of `runs` records of shard `shard` of `spec` (parsed from `spec_toml`), whose
    /// matrix has `total_runs` runs.
    pub fn new(spec: &Spec, spec_toml: &str, total_runs: usize, shard: Shard, runs: usize) -> Self {
        Self {
            format: FORMAT,
            spec_name: spec.name.clone(),
            spec_fingerprint: spec.fingerprint(),
            spec_toml: spec_toml.to_string(),
            total_runs,
            shard,
            runs,
            merged_from: Vec::new(),
            files: Vec::new(),
            written_at_unix_s: None,
            command: Vec::new(),
        }
    }

    /// The manifest's own fields as JSON (for the writer to extend).
    pub fn to_json(&self) -> serde_json::Value {
        // Plain data with string keys: serializing cannot fail.
        serde_json::to_value(self).unwrap_or_default()
    }
}

/// The files a run directory gets besides manifest.json: runs.jsonl, and for the whole matrix the
/// summaries and (with `plots`) the plots the spec can give ([`crate::plot_names::file_names`]).
pub fn output_files(spec: &Spec, whole: bool, plots: bool) -> Vec<String> {
    let mut v: Vec<String> = vec![RUNS_FILE.into()];
    if whole {
        v.extend(SUMMARY_FILES.map(String::from));
        if plots {
            v.extend(crate::plot_names::file_names(spec));
        }
    }
    v
}

/// runs.jsonl from record lines: one line each, each ended by a newline.
pub fn jsonl(lines: &[String]) -> String {
    let mut s = String::with_capacity(lines.iter().map(|l| l.len() + 1).sum());
    for l in lines {
        s.push_str(l);
        s.push('\n');
    }
    s
}

/// Parses record lines read from `origin`.
pub fn parse_lines(lines: &[String], origin: &Path) -> Result<Vec<Record>, MergeError> {
    lines
        .iter()
        .enumerate()
        .map(|(i, l)| {
            serde_json::from_str(l).map_err(|source| MergeError::Json {
                what: format!("{} line {}: not a run record", origin.display(), i + 1),
                source,
            })
        })
        .collect()
}

/// The part of a runs.jsonl line that must not depend on the machine: everything before the
/// wall-clock `timing` field (the last one of a record).
pub fn deterministic_part(line: &str) -> &str {
    match line.rfind(",\"timing\":") {
        Some(i) => &line[..i],
        None => line,
    }
}

/// Shard directories merged: the spec, its text and the record lines in run order.
#[derive(Clone, Debug)]
pub struct Merged {
    /// The spec of every directory.
    pub spec: Spec,
    /// Its TOML text.
    pub spec_toml: String,
    /// Every run's record line, in run order.
    pub lines: Vec<String>,
}

fn read(path: &Path) -> Result<String, MergeError> {
    rollnash_infile::read_text_lines(path, rollnash_infile::DATA_LIMIT).map_err(|e| match e {
        rollnash_infile::ReadError::Io { path, source } => MergeError::Io { path, source },
        other => MergeError::Read(other),
    })
}

fn manifest_err(path: &Path, reason: String) -> MergeError {
    MergeError::Manifest {
        path: path.to_path_buf(),
        reason,
    }
}

/// Reads shard directories (each with runs.jsonl and manifest.json), checks them against one spec
/// and returns the spec, its text and the record lines in run order. Every record is checked: its
/// id is in the spec, its stored `key` is the one its `config` gives and the one the spec gives for
/// its id, its blocks are the spec's, and its content is possible ([`Record::check`]); the error
/// names the file, the line and the field.
pub fn merge_dirs(dirs: &[PathBuf]) -> Result<Merged, MergeError> {
    let mut first: Option<(PathBuf, Manifest)> = None;
    let mut slots: Vec<Option<(String, usize)>> = Vec::new();
    let mut expected: Vec<PlannedRun> = Vec::new();
    let mut spec: Option<Spec> = None;
    for (di, dir) in dirs.iter().enumerate() {
        let mp = dir.join(MANIFEST_FILE);
        let m: Manifest = serde_json::from_str(&read(&mp)?).map_err(|source| MergeError::Json {
            what: format!("{}: not a validate manifest", mp.display()),
            source,
        })?;
        if m.format != FORMAT {
            return Err(manifest_err(
                &mp,
                format!("format {} (this build reads {FORMAT})", m.format),
            ));
        }
        match &first {
            None => {
                let s = Spec::from_toml_str(&m.spec_toml, &mp.display().to_string())?;
                if s.fingerprint() != m.spec_fingerprint {
                    return Err(manifest_err(
                        &mp,
                        format!(
                            "the spec text does not match its fingerprint {} (edited manifest?)",
                            m.spec_fingerprint
                        ),
                    ));
                }
                expected = s.expand();
                if expected.len() != m.total_runs {
                    return Err(manifest_err(
                        &mp,
                        format!(
                            "the spec expands to {} runs, the manifest says {} (another version of the tool?)",
                            expected.len(),
                            m.total_runs
                        ),
                    ));
                }
                slots = vec![None; expected.len()];
                spec = Some(s);
                first = Some((dir.clone(), m.clone()));
            }
            Some((d0, m0)) => {
                if m.spec_fingerprint != m0.spec_fingerprint || m.spec_toml != m0.spec_toml {
                    return Err(MergeError::SpecMismatch {
                        dir: dir.clone(),
                        spec: format!("`{}` ({})", m.spec_name, m.spec_fingerprint),
                        first: d0.clone(),
                        first_spec: format!("`{}` ({})", m0.spec_name, m0.spec_fingerprint),
                    });
                }
            }
        }
        let rp = dir.join(RUNS_FILE);
        let text = read(&rp)?;
        if let Some(f) = m.files.iter().find(|f| f.name == RUNS_FILE)
            && f.bytes != text.len() as u64
        {
            return Err(manifest_err(
                &rp,
                format!(
                    "{} bytes, its manifest {} says {} (changed after it was written?)",
                    text.len(),
                    mp.display(),
                    f.bytes
                ),
            ));
        }
        let mut n = 0;
        for (li, line) in text.lines().enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            n += 1;
            let at = format!("{} line {}", rp.display(), li + 1);
            let bad = |field: &str, reason: String| MergeError::Record {
                at: at.clone(),
                field: field.to_string(),
                reason,
            };
            let r: Record = serde_json::from_str(line).map_err(|source| MergeError::Json {
                what: format!("{at}: not a run record"),
                source,
            })?;
            let Some(want) = expected.get(r.id) else {
                return Err(bad(
                    "id",
                    format!(
                        "run id {} is outside the spec's {} runs",
                        r.id,
                        expected.len()
                    ),
                ));
            };
            let derived = r.config.key();
            if derived != r.key {
                return Err(bad(
                    "key",
                    format!(
                        "`{}` is not the key of the record's `config`, which is `{derived}` (an edited record?)",
                        r.key
                    ),
                ));
            }
            if want.key != r.key {
                return Err(bad(
                    "config",
                    format!(
                        "run {} has configuration `{}`, the spec says `{}`",
                        r.id, r.key, want.key
                    ),
                ));
            }
            // Equal keys, but a configuration written another way (coalitions out of canonical
            // order, a drone alone listed) is not what the run list holds.
            if want.config != r.config {
                return Err(bad(
                    "config",
                    format!(
                        "run {} has the key `{}` but a configuration written differently from the spec's (coalitions must be in canonical form)",
                        r.id, r.key
                    ),
                ));
            }
            if want.blocks != r.blocks {
                return Err(bad(
                    "blocks",
                    format!(
                        "run {} lists blocks {:?}, the spec gives {:?}",
                        r.id, r.blocks, want.blocks
                    ),
                ));
            }
            r.check().map_err(|(field, why)| {
                bad(&field, format!("{why}; refusing an impossible record"))
            })?;
            let Some(slot) = slots.get_mut(r.id) else {
                return Err(bad("id", format!("run id {} out of range", r.id)));
            };
            if let Some((_, d)) = slot {
                return Err(MergeError::Duplicate {
                    id: r.id,
                    key: r.key.clone(),
                    first: dirs.get(*d).cloned().unwrap_or_default(),
                    second: dir.clone(),
                });
            }
            *slot = Some((line.to_string(), di));
        }
        if n != m.runs {
            return Err(manifest_err(
                &rp,
                format!("{n} records, its manifest says {}", m.runs),
            ));
        }
    }
    let missing: Vec<usize> = slots
        .iter()
        .enumerate()
        .filter(|(_, s)| s.is_none())
        .map(|(i, _)| i)
        .collect();
    if !missing.is_empty() {
        let show: Vec<String> = missing.iter().take(20).map(|i| i.to_string()).collect();
        return Err(MergeError::Missing {
            count: missing.len(),
            total: slots.len(),
            ids: format!(
                "{}{}",
                show.join(", "),
                if missing.len() > 20 { ", ..." } else { "" }
            ),
        });
    }
    let (Some(spec), Some((_, m0))) = (spec, first) else {
        return Err(MergeError::NoInput);
    };
    let lines = slots.into_iter().flatten().map(|(l, _)| l).collect();
    Ok(Merged {
        spec,
        spec_toml: m0.spec_toml,
        lines,
    })
}
