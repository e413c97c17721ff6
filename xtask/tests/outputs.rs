//! Output discipline of the `cargo xtask` binary as a user meets it: a failed command leaves an
//! existing results directory exactly as it was, a rerun replaces the set and drops stale files,
//! and a closed stdout pipe ends the program quietly.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

mod common;
use common::{repo, xtask};

/// Every file below `dir` (relative name -> bytes).
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).expect("read_dir") {
            let p = e.expect("entry").path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().to_string_lossy().to_string();
                out.insert(rel, std::fs::read(&p).expect("read"));
            }
        }
    }
    out
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rollnash-outputs-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn a_failed_simulate_leaves_the_previous_results_intact() {
    let root = temp_dir("simulate");
    let out = root.join("results");
    let out_s = out.to_str().unwrap();
    let ok = xtask(&[
        "simulate",
        "scenarios/paper-scenario1.toml",
        "--controller",
        "lqr",
        "--out",
        out_s,
    ]);
    assert_eq!(
        ok.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let before = snapshot(&out);
    assert!(before.contains_key("trajectory.csv") && before.contains_key("metrics.json"));
    assert!(before.contains_key("manifest.json"));

    // A scenario that fails validation, a disturbance CSV that is one of the outputs, and a
    // scenario whose run is cut short by a controller override that does not parse: each fails,
    // and the directory is byte for byte what it was.
    let bad = root.join("bad.toml");
    std::fs::write(
        &bad,
        "name = \"bad\"\nduration_s = -1.0\n[reference]\nkind = \"hover\"\n[disturbance]\nkind = \"none\"\n",
    )
    .unwrap();
    let csv_in_out = out.join("trajectory.csv");
    let attempts: Vec<Vec<&str>> = vec![
        vec!["simulate", bad.to_str().unwrap(), "--out", out_s],
        vec![
            "simulate",
            "scenarios/paper-scenario1.toml",
            "--disturbance-csv",
            csv_in_out.to_str().unwrap(),
            "--out",
            out_s,
        ],
        vec![
            "simulate",
            "scenarios/paper-scenario1.toml",
            "--rho-w1",
            "x",
            "--out",
            out_s,
        ],
    ];
    for args in &attempts {
        let r = xtask(args);
        assert_ne!(r.status.code(), Some(0), "{args:?} succeeded");
        assert_eq!(snapshot(&out), before, "{args:?} changed {}", out.display());
    }
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn a_rerun_replaces_the_set_and_removes_stale_files() {
    let root = temp_dir("rerun");
    let out = root.join("r");
    let out_s = out.to_str().unwrap();
    let run = |controller: &str| {
        let r = xtask(&[
            "simulate",
            "scenarios/paper-scenario1.toml",
            "--controller",
            controller,
            "--mode",
            "cached",
            "--out",
            out_s,
        ]);
        assert_eq!(
            r.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&r.stderr)
        );
    };
    run("lqr");
    // A file the previous manifest lists but the next set does not write is removed; a user's
    // own file (not in any manifest) is kept.
    let manifest_path = out.join("manifest.json");
    let mut m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&manifest_path).unwrap()).unwrap();
    m["files"]
        .as_array_mut()
        .unwrap()
        .push(serde_json::json!({"name": "old-extra.csv", "bytes": 1}));
    std::fs::write(&manifest_path, m.to_string()).unwrap();
    std::fs::write(out.join("old-extra.csv"), "x").unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    run("nash");
    assert!(!out.join("old-extra.csv").exists());
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(metrics["controller"], "nash");
    let files = snapshot(&out);
    assert!(
        files.keys().all(|k| !k.contains(".tmp-")),
        "temporary files left: {:?}",
        files.keys().collect::<Vec<_>>()
    );
    std::fs::remove_dir_all(&root).ok();
}

#[cfg(unix)]
#[test]
fn a_closed_stdout_pipe_ends_the_program_quietly() {
    use std::os::unix::process::ExitStatusExt;
    for args in [
        vec!["linearize", "--json"],
        vec!["gains", "--json"],
        vec!["solve-game", "docs/examples/two_player_game.json", "--json"],
    ] {
        // The read end is closed before the program starts, so its first write meets a closed
        // pipe (`| head -1` closes it after the first line; a small output could otherwise fit
        // into the pipe's buffer before the reader goes away).
        let (reader, writer) = std::io::pipe().expect("pipe");
        drop(reader);
        let out = Command::new(env!("CARGO_BIN_EXE_xtask"))
            .args(&args)
            .current_dir(repo())
            .stdin(Stdio::null())
            .stdout(writer)
            .stderr(Stdio::piped())
            .output()
            .expect("run xtask");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert!(
            stderr.trim().is_empty(),
            "{args:?} printed on stderr: {stderr}"
        );
        // Killed by SIGPIPE, as cat or grep are (the shell reports status 141).
        assert_eq!(out.status.signal(), Some(13), "{args:?}: {:?}", out.status);
    }
}
