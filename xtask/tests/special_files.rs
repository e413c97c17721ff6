//! Outputs that are not regular files, and runs that are interrupted (issue 26): a symlink, a
//! FIFO or a device at an output path is refused before any work and left as it was; the
//! staging files of an interrupted run are removed by Ctrl-C on the way out and, when a kill
//! left them, by the next run into the same directory.
//!
//! Set `ROLLNASH_XTASK_BIN` to run these tests against another build of the binary.

use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{binary, xtask};

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rollnash-special-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn mkfifo(path: &Path) {
    let ok = Command::new("mkfifo").arg(path).status().expect("mkfifo");
    assert!(ok.success(), "mkfifo {}", path.display());
}

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The names in `dir` that begin with `.tmp-`.
fn temporaries(dir: &Path) -> Vec<String> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut v: Vec<String> = entries
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".tmp-"))
        .collect();
    v.sort();
    v
}

/// `cargo xtask simulate SCENARIO EXTRA... --out OUT`.
fn simulate(scenario: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["simulate", scenario.to_str().unwrap()];
    args.extend(extra);
    args.extend(["--out", out.to_str().unwrap()]);
    xtask(&args)
}

/// A hover scenario of `duration_s` seconds, written into `dir`.
fn hover(dir: &Path, duration_s: f64) -> PathBuf {
    let p = dir.join("hover.toml");
    std::fs::write(
        &p,
        format!(
            "name = \"hover\"\nduration_s = {duration_s}\n[reference]\nkind = \"hover\"\n\
             [disturbance]\nkind = \"none\"\n"
        ),
    )
    .unwrap();
    p
}

#[test]
fn export_game_refuses_a_fifo_and_a_symlink_and_leaves_them_as_they_were() {
    let root = temp_dir("export");
    let fifo = root.join("game.fifo");
    mkfifo(&fifo);
    let out = xtask(&["gains", "--export-game", fifo.to_str().unwrap()]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("--export-game") && err.contains("is a FIFO"),
        "{err}"
    );
    assert!(err.contains("not replaced"), "{err}");
    let ft = std::fs::symlink_metadata(&fifo).unwrap().file_type();
    assert!(ft.is_fifo(), "the FIFO was replaced");

    let target = root.join("precious.json");
    std::fs::write(&target, "keep me\n").unwrap();
    let link = root.join("game.json");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let out = xtask(&["gains", "--export-game", link.to_str().unwrap()]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("is a symbolic link"), "{err}");
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "keep me\n");
}

#[test]
fn simulate_refuses_a_symlinked_output_directory_and_a_symlinked_output_file() {
    let root = temp_dir("simulate");
    let scenario = hover(&root, 0.2);
    let real = root.join("real");
    std::fs::create_dir(&real).unwrap();
    let link = root.join("results");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    let out = simulate(&scenario, &link, &[]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("--out") && err.contains("is a symbolic link"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_dir(&real).unwrap().count(),
        0,
        "wrote through the link"
    );

    // An output file of the set that is a link to a file outside the directory.
    let dir = root.join("out");
    std::fs::create_dir(&dir).unwrap();
    let outside = root.join("outside.csv");
    std::fs::write(&outside, "mine\n").unwrap();
    std::os::unix::fs::symlink(&outside, dir.join("trajectory.csv")).unwrap();
    let out = simulate(&scenario, &dir, &[]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("trajectory.csv exists and is a symbolic link"),
        "{err}"
    );
    assert!(!err.contains("hover with"), "the run started: {err}");
    let ft = std::fs::symlink_metadata(dir.join("trajectory.csv"))
        .unwrap()
        .file_type();
    assert!(ft.is_symlink(), "the link was replaced");
    assert_eq!(std::fs::read_to_string(&outside).unwrap(), "mine\n");
    assert!(!dir.join("metrics.json").exists());
}

#[test]
fn the_next_run_removes_the_staging_files_a_killed_run_left() {
    let root = temp_dir("stale");
    let scenario = hover(&root, 0.2);
    let dir = root.join("out");
    let run = || simulate(&scenario, &dir, &["--controller", "lqr"]);
    let first = run();
    assert_eq!(first.status.code(), Some(0), "{}", stderr(&first));
    // What a kill during staging leaves: this scheme's temporaries of planned or listed names...
    let stale = [
        ".tmp-Ab12Cd-trajectory.csv",
        ".tmp-Zz99Yy-manifest.json",
        ".tmp-probe-Qq11Ww",
    ];
    for n in stale {
        std::fs::write(dir.join(n), "half-written").unwrap();
    }
    std::fs::create_dir(dir.join(".tmp-figures-Rr22Tt")).unwrap();
    std::fs::write(dir.join(".tmp-figures-Rr22Tt/f.svg"), "<svg/>").unwrap();
    // ...and files that only look alike: not this scheme's, so they are the user's and stay.
    let kept = [".tmp-Ab12Cd-notes.txt", ".tmp-keep.txt"];
    for n in kept {
        std::fs::write(dir.join(n), "user's").unwrap();
    }
    let second = run();
    assert_eq!(second.status.code(), Some(0), "{}", stderr(&second));
    assert_eq!(temporaries(&dir), kept.map(String::from).to_vec());
    for n in kept {
        assert_eq!(std::fs::read_to_string(dir.join(n)).unwrap(), "user's");
    }
}

#[test]
fn ctrl_c_during_simulate_removes_the_staging_files_and_exits_130() {
    let root = temp_dir("interrupt");
    // Long enough that its report (the animation) takes seconds while the run's files are staged.
    let scenario = hover(&root, 120.0);
    let dir = root.join("out");
    let mut child = Command::new(binary())
        .args([
            "simulate",
            scenario.to_str().unwrap(),
            "--controller",
            "lqr",
            "--out",
            dir.to_str().unwrap(),
        ])
        .current_dir(common::repo())
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn xtask");
    let start = Instant::now();
    let seen = loop {
        let t = temporaries(&dir);
        if t.iter().any(|n| n.contains("trajectory.csv")) {
            break t;
        }
        if child.try_wait().unwrap().is_some() || start.elapsed() > Duration::from_secs(300) {
            let _ = child.kill();
            panic!("no staging file seen before simulate ended");
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let pid = child.id().to_string();
    let killed = Command::new("kill").args(["-INT", &pid]).status().unwrap();
    assert!(killed.success());
    let out = child.wait_with_output().unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(130), "seen {seen:?}; {err}");
    assert!(err.contains("interrupted"), "{err}");
    assert_eq!(temporaries(&dir), Vec::<String>::new(), "{err}");
    assert!(!dir.join("manifest.json").exists(), "a set was committed");
}

#[test]
fn a_non_utf8_output_path_works_and_the_manifest_says_it_was_recorded_lossily() {
    use std::ffi::OsStr;
    use std::os::unix::ffi::OsStrExt;
    let root = temp_dir("non-utf8");
    let scenario = hover(&root, 0.2);
    let dir = root.join(OsStr::from_bytes(b"out-\xff\xfe"));
    let out = Command::new(binary())
        .arg("simulate")
        .arg(&scenario)
        .args(["--controller", "lqr", "--out"])
        .arg(&dir)
        .current_dir(common::repo())
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(0), "{err}");
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap();
    let command: Vec<&str> = manifest["command"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert!(
        command.iter().any(|a| a.ends_with("out-\u{fffd}\u{fffd}")),
        "{command:?}"
    );
    assert!(
        manifest["command_lossy"]
            .as_str()
            .is_some_and(|s| s.contains("not UTF-8")),
        "{manifest}"
    );
}

/// Runs `args` with the address space capped at 3 GiB, so an input read to its end (or a 4 GiB
/// buffer) fails the test instead of the machine.
fn capped(args: &[&std::ffi::OsStr]) -> (Option<i32>, String, Duration) {
    let start = Instant::now();
    let mut cmd = Command::new("bash");
    cmd.arg("-c")
        .arg("ulimit -v 3145728 && exec \"$@\"")
        .arg("capped")
        .arg(binary())
        .args(args)
        .current_dir(common::repo())
        .stdin(Stdio::null());
    let out = cmd.output().unwrap();
    (out.status.code(), stderr(&out), start.elapsed())
}

#[test]
fn endless_inputs_are_refused_at_their_limit_with_bounded_memory() {
    let root = temp_dir("endless");
    let zero = Path::new("/dev/zero");
    let link = |name: &str| {
        let p = root.join(name);
        std::os::unix::fs::symlink(zero, &p).unwrap();
        p
    };
    let scenario = link("scenario.toml");
    let params = link("params.json");
    let game = link("game.json");
    let spec = link("spec.toml");
    // A scenario whose waypoint CSV is endless, and a run directory whose trajectory is.
    link("path.csv");
    let waypoints = root.join("waypoints.toml");
    std::fs::write(
        &waypoints,
        "name = \"w\"\nduration_s = 1.0\n[reference]\nkind = \"waypoints\"\nfile = \"path.csv\"\n\
         [disturbance]\nkind = \"none\"\n",
    )
    .unwrap();
    let run = root.join("run");
    let hover = hover(&root, 0.2);
    let made = simulate(&hover, &run, &["--controller", "lqr"]);
    assert_eq!(made.status.code(), Some(0), "{}", stderr(&made));
    std::fs::remove_file(run.join("trajectory.csv")).unwrap();
    std::os::unix::fs::symlink(zero, run.join("trajectory.csv")).unwrap();
    let out = root.join("out");
    let o = out.as_os_str();
    let gif = root.join("a.gif");
    let cases: Vec<(Vec<&std::ffi::OsStr>, &str)> = vec![
        (
            vec![
                "simulate".as_ref(),
                scenario.as_os_str(),
                "--out".as_ref(),
                o,
            ],
            "scenario.toml: file too large (limit 16 MiB)",
        ),
        (
            vec![
                "linearize".as_ref(),
                "--params".as_ref(),
                params.as_os_str(),
            ],
            "params.json: file too large (limit 16 MiB)",
        ),
        (
            vec!["solve-game".as_ref(), game.as_os_str()],
            "game.json: file too large",
        ),
        (
            vec!["validate".as_ref(), spec.as_os_str(), "--out".as_ref(), o],
            "spec.toml: file too large",
        ),
        (
            vec!["tune".as_ref(), spec.as_os_str(), "--out".as_ref(), o],
            "spec.toml: file too large (limit 16 MiB)",
        ),
        (
            vec![
                "simulate".as_ref(),
                waypoints.as_os_str(),
                "--out".as_ref(),
                o,
            ],
            "path.csv: line 1 is longer than 1 MiB",
        ),
        (
            vec![
                "animate".as_ref(),
                run.as_os_str(),
                "--out".as_ref(),
                gif.as_os_str(),
            ],
            "trajectory.csv: line 1 is longer than 1 MiB",
        ),
    ];
    for (args, expected) in &cases {
        let (code, err, took) = capped(args);
        assert_eq!(code, Some(1), "{args:?}: {err}");
        assert!(
            err.contains(expected),
            "{args:?}: expected {expected:?} in {err}"
        );
        assert!(!err.contains("panicked"), "{err}");
        // Generous for a slow machine: 16 MiB of zeros is read in milliseconds.
        assert!(took < Duration::from_secs(30), "{args:?} took {took:?}");
    }
    assert!(!out.exists(), "an output directory was created");
}

#[test]
fn tune_refuses_a_checkpoint_that_is_a_symlink_and_appends_nothing_through_it() {
    let root = temp_dir("tune-checkpoint");
    let out = root.join("out");
    std::fs::create_dir(&out).unwrap();
    let outside = root.join("outside.jsonl");
    std::fs::write(&outside, "").unwrap();
    std::os::unix::fs::symlink(&outside, out.join("checkpoint.jsonl")).unwrap();
    let o = xtask(&[
        "tune",
        "tuning/paper-scenario2.toml",
        "--quick",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("checkpoint.jsonl: exists and is a symbolic link"),
        "{err}"
    );
    assert_eq!(
        std::fs::read(&outside).unwrap(),
        b"",
        "appended through the link"
    );
}
