//! `cargo xtask reproduce-paper [--out DIR] [--mode resolve|cached] [--bless]`: both paper scenarios
//! with the rolling Nash controller and the LQR baseline on the nonlinear plant; prints Table 2 with
//! the paper's values beside ours and the Nash/LQR ratios, writes DIR/table2.json, DIR/table2.md,
//! each run's trajectory.csv and metrics.json, and Figures 3-6 (SVG and PNG) under DIR/figures.
//!
//! `--bless` also rewrites the golden file tests/golden/table2.json that the test suite compares
//! against (use it only for an intended change of the numbers, and say why in the commit).

use crate::figures;
use crate::outdir::OutDir;
use anyhow::Context;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rollnash_scenarios::config::ControllerMode;
use rollnash_scenarios::output::OUTPUT_FILES;
use rollnash_scenarios::paper::{
    PAPER_TABLE2, Table2, compare_with_golden, metric_value, run_table2,
};
use rollnash_scenarios::{SimResult, write_metrics_json, write_trajectory_csv};
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Where the golden Table 2 lives, relative to the workspace root.
pub const GOLDEN: &str = "tests/golden/table2.json";

/// Relative tolerance of the golden comparison.
pub const GOLDEN_REL_TOL: f64 = 1e-6;

/// Arguments of `cargo xtask reproduce-paper`.
#[derive(clap::Args)]
pub struct Args {
    /// Output directory.
    #[arg(long, default_value = "results")]
    out: PathBuf,
    /// Nash solve mode: `resolve` (the paper's algorithm, default) or `cached`.
    #[arg(long, value_enum, default_value_t = Mode::Resolve)]
    mode: Mode,
    /// Rewrite tests/golden/table2.json with the computed metrics.
    #[arg(long)]
    bless: bool,
    /// Skip the figures (the table and the runs' files are still written).
    #[arg(long)]
    no_figures: bool,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Mode {
    Resolve,
    Cached,
}

fn workspace_root() -> PathBuf {
    // xtask lives one level below the workspace root.
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

fn progress(len: u64) -> ProgressBar {
    let hidden = std::env::var_os("CI").is_some() || !std::io::stderr().is_terminal();
    let bar = ProgressBar::with_draw_target(
        Some(len),
        if hidden {
            ProgressDrawTarget::hidden()
        } else {
            ProgressDrawTarget::stderr()
        },
    );
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:30} {pos}/{len} runs, {elapsed} elapsed, ETA {eta}: {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}

fn fmt_value(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.4}")
    } else {
        "n/a".into()
    }
}

/// A table row: metric name, label, the paper's (Nash, LQR) values if it prints them.
type Row = (&'static str, &'static str, Option<(f64, f64)>);

/// Table 2 as markdown: the paper's values, then ours per scenario, with Nash/LQR ratios.
pub fn markdown(table: &Table2) -> String {
    let mut s = String::new();
    let scen = ["paper-scenario1", "paper-scenario2"];
    let _ = writeln!(
        s,
        "| Metric | Paper Nash | Paper LQR | Paper ratio | S1 Nash | S1 LQR | S1 ratio | S2 Nash | S2 LQR | S2 ratio |"
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let rows: Vec<Row> = PAPER_TABLE2
        .iter()
        .map(|p| (p.metric, p.label, Some((p.nash, p.lqr))))
        .chain([
            (
                "effort_delta",
                "Control effort about the trim (norm of u - u_eq)",
                None,
            ),
            ("min_tension_n", "Smallest cable tension (N)", None),
            ("max_tension_n", "Largest cable tension (N)", None),
        ])
        .collect();
    for (metric, label, paper) in rows {
        let mut line = format!("| {label} |");
        match paper {
            Some((n, l)) => {
                let _ = write!(line, " {n} | {l} | {:.2} |", n / l);
            }
            None => line.push_str(" - | - | - |"),
        }
        for sc in scen {
            let n = table
                .entry(sc, "nash")
                .and_then(|e| metric_value(&e.metrics, metric));
            let l = table
                .entry(sc, "lqr")
                .and_then(|e| metric_value(&e.metrics, metric));
            match (n, l) {
                (Some(n), Some(l)) => {
                    let _ = write!(
                        line,
                        " {} | {} | {:.2} |",
                        fmt_value(n),
                        fmt_value(l),
                        n / l
                    );
                }
                _ => line.push_str(" n/a | n/a | n/a |"),
            }
        }
        let _ = writeln!(s, "{line}");
    }
    s
}

/// The paper's qualitative claims, checked against the computed table.
pub fn claims(table: &Table2) -> String {
    let mut s = String::new();
    let claims: [(&str, &str, bool); 4] = [
        (
            "pos_rmse_m",
            "rolling Nash tracks Drone 1's position better than LQR",
            true,
        ),
        (
            "swing_rmse_deg",
            "rolling Nash swings the payload less than LQR",
            true,
        ),
        (
            "formation_rmse_m",
            "rolling Nash keeps the formation better than LQR",
            true,
        ),
        (
            "effort",
            "rolling Nash uses (slightly) more control effort than LQR",
            false,
        ),
    ];
    for (metric, text, nash_lower) in claims {
        for sc in ["paper-scenario1", "paper-scenario2"] {
            let (Some(n), Some(l)) = (
                table
                    .entry(sc, "nash")
                    .and_then(|e| metric_value(&e.metrics, metric)),
                table
                    .entry(sc, "lqr")
                    .and_then(|e| metric_value(&e.metrics, metric)),
            ) else {
                continue;
            };
            let holds = if nash_lower { n < l } else { n > l };
            let _ = writeln!(
                s,
                "- {sc}: \"{text}\": {} (Nash {}, LQR {}, ratio {:.2})",
                if holds {
                    "reproduced"
                } else {
                    "NOT reproduced"
                },
                fmt_value(n),
                fmt_value(l),
                n / l
            );
        }
    }
    s
}

fn timing(table: &Table2) -> String {
    let mut s = String::new();
    for e in &table.entries {
        if let Some(t) = &e.solve_time {
            let _ = writeln!(
                s,
                "- {} / {}: control call median {:.3} ms, p99 {:.3} ms, max {:.3} ms; {} of {} over the {:.0} ms budget",
                e.scenario,
                e.controller,
                t.median_s * 1e3,
                t.p99_s * 1e3,
                t.max_s * 1e3,
                t.over_budget,
                t.count,
                t.budget_s * 1e3
            );
        }
    }
    s
}

fn flags(table: &Table2) -> String {
    let mut s = String::new();
    for e in &table.entries {
        let f = &e.metrics.flags;
        let status = if f.ok() {
            "completed, no slack, no divergence".to_string()
        } else {
            format!("FLAGGED: {}", serde_json::to_string(f).unwrap_or_default())
        };
        let _ = writeln!(
            s,
            "- {} / {}: {status}; linear closed-loop spectral radius {:.6}",
            e.scenario, e.controller, e.spectral_radius
        );
    }
    s
}

fn write_figures(dir: &Path, results: &[SimResult]) -> anyhow::Result<Vec<PathBuf>> {
    let find = |scenario: &str, controller: &str| {
        results
            .iter()
            .find(|r| r.scenario == scenario && r.controller == controller)
            .with_context(|| format!("missing run {scenario} / {controller}"))
    };
    let (s1n, s1l) = (
        find("paper-scenario1", "nash")?,
        find("paper-scenario1", "lqr")?,
    );
    let (s2n, s2l) = (
        find("paper-scenario2", "nash")?,
        find("paper-scenario2", "lqr")?,
    );
    let tr = &s1n.trajectory;
    let t: Vec<f64> = (0..tr.len()).map(|j| tr.time(j)).collect();
    let d: Vec<f64> = tr.w.iter().map(|w| w[1]).collect();
    let mut files = figures::fig3_disturbance(dir, &t, &d)?;
    files.extend(figures::fig4_planar(dir, s1n, s1l)?);
    files.extend(figures::fig5_y_errors(dir, s1n, s1l)?);
    files.extend(figures::fig6_star(dir, s2n, s2l)?);
    Ok(files)
}

/// Runs `cargo xtask reproduce-paper`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let start = Instant::now();
    let mode = match args.mode {
        Mode::Resolve => ControllerMode::Resolve,
        Mode::Cached => ControllerMode::Cached,
    };
    let runs: Vec<String> = ["paper-scenario1", "paper-scenario2"]
        .iter()
        .flat_map(|sc| ["nash", "lqr"].map(|c| format!("{sc}-{c}")))
        .collect();
    let mut planned: Vec<String> = vec!["table2.json".into(), "table2.md".into()];
    for r in &runs {
        planned.extend(OUTPUT_FILES.iter().map(|f| format!("{r}/{f}")));
    }
    let planned_refs: Vec<&str> = planned.iter().map(String::as_str).collect();
    let golden_path = workspace_root().join(GOLDEN);
    // Checked before any run: a bad --out fails at once, not after the simulations.
    let mut out = OutDir::prepare(&args.out, &[golden_path.as_path()], &planned_refs)?;
    let bar = progress(4);
    let (table, results) = run_table2(mode, |label| {
        bar.set_message(label.to_string());
        bar.inc(1);
    })
    .context("running the paper's scenarios")?;
    bar.finish_and_clear();
    let compute_s = start.elapsed().as_secs_f64();

    for r in &results {
        let run = format!("{}-{}", r.scenario, r.controller);
        write_trajectory_csv(
            &out.stage(format!("{run}/{}", OUTPUT_FILES[0]))?,
            &r.trajectory,
        )?;
        write_metrics_json(&out.stage(format!("{run}/{}", OUTPUT_FILES[1]))?, r)?;
    }
    let md = markdown(&table);
    let claims = claims(&table);
    let report = format!(
        "# Table 2, reproduced\n\nProduced by `{}`.\n\n{md}\nPaper values: the paper's Table 2 (it does not say which scenario it summarizes). \
         Ratios are Nash / LQR.\n\n## The paper's claims\n\n{claims}\n## Runs\n\n{}\n## Control-call wall time\n\n{}",
        table.produced_by,
        flags(&table),
        timing(&table)
    );
    out.write("table2.md", &report)?;
    out.write("table2.json", serde_json::to_string_pretty(&table)? + "\n")?;
    println!("{md}");
    println!("The paper's claims under conventions.md:\n{claims}");
    println!("Runs:\n{}", flags(&table));
    println!(
        "Control-call wall time (budget 20 ms at 50 Hz):\n{}",
        timing(&table)
    );

    if !args.no_figures {
        // The figures are drawn into a private directory beside the outputs, then joined to the
        // set, so a failed drawing leaves the previous figures in place.
        let tmp = tempfile::Builder::new()
            .prefix(".tmp-figures-")
            .tempdir_in(&args.out)
            .with_context(|| {
                format!(
                    "cannot create a temporary directory in {}",
                    args.out.display()
                )
            })?;
        let files = write_figures(tmp.path(), &results)?;
        for f in &files {
            let name = f.file_name().context("figure without a file name")?;
            let staged = out.stage(Path::new("figures").join(name))?;
            std::fs::rename(f, &staged)
                .with_context(|| format!("cannot move {} to {}", f.display(), staged.display()))?;
        }
        println!(
            "figures: {} files in {}",
            files.len(),
            args.out.join("figures").display()
        );
    }
    out.commit(serde_json::json!({"table": "paper Table 2", "mode": format!("{mode:?}")}))?;
    let mut problems: Vec<String> = results
        .iter()
        .filter_map(|r| {
            crate::simulate::flag_summary(&r.metrics.flags)
                .map(|f| format!("{} with {}: {f}", r.scenario, r.controller))
        })
        .collect();

    if args.bless {
        crate::outdir::check_file("--bless", &golden_path)?;
        crate::outdir::write_file(
            &golden_path,
            serde_json::to_string_pretty(&table.without_timing())? + "\n",
        )?;
        println!("blessed {}", golden_path.display());
    } else if let Ok(text) = std::fs::read_to_string(&golden_path) {
        let golden: Table2 = serde_json::from_str(&text)
            .with_context(|| format!("parsing {}", golden_path.display()))?;
        let diffs = compare_with_golden(&table, &golden, GOLDEN_REL_TOL);
        if diffs.is_empty() {
            println!("golden check: all metrics within {GOLDEN_REL_TOL:e} relative of {GOLDEN}");
        } else {
            for d in &diffs {
                eprintln!("golden mismatch: {d}");
            }
            problems.push(format!(
                "{} metric(s) differ from {GOLDEN}; if the change is intended, rerun with --bless",
                diffs.len()
            ));
        }
    }
    println!(
        "wrote {} (table2.json, table2.md, runs, figures) in {:.2} s (runs {:.2} s)",
        args.out.display(),
        start.elapsed().as_secs_f64(),
        compute_s
    );
    if problems.is_empty() {
        Ok(())
    } else {
        Err(crate::Flagged(problems.join("; ")).into())
    }
}
