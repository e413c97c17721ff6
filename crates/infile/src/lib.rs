//! # rollnash-infile
//!
//! Every input file of rollnash (scenario, validation and tuning specs, parameter and design
//! files, CSV data, run directories) is read through this crate, with a byte limit enforced on
//! the bytes actually read, never on the size the file reports: `/dev/zero`, a FIFO fed by an
//! endless writer or a growing file is refused with "file too large (limit L)" as soon as
//! L + 1 bytes have arrived, with memory bounded by L.
//!
//! - [`read_text`] and [`read_bytes`]: a whole file, for parsers that take a string.
//! - [`open`]: a [`Limited`] reader for streaming parsers: its `read` fails with an
//!   [`std::io::Error`] whose message is [`ReadError::TooLarge`]'s once the limit is passed, and
//!   [`ReadError::from_io`] recovers the typed error from it. [`open_lines`] adds a line limit
//!   ([`LINE_LIMIT`], [`ReadError::LineTooLong`]) for CSV and JSON lines, so that an input without
//!   line breaks cannot make a parser buffer gigabytes.
//! - The limits: [`TEXT_LIMIT`] for hand-written files (TOML, JSON specs), [`DATA_LIMIT`] for data
//!   (CSV, JSONL records).
//! - [`strict`]: fixed-length arrays (`[f64; 3]`, 3x3 inertia) that refuse a longer array as they
//!   refuse a shorter one, naming the length, where serde's own impl (with `toml`) drops the rest.
//!
//! What it does NOT do: it does not refuse special files as inputs (a FIFO with a finite writer,
//! `<(command)` in a shell, is a fine input), and it does not time out a FIFO that no one writes
//! to (opening it waits for a writer, as every Unix reader does).

#![cfg_attr(not(test), warn(unused_crate_dependencies))]

pub mod strict;

use std::io::Read;
use std::path::{Path, PathBuf};

/// Byte limit of hand-written input files (scenarios, specs, parameter and design files, game
/// files are dgame's own): 16 MiB, a thousand times the largest shipped one.
pub const TEXT_LIMIT: u64 = 16 << 20;

/// Byte limit of data files (waypoint and disturbance CSV of up to 1,000,000 rows, a run's
/// trajectory.csv, validation and tuning records): 4 GiB.
pub const DATA_LIMIT: u64 = 4 << 30;

/// Byte limit of one line of a line-oriented data file ([`open_lines`]: CSV, JSON lines): 1 MiB,
/// some eighty times the widest row rollnash writes (a 16-drone trajectory.csv row). Memory stays
/// bounded by this, not by [`DATA_LIMIT`], on an input without line breaks such as /dev/zero.
pub const LINE_LIMIT: u64 = 1 << 20;

/// `bytes` as a person reads a limit: `16 MiB`, `4 GiB`, `1000 bytes`.
pub fn fmt_bytes(bytes: u64) -> String {
    match bytes {
        b if b >= 1 << 30 && b % (1 << 30) == 0 => format!("{} GiB", b >> 30),
        b if b >= 1 << 20 && b % (1 << 20) == 0 => format!("{} MiB", b >> 20),
        b if b >= 1 << 10 && b % (1 << 10) == 0 => format!("{} KiB", b >> 10),
        b => format!("{b} bytes"),
    }
}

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
    #[error("{}: file too large (limit {})", path.display(), fmt_bytes(*.limit))]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// The limit in bytes.
        limit: u64,
    },
    /// A line of a line-oriented file ([`open_lines`]) is longer than `limit` bytes: not a data
    /// file of rollnash (or an endless input without line breaks).
    #[error(
        "{}: line {line} is longer than {} (not a CSV or JSON-lines data file)",
        path.display(),
        fmt_bytes(*.limit)
    )]
    LineTooLong {
        /// The file.
        path: PathBuf,
        /// The line (1-based).
        line: u64,
        /// The line limit in bytes.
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

/// The marker of a [`Limited`] reader's over-limit error (a `TooLarge` or `LineTooLong`
/// [`ReadError`]), so [`ReadError::from_io`] can tell it from other IO errors.
#[derive(Debug)]
struct OverLimit(ReadError);

impl std::fmt::Display for OverLimit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl std::error::Error for OverLimit {}

impl ReadError {
    /// The typed error behind an IO error of a [`Limited`] reader (`TooLarge` for its over-limit
    /// error, `Io` for anything else), for parsers that wrap the reader's errors.
    pub fn from_io(path: &Path, source: std::io::Error) -> Self {
        if let Some(OverLimit(e)) = source.get_ref().and_then(|e| e.downcast_ref::<OverLimit>()) {
            return match e {
                Self::TooLarge { path, limit } => Self::TooLarge {
                    path: path.clone(),
                    limit: *limit,
                },
                Self::LineTooLong { path, line, limit } => Self::LineTooLong {
                    path: path.clone(),
                    line: *line,
                    limit: *limit,
                },
                // Only the two above are ever wrapped.
                _ => Self::Io {
                    path: path.to_path_buf(),
                    source: std::io::Error::other(e.to_string()),
                },
            };
        }
        Self::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    /// Whether this is [`ReadError::TooLarge`] or [`ReadError::LineTooLong`] (an input over a
    /// limit).
    pub fn is_too_large(&self) -> bool {
        matches!(self, Self::TooLarge { .. } | Self::LineTooLong { .. })
    }
}

/// A reader that fails once more than `limit` bytes have been read from it (see [`open`]) or,
/// with a line limit ([`open_lines`]), once a line is longer than that.
pub struct Limited<R> {
    inner: R,
    left: u64,
    limit: u64,
    path: PathBuf,
    /// The line limit, and the bytes read since the last line break and the line number.
    line_limit: Option<u64>,
    in_line: u64,
    line: u64,
}

impl<R: Read> Limited<R> {
    /// Wraps `inner`, read as the file `path` (for the message), with `limit` bytes at most.
    pub fn new(inner: R, path: &Path, limit: u64) -> Self {
        Self {
            inner,
            left: limit,
            limit,
            path: path.to_path_buf(),
            line_limit: None,
            in_line: 0,
            line: 1,
        }
    }

    /// The same with lines of at most `line_limit` bytes (the line break not counted).
    pub fn with_line_limit(mut self, line_limit: u64) -> Self {
        self.line_limit = Some(line_limit);
        self
    }

    fn over(&self, e: ReadError) -> std::io::Error {
        std::io::Error::new(std::io::ErrorKind::FileTooLarge, OverLimit(e))
    }

    /// Counts the line breaks of `chunk`; fails when the current line passes the line limit.
    fn check_lines(&mut self, chunk: &[u8]) -> std::io::Result<()> {
        let Some(max) = self.line_limit else {
            return Ok(());
        };
        for piece in chunk.split_inclusive(|&b| b == b'\n') {
            let ends = piece.last() == Some(&b'\n');
            self.in_line += piece.len() as u64 - u64::from(ends);
            if self.in_line > max {
                let e = ReadError::LineTooLong {
                    path: self.path.clone(),
                    line: self.line,
                    limit: max,
                };
                return Err(self.over(e));
            }
            if ends {
                self.in_line = 0;
                self.line += 1;
            }
        }
        Ok(())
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
                _ => Err(self.over(ReadError::TooLarge {
                    path: self.path.clone(),
                    limit: self.limit,
                })),
            };
        }
        let max = buf
            .len()
            .min(usize::try_from(self.left).unwrap_or(usize::MAX));
        let n = self.inner.read(&mut buf[..max])?;
        self.left -= n as u64;
        self.check_lines(&buf[..n])?;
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

/// Opens the line-oriented data file `path` (CSV, JSON lines) with at most `limit` bytes and
/// lines of at most [`LINE_LIMIT`] bytes, so that memory stays bounded whatever arrives.
pub fn open_lines(path: &Path, limit: u64) -> Result<Limited<std::fs::File>, ReadError> {
    Ok(open(path, limit)?.with_line_limit(LINE_LIMIT))
}

/// The text of the JSON-lines file `path`, refused above `limit` bytes, with a line longer than
/// [`LINE_LIMIT`] or when it is not UTF-8: [`read_text`] whose memory a file without line breaks
/// (/dev/zero) cannot drive past the line limit.
pub fn read_text_lines(path: &Path, limit: u64) -> Result<String, ReadError> {
    let mut bytes = Vec::new();
    open_lines(path, limit)?
        .read_to_end(&mut bytes)
        .map_err(|e| ReadError::from_io(path, e))?;
    String::from_utf8(bytes).map_err(|e| ReadError::NotUtf8 {
        path: path.to_path_buf(),
        valid_up_to: e.utf8_error().valid_up_to(),
    })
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
    fn a_line_over_the_line_limit_is_refused_with_its_number() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("d.csv");
        std::fs::write(&p, "t,x\n0,1\n0123456789ABCDEF\n").unwrap();
        let read = |limit: u64| {
            let mut r = open(&p, 1000).unwrap().with_line_limit(limit);
            let mut sink = Vec::new();
            r.read_to_end(&mut sink)
                .map(|_| sink.len())
                .map_err(|e| ReadError::from_io(&p, e))
        };
        assert_eq!(read(16).unwrap(), 25, "a line of exactly the limit is read");
        let e = read(15).unwrap_err();
        assert!(
            matches!(
                e,
                ReadError::LineTooLong {
                    line: 3,
                    limit: 15,
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.is_too_large());
        assert!(
            e.to_string().ends_with(
                "d.csv: line 3 is longer than 15 bytes (not a CSV or JSON-lines data file)"
            ),
            "{e}"
        );
        // /dev/zero has no line break: refused after LINE_LIMIT bytes, not DATA_LIMIT.
        let mut r = open_lines(Path::new("/dev/zero"), DATA_LIMIT).unwrap();
        let mut sink = Vec::new();
        let e = ReadError::from_io(
            Path::new("/dev/zero"),
            r.read_to_end(&mut sink).unwrap_err(),
        );
        assert_eq!(
            e.to_string(),
            "/dev/zero: line 1 is longer than 1 MiB (not a CSV or JSON-lines data file)"
        );
        assert!(
            sink.len() as u64 <= LINE_LIMIT + 64 * 1024,
            "{}",
            sink.len()
        );
        assert_eq!(fmt_bytes(4 << 30), "4 GiB");
        assert_eq!(fmt_bytes(1000), "1000 bytes");
    }

    #[test]
    fn endless_inputs_stop_at_the_limit() {
        let e = read_text(Path::new("/dev/zero"), 1000).unwrap_err();
        assert!(e.is_too_large(), "{e}");
        assert_eq!(
            e.to_string(),
            "/dev/zero: file too large (limit 1000 bytes)"
        );
        let e = read_text(Path::new("/dev/zero"), TEXT_LIMIT).unwrap_err();
        assert_eq!(e.to_string(), "/dev/zero: file too large (limit 16 MiB)");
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
