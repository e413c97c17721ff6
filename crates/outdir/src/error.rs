//! The errors of an output directory and of a single output file.

use std::path::PathBuf;

/// Why an output directory or file cannot be used or written.
///
/// Every message names the path; the ones about a directory a command was given also name the
/// command-line flag that gave it (the `flag` passed to [`crate::OutDir::prepare`] or
/// [`crate::check_file`]), so the message reads as the answer to what the user typed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutDirError {
    /// The output directory is the empty path.
    #[error("{flag}: the output directory is an empty path")]
    EmptyPath {
        /// The flag that named the directory (`--out`).
        flag: String,
    },
    /// The output directory exists and is a file (or something else that is not a directory).
    #[error("{flag} {}: exists and is not a directory (it is {kind})", dir.display())]
    NotADirectory {
        /// The flag that named the directory.
        flag: String,
        /// The directory as given.
        dir: PathBuf,
        /// What it is ("a regular file", "a FIFO", ...).
        kind: &'static str,
    },
    /// The output directory is a symbolic link: it is not followed, so nothing is written where
    /// the link points.
    #[error(
        "{flag} {}: is a symbolic link (to {}); it is not followed: give the directory it points to, or another one",
        dir.display(),
        target.display()
    )]
    DirIsSymlink {
        /// The flag that named the directory.
        flag: String,
        /// The directory as given.
        dir: PathBuf,
        /// Where the link points (as stored in the link).
        target: PathBuf,
    },
    /// The output directory is one of the command's inputs.
    #[error(
        "{flag} {}: is an input of this command ({}); choose another output directory so the input is not overwritten",
        dir.display(),
        input.display()
    )]
    IsAnInput {
        /// The flag that named the directory.
        flag: String,
        /// The directory as given.
        dir: PathBuf,
        /// The input it is (resolved to an absolute path).
        input: PathBuf,
    },
    /// The output directory could not be created.
    #[error("{flag} {}: cannot create the directory", dir.display())]
    CreateDir {
        /// The flag that named the directory.
        flag: String,
        /// The directory as given.
        dir: PathBuf,
        /// The IO error.
        source: std::io::Error,
    },
    /// No file can be created in the output directory.
    #[error("{flag} {}: the directory is not writable", dir.display())]
    NotWritable {
        /// The flag that named the directory.
        flag: String,
        /// The directory as given.
        dir: PathBuf,
        /// The IO error of the probe file.
        source: std::io::Error,
    },
    /// An output file name is absolute or has `.`, `..` or a root among its components.
    #[error("output file name {} must be a plain relative path", name.display())]
    NotPlainName {
        /// The file name as given.
        name: PathBuf,
    },
    /// An output file's path is an existing directory.
    #[error(
        "{flag} {}: {} is a directory, where this command writes a file; remove or rename it",
        dir.display(),
        target.display()
    )]
    TargetIsDirectory {
        /// The flag that named the directory.
        flag: String,
        /// The output directory as given.
        dir: PathBuf,
        /// The output file's path.
        target: PathBuf,
    },
    /// An output file's path is one of the command's inputs.
    #[error(
        "{flag} {}: writing {} would overwrite an input of this command",
        dir.display(),
        target.display()
    )]
    OverwritesInput {
        /// The flag that named the directory.
        flag: String,
        /// The output directory as given.
        dir: PathBuf,
        /// The output file's path.
        target: PathBuf,
    },
    /// A directory on an output file's path exists as a file (or a link, a FIFO, ...).
    #[error(
        "{flag} {}: {} is {kind}, where this command needs a directory",
        dir.display(),
        path.display()
    )]
    ComponentIsFile {
        /// The flag that named the directory.
        flag: String,
        /// The output directory as given.
        dir: PathBuf,
        /// The path that is not a directory.
        path: PathBuf,
        /// What it is ("a file", "a symbolic link", ...).
        kind: &'static str,
    },
    /// An output file's path exists and is not a regular file (a symbolic link, a FIFO, a socket,
    /// a device): it is neither replaced nor followed.
    #[error(
        "{flag} {}: {} exists and is {kind}, where this command writes a regular file; it is not replaced: remove it or choose another directory",
        dir.display(),
        target.display()
    )]
    TargetNotRegular {
        /// The flag that named the directory.
        flag: String,
        /// The output directory as given.
        dir: PathBuf,
        /// The output file's path.
        target: PathBuf,
        /// What it is.
        kind: &'static str,
    },
    /// The same output file was staged twice in one set.
    #[error("output file {} staged twice", name.display())]
    StagedTwice {
        /// The file name (relative to the output directory).
        name: PathBuf,
    },
    /// A sub-directory of the output directory could not be created.
    #[error("cannot create {}", path.display())]
    CreateSubdir {
        /// The sub-directory.
        path: PathBuf,
        /// The IO error.
        source: std::io::Error,
    },
    /// A temporary file could not be created beside an output file.
    #[error("cannot create a temporary file in {}", dir.display())]
    CreateTemp {
        /// The directory of the temporary file.
        dir: PathBuf,
        /// The IO error.
        source: std::io::Error,
    },
    /// The temporary file of `manifest.json` could not be created.
    #[error("cannot write in {}", dir.display())]
    ManifestTemp {
        /// The output directory.
        dir: PathBuf,
        /// The IO error.
        source: std::io::Error,
    },
    /// An output file's content could not be written.
    #[error("cannot write {}", path.display())]
    Write {
        /// The output file's path (its final name, not the temporary one).
        path: PathBuf,
        /// The IO error.
        source: std::io::Error,
    },
    /// A written file could not be renamed into place.
    #[error("cannot move the new {} into place", path.display())]
    Persist {
        /// The output file's path.
        path: PathBuf,
        /// The rename's error (its text and its IO source).
        source: tempfile::PathPersistError,
    },
    /// A file that the previous manifest listed, and this set does not hold, could not be removed.
    #[error("cannot remove the stale {}", path.display())]
    RemoveStale {
        /// The stale file.
        path: PathBuf,
        /// The IO error.
        source: std::io::Error,
    },
    /// The manifest fields given to [`crate::OutDir::commit`] are neither a JSON object nor null.
    #[error("manifest fields must be a JSON object, not {value}")]
    ManifestFields {
        /// The value given, as JSON text.
        value: String,
    },
    /// `manifest.json` could not be serialized (not expected: its keys are strings).
    #[error("cannot serialize {}", path.display())]
    Serialize {
        /// The manifest's path.
        path: PathBuf,
        /// The serializer's error.
        source: serde_json::Error,
    },
    /// A single output file's path is an existing directory ([`crate::check_file`]).
    #[error("{flag} {}: is a directory, not a file", path.display())]
    FileIsDirectory {
        /// The flag that named the file.
        flag: String,
        /// The file as given.
        path: PathBuf,
    },
    /// A single output file's path exists and is not a regular file (a symbolic link, a FIFO, a
    /// socket, a device; [`crate::check_file`], [`crate::write_file`]): it is neither replaced
    /// nor followed.
    #[error(
        "{flag} {}: exists and is {kind}, not a regular file; it is not replaced: remove it or choose another path",
        path.display()
    )]
    FileNotRegular {
        /// The flag that named the file.
        flag: String,
        /// The file as given.
        path: PathBuf,
        /// What it is.
        kind: &'static str,
    },
    /// A single output file is the empty path ([`crate::check_file`]).
    #[error("{flag}: the output file is an empty path")]
    EmptyFile {
        /// The flag that named the file.
        flag: String,
    },
    /// A single output file's directory exists and is not a directory ([`crate::check_file`]).
    #[error("{flag} {}: {} is not a directory", path.display(), parent.display())]
    ParentNotDirectory {
        /// The flag that named the file.
        flag: String,
        /// The file as given.
        path: PathBuf,
        /// Its directory.
        parent: PathBuf,
    },
    /// A single output file's directory could not be created ([`crate::check_file`]).
    #[error("{flag} {}: cannot create {}", path.display(), parent.display())]
    CreateParent {
        /// The flag that named the file.
        flag: String,
        /// The file as given.
        path: PathBuf,
        /// Its directory.
        parent: PathBuf,
        /// The IO error.
        source: std::io::Error,
    },
}
