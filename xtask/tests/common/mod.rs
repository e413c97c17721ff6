//! What every `cargo xtask` CLI test needs: the repository root and a run of the built binary
//! there, with no standard input and no backtrace setting from the caller's environment.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// The workspace root (xtask/ is one level below it).
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask/ has a parent")
        .to_path_buf()
}

/// The binary under test: the one cargo built, or the one `ROLLNASH_XTASK_BIN` names (to check
/// that a test fails on an older build).
#[allow(dead_code)] // not every test file spawns the binary itself
pub fn binary() -> PathBuf {
    std::env::var_os("ROLLNASH_XTASK_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_xtask")))
}

/// Runs `cargo xtask ARGS` (the built binary) in the workspace root.
pub fn xtask(args: &[&str]) -> Output {
    Command::new(binary())
        .args(args)
        .current_dir(repo())
        .env_remove("RUST_BACKTRACE")
        .stdin(Stdio::null())
        .output()
        .expect("run xtask")
}
