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

/// The most lines of Rust that `xtask/src` may hold (every file, tests included): xtask is the
/// command line, each subcommand module parsing and checking its flags, calling a library, printing
/// and committing its output set; reports, tables and run loops belong to the library crates
/// (issue 27).
const XTASK_MAX_LINES: usize = 1_500;

/// xtask stays a thin CLI: its source is at most [`XTASK_MAX_LINES`] lines.
// Ignored until the rest of issue 27's xtask part lands (xtask/src is at about 2,600 lines: the
// flag definitions and the remaining run loops of validate, reproduce-paper and the table
// subcommands); run it with `cargo test -p rollnash --test repo_checks -- --ignored`.
#[test]
#[ignore = "xtask/src is still over the limit (issue 27)"]
fn xtask_stays_thin() {
    let mut files = Vec::new();
    rust_files(&root().join("xtask/src"), &mut files);
    let lines: usize = files
        .iter()
        .map(|f| std::fs::read_to_string(f).expect("source").lines().count())
        .sum();
    assert!(
        lines <= XTASK_MAX_LINES,
        "xtask/src holds {lines} lines of Rust, over the limit of {XTASK_MAX_LINES}: move what is \
         not flag parsing, printing or committing an output set into a library crate"
    );
}
