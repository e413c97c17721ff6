//! Repository checks as tests: properties of the source tree itself.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The crates' source roots: every `crates/*/src` and `xtask/src`.
fn source_roots() -> Vec<PathBuf> {
    let mut roots: Vec<PathBuf> = std::fs::read_dir(root().join("crates"))
        .expect("crates/")
        .map(|e| e.expect("entry").path().join("src"))
        .filter(|p| p.is_dir())
        .collect();
    roots.push(root().join("xtask/src"));
    roots.sort();
    roots
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).expect("read_dir") {
        let p = e.expect("entry").path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a source file below `src` (`lib.rs`/`main.rs` -> [], `a.rs` and
/// `a/mod.rs` -> [a], `a/b.rs` -> [a, b]).
fn module_path(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).expect("below src");
    let mut parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().to_string())
        .collect();
    let last = parts.pop().expect("a file name");
    let stem = last.trim_end_matches(".rs").to_string();
    if !(parts.is_empty() && (stem == "lib" || stem == "main")) && stem != "mod" {
        parts.push(stem);
    }
    parts
}

/// Code without comments, strings kept (paths never hide in strings here).
fn strip_comments(text: &str) -> String {
    text.lines()
        .map(|l| match l.find("//") {
            Some(i) => &l[..i],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The modules a file refers to through `crate::a::b` or `super::a` paths, resolved to the longest
/// known module path.
fn references(
    code: &str,
    me: &[String],
    modules: &BTreeSet<Vec<String>>,
    is_mod_rs_like: bool,
) -> BTreeSet<Vec<String>> {
    let mut out = BTreeSet::new();
    let bytes = code.as_bytes();
    let idents = |start: usize| -> Vec<String> {
        let mut segs = Vec::new();
        let mut i = start;
        loop {
            let s = i;
            while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                i += 1;
            }
            if i == s {
                break;
            }
            segs.push(code[s..i].to_string());
            if code[i..].starts_with("::") {
                i += 2;
            } else {
                break;
            }
        }
        segs
    };
    let resolve = |base: Vec<String>, segs: Vec<String>| -> Option<Vec<String>> {
        let mut best = None;
        let mut p = base.clone();
        if modules.contains(&p) {
            best = Some(p.clone());
        }
        for s in segs {
            p.push(s);
            if modules.contains(&p) {
                best = Some(p.clone());
            }
        }
        best
    };
    for (i, _) in code.match_indices("crate::") {
        let prev = code[..i].chars().last();
        if prev.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_') {
            continue;
        }
        let segs = idents(i + "crate::".len());
        if let Some(m) = resolve(Vec::new(), segs) {
            out.insert(m);
        }
    }
    for (i, _) in code.match_indices("super::") {
        let prev = code[..i].chars().last();
        if prev.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_' || c == ':') {
            continue;
        }
        // `super` of a module file a/b.rs is a; inline `mod tests` blocks are skipped below.
        let mut base = me.to_vec();
        if !is_mod_rs_like {
            base.pop();
        }
        let segs = idents(i + "super::".len());
        if let Some(m) = resolve(base, segs) {
            out.insert(m);
        }
    }
    out
}

fn is_ancestor(a: &[String], b: &[String]) -> bool {
    a.len() < b.len() && b[..a.len()] == *a
}

/// Sibling modules of one crate that import each other (directly or through a chain) make the
/// crate's parts impossible to understand or test one at a time: the module graph of every crate
/// (edges between modules of which neither contains the other) must be acyclic.
#[test]
fn no_import_loops_inside_any_crate() {
    let mut loops = Vec::new();
    for src in source_roots() {
        let mut files = Vec::new();
        rust_files(&src, &mut files);
        let modules: BTreeSet<Vec<String>> = files.iter().map(|f| module_path(&src, f)).collect();
        let mut edges: BTreeMap<Vec<String>, BTreeSet<Vec<String>>> = BTreeMap::new();
        for f in &files {
            let me = module_path(&src, f);
            let text = std::fs::read_to_string(f).expect("source");
            // Unit-test modules may use their parent freely: cut at the first `#[cfg(test)]`.
            let code = strip_comments(&text);
            let code = code.split("#[cfg(test)]").next().unwrap_or("");
            let stem_is_mod = f
                .file_name()
                .is_some_and(|n| n == "mod.rs" || n == "lib.rs" || n == "main.rs");
            for r in references(code, &me, &modules, stem_is_mod) {
                if r != me && !is_ancestor(&r, &me) && !is_ancestor(&me, &r) {
                    edges.entry(me.clone()).or_default().insert(r);
                }
            }
        }
        // Depth-first search for a cycle; report each cycle once by its smallest member.
        let mut reported = BTreeSet::new();
        for start in edges.keys() {
            let mut stack = vec![(start.clone(), vec![start.clone()])];
            while let Some((node, path)) = stack.pop() {
                for next in edges.get(&node).into_iter().flatten() {
                    if next == start {
                        let mut cycle = path.clone();
                        let key: BTreeSet<_> = cycle.iter().cloned().collect();
                        if reported.insert(key) {
                            cycle.push(start.clone());
                            let names: Vec<String> = cycle
                                .iter()
                                .map(|m| {
                                    if m.is_empty() {
                                        "<root>".into()
                                    } else {
                                        m.join("::")
                                    }
                                })
                                .collect();
                            loops.push(format!("{}: {}", src.display(), names.join(" -> ")));
                        }
                    } else if !path.contains(next) && path.len() < 12 {
                        let mut p = path.clone();
                        p.push(next.clone());
                        stack.push((next.clone(), p));
                    }
                }
            }
        }
    }
    assert!(
        loops.is_empty(),
        "import loops inside crates:\n{}",
        loops.join("\n")
    );
}

/// Absolute paths that every Linux machine has (kernel interfaces, standard programs such as
/// `/usr/bin/time`): naming them is not naming one machine's file system.
const SYSTEM_PATHS: [&str; 4] = ["/proc/", "/sys/", "/dev/", "/usr/bin/"];

/// The problems of a page meant to outlive the machine and the tracker it was written with: an
/// absolute path of one machine (`/work/...`, `/tmp/...`, `~/...`) or an issue tag (`issue 12`,
/// `issues 3`, `#14`), each as "line N: what `token`: the line".
fn machine_paths_and_issue_tags(text: &str) -> Vec<String> {
    // A token starts after a space or an opening delimiter (so `https://`, `1/f_s` and `m/s` are
    // not paths, and `a/#1` is not a tag).
    let starts_token =
        |prev: Option<char>| prev.is_none_or(|c| c.is_whitespace() || "([{`'\"=<,;".contains(c));
    let token_at = |line: &str, i: usize| -> String {
        line[i..]
            .chars()
            .take_while(|c| !c.is_whitespace() && !")]}`'\",;".contains(*c))
            .collect()
    };
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let mut problems: Vec<String> = Vec::new();
        // `issue 12`, `issues 3`, `issue #4`, `(issue N)`: the word, blanks, an optional `#`, a
        // digit. ASCII lowercase keeps every byte offset of `line`.
        let lower = line.to_ascii_lowercase();
        let mut tagged = Vec::new();
        let mut from = 0;
        while let Some(k) = lower[from..].find("issue") {
            let at = from + k;
            from = at + "issue".len();
            if lower[..at]
                .chars()
                .next_back()
                .is_some_and(char::is_alphanumeric)
            {
                continue;
            }
            let rest = lower[from..].strip_prefix('s').unwrap_or(&lower[from..]);
            let trimmed = rest.trim_start();
            if trimmed.len() == rest.len() {
                continue; // no blank after the word: `issue's`, `issued`
            }
            let number = trimmed.strip_prefix('#').unwrap_or(trimmed);
            if number.starts_with(|d: char| d.is_ascii_digit()) {
                let end = lower.len() - number.len()
                    + number.chars().take_while(char::is_ascii_digit).count();
                problems.push(format!("issue tag `{}`", &line[at..end]));
                tagged.push(at..end);
            }
        }
        for (i, c) in line.char_indices() {
            let prev = line[..i].chars().next_back();
            let next = line[i + c.len_utf8()..].chars().next();
            if !starts_token(prev) {
                continue;
            }
            let path_start = match c {
                '/' => next.is_some_and(|d| d.is_alphanumeric() || "._~".contains(d)),
                '~' => next == Some('/'),
                _ => false,
            };
            if path_start {
                let token = token_at(line, i);
                if !SYSTEM_PATHS.iter().any(|p| token.starts_with(p)) {
                    problems.push(format!("absolute path of a machine `{token}`"));
                }
            }
            if c == '#' && !tagged.iter().any(|r| r.contains(&i)) {
                let digits: String = line[i + 1..]
                    .chars()
                    .take_while(char::is_ascii_digit)
                    .collect();
                let after = line[i + 1 + digits.len()..].chars().next();
                if !digits.is_empty() && after.is_none_or(|d| !d.is_alphanumeric()) {
                    problems.push(format!("issue tag `#{digits}`"));
                }
            }
        }
        for p in problems {
            out.push(format!("line {}: {p}: {line}", n + 1));
        }
    }
    out
}

/// docs/performance.md is read on other machines, long after the work that produced a figure:
/// a path of the machine it was measured on, or an issue number, tells that reader nothing.
#[test]
fn performance_doc_names_no_machine_path_and_no_issue() {
    let text = std::fs::read_to_string(root().join("docs/performance.md")).expect("performance.md");
    let problems = machine_paths_and_issue_tags(&text);
    assert!(
        problems.is_empty(),
        "docs/performance.md (describe the machine and the command instead):\n{}",
        problems.join("\n")
    );
}

/// The check above finds what it is for and nothing else.
#[test]
fn machine_path_and_issue_check_finds_them() {
    let bad = [
        "CARGO_TARGET_DIR=/work/target-mperf",
        "--out /tmp/perf1 --no-plots",
        "(/var/log/apt/history.log: 00:14)",
        "`~/rollnash/target`",
        "met (issue 12)",
        "Issues 3 and 4",
        "the issue #15 target",
        "a target (#14)",
    ];
    for line in bad {
        assert_eq!(machine_paths_and_issue_tags(line).len(), 1, "{line}");
    }
    let problem = &machine_paths_and_issue_tags("x\n--out /tmp/perf1 --no-plots")[0];
    assert_eq!(
        problem,
        "line 2: absolute path of a machine `/tmp/perf1`: --out /tmp/perf1 --no-plots"
    );
    let good = [
        "`/usr/bin/time cargo xtask reproduce-paper`",
        "from `/proc/thread-self/schedstat`, 20 ms at 1/f_s, 23.7 GFLOP/s",
        "https://example.invalid/rollnash and docs/performance.md",
        "the issue's target; the paper's issue; ## 12. Heading; colour #1f77b4",
        "`target/release/xtask validate validation/perf.toml --out DIR1`",
    ];
    for line in good {
        assert_eq!(
            machine_paths_and_issue_tags(line),
            Vec::<String>::new(),
            "{line}"
        );
    }
}

/// The size a thin `xtask/src` may have (every file, tests included): xtask is the command line,
/// each subcommand module parsing and checking its flags, calling a library, printing and
/// committing its output set; reports, tables and run loops belong to the library crates.
const XTASK_MAX_LINES: usize = 1_500;

/// xtask stays thin: its source is at most [`XTASK_MAX_LINES`] lines.
#[test]
fn xtask_does_not_grow() {
    let mut files = Vec::new();
    rust_files(&root().join("xtask/src"), &mut files);
    let lines: usize = files
        .iter()
        .map(|f| std::fs::read_to_string(f).expect("source").lines().count())
        .sum();
    assert!(
        lines <= XTASK_MAX_LINES,
        "xtask/src holds {lines} lines of Rust, over its limit of {XTASK_MAX_LINES}: move what \
         is not flag parsing, printing or committing an output set into a library crate"
    );
}

/// The largest share of the workspace's source (every `crates/*/src` and `xtask/src`, in lines)
/// one crate may hold: each crate has one job, and a crate that grows past a fifth of the whole is
/// doing several.
const MAX_CRATE_SHARE: f64 = 0.20;

/// No crate holds more than [`MAX_CRATE_SHARE`] of the source.
#[test]
fn no_crate_holds_more_than_a_fifth_of_the_source() {
    let sizes: Vec<(PathBuf, usize)> = source_roots()
        .into_iter()
        .map(|src| {
            let mut files = Vec::new();
            rust_files(&src, &mut files);
            let lines = files
                .iter()
                .map(|f| std::fs::read_to_string(f).expect("source").lines().count())
                .sum();
            (src, lines)
        })
        .collect();
    let total: usize = sizes.iter().map(|(_, n)| n).sum();
    assert!(total > 0, "no source found");
    for (src, lines) in &sizes {
        let share = *lines as f64 / total as f64;
        assert!(
            share <= MAX_CRATE_SHARE,
            "{} holds {lines} of the workspace's {total} lines of Rust ({:.1} %), over {:.0} %: \
             split it by job",
            src.display(),
            100.0 * share,
            100.0 * MAX_CRATE_SHARE
        );
    }
}
