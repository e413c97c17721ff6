//! The table of rejected inputs: every `tests/bad-inputs/*.toml` file is one bad invocation of
//! `cargo xtask` with the exit status and the message fragments it must produce.
//!
//! A case file has the fields
//!
//! ```toml
//! description = "what is wrong with the input"
//! args = ["simulate", "{case}/scenario.toml", "--out", "{case}/out"]
//! status = 1                                   # the documented exit status (README, "Errors and exit statuses")
//! stderr = ["reference.circumradius_m", "> 0"] # fragments that must all appear on stderr
//! stderr_absent = []                           # fragments that must not appear (optional)
//! stdout = []                                  # fragments that must appear on stdout (optional)
//! stdout_absent = []                           # fragments that must not appear on stdout (optional)
//! env = { RUST_BACKTRACE = "1" }               # extra environment (optional)
//! absent = ["{case}/out"]                      # paths that must not exist afterwards (optional)
//! present = ["{case}/out/metrics.json"]        # paths that must exist afterwards (optional; a
//!                                              # flagged run, status 3, still writes its files)
//! [files]                                      # input files written into {case} first (optional)
//! "scenario.toml" = """ ... """
//! ```
//!
//! `{case}` is a fresh temporary directory holding the case's `[files]`; `{repo}` is the repository
//! root, which is also the working directory. Every case must finish within [`TIMEOUT`], must not
//! panic ("panicked at") and must not print a backtrace.

use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// No bad input may take longer than this to be rejected.
const TIMEOUT: Duration = Duration::from_secs(60);

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Case {
    description: String,
    args: Vec<String>,
    status: i32,
    #[serde(default)]
    stderr: Vec<String>,
    #[serde(default)]
    stderr_absent: Vec<String>,
    #[serde(default)]
    stdout: Vec<String>,
    #[serde(default)]
    stdout_absent: Vec<String>,
    #[serde(default)]
    env: BTreeMap<String, String>,
    #[serde(default)]
    absent: Vec<String>,
    #[serde(default)]
    present: Vec<String>,
    #[serde(default)]
    files: BTreeMap<String, String>,
}

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask/ has a parent")
        .to_path_buf()
}

fn expand(s: &str, case_dir: &Path, repo: &Path) -> String {
    s.replace("{case}", &case_dir.display().to_string())
        .replace("{repo}", &repo.display().to_string())
}

/// Runs one case; returns what went wrong (empty: the case passed).
fn run_case(name: &str, case: &Case, repo: &Path) -> Vec<String> {
    let dir =
        std::env::temp_dir().join(format!("rollnash-bad-input-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    for (file, text) in &case.files {
        let path = dir.join(file);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).expect("case sub-directory");
        }
        std::fs::write(&path, expand(text, &dir, repo)).expect("case file");
    }
    let args: Vec<String> = case.args.iter().map(|a| expand(a, &dir, repo)).collect();
    // Captured in files beside the case (not pipes), so a chatty child can never block.
    let out_path = dir.join(".stdout");
    let err_path = dir.join(".stderr");
    let mut child = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(&args)
        .current_dir(repo)
        .env_remove("RUST_BACKTRACE")
        .env_remove("RUST_LIB_BACKTRACE")
        .envs(&case.env)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out_path).expect("stdout file"))
        .stderr(std::fs::File::create(&err_path).expect("stderr file"))
        .spawn()
        .expect("spawn xtask");
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break Some(s);
        }
        if start.elapsed() > TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let stdout = std::fs::read_to_string(&out_path).unwrap_or_default();
    let stderr = std::fs::read_to_string(&err_path).unwrap_or_default();
    let mut problems = Vec::new();
    match status {
        None => problems.push(format!("did not finish within {TIMEOUT:?}")),
        Some(s) if s.code() != Some(case.status) => problems.push(format!(
            "exit status {:?}, expected {}",
            s.code(),
            case.status
        )),
        Some(_) => {}
    }
    for f in &case.stderr {
        let f = expand(f, &dir, repo);
        if !stderr.contains(&f) {
            problems.push(format!("stderr lacks {f:?}"));
        }
    }
    for f in &case.stdout {
        let f = expand(f, &dir, repo);
        if !stdout.contains(&f) {
            problems.push(format!("stdout lacks {f:?}"));
        }
    }
    for f in &case.stdout_absent {
        if stdout.contains(f.as_str()) {
            problems.push(format!("stdout contains {f:?}"));
        }
    }
    let always_absent = ["panicked at", "stack backtrace"];
    for f in case
        .stderr_absent
        .iter()
        .map(String::as_str)
        .chain(always_absent)
    {
        if stderr.contains(f) {
            problems.push(format!("stderr contains {f:?}"));
        }
    }
    for p in &case.absent {
        let p = expand(p, &dir, repo);
        if Path::new(&p).exists() {
            problems.push(format!("{p} exists afterwards"));
        }
    }
    for p in &case.present {
        let p = expand(p, &dir, repo);
        if !Path::new(&p).exists() {
            problems.push(format!("{p} does not exist afterwards"));
        }
    }
    if !problems.is_empty() {
        problems.push(format!("args: {args:?}\n  stderr:\n{stderr}"));
    }
    let _ = std::fs::remove_dir_all(&dir);
    problems
}

#[test]
fn every_bad_input_is_rejected_as_documented() {
    let repo = repo_root();
    let cases_dir = repo.join("tests/bad-inputs");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&cases_dir)
        .expect("tests/bad-inputs exists")
        .map(|e| e.expect("dir entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    assert!(!paths.is_empty(), "no cases in {}", cases_dir.display());
    let mut failures = Vec::new();
    for path in &paths {
        let name = path
            .file_stem()
            .expect("a file name")
            .to_string_lossy()
            .to_string();
        let text = std::fs::read_to_string(path).expect("case file");
        let case: Case = match toml::from_str(&text) {
            Ok(c) => c,
            Err(e) => {
                failures.push(format!("{name}: unreadable case file: {e}"));
                continue;
            }
        };
        if case.description.trim().is_empty() {
            failures.push(format!("{name}: empty description"));
            continue;
        }
        let problems = run_case(&name, &case, &repo);
        if !problems.is_empty() {
            failures.push(format!(
                "{name} ({}):\n  {}",
                case.description,
                problems.join("\n  ")
            ));
        }
    }
    println!("{} bad-input cases, {} failed", paths.len(), failures.len());
    assert!(
        failures.is_empty(),
        "{} of {} bad-input cases failed:\n{}",
        failures.len(),
        paths.len(),
        failures.join("\n")
    );
}

/// The good case beside the table: a `--params` file with a `drones` array sets N (no `--drones`),
/// every size of `linearize --json` is N's, the file's own drones are used, and `--drones N` and
/// `--fs` agree with it.
#[test]
fn a_fleet_params_file_sets_the_number_of_drones() {
    let dir = std::env::temp_dir().join(format!("rollnash-fleet-params-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let file = dir.join("fleet.toml");
    let text = "m_p = 0.3\n\n[[drones]]\nm_q = 0.6\ninertia_q = [0.003, 0.003, 0.005]\n\n\
                [[drones]]\nazimuth_deg = 100\n\n[[drones]]\nl_r = 1.2\n\n[[drones]]\n";
    std::fs::write(&file, text).expect("fleet file");
    let run = |extra: &[&str]| -> serde_json::Value {
        let out = Command::new(env!("CARGO_BIN_EXE_xtask"))
            .args(["linearize", "--json", "--params"])
            .arg(&file)
            .args(extra)
            .current_dir(repo_root())
            .output()
            .expect("run xtask");
        assert!(
            out.status.success(),
            "{extra:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).expect("one JSON object")
    };
    let o = run(&[]);
    let n = 4;
    let (nx, nu) = (2 * (3 + 5 * n), 4 * n);
    assert_eq!(o["drones"], n);
    let len = |k: &str| o[k].as_array().map_or(0, Vec::len);
    assert_eq!(len("state_names"), nx);
    assert_eq!(len("input_names"), nu);
    assert_eq!(len("tensions"), n);
    assert_eq!(o["trim"]["x"].as_array().map(Vec::len), Some(nx));
    assert_eq!(o["trim"]["u"].as_array().map(Vec::len), Some(nu));
    for (key, cols) in [
        ("A", nx),
        ("B_u", nu),
        ("B_w", 3),
        ("A_d", nx),
        ("B_ud", nu),
    ] {
        let rows = o[key].as_array().expect("rows");
        assert_eq!(rows.len(), nx, "{key}");
        assert!(
            rows.iter()
                .all(|r| r.as_array().map(Vec::len) == Some(cols)),
            "{key}"
        );
    }
    assert_eq!(o["input_names"][nu - 1], "Mz4");
    // The file's drones, with their defaults: Drone 2 at the given azimuth, Drone 3 at the polygon's.
    let d = &o["params"]["drones"];
    assert_eq!(o["params"]["m_p"], 0.3);
    assert_eq!(d[0]["m_q"], 0.6);
    assert_eq!(d[0]["inertia_q"][1][1], 0.003);
    assert_eq!(d[1]["azimuth_deg"], 100.0);
    assert_eq!(d[2]["azimuth_deg"], 180.0);
    assert_eq!(d[2]["l_r"], 1.2);
    assert_eq!(d[3]["m_q"], 0.55);
    // --drones 4 agrees; --fs overrides the file's f_s.
    assert_eq!(run(&["--drones", "4"]), o);
    assert_eq!(run(&["--fs", "40"])["params"]["f_s"], 40.0);
    let _ = std::fs::remove_dir_all(&dir);
}
