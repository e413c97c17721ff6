//! # rollnash-infile
//!
//! Every input file of rollnash (scenario, validation and tuning specs, parameter and design
//! files, CSV data, run directories) is read through this crate, with a byte limit enforced on
//! the bytes actually read, never on the size the file reports: `/dev/zero`, a FIFO fed by an
//! endless writer or a growing file is refused with "file too large (limit L bytes)" as soon as
//! L + 1 bytes have arrived, with memory bounded by L.
//!
//! - [`read_text`] and [`read_bytes`]: a whole file, for parsers that take a string.
//! - [`open`]: a [`Limited`] reader for streaming parsers (CSV): its `read` fails with an
//!   [`std::io::Error`] whose message is [`ReadError::TooLarge`]'s once the limit is passed, and
//!   [`ReadError::from_io`] recovers the typed error from it.
//! - The limits: [`TEXT_LIMIT`] for hand-written files (TOML, JSON specs), [`DATA_LIMIT`] for data
//!   (CSV, JSONL records).
//!
//! What it does NOT do: it does not refuse special files as inputs (a FIFO with a finite writer,
//! `<(command)` in a shell, is a fine input), and it does not time out a FIFO that no one writes
//! to (opening it waits for a writer, as every Unix reader does).

#![cfg_attr(not(test), warn(unused_crate_dependencies))]

use std::io::Read;
use std::path::{Path, PathBuf};

/// Byte limit of hand-written input files (scenarios, specs, parameter and design files, game
/// files are dgame's own): 16 MiB, a thousand times the largest shipped one.
pub const TEXT_LIMIT: u64 = 16 << 20;

/// Byte limit of data files (waypoint and disturbance CSV of up to 1,000,000 rows, a run's
/// trajectory.csv, validation and tuning records): 4 GiB.
pub const DATA_LIMIT: u64 = 4 << 30;

/// Why an input file could not be read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReadError {
    /// The file could not be opened or read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The IO error.
        #[source]
        source: std::io::Error,
    },
    /// More than `limit` bytes arrived: an endless or oversized input.
    #[error("{}: file too large (limit {limit} bytes)", path.display())]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// The limit in bytes.
        limit: u64,
    },
    /// The file is not UTF-8 text.
    #[error("{}: not UTF-8 text (byte {valid_up_to} is not valid UTF-8)", path.display())]
    NotUtf8 {
        /// The file.
        path: PathBuf,
        /// The length of its valid UTF-8 prefix.
        valid_up_to: usize,
    },
}

/// The marker of a [`Limited`] reader's over-limit error, so [`ReadError::from_io`] can tell it
/// from other IO errors.
#[derive(Debug)]
struct OverLimit {
    path: PathBuf,
    limit: u64,
}

impl std::fmt::Display for OverLimit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: file too large (limit {} bytes)",
            self.path.display(),
            self.limit
        )
    }
}

impl std::error::Error for OverLimit {}

impl ReadError {
    /// The typed error behind an IO error of a [`Limited`] reader (`TooLarge` for its over-limit
    /// error, `Io` for anything else), for parsers that wrap the reader's errors.
    pub fn from_io(path: &Path, source: std::io::Error) -> Self {
        if let Some(o) = source.get_ref().and_then(|e| e.downcast_ref::<OverLimit>()) {
            return Self::TooLarge {
                path: o.path.clone(),
                limit: o.limit,
            };
        }
        Self::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    /// Whether this is [`ReadError::TooLarge`].
    pub fn is_too_large(&self) -> bool {
        matches!(self, Self::TooLarge { .. })
    }
}

/// A reader that fails once more than `limit` bytes have been read from it (see [`open`]).
pub struct Limited<R> {
    inner: R,
    left: u64,
    limit: u64,
    path: PathBuf,
}

impl<R: Read> Limited<R> {
    /// Wraps `inner`, read as the file `path` (for the message), with `limit` bytes at most.
    pub fn new(inner: R, path: &Path, limit: u64) -> Self {
        Self {
            inner,
            left: limit,
            limit,
            path: path.to_path_buf(),
        }
    }
}

impl<R: Read> Read for Limited<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if buf.is_empty() {
            return Ok(0);
        }
        if self.left == 0 {
            // At the limit: one more byte means the file is larger than allowed.
            let mut probe = [0u8; 1];
            return match self.inner.read(&mut probe)? {
                0 => Ok(0),
                _ => Err(std::io::Error::new(
                    std::io::ErrorKind::FileTooLarge,
                    OverLimit {
                        path: self.path.clone(),
                        limit: self.limit,
                    },
                )),
            };
        }
        let max = buf
            .len()
            .min(usize::try_from(self.left).unwrap_or(usize::MAX));
        let n = self.inner.read(&mut buf[..max])?;
        self.left -= n as u64;
        Ok(n)
    }
}

/// Opens `path` for reading with at most `limit` bytes.
pub fn open(path: &Path, limit: u64) -> Result<Limited<std::fs::File>, ReadError> {
    let file = std::fs::File::open(path).map_err(|source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(Limited::new(file, path, limit))
}

/// The bytes of `path`, refused above `limit` bytes (read only up to `limit + 1`).
pub fn read_bytes(path: &Path, limit: u64) -> Result<Vec<u8>, ReadError> {
    let mut bytes = Vec::new();
    open(path, limit)?
        .read_to_end(&mut bytes)
        .map_err(|e| ReadError::from_io(path, e))?;
    Ok(bytes)
}

/// The text of `path`, refused above `limit` bytes or when it is not UTF-8.
pub fn read_text(path: &Path, limit: u64) -> Result<String, ReadError> {
    let bytes = read_bytes(path, limit)?;
    String::from_utf8(bytes).map_err(|e| ReadError::NotUtf8 {
        path: path.to_path_buf(),
        valid_up_to: e.utf8_error().valid_up_to(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endless_inputs_stop_at_the_limit() {
        let e = read_text(Path::new("/dev/zero"), 1000).unwrap_err();
        assert!(e.is_too_large(), "{e}");
        assert_eq!(
            e.to_string(),
            "/dev/zero: file too large (limit 1000 bytes)"
        );
        // A streaming reader: the typed error comes back from the IO error.
        let mut r = open(Path::new("/dev/zero"), 10).unwrap();
        let mut sink = Vec::new();
        let io = r.read_to_end(&mut sink).unwrap_err();
        assert_eq!(sink.len(), 10);
        assert!(ReadError::from_io(Path::new("x"), io).is_too_large());
    }

    #[test]
    fn files_at_the_limit_are_read_whole() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.txt");
        std::fs::write(&p, "12345").unwrap();
        assert_eq!(read_text(&p, 5).unwrap(), "12345");
        assert!(read_text(&p, 4).unwrap_err().is_too_large());
        std::fs::write(&p, [0xffu8, 0x41]).unwrap();
        let e = read_text(&p, 5).unwrap_err();
        assert!(
            matches!(e, ReadError::NotUtf8 { valid_up_to: 0, .. }),
            "{e}"
        );
        let e = read_text(&d.path().join("missing"), 5).unwrap_err();
        assert!(e.to_string().starts_with("cannot read "), "{e}");
    }

    #[cfg(unix)]
    #[test]
    fn a_fifo_with_an_endless_writer_is_refused_at_the_limit() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("fifo");
        let status = std::process::Command::new("mkfifo")
            .arg(&p)
            .status()
            .unwrap();
        assert!(status.success());
        let writer_path = p.clone();
        let writer = std::thread::spawn(move || {
            use std::io::Write as _;
            let mut f = std::fs::OpenOptions::new()
                .write(true)
                .open(writer_path)
                .unwrap();
            let chunk = [b'y'; 4096];
            // Ends when the reader closes its end (EPIPE).
            while f.write_all(&chunk).is_ok() {}
        });
        let e = read_bytes(&p, 1 << 20).unwrap_err();
        assert!(e.is_too_large(), "{e}");
        writer.join().unwrap();
    }
}
