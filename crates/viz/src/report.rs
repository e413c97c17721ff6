//! The HTML report of an output directory, `index.html`: one self-contained page (inline SVG
//! figures, tables, the animation as a GIF file beside it, links to the CSV and JSON files) with
//! no script and nothing from the network, readable on a laptop screen and in a phone-width
//! window (the figures scale to the page width, wide tables scroll inside their box).
//!
//! [`Page`] builds a page block by block; [`run_page`] is the page of one run and
//! [`stage_run_report`] stages it (and its animation) in a run's output directory. Every text is
//! HTML-escaped; Markdown (the summaries) is rendered by pulldown-cmark with raw HTML escaped, so
//! no input can inject markup.

use crate::animate::{self, Options};
use crate::error::VizError;
use crate::plot::{self, Figure};
use crate::run::{METRICS, Run, TRAJECTORY};
use rollnash_outdir::{MANIFEST, OutDir};
use std::fmt::Write as _;
use std::path::Path;

/// The report's file name.
pub const INDEX: &str = "index.html";
/// The animation a run's report shows.
pub const ANIMATION: &str = "animation.gif";
/// Frames per second of a report's animation (one frame per five of a run's 50 Hz samples: small
/// files).
pub const REPORT_FPS: f64 = 10.0;
/// The longest animation of a report, in GIF seconds: a longer run plays faster.
pub const REPORT_MAX_S: f64 = 30.0;

/// `text` with `& < > " '` escaped.
pub fn escape(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            '\'' => s.push_str("&#39;"),
            c => s.push(c),
        }
    }
    s
}

const STYLE: &str = "\
*{box-sizing:border-box}\
body{font-family:system-ui,-apple-system,'Segoe UI',Roboto,sans-serif;margin:0;color:#222;background:#fafafa;line-height:1.45}\
main{max-width:1200px;margin:0 auto;padding:12px 16px 40px}\
h1{font-size:1.5rem;margin:.6em 0 .3em}h2{font-size:1.2rem;margin:1.4em 0 .4em;border-bottom:1px solid #ddd}\
figure{margin:.8em 0;background:#fff;border:1px solid #e4e4e4;padding:6px}\
figure svg{display:block;width:100%;height:auto}figure img{display:block;max-width:100%;height:auto}\
figcaption{font-size:.9rem;color:#555;margin-top:4px}\
.scroll{overflow-x:auto;max-width:100%}\
table{border-collapse:collapse;font-size:.9rem;background:#fff}\
th,td{border:1px solid #ddd;padding:3px 8px;text-align:left;white-space:nowrap}\
th{background:#f0f0f0}\
.alert{border:2px solid #d00;background:#fff0f0;color:#900;padding:8px 12px;font-weight:600}\
.ok{border:1px solid #6a6;background:#f3fff3;padding:8px 12px}\
ul.links{padding-left:1.2em}code,pre{font-family:ui-monospace,monospace;font-size:.85rem}\
pre{overflow-x:auto;background:#fff;border:1px solid #e4e4e4;padding:8px}\
@media (max-width:600px){main{padding:8px}h1{font-size:1.2rem}th,td{padding:2px 5px}}";

/// A report page, built block by block.
#[derive(Clone, Debug, Default)]
pub struct Page {
    title: String,
    body: String,
}

impl Page {
    /// An empty page titled `title`.
    pub fn new(title: &str) -> Self {
        Self {
            title: title.to_string(),
            body: String::new(),
        }
    }

    /// A section heading.
    pub fn heading(&mut self, text: &str) -> &mut Self {
        let _ = writeln!(self.body, "<h2>{}</h2>", escape(text));
        self
    }

    /// A paragraph of plain text.
    pub fn text(&mut self, text: &str) -> &mut Self {
        let _ = writeln!(self.body, "<p>{}</p>", escape(text));
        self
    }

    /// A red box (a flagged run, a failed criterion).
    pub fn alert(&mut self, text: &str) -> &mut Self {
        let _ = writeln!(self.body, "<p class=\"alert\">{}</p>", escape(text));
        self
    }

    /// A green box (a clean run).
    pub fn ok(&mut self, text: &str) -> &mut Self {
        let _ = writeln!(self.body, "<p class=\"ok\">{}</p>", escape(text));
        self
    }

    /// Markdown (CommonMark with tables) rendered to HTML; raw HTML in it is shown as text.
    pub fn markdown(&mut self, md: &str) -> &mut Self {
        use pulldown_cmark::{CowStr, Event, Options, Parser, Tag, html};
        // Only relative links and images: no script (`javascript:`), no network (`https:`,
        // `//host`); any other target becomes "#".
        let relative = |u: &str| {
            let head = u.split(['/', '?', '#']).next().unwrap_or("");
            !u.starts_with("//") && !head.contains(':')
        };
        let events = Parser::new_ext(md, Options::ENABLE_TABLES).map(|e| match e {
            Event::Html(t) | Event::InlineHtml(t) => Event::Text(t),
            Event::Start(Tag::Link {
                link_type,
                dest_url,
                title,
                id,
            }) if !relative(&dest_url) => Event::Start(Tag::Link {
                link_type,
                dest_url: CowStr::Borrowed("#"),
                title,
                id,
            }),
            Event::Start(Tag::Image {
                link_type,
                dest_url,
                title,
                id,
            }) if !relative(&dest_url) => Event::Start(Tag::Image {
                link_type,
                dest_url: CowStr::Borrowed("#"),
                title,
                id,
            }),
            e => e,
        });
        let mut out = String::new();
        html::push_html(&mut out, events);
        // Wide tables scroll inside their box instead of widening the page.
        let out = out
            .replace("<table>", "<div class=\"scroll\"><table>")
            .replace("</table>", "</table></div>");
        self.body.push_str(&out);
        self
    }

    /// An inline SVG figure (the document as plotters writes it) with a caption.
    pub fn svg(&mut self, caption: &str, svg: &str) -> &mut Self {
        // An XML declaration is not allowed inside HTML.
        let svg = match svg.find("<svg") {
            Some(i) => &svg[i..],
            None => svg,
        };
        let _ = writeln!(
            self.body,
            "<figure>{}\n<figcaption>{}</figcaption></figure>",
            svg.trim_end(),
            escape(caption)
        );
        self
    }

    /// An image file (relative `src`) with a caption and alternative text.
    pub fn image(&mut self, src: &str, alt: &str, caption: &str) -> &mut Self {
        let _ = writeln!(
            self.body,
            "<figure><img src=\"{}\" alt=\"{}\">\n<figcaption>{}</figcaption></figure>",
            escape(src),
            escape(alt),
            escape(caption)
        );
        self
    }

    /// A list of links `(href, text)` (relative paths).
    pub fn links(&mut self, items: &[(String, String)]) -> &mut Self {
        self.body.push_str("<ul class=\"links\">\n");
        for (href, text) in items {
            let _ = writeln!(
                self.body,
                "<li><a href=\"{}\">{}</a></li>",
                escape(href),
                escape(text)
            );
        }
        self.body.push_str("</ul>\n");
        self
    }

    /// A table of `head` and `rows` (text cells).
    pub fn table(&mut self, head: &[&str], rows: &[Vec<String>]) -> &mut Self {
        self.body
            .push_str("<div class=\"scroll\"><table>\n<thead><tr>");
        for h in head {
            let _ = write!(self.body, "<th>{}</th>", escape(h));
        }
        self.body.push_str("</tr></thead>\n<tbody>\n");
        for r in rows {
            self.body.push_str("<tr>");
            for c in r {
                let _ = write!(self.body, "<td>{}</td>", escape(c));
            }
            self.body.push_str("</tr>\n");
        }
        self.body.push_str("</tbody></table></div>\n");
        self
    }

    /// The page as an HTML document.
    pub fn html(&self) -> String {
        format!(
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
             <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
             <title>{t}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<main>\n<h1>{t}</h1>\n{b}\
             <p><small>Written by rollnash (cargo xtask); a self-contained page: no script, no \
             network.</small></p>\n</main>\n</body>\n</html>\n",
            t = escape(&self.title),
            b = self.body
        )
    }
}

/// Formats a metric for the tables: 6 significant digits, or the value as written.
pub fn number(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (v.fract() == 0.0 && v.abs() < 1e9) {
        // Counts (drones, samples) and zero as written.
        return format!("{v}");
    }
    let mag = v.abs().log10().floor() as i32;
    if (-4..6).contains(&mag) {
        let decimals = (5 - mag).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.5e}")
    }
}

/// The report of one run: its flags, its set-up (`setup`: the lines `cargo xtask simulate`
/// printed before the run, as scenario.json's `said` holds them, so the page and the terminal
/// name the same settings), its metrics, the animation (when `animation` names the file beside
/// the page), every standard figure inline, and links to its files (with a set-up, also
/// scenario.json and datapackage.json).
pub fn run_page(run: &Run, animation: Option<&str>, setup: &[String]) -> Result<String, VizError> {
    let mut p = Page::new(&format!("{} with {}", run.scenario, run.controller));
    p.text(&format!(
        "{} drones, {} samples over {:.2} s.",
        run.drones,
        run.len(),
        run.t.last().copied().unwrap_or(0.0)
    ));
    match run.metrics.flag_text() {
        Some(f) => p.alert(&format!("Flagged: {f}")),
        None => p.ok("Completed: every cable taut, no divergence, no controller failure."),
    };
    if !setup.is_empty() {
        p.heading("Set-up");
        for line in setup {
            p.text(line);
        }
    }
    p.heading("Metrics");
    let rows: Vec<Vec<String>> = run
        .metrics
        .values
        .iter()
        .map(|(k, v)| vec![k.clone(), number(*v)])
        .collect();
    p.table(&["metric", "value"], &rows);
    if let Some(a) = animation {
        p.heading("Animation");
        p.image(
            a,
            &format!("animation of {}", run.label()),
            "3-D view and top view; red: a slack cable or a divergence, when it happens.",
        );
    }
    p.heading("Figures");
    for fig in Figure::ALL {
        p.svg(fig.title(), &plot::svg(fig, std::slice::from_ref(run))?);
    }
    p.heading("Files");
    let mut files = vec![
        (TRAJECTORY.into(), format!("{TRAJECTORY} (every sample)")),
        (METRICS.into(), format!("{METRICS} (metrics and flags)")),
    ];
    if !setup.is_empty() {
        let [scenario, package] = rollnash_scenarios::describe::DESCRIPTION_FILES;
        files.push((scenario.into(), format!("{scenario} (the scenario as run)")));
        files.push((
            package.into(),
            format!("{package} (every column's unit and meaning)"),
        ));
    }
    files.push((
        MANIFEST.into(),
        format!("{MANIFEST} (the files of this set)"),
    ));
    p.links(&files);
    Ok(p.html())
}

/// The options of a report's animation of a run lasting `duration` s: [`REPORT_FPS`] frames per
/// second, at real time up to [`REPORT_MAX_S`] s and faster for a longer run. Both adapt so that
/// they stay in their ranges ([`Options::check`]) for any duration: the speed is at most
/// [`animate::MAX_SPEED`], and where that still gives more than [`animate::MAX_FRAMES`] frames
/// the frame rate is lowered (a 1,000,000 s run plays at 100x and 0.6 frames per second).
pub fn report_options(duration: f64) -> Options {
    let duration = if duration.is_finite() {
        duration.max(0.0)
    } else {
        0.0
    };
    let speed = (duration / REPORT_MAX_S).clamp(1.0, animate::MAX_SPEED);
    // Frames are floor(duration / speed * fps) + 1: keep one under the limit.
    let span = duration / speed;
    let fps = if span * REPORT_FPS < (animate::MAX_FRAMES - 1) as f64 {
        REPORT_FPS
    } else {
        (animate::MAX_FRAMES - 1) as f64 / span
    };
    Options { fps, speed }
}

/// Stages a run's report in `out`: reads the run from its staged `csv` and `json` files (and,
/// when given, the set-up lines from its staged scenario.json, [`run_page`]), then writes
/// [`ANIMATION`] and [`INDEX`].
pub fn stage_run_report(
    out: &mut OutDir,
    csv: &Path,
    json: &Path,
    scenario: Option<&Path>,
) -> Result<(), VizError> {
    let run = Run::from_files(csv, json, out.path())?;
    let setup: Vec<String> = scenario
        .and_then(|p| std::fs::read_to_string(p).ok())
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| {
            v["said"].as_array().map(|a| {
                a.iter()
                    .filter_map(|l| l.as_str().map(String::from))
                    .collect()
            })
        })
        .unwrap_or_default();
    let opts = report_options(run.t.last().copied().unwrap_or(0.0));
    let gif = animate::gif(std::slice::from_ref(&run), &opts)?;
    out.write(ANIMATION, gif)?;
    out.write(INDEX, run_page(&run, Some(ANIMATION), &setup)?)?;
    Ok(())
}

/// The animation of the paper report: the star flight (scenario 2), Nash beside LQR.
pub const STAR_ANIMATION: &str = "star.gif";
/// The run directories the star animation shows (`rollnash_validate::paper::run_dir`), top then
/// bottom; each slot lists its candidates (the rolling Nash run is the open-loop one, or the
/// feedback one of `reproduce-paper --equilibrium feedback`).
pub const STAR_RUNS: [&[&str]; 2] = [
    &["paper-scenario2-nash", "paper-scenario2-nash_feedback"],
    &["paper-scenario2-lqr"],
];

/// One run of the paper report: its directory (relative to the report) and its staged files.
pub struct StagedRun<'a> {
    /// The run's directory relative to the output directory (`paper-scenario2-nash`).
    pub dir: &'a str,
    /// Its staged trajectory.csv.
    pub csv: &'a Path,
    /// Its staged metrics.json.
    pub json: &'a Path,
}

/// Stages the report of `cargo xtask reproduce-paper` in `out`: Table 2 (`table_md`, the
/// Markdown of table2.md), the star flight's animation (Nash above LQR, [`STAR_ANIMATION`], when
/// `animation` and both runs of [`STAR_RUNS`] are given), the figures inline (`figures`: each
/// SVG's name relative to the report and its staged file; the PNG beside it is linked), and links
/// to every run's files.
pub fn stage_paper_report(
    out: &mut OutDir,
    table_md: &str,
    figures: &[(String, &Path)],
    runs: &[StagedRun<'_>],
    animation: bool,
) -> Result<(), VizError> {
    let mut p = Page::new("rollnash: the paper's Table 2 and Figures 3-6, reproduced");
    let loaded = runs
        .iter()
        .map(|r| Ok((r.dir, Run::from_files(r.csv, r.json, out.path())?)))
        .collect::<Result<Vec<_>, VizError>>()?;
    let flagged: Vec<String> = loaded
        .iter()
        .filter_map(|(d, r)| r.metrics.flag_text().map(|f| format!("{d}: {f}")))
        .collect();
    if flagged.is_empty() {
        p.ok("Every run completed with taut cables.");
    } else {
        p.alert(&format!("Flagged runs: {}", flagged.join("; ")));
    }
    let star: Vec<Run> = STAR_RUNS
        .iter()
        .filter_map(|slot| {
            loaded
                .iter()
                .find(|(n, _)| slot.contains(n))
                .map(|(_, r)| r.clone())
        })
        .collect();
    if animation && star.len() == 2 {
        // Scenario 2 lasts 30 s: at 2x, a 15 s loop of 151 frames.
        let opts = Options {
            fps: REPORT_FPS,
            speed: 2.0,
        };
        out.write(STAR_ANIMATION, animate::gif(&star, &opts)?)?;
        p.heading("The star flight (scenario 2): rolling Nash (top) and LQR (bottom)");
        p.image(
            STAR_ANIMATION,
            "animation of the star flight, Nash above LQR",
            "Played at twice the real speed; 3-D view and top view, red: a slack cable.",
        );
    }
    p.markdown(table_md);
    if !figures.is_empty() {
        p.heading("Figures");
        for (name, path) in figures {
            let svg = std::fs::read_to_string(path).map_err(|source| VizError::Io {
                path: path.to_path_buf(),
                source,
            })?;
            let png = name.strip_suffix(".svg").map(|s| format!("{s}.png"));
            p.svg(name, &svg);
            if let Some(png) = png {
                p.links(&[(png.clone(), format!("{png} (bitmap)"))]);
            }
        }
    }
    p.heading("Runs");
    let rows: Vec<Vec<String>> = loaded
        .iter()
        .map(|(d, r)| {
            vec![
                d.to_string(),
                r.metrics.get("pos_rmse_m").map(number).unwrap_or_default(),
                r.metrics
                    .get("swing_rmse_deg")
                    .map(number)
                    .unwrap_or_default(),
                r.metrics
                    .get("min_tension_n")
                    .map(number)
                    .unwrap_or_default(),
                r.metrics.flag_text().unwrap_or_else(|| "ok".into()),
            ]
        })
        .collect();
    p.table(
        &[
            "run",
            "pos_rmse_m",
            "swing_rmse_deg",
            "min_tension_n",
            "flags",
        ],
        &rows,
    );
    let mut links: Vec<(String, String)> = vec![
        ("table2.md".into(), "table2.md".into()),
        ("table2.json".into(), "table2.json".into()),
        (MANIFEST.into(), MANIFEST.into()),
    ];
    for (d, _) in &loaded {
        for f in [TRAJECTORY, METRICS] {
            links.push((format!("{d}/{f}"), format!("{d}/{f}")));
        }
    }
    p.heading("Files");
    p.links(&links);
    out.write(INDEX, p.html())?;
    Ok(())
}

/// Stages the report of `cargo xtask validate` in `out`: the failed criteria (red) or a green
/// line, summary.md rendered (`summary_md`), every plot inline (`plots`: each SVG's name relative
/// to the report and its text) and links to the matrix's files (`files`, relative names).
pub fn stage_validate_report(
    out: &mut OutDir,
    summary_md: &str,
    plots: &[(String, String)],
    failed: &[&str],
    files: &[&str],
) -> Result<(), VizError> {
    let mut p = Page::new("rollnash: validation matrix");
    if failed.is_empty() {
        p.ok("Every criterion passed.");
    } else {
        p.alert(&format!("Failed criteria: {}", failed.join(", ")));
    }
    p.markdown(summary_md);
    if !plots.is_empty() {
        p.heading("Plots");
        for (name, svg) in plots {
            p.svg(name, svg);
        }
    }
    p.heading("Files");
    let mut links: Vec<(String, String)> = files
        .iter()
        .map(|f| (f.to_string(), f.to_string()))
        .collect();
    links.push((MANIFEST.into(), MANIFEST.into()));
    p.links(&links);
    out.write(INDEX, p.html())?;
    Ok(())
}
