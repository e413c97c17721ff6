//! The text of the paper's Table 2 report (`cargo xtask reproduce-paper`): the table beside the
//! paper's values with Nash/LQR ratios, the paper's qualitative claims checked against it, how
//! every run ended and its control-call wall times. Numbers come from
//! [`rollnash_scenarios::paper`]; this module only formats them.

use rollnash_scenarios::Metric;
use rollnash_scenarios::paper::{PAPER_TABLE2, Table2};
use std::fmt::Write as _;

fn fmt_value(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.4}")
    } else {
        "n/a".into()
    }
}

/// A table row: the metric and the paper's (Nash, LQR) values if it prints them.
type Row = (Metric, Option<(f64, f64)>);

/// Table 2 as markdown: the paper's values, then ours per scenario, with Nash/LQR ratios.
pub fn markdown(table: &Table2) -> String {
    let mut s = String::new();
    let scen = ["paper-scenario1", "paper-scenario2"];
    let _ = writeln!(
        s,
        "| Metric | Paper Nash | Paper LQR | Paper ratio | S1 Nash | S1 LQR | S1 ratio | S2 Nash | S2 LQR | S2 ratio |"
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    // The paper's rows, then every other metric in field order.
    let rows: Vec<Row> = PAPER_TABLE2
        .iter()
        .map(|p| (p.metric, Some((p.nash, p.lqr))))
        .chain(
            Metric::ALL
                .iter()
                .filter(|m| PAPER_TABLE2.iter().all(|p| p.metric != **m))
                .map(|&m| (m, None)),
        )
        .collect();
    for (metric, paper) in rows {
        let mut line = format!("| {} |", metric.description());
        match paper {
            Some((n, l)) => {
                let _ = write!(line, " {n} | {l} | {:.2} |", n / l);
            }
            None => line.push_str(" - | - | - |"),
        }
        for sc in scen {
            let n = table
                .entry(sc, table.nash_controller())
                .map(|e| metric.value(&e.metrics));
            let l = table.entry(sc, "lqr").map(|e| metric.value(&e.metrics));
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
    let claims: [(Metric, &str, bool); 4] = [
        (
            Metric::PosRmse,
            "rolling Nash tracks Drone 1's position better than LQR",
            true,
        ),
        (
            Metric::SwingRmse,
            "rolling Nash swings the payload less than LQR",
            true,
        ),
        (
            Metric::FormationRmse,
            "rolling Nash keeps the formation better than LQR",
            true,
        ),
        (
            Metric::Effort,
            "rolling Nash uses (slightly) more control effort than LQR",
            false,
        ),
    ];
    for (metric, text, nash_lower) in claims {
        for sc in ["paper-scenario1", "paper-scenario2"] {
            let (Some(n), Some(l)) = (
                table
                    .entry(sc, table.nash_controller())
                    .map(|e| metric.value(&e.metrics)),
                table.entry(sc, "lqr").map(|e| metric.value(&e.metrics)),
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

/// The control-call wall times of every run, one line each.
pub fn timing(table: &Table2) -> String {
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

/// How every run ended (flags) and its linear closed-loop spectral radius, one line each.
pub fn flags(table: &Table2) -> String {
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

/// The whole table2.md: the table, the claims, the runs and their wall times.
pub fn report(table: &Table2) -> String {
    format!(
        "# Table 2, reproduced\n\nProduced by `{}`.\n\n{}\nPaper values: the paper's Table 2 (it does not say which scenario it summarizes). \
         Ratios are Nash / LQR.\n\n## The paper's claims\n\n{}\n## Runs\n\n{}\n## Control-call wall time\n\n{}",
        table.produced_by,
        markdown(table),
        claims(table),
        flags(table),
        timing(table)
    )
}

/// What `cargo xtask reproduce-paper` prints of `table`: the Markdown table ([`markdown`]), the
/// paper's claims ([`claims`]), the runs' flags ([`flags`]) and the control-call wall time
/// ([`timing`]), each under its heading.
pub fn console(table: &Table2) -> String {
    format!(
        "{}\nThe paper's claims under conventions.md:\n{}\nRuns:\n{}\nControl-call wall time (budget 20 ms at 50 Hz):\n{}\n",
        markdown(table),
        claims(table),
        flags(table),
        timing(table)
    )
}

/// The report's table files, written beside the runs: the Table 2 JSON and [`report`]'s markdown.
pub const TABLE_FILES: [&str; 2] = ["table2.json", "table2.md"];

/// The files of the paper's Figures 3-6 (`rollnash_viz::figures::paper_figures` draws them), each
/// figure as SVG and PNG, in drawing order.
pub const PAPER_FIGURE_FILES: [&str; 8] = [
    "fig3_disturbance.svg",
    "fig3_disturbance.png",
    "fig4_planar.svg",
    "fig4_planar.png",
    "fig5_y_errors.svg",
    "fig5_y_errors.png",
    "fig6_star.svg",
    "fig6_star.png",
];

/// The directory of one run of the report (relative to the output directory):
/// `{scenario}-{controller}`, e.g. `paper-scenario1-nash`.
pub fn run_dir(scenario: &str, controller: &str) -> String {
    format!("{scenario}-{controller}")
}

/// Every file the paper's report writes besides its manifest, relative to the output directory:
/// [`TABLE_FILES`], each built-in scenario's rolling-Nash (of `equilibrium`) and LQR run files
/// ([`rollnash_scenarios::output::OUTPUT_FILES`] under [`run_dir`]) and, with `figures`, the
/// figures under `figures/` ([`PAPER_FIGURE_FILES`]). A caller checks these before the runs start.
pub fn output_files(
    figures: bool,
    equilibrium: rollnash_scenarios::config::InformationStructure,
) -> Vec<String> {
    use rollnash_scenarios::ControllerChoice;
    use rollnash_scenarios::output::OUTPUT_FILES;
    let mut files: Vec<String> = TABLE_FILES.map(String::from).to_vec();
    for sc in rollnash_scenarios::builtin::BUILTIN_NAMES {
        for c in [
            ControllerChoice::Nash { equilibrium },
            ControllerChoice::Lqr,
        ]
        .map(ControllerChoice::name)
        {
            let run = run_dir(sc, c);
            files.extend(OUTPUT_FILES.iter().map(|f| format!("{run}/{f}")));
        }
    }
    if figures {
        let figs = PAPER_FIGURE_FILES.iter();
        files.extend(figs.map(|f| format!("figures/{f}")));
    }
    files
}

/// One `"{scenario} with {controller}: {why}"` line per flagged run of the report
/// ([`rollnash_scenarios::Flags::summary`]), in run order; empty when every run is clean.
pub fn flagged_runs(results: &[rollnash_scenarios::SimResult]) -> Vec<String> {
    results
        .iter()
        .filter_map(|r| {
            let why = r.metrics.flags.summary()?;
            Some(format!("{} with {}: {why}", r.scenario, r.controller))
        })
        .collect()
}
