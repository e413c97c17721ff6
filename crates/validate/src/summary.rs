//! Statistics over the records: per group of runs that differ only in the seed (median, quartiles,
//! extremes), per axis value, paired ratios `numerator / denominator` controller with deterministic
//! bootstrap intervals, and the pass/fail criteria; the text of summary.md ([`markdown`]) and
//! summary.csv ([`csv`]).
//!
//! Metric statistics use the runs that completed (status ok or slack); a diverged run's metrics
//! cover only the samples before it stopped and would mix two different things. Ratios pair the
//! two controllers' runs with the same configuration and seed, both completed; the statistic is the
//! median over seeds of the per-seed ratio, its interval the percentile bootstrap of that median.

use crate::record::{Record, Status};
use crate::spec::{Axis, AxisValue, Execution, Requirement, RunConfig, Spec, Station, fnv1a};
use rollnash_scenarios::Metric;
use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;

/// Why a report could not be formatted.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReportError {
    /// The CSV writer failed (formatting into memory: not expected to happen).
    #[error("cannot format summary.csv: {0}")]
    Csv(String),
}

/// The metrics summarized, in the order of the tables' and summary.csv's columns (and of
/// [`Group::dists`] and [`Group::ratios`]).
pub const METRICS: [Metric; 5] = [
    Metric::PosRmse,
    Metric::SwingRmse,
    Metric::FormationRmse,
    Metric::Effort,
    Metric::EffortDelta,
];

/// The value of metric `m` of a record (NaN when the record has no metrics).
pub fn metric(r: &Record, m: Metric) -> f64 {
    r.metrics.as_ref().map_or(f64::NAN, |x| m.value(x))
}

/// Median, quartiles and extremes of a sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dist {
    /// Sample size.
    pub n: usize,
    /// Median.
    pub median: f64,
    /// First quartile.
    pub q1: f64,
    /// Third quartile.
    pub q3: f64,
    /// Minimum.
    pub min: f64,
    /// Maximum.
    pub max: f64,
}

/// Quantile `p` of sorted `s` by linear interpolation between order statistics (R type 7).
pub fn quantile(s: &[f64], p: f64) -> f64 {
    if s.is_empty() {
        return f64::NAN;
    }
    let h = (s.len() - 1) as f64 * p;
    let lo = h.floor() as usize;
    let hi = h.ceil() as usize;
    s[lo] + (h - lo as f64) * (s[hi] - s[lo])
}

impl Dist {
    /// The distribution of the finite values of `v`.
    pub fn of(v: &[f64]) -> Dist {
        let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
        s.sort_by(f64::total_cmp);
        Dist {
            n: s.len(),
            median: quantile(&s, 0.5),
            q1: quantile(&s, 0.25),
            q3: quantile(&s, 0.75),
            min: s.first().copied().unwrap_or(f64::NAN),
            max: s.last().copied().unwrap_or(f64::NAN),
        }
    }
}

/// SplitMix64: a tiny, fully specified generator, so the bootstrap is reproducible everywhere.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in 0..n (n >= 1), by rejection so that it is unbiased.
    fn below(&mut self, n: u64) -> u64 {
        let zone = u64::MAX - (u64::MAX % n);
        loop {
            let v = self.next();
            if v < zone {
                return v % n;
            }
        }
    }
}

/// A ratio statistic: median over seeds of the paired per-seed ratios and its bootstrap interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ratio {
    /// Pairs used (both runs completed, finite metrics, denominator > 0).
    pub n: usize,
    /// Median ratio.
    pub median: f64,
    /// Lower bound of the interval.
    pub lo: f64,
    /// Upper bound of the interval.
    pub hi: f64,
}

/// Median of `ratios` with a percentile-bootstrap interval at level `conf` from `resamples`
/// resamples, generator seeded with `seed`.
pub fn bootstrap_median(ratios: &[f64], resamples: usize, conf: f64, seed: u64) -> Ratio {
    let d = Dist::of(ratios);
    let v: Vec<f64> = ratios.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return Ratio {
            n: 0,
            median: f64::NAN,
            lo: f64::NAN,
            hi: f64::NAN,
        };
    }
    let mut rng = SplitMix64(seed);
    let mut meds = Vec::with_capacity(resamples);
    let mut buf = vec![0.0; v.len()];
    for _ in 0..resamples {
        for b in buf.iter_mut() {
            *b = v[rng.below(v.len() as u64) as usize];
        }
        buf.sort_by(f64::total_cmp);
        meds.push(quantile(&buf, 0.5));
    }
    meds.sort_by(f64::total_cmp);
    let a = (1.0 - conf) / 2.0;
    Ratio {
        n: v.len(),
        median: d.median,
        lo: quantile(&meds, a),
        hi: quantile(&meds, 1.0 - a),
    }
}

/// Runs that differ only in the seed, within one block.
#[derive(Clone, Debug)]
pub struct Group {
    /// The block.
    pub block: String,
    /// Configuration without the seed.
    pub key: String,
    /// Index (into the records) of a representative run (for its axis values).
    pub first: usize,
    /// Record indices, in seed (run) order.
    pub runs: Vec<usize>,
    /// Stable runs.
    pub stable: usize,
    /// Runs with slack samples.
    pub slack_runs: usize,
    /// Slack samples over all runs.
    pub slack_samples: usize,
    /// Runs that did not complete (design, set-up, controller failure, divergence).
    pub failed: usize,
    /// Per metric (order of [`METRICS`]): the distribution over the completed runs.
    pub dists: Vec<Dist>,
    /// Per metric: ratio against the paired denominator group (numerator-controller groups only).
    pub ratios: Option<Vec<Ratio>>,
}

/// Result of one criterion.
#[derive(Clone, Debug)]
pub struct CriterionResult {
    /// Criterion name.
    pub name: String,
    /// Its description.
    pub description: String,
    /// Its requirements.
    pub require: Vec<Requirement>,
    /// Runs it selects.
    pub selected: usize,
    /// Failing runs: (id, key, reasons).
    pub failures: Vec<(usize, String, Vec<String>)>,
}

impl CriterionResult {
    /// True when it selects at least one run and no selected run fails (a criterion that selects
    /// nothing fails, so that a typo cannot make it pass vacuously).
    pub fn passed(&self) -> bool {
        self.selected > 0 && self.failures.is_empty()
    }
}

/// Everything written to summary.md / summary.csv and drawn.
#[derive(Clone, Debug)]
pub struct Summary {
    /// The records (run order).
    pub records: Vec<Record>,
    /// Groups in first-appearance order, per block in block order.
    pub groups: Vec<Group>,
    /// Criteria results.
    pub criteria: Vec<CriterionResult>,
}

fn failure_reasons(r: &Record, req: Requirement) -> Option<String> {
    let flags = r.metrics.as_ref().map(|m| &m.flags);
    let setup = || match r.status {
        Status::DesignError | Status::RunError => {
            Some(r.error.clone().unwrap_or_else(|| "no result".into()))
        }
        _ => None,
    };
    match req {
        Requirement::DesignOk => (r.status == Status::DesignError)
            .then(|| r.error.clone().unwrap_or_else(|| "design error".into())),
        Requirement::Stable => {
            if r.stable {
                None
            } else {
                setup().or_else(|| {
                    let f = flags?;
                    if let Some(e) = &f.controller_error {
                        Some(format!("controller error at t = {} s: {}", e.t_s, e.reason))
                    } else if let Some(e) = &f.diverged {
                        Some(format!("diverged at t = {} s: {}", e.t_s, e.reason))
                    } else {
                        Some(format!("incomplete: {} samples", f.samples))
                    }
                })
            }
        }
        Requirement::NoDivergence => setup().or_else(|| {
            let e = flags?.diverged.as_ref()?;
            Some(format!("diverged at t = {} s: {}", e.t_s, e.reason))
        }),
        Requirement::NoControllerError => setup().or_else(|| {
            let e = flags?.controller_error.as_ref()?;
            Some(format!("controller error at t = {} s: {}", e.t_s, e.reason))
        }),
        Requirement::Completed => setup().or_else(|| {
            let f = flags?;
            (!f.completed).then(|| format!("stopped after {} samples", f.samples))
        }),
        Requirement::NoSlack => setup().or_else(|| {
            let s = flags?.slack.as_ref()?;
            Some(format!(
                "slack cable from t = {} s ({} samples)",
                s.first_t_s, s.count
            ))
        }),
    }
}

fn completed(r: &Record) -> bool {
    matches!(r.status, Status::Ok | Status::Slack)
}

/// Computes the summary (records in run order).
pub fn summarize(spec: &Spec, records: &[Record]) -> Summary {
    let [num, den] = &spec.summary.ratio;
    // Groups: per block, runs with equal configuration except the seed.
    let mut groups: Vec<Group> = Vec::new();
    let mut gidx: HashMap<(String, String), usize> = HashMap::new();
    for b in &spec.blocks {
        for (i, r) in records.iter().enumerate() {
            if !r.blocks.contains(&b.name) {
                continue;
            }
            let key = r.config.key_without(&[Axis::Seed]);
            let gi = *gidx
                .entry((b.name.clone(), key.clone()))
                .or_insert_with(|| {
                    groups.push(Group {
                        block: b.name.clone(),
                        key,
                        first: i,
                        runs: Vec::new(),
                        stable: 0,
                        slack_runs: 0,
                        slack_samples: 0,
                        failed: 0,
                        dists: Vec::new(),
                        ratios: None,
                    });
                    groups.len() - 1
                });
            let g = &mut groups[gi];
            g.runs.push(i);
            g.stable += r.stable as usize;
            if let Some(s) = r.metrics.as_ref().and_then(|m| m.flags.slack.as_ref()) {
                g.slack_runs += 1;
                g.slack_samples += s.count;
            }
            g.failed += (!completed(r)) as usize;
        }
    }
    for g in groups.iter_mut() {
        g.dists = METRICS
            .iter()
            .map(|&m| {
                let v: Vec<f64> = g
                    .runs
                    .iter()
                    .map(|&i| &records[i])
                    .filter(|r| completed(r))
                    .map(|r| metric(r, m))
                    .collect();
                Dist::of(&v)
            })
            .collect();
    }
    // Ratios: numerator group vs the denominator group of the same block and configuration.
    let by_key: HashMap<(String, String), usize> = groups
        .iter()
        .enumerate()
        .map(|(i, g)| ((g.block.clone(), g.key.clone()), i))
        .collect();
    let mut ratios: Vec<(usize, Vec<Ratio>)> = Vec::new();
    for (gi, g) in groups.iter().enumerate() {
        let rep = &records[g.first].config;
        if &rep.controller != num {
            continue;
        }
        let mut other = rep.clone();
        other.controller = *den;
        // As the run list has it: an LQR denominator has no coalitions, so every coalition
        // structure of the numerator pairs with the block's one LQR run.
        other.normalize();
        let Some(&dj) = by_key.get(&(g.block.clone(), other.key_without(&[Axis::Seed]))) else {
            continue;
        };
        let dg = &groups[dj];
        let den_by_seed: HashMap<u64, &Record> = dg
            .runs
            .iter()
            .map(|&i| (records[i].config.seed, &records[i]))
            .collect();
        let rs = METRICS
            .iter()
            .map(|&m| {
                let v: Vec<f64> = g
                    .runs
                    .iter()
                    .filter_map(|&i| {
                        let a = &records[i];
                        let b = den_by_seed.get(&a.config.seed)?;
                        let (x, y) = (metric(a, m), metric(b, m));
                        (completed(a) && completed(b) && y > 0.0 && x.is_finite() && y.is_finite())
                            .then_some(x / y)
                    })
                    .collect();
                let seed = spec.summary.bootstrap_seed
                    ^ fnv1a(format!("{}|{}|{m}", g.block, g.key).as_bytes());
                bootstrap_median(
                    &v,
                    spec.summary.bootstrap_resamples,
                    spec.summary.confidence,
                    seed,
                )
            })
            .collect();
        ratios.push((gi, rs));
    }
    for (gi, rs) in ratios {
        groups[gi].ratios = Some(rs);
    }
    // Criteria.
    let criteria = spec
        .criteria
        .iter()
        .map(|c| {
            let mut res = CriterionResult {
                name: c.name.clone(),
                description: c.description.clone(),
                require: c.require.clone(),
                selected: 0,
                failures: Vec::new(),
            };
            for r in records {
                if let Some(bl) = &c.blocks
                    && !r.blocks.iter().any(|b| bl.contains(b))
                {
                    continue;
                }
                if !c.filter.matches(&r.config) {
                    continue;
                }
                res.selected += 1;
                let reasons: Vec<String> = c
                    .require
                    .iter()
                    .filter_map(|&q| {
                        failure_reasons(r, q).map(|why| format!("{}: {why}", q.name()))
                    })
                    .collect();
                if !reasons.is_empty() {
                    res.failures.push((r.id, r.key.clone(), reasons));
                }
            }
            res
        })
        .collect();
    Summary {
        records: records.to_vec(),
        groups,
        criteria,
    }
}

/// The runs of one margin group at one value of the margin's axis.
#[derive(Clone, Debug, PartialEq)]
pub struct MarginLevel {
    /// The axis value (a delay in samples, a loss probability).
    pub value: f64,
    /// Record indices of the group's runs at this value, in run order.
    pub runs: Vec<usize>,
    /// How many of them survived ([`survived`]).
    pub survived: usize,
}

/// A margin over one axis for one group of runs: the runs that differ only in the seed and in
/// that axis ([`margins`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Margin {
    /// The axis (`delay`, `loss`).
    pub axis: Axis,
    /// The group's key: the configuration without the seed and `axis`.
    pub key: String,
    /// Index of the group's first record (for its axis values).
    pub first: usize,
    /// The tested values, ascending.
    pub levels: Vec<MarginLevel>,
    /// The largest tested value v such that every run at every tested value <= v survived; None
    /// when a run at the smallest tested value did not.
    pub margin: Option<f64>,
}

impl Margin {
    /// The first level at which some run did not survive (None: every run survived).
    pub fn first_failure(&self) -> Option<&MarginLevel> {
        self.levels.iter().find(|l| l.survived < l.runs.len())
    }
}

/// True when a run survived, for the margins: it completed with taut cables (status `ok`: no
/// slack sample, no divergence, no controller error, no design or set-up error).
pub fn survived(r: &Record) -> bool {
    r.status == Status::Ok
}

/// The margins over numeric axis `axis` ([`RunConfig::number`]: `delay`, `loss`, ...) of the
/// records that set it: the records are grouped by their configuration without the seed and
/// `axis` (scenario, controller, execution, station and every other axis: the loss for a delay
/// margin, the delay for a loss margin), groups in first-appearance order; per group, the tested
/// values ascending with their runs, and the margin: the largest tested value v such that every
/// run (every seed) at every tested value <= v survived ([`survived`]), None when the smallest
/// tested value already fails. A run of several blocks is one record, so the groups pool the
/// blocks. Records whose axis value is not finite are left out.
///
/// [`RunConfig::number`]: crate::spec::RunConfig::number
pub fn margins(records: &[Record], axis: Axis) -> Vec<Margin> {
    let mut out: Vec<Margin> = Vec::new();
    let mut index: HashMap<String, usize> = HashMap::new();
    for (i, r) in records.iter().enumerate() {
        let Some(v) = r.config.number(axis).filter(|v| v.is_finite()) else {
            continue;
        };
        let key = r.config.key_without(&[Axis::Seed, axis]);
        let gi = *index.entry(key.clone()).or_insert_with(|| {
            out.push(Margin {
                axis,
                key,
                first: i,
                levels: Vec::new(),
                margin: None,
            });
            out.len() - 1
        });
        let g = &mut out[gi];
        let level = match g.levels.iter().position(|l| l.value == v) {
            Some(li) => &mut g.levels[li],
            None => {
                g.levels.push(MarginLevel {
                    value: v,
                    runs: Vec::new(),
                    survived: 0,
                });
                let last = g.levels.len() - 1;
                &mut g.levels[last]
            }
        };
        level.runs.push(i);
        level.survived += survived(r) as usize;
    }
    for g in out.iter_mut() {
        g.levels.sort_by(|a, b| a.value.total_cmp(&b.value));
        g.margin = g
            .levels
            .iter()
            .take_while(|l| l.survived == l.runs.len())
            .last()
            .map(|l| l.value);
    }
    out
}

/// The linear delay margin of a group (the "linear margin" column of summary.md's delay-margin
/// table), from the spectral radius of the delay-augmented linear closed loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinearMargin {
    /// Stable at every delay up to and including this many samples, unstable at the next.
    Samples(usize),
    /// Unstable already without delay.
    None,
    /// Stable at every delay checked, up to and including this many samples.
    AtLeast(usize),
}

impl std::fmt::Display for LinearMargin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LinearMargin::Samples(d) => write!(f, "{d}"),
            LinearMargin::None => f.write_str("none"),
            LinearMargin::AtLeast(d) => write!(f, ">= {d}"),
        }
    }
}

/// Computes a group's linear delay margin from its configuration (the group's first run's, with
/// `delay` None: the hook chooses the delays it checks); None leaves the cell empty (`-`).
pub type LinearMarginFn<'a> = dyn Fn(&RunConfig) -> Option<LinearMargin> + 'a;

/// What [`markdown_with`] can add to summary.md beyond the records' own statistics.
#[derive(Clone, Copy, Default)]
pub struct SummaryHooks<'a> {
    /// When set, the delay-margin table gets a "linear margin (samples)" column from it (the
    /// spectral radius of the delay-augmented linear loop; `rollnash_scenarios::delay_margin`).
    pub linear_delay_margin: Option<&'a LinearMarginFn<'a>>,
}

impl std::fmt::Debug for SummaryHooks<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SummaryHooks")
            .field("linear_delay_margin", &self.linear_delay_margin.is_some())
            .finish()
    }
}

/// The execution of a run as the margin tables and the plots show it: the run's own, else the
/// controller's default marked `(default)` when `mark`.
fn execution_text(c: &RunConfig, mark: bool) -> String {
    let e = c.execution_or_default().name();
    if c.execution.is_none() && mark {
        format!("{e} (default)")
    } else {
        e.to_string()
    }
}

/// The station of a run as the margin tables and the plots show it: `-` for a distributed run,
/// else the run's own or the default `drone1`, marked `(default)` when `mark`.
fn station_text(c: &RunConfig, mark: bool) -> String {
    if c.execution_or_default() == Execution::Distributed {
        return "-".into();
    }
    match c.station {
        Some(s) => s.name().to_string(),
        None if mark => format!("{} (default)", Station::default().name()),
        None => Station::default().name().to_string(),
    }
}

/// The controller variant of a run: controller, execution and (central) station, e.g.
/// `lqr central@drone1`, `nash distributed`.
pub fn variant_text(c: &RunConfig) -> String {
    let mut v = format!("{} {}", c.controller, execution_text(c, false));
    if c.execution_or_default() == Execution::Central {
        v.push('@');
        v.push_str(&station_text(c, false));
    }
    v
}

/// The axes shown as columns of a margin table besides scenario, controller, execution and
/// station: those whose value differs between the groups (never the seed or the margin's axis).
fn margin_columns(records: &[Record], ms: &[Margin], axis: Axis) -> Vec<Axis> {
    Axis::ALL
        .into_iter()
        .filter(|a| {
            !matches!(
                a,
                Axis::Scenario | Axis::Controller | Axis::Execution | Axis::Station | Axis::Seed
            ) && *a != axis
        })
        .filter(|a| {
            let mut vals = ms.iter().map(|m| records[m.first].config.get(*a));
            let Some(v0) = vals.next() else {
                return false;
            };
            vals.any(|v| v != v0)
        })
        .collect()
}

/// The margin table of `axis` as Markdown (a `## Delay margin` or `## Loss margin` section, or
/// `## <axis> margin`): one row per group of [`margins`], with the tested values, the margin
/// (`none` when the smallest tested value fails) and the first failing value with its failing runs
/// by status; for `delay`, a "linear margin" column when `linear` is given.
pub fn margin_markdown(
    records: &[Record],
    axis: Axis,
    linear: Option<&LinearMarginFn<'_>>,
) -> String {
    let all = margins(records, axis);
    // A group that tests one value only (e.g. a loss block's runs at one delay) bounds nothing.
    let single = all.iter().filter(|m| m.levels.len() < 2).count();
    let ms: Vec<Margin> = all.into_iter().filter(|m| m.levels.len() >= 2).collect();
    let (title, unit) = match axis {
        Axis::Delay => ("Delay margin", " (samples)"),
        Axis::Loss => ("Loss margin", " (probability)"),
        _ => ("", ""),
    };
    let title = if title.is_empty() {
        format!("{axis} margin")
    } else {
        title.to_string()
    };
    let linear = linear.filter(|_| axis == Axis::Delay);
    let mut md = String::new();
    let _ = writeln!(
        md,
        "
## {title}
"
    );
    let single_note = |md: &mut String| {
        if single > 0 {
            let _ = writeln!(
                md,
                "\n{single} group(s) of runs test a single `{axis}` value (e.g. another axis's block at one \
                 `{axis}`) and are left out of this table; their runs are in their blocks' tables."
            );
        }
    };
    if ms.is_empty() {
        let _ = writeln!(md, "No group of runs tests two or more values of `{axis}`.");
        single_note(&mut md);
        return md;
    }
    let _ = writeln!(
        md,
        "Per group of runs that differ only in the seed and in `{axis}` (over every block): the \
         largest tested `{axis}` such that every run at it and at every smaller tested value \
         completed with taut cables (status `ok`: no slack, no divergence, no controller, design or \
         set-up error); `none` when the smallest tested value already fails. First failure: the \
         smallest tested value with a run that is not `ok`, and how many of the runs there are not, \
         by status. `-`: the run does not set the axis (the base scenario's own); `(default)`: the \
         run does not set it, so the controller's default applies (rolling Nash distributed, the \
         LQR central at drone1) unless the base scenario file sets its own.\n"
    );
    let cols = margin_columns(records, &ms, axis);
    let mut head = vec![
        "scenario".to_string(),
        "controller".into(),
        "execution".into(),
        "station".into(),
    ];
    head.extend(cols.iter().map(|a| a.to_string()));
    head.push(format!("{axis} tested"));
    head.push(format!("margin{unit}"));
    head.push("first failure".into());
    if linear.is_some() {
        head.push("linear margin (samples)".into());
    }
    let _ = writeln!(md, "| {} |", head.join(" | "));
    let _ = writeln!(md, "|{}", "---|".repeat(head.len()));
    let statuses = [
        Status::Slack,
        Status::Diverged,
        Status::ControllerError,
        Status::Incomplete,
        Status::RunError,
        Status::DesignError,
    ];
    for m in &ms {
        let c = &records[m.first].config;
        let mut row = vec![
            c.scenario.clone(),
            c.controller.to_string(),
            execution_text(c, true),
            station_text(c, true),
        ];
        row.extend(cols.iter().map(|a| {
            let v = axis_label(&c.get(*a));
            if v.is_empty() { "-".to_string() } else { v }
        }));
        row.push(
            m.levels
                .iter()
                .map(|l| format!("{}", l.value))
                .collect::<Vec<_>>()
                .join(", "),
        );
        row.push(m.margin.map_or("none".into(), |v| format!("{v}")));
        row.push(match m.first_failure() {
            None => "-".into(),
            Some(l) => {
                let runs: Vec<&Record> = l.runs.iter().map(|&i| &records[i]).collect();
                format!(
                    "{} = {}: {} of {} ({})",
                    axis,
                    l.value,
                    l.runs.len() - l.survived,
                    l.runs.len(),
                    flags_cell(&runs, &statuses)
                )
            }
        });
        if let Some(f) = linear {
            let mut probe = c.clone();
            probe.delay = None;
            row.push(f(&probe).map_or("-".into(), |v| v.to_string()));
        }
        let _ = writeln!(md, "| {} |", row.join(" | "));
    }
    single_note(&mut md);
    md
}

/// The criteria as text (printed at the end of a run): one line per criterion, the failing runs
/// below it (at most 20 each).
pub fn criteria_report(s: &Summary) -> String {
    let mut out = String::new();
    for c in &s.criteria {
        let verdict = if c.passed() { "PASS" } else { "FAIL" };
        let _ = writeln!(
            out,
            "criterion {verdict} {}: {} of {} selected runs fail [{}]",
            c.name,
            c.failures.len(),
            c.selected,
            c.require
                .iter()
                .map(|r| r.name())
                .collect::<Vec<_>>()
                .join(", ")
        );
        if c.selected == 0 {
            let _ = writeln!(out, "  selects no run");
        }
        for (id, key, why) in c.failures.iter().take(20) {
            let _ = writeln!(out, "  run {id} [{key}]: {}", why.join("; "));
        }
        if c.failures.len() > 20 {
            let _ = writeln!(
                out,
                "  ... and {} more (see summary.md)",
                c.failures.len() - 20
            );
        }
    }
    out
}

fn fmt(v: f64) -> String {
    if v.is_nan() {
        "-".into()
    } else if v != 0.0 && (v.abs() >= 1e4 || v.abs() < 1e-3) {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}

fn csv_num(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

/// The axes a block's tables show (varied axes other than controller and seed; the scenario
/// always).
pub fn table_axes(spec: &Spec, block: &str) -> Vec<Axis> {
    let mut v: Vec<Axis> = spec
        .varied_axes(block)
        .into_iter()
        .filter(|a| *a != Axis::Controller && *a != Axis::Seed)
        .collect();
    if !v.contains(&Axis::Scenario) {
        v.insert(0, Axis::Scenario);
    }
    v
}

fn names(axes: &[Axis]) -> Vec<&'static str> {
    axes.iter().map(|a| a.name()).collect()
}

fn axis_label(v: &AxisValue) -> String {
    v.to_string()
}

/// The flags of a group's runs: `ok` when every run is, else the count of each other status in
/// the order of `statuses` (names as in runs.jsonl), e.g. `slack 3, diverged 1`.
fn flags_cell(runs: &[&Record], statuses: &[Status]) -> String {
    let parts: Vec<String> = statuses
        .iter()
        .filter(|st| **st != Status::Ok)
        .filter_map(|st| {
            let n = runs.iter().filter(|r| r.status == *st).count();
            let name = serde_json::to_value(st).ok()?.as_str()?.to_string();
            (n > 0).then(|| format!("{name} {n}"))
        })
        .collect();
    if parts.is_empty() {
        "ok".into()
    } else {
        parts.join(", ")
    }
}

/// The text of summary.md ([`markdown_with`] without hooks).
pub fn markdown(s: &Summary, spec: &Spec) -> String {
    markdown_with(s, spec, &SummaryHooks::default())
}

/// The text of summary.md, with what `hooks` adds (a linear delay-margin column).
pub fn markdown_with(s: &Summary, spec: &Spec, hooks: &SummaryHooks<'_>) -> String {
    let [num, den] = &spec.summary.ratio;
    let conf = (spec.summary.confidence * 100.0).round();
    let mut md = String::new();
    let _ = writeln!(md, "# Validation summary: `{}`\n", spec.name);
    let _ = writeln!(
        md,
        "Spec fingerprint `{}`; {} runs; controller mode `{}`. Generated by `cargo xtask validate` \
         (docs/validate.md explains every column).\n",
        spec.fingerprint(),
        s.records.len(),
        serde_json::to_value(spec.mode)
            .ok()
            .and_then(|v| v.as_str().map(String::from))
            .unwrap_or_default()
    );
    // Status counts per controller.
    let statuses = [
        Status::Ok,
        Status::Slack,
        Status::Diverged,
        Status::ControllerError,
        Status::Incomplete,
        Status::RunError,
        Status::DesignError,
    ];
    // By name: the table's rows in the names' order.
    let mut counts: BTreeMap<&str, [usize; 7]> = BTreeMap::new();
    for r in &s.records {
        let e = counts.entry(r.config.controller.name()).or_default();
        if let Some(i) = statuses.iter().position(|x| *x == r.status) {
            e[i] += 1;
        }
    }
    let _ = writeln!(md, "## Outcomes\n");
    let _ = writeln!(
        md,
        "| controller | runs | ok | slack | diverged | controller error | incomplete | set-up error | design error |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|");
    for (c, n) in &counts {
        let total: usize = n.iter().sum();
        let _ = writeln!(
            md,
            "| {c} | {total} | {} |",
            n.iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join(" | ")
        );
    }
    let _ = writeln!(md, "\n## Criteria\n");
    if s.criteria.is_empty() {
        let _ = writeln!(md, "The spec defines no criteria.");
    } else {
        let _ = writeln!(
            md,
            "| criterion | requires | selected runs | failing runs | result |"
        );
        let _ = writeln!(md, "|---|---|---|---|---|");
        for c in &s.criteria {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | **{}** |",
                c.name,
                c.require
                    .iter()
                    .map(|r| r.name())
                    .collect::<Vec<_>>()
                    .join(", "),
                c.selected,
                c.failures.len(),
                if c.passed() { "PASS" } else { "FAIL" }
            );
        }
        for c in &s.criteria {
            if !c.description.is_empty() {
                let _ = writeln!(md, "\n- `{}`: {}", c.name, c.description);
            }
            if !c.passed() {
                if c.selected == 0 {
                    let _ = writeln!(md, "  - selects no run");
                }
                for (id, key, why) in c.failures.iter().take(100) {
                    let _ = writeln!(md, "  - run {id} `{key}`: {}", why.join("; "));
                }
                if c.failures.len() > 100 {
                    let _ = writeln!(
                        md,
                        "  - ... and {} more (runs.jsonl)",
                        c.failures.len() - 100
                    );
                }
            }
        }
    }
    // The margins pool every block, after the criteria and before the blocks.
    if spec.lists_axis(Axis::Delay) {
        md.push_str(&margin_markdown(
            &s.records,
            Axis::Delay,
            hooks.linear_delay_margin,
        ));
    }
    if spec.lists_axis(Axis::Loss) {
        md.push_str(&margin_markdown(&s.records, Axis::Loss, None));
    }
    for b in &spec.blocks {
        let axes = table_axes(spec, &b.name);
        let gs: Vec<&Group> = s.groups.iter().filter(|g| g.block == b.name).collect();
        let nruns: usize = gs.iter().map(|g| g.runs.len()).sum();
        let _ = writeln!(md, "\n## Block `{}` ({} runs)\n", b.name, nruns);
        let _ = writeln!(
            md,
            "Varied: {}. Metric cells: median [first quartile, third quartile] over the completed runs.\n",
            names(&spec.varied_axes(&b.name)).join(", ")
        );
        // By axis value (pooled over the block's other axes).
        let _ = writeln!(md, "### By axis value\n");
        let _ = writeln!(
            md,
            "| axis | value | controller | runs | stable | slack runs | {} |",
            METRICS.map(Metric::name).join(" | ")
        );
        let _ = writeln!(
            md,
            "|---|---|---|---|---|---|{}",
            "---|".repeat(METRICS.len())
        );
        for axis in &axes {
            for v in spec.block_values(&b.name, *axis) {
                for c in spec.block_values(&b.name, Axis::Controller) {
                    let sel: Vec<&Record> = gs
                        .iter()
                        .flat_map(|g| g.runs.iter().map(|&i| &s.records[i]))
                        .filter(|r| r.config.get(*axis) == v)
                        .filter(|r| r.config.get(Axis::Controller) == c)
                        .collect();
                    if sel.is_empty() {
                        continue;
                    }
                    let stable = sel.iter().filter(|r| r.stable).count();
                    let slack = sel
                        .iter()
                        .filter(|r| r.metrics.as_ref().is_some_and(|m| m.flags.slack.is_some()))
                        .count();
                    let cells: Vec<String> = METRICS
                        .iter()
                        .map(|&m| {
                            let v: Vec<f64> = sel
                                .iter()
                                .filter(|r| completed(r))
                                .map(|r| metric(r, m))
                                .collect();
                            let d = Dist::of(&v);
                            format!("{} [{}, {}]", fmt(d.median), fmt(d.q1), fmt(d.q3))
                        })
                        .collect();
                    let _ = writeln!(
                        md,
                        "| {axis} | {} | {c} | {} | {:.0} % | {slack} | {} |",
                        axis_label(&v),
                        sel.len(),
                        100.0 * stable as f64 / sel.len() as f64,
                        cells.join(" | ")
                    );
                }
            }
        }
        // By configuration: a block that varies two or more axes besides the controller and the
        // seed has by-axis-value rows pooled over the other axes; these rows are not pooled.
        let others = spec
            .varied_axes(&b.name)
            .into_iter()
            .filter(|a| !matches!(a, Axis::Controller | Axis::Seed))
            .count();
        if others >= 2 {
            let _ = writeln!(md, "\n### By configuration\n");
            let _ = writeln!(
                md,
                "One row per configuration (every axis but the seed). Metric cells: median [first quartile, \
                 third quartile] over the completed seeds; `{}`: each run's smallest cable tension (N); \
                 flags: the runs whose status is not `ok`, by status.\n",
                Metric::MinTension.name()
            );
            let _ = writeln!(
                md,
                "| {} | controller | runs | stable | {} | {} | flags |",
                names(&axes).join(" | "),
                METRICS.map(Metric::name).join(" | "),
                Metric::MinTension.name()
            );
            let _ = writeln!(
                md,
                "|{}---|---|---|{}---|---|",
                "---|".repeat(axes.len()),
                "---|".repeat(METRICS.len())
            );
            for g in &gs {
                let rep = &s.records[g.first].config;
                let vals: Vec<String> = axes.iter().map(|a| axis_label(&rep.get(*a))).collect();
                let runs: Vec<&Record> = g.runs.iter().map(|&i| &s.records[i]).collect();
                let tension: Vec<f64> = runs
                    .iter()
                    .filter(|r| completed(r))
                    .map(|r| metric(r, Metric::MinTension))
                    .collect();
                let cells: Vec<String> = g
                    .dists
                    .iter()
                    .chain(std::iter::once(&Dist::of(&tension)))
                    .map(|d| format!("{} [{}, {}]", fmt(d.median), fmt(d.q1), fmt(d.q3)))
                    .collect();
                let _ = writeln!(
                    md,
                    "| {} | {} | {} | {:.0} % | {} | {} |",
                    vals.join(" | "),
                    rep.controller,
                    g.runs.len(),
                    100.0 * g.stable as f64 / g.runs.len().max(1) as f64,
                    cells.join(" | "),
                    flags_cell(&runs, &statuses)
                );
            }
        }
        // Ratios.
        let rows: Vec<&&Group> = gs.iter().filter(|g| g.ratios.is_some()).collect();
        if !rows.is_empty() {
            let _ = writeln!(
                md,
                "\n### {num}/{den} ratios\n\nPaired by configuration and seed (both runs completed); median over seeds \
                 [{conf} % percentile-bootstrap interval of the median, {} resamples]. Below 1: {num} has the smaller value.\n",
                spec.summary.bootstrap_resamples
            );
            let _ = writeln!(
                md,
                "| {} | pairs | {} |",
                names(&axes).join(" | "),
                METRICS.map(Metric::name).join(" | ")
            );
            let _ = writeln!(
                md,
                "|{}---|{}",
                "---|".repeat(axes.len()),
                "---|".repeat(METRICS.len())
            );
            for g in rows {
                let rep = &s.records[g.first].config;
                let vals: Vec<String> = axes.iter().map(|a| axis_label(&rep.get(*a))).collect();
                let rs = g.ratios.as_deref().unwrap_or(&[]);
                let cells: Vec<String> = rs
                    .iter()
                    .map(|r| format!("{} [{}, {}]", fmt(r.median), fmt(r.lo), fmt(r.hi)))
                    .collect();
                let _ = writeln!(
                    md,
                    "| {} | {} | {} |",
                    vals.join(" | "),
                    rs.first().map_or(0, |r| r.n),
                    cells.join(" | ")
                );
            }
        }
    }
    md
}

/// The text of summary.csv: one row per group of runs that differ only in the seed.
pub fn csv(s: &Summary) -> Result<String, ReportError> {
    let err = |e: &dyn std::fmt::Display| ReportError::Csv(e.to_string());
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = vec!["block".into()];
    header.extend(
        Axis::ALL
            .iter()
            .filter(|a| **a != Axis::Seed)
            .map(|a| a.to_string()),
    );
    header.extend(
        [
            "seeds",
            "stable",
            "stable_rate",
            "slack_runs",
            "slack_samples",
            "failed",
        ]
        .iter()
        .map(|s| s.to_string()),
    );
    for m in METRICS {
        for st in ["n", "median", "q1", "q3", "min", "max"] {
            header.push(format!("{m}_{st}"));
        }
    }
    for m in METRICS {
        for st in ["pairs", "median", "lo", "hi"] {
            header.push(format!("ratio_{m}_{st}"));
        }
    }
    w.write_record(&header).map_err(|e| err(&e))?;
    for g in &s.groups {
        let rep = &s.records[g.first].config;
        let mut row: Vec<String> = vec![g.block.clone()];
        row.extend(
            Axis::ALL
                .iter()
                .filter(|a| **a != Axis::Seed)
                .map(|a| rep.get(*a).to_string()),
        );
        row.push(g.runs.len().to_string());
        row.push(g.stable.to_string());
        row.push(csv_num(g.stable as f64 / g.runs.len().max(1) as f64));
        row.push(g.slack_runs.to_string());
        row.push(g.slack_samples.to_string());
        row.push(g.failed.to_string());
        for d in &g.dists {
            row.push(d.n.to_string());
            for v in [d.median, d.q1, d.q3, d.min, d.max] {
                row.push(csv_num(v));
            }
        }
        match &g.ratios {
            Some(rs) => {
                for r in rs {
                    row.push(r.n.to_string());
                    for v in [r.median, r.lo, r.hi] {
                        row.push(csv_num(v));
                    }
                }
            }
            None => row.extend(std::iter::repeat_n(String::new(), 4 * METRICS.len())),
        }
        w.write_record(&row).map_err(|e| err(&e))?;
    }
    let bytes = w.into_inner().map_err(|e| err(&e))?;
    String::from_utf8(bytes).map_err(|e| err(&e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_type7() {
        let s = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&s, 0.5), 2.5);
        assert_eq!(quantile(&s, 0.25), 1.75);
        assert_eq!(quantile(&s, 0.0), 1.0);
        assert_eq!(quantile(&s, 1.0), 4.0);
        let d = Dist::of(&[3.0, f64::NAN, 1.0, 2.0]);
        assert_eq!((d.n, d.median, d.min, d.max), (3, 2.0, 1.0, 3.0));
        assert!(Dist::of(&[]).median.is_nan());
    }

    #[test]
    fn bootstrap_is_deterministic_and_brackets_the_median() {
        let v: Vec<f64> = (0..10).map(|i| 0.5 + 0.05 * i as f64).collect();
        let a = bootstrap_median(&v, 2000, 0.95, 7);
        let b = bootstrap_median(&v, 2000, 0.95, 7);
        assert_eq!(a, b);
        assert!(a.lo <= a.median && a.median <= a.hi, "{a:?}");
        assert!(a.lo >= 0.5 && a.hi <= 0.95, "{a:?}");
        assert!(a.hi > a.lo);
        let c = bootstrap_median(&v, 2000, 0.95, 8);
        assert_eq!(c.median, a.median);
        // A constant sample has a degenerate interval.
        let k = bootstrap_median(&[2.0; 5], 500, 0.9, 1);
        assert_eq!((k.lo, k.median, k.hi), (2.0, 2.0, 2.0));
        assert_eq!(bootstrap_median(&[], 500, 0.9, 1).n, 0);
    }

    use crate::record::Timing;
    use rollnash_scenarios::ControllerChoice;

    /// A hand-made record: `status`, no metrics (the margins read the status only).
    fn rec(id: usize, f: impl Fn(&mut RunConfig), status: Status) -> Record {
        let mut config = Spec::from_toml_str("name = \"t\"\n[[block]]\nname = \"b\"\n", "t")
            .unwrap()
            .expand()
            .swap_remove(0)
            .config;
        f(&mut config);
        Record {
            id,
            key: config.key(),
            blocks: vec!["b".into()],
            config,
            status,
            stable: matches!(status, Status::Ok | Status::Slack),
            error: None,
            metrics: None,
            extra: None,
            design: None,
            timing: Timing::default(),
        }
    }

    #[test]
    fn margins_group_by_everything_but_seed_and_axis() {
        use Status::{Diverged, Ok, Slack};
        /// (scenario, controller, execution, loss, delay, seed, status)
        type Case = (
            &'static str,
            ControllerChoice,
            Option<Execution>,
            Option<f64>,
            usize,
            u64,
            Status,
        );
        let cases: &[Case] = &[
            // Nash: every run ok up to 5, one seed slack at 10: margin 5.
            ("s1", ControllerChoice::NASH, None, None, 10, 1, Slack),
            ("s1", ControllerChoice::NASH, None, None, 0, 1, Ok),
            ("s1", ControllerChoice::NASH, None, None, 0, 2, Ok),
            ("s1", ControllerChoice::NASH, None, None, 5, 1, Ok),
            ("s1", ControllerChoice::NASH, None, None, 5, 2, Ok),
            ("s1", ControllerChoice::NASH, None, None, 10, 2, Ok),
            // LQR central: fails at 2, survives at 5 again: the margin stays 1 (every delay up
            // to the margin survives).
            ("s1", ControllerChoice::Lqr, None, None, 0, 1, Ok),
            ("s1", ControllerChoice::Lqr, None, None, 1, 1, Ok),
            ("s1", ControllerChoice::Lqr, None, None, 2, 1, Diverged),
            ("s1", ControllerChoice::Lqr, None, None, 5, 1, Ok),
            // LQR distributed is its own group: fails at 0 already.
            (
                "s1",
                ControllerChoice::Lqr,
                Some(Execution::Distributed),
                None,
                0,
                1,
                Slack,
            ),
            (
                "s1",
                ControllerChoice::Lqr,
                Some(Execution::Distributed),
                None,
                1,
                1,
                Ok,
            ),
            // Another scenario is another group.
            ("s2", ControllerChoice::NASH, None, None, 0, 1, Ok),
            ("s2", ControllerChoice::NASH, None, None, 3, 1, Ok),
            // The loss is part of the group of a delay margin.
            ("s1", ControllerChoice::NASH, None, Some(0.1), 0, 1, Ok),
            (
                "s1",
                ControllerChoice::NASH,
                None,
                Some(0.1),
                1,
                1,
                Diverged,
            ),
        ];
        let mut records: Vec<Record> = cases
            .iter()
            .enumerate()
            .map(|(i, &(sc, c, e, loss, d, seed, st))| {
                rec(
                    i,
                    |x| {
                        x.scenario = sc.into();
                        x.controller = c;
                        x.execution = e;
                        x.loss = loss;
                        x.delay = Some(d);
                        x.seed = seed;
                    },
                    st,
                )
            })
            .collect();
        // A run without a delay is in no delay group.
        records.push(rec(99, |x| x.noise_scale = Some(1.0), Diverged));
        let ms = margins(&records, Axis::Delay);
        let got: Vec<(String, Vec<f64>, Option<f64>)> = ms
            .iter()
            .map(|m| {
                let c = &records[m.first].config;
                (
                    format!(
                        "{} {} {:?} {:?}",
                        c.scenario, c.controller, c.execution, c.loss
                    ),
                    m.levels.iter().map(|l| l.value).collect(),
                    m.margin,
                )
            })
            .collect();
        let want: Vec<(String, Vec<f64>, Option<f64>)> = vec![
            ("s1 nash None None".into(), vec![0.0, 5.0, 10.0], Some(5.0)),
            (
                "s1 lqr None None".into(),
                vec![0.0, 1.0, 2.0, 5.0],
                Some(1.0),
            ),
            ("s1 lqr Some(Distributed) None".into(), vec![0.0, 1.0], None),
            ("s2 nash None None".into(), vec![0.0, 3.0], Some(3.0)),
            ("s1 nash None Some(0.1)".into(), vec![0.0, 1.0], Some(0.0)),
        ];
        assert_eq!(got, want);
        // Seeds pool into a level; the first failure names its value and counts.
        let nash = &ms[0];
        assert_eq!(nash.levels[2].runs.len(), 2);
        assert_eq!(nash.levels[2].survived, 1);
        assert_eq!(nash.first_failure().map(|l| l.value), Some(10.0));
        assert!(ms[3].first_failure().is_none());
        assert!(
            ms.iter()
                .all(|m| m.axis == Axis::Delay && !m.key.contains("delay="))
        );
        assert!(ms.iter().all(|m| !m.key.contains("seed=")));
        // A loss margin groups by the delay instead: (s1, nash, delay 0) and (delay 1) each test
        // the one loss 0.1.
        let lm = margins(&records, Axis::Loss);
        assert_eq!(lm.len(), 2);
        assert_eq!(lm[0].margin, Some(0.1));
        assert_eq!(lm[1].margin, None);
        assert!(lm[0].key.contains("delay=0") && lm[1].key.contains("delay=1"));
        // Input order does not matter for the levels.
        let mut rev = records.clone();
        rev.reverse();
        let again = margins(&rev, Axis::Delay);
        let nash_rev = again.iter().find(|m| m.key == nash.key).unwrap();
        assert_eq!(nash_rev.margin, Some(5.0));
        assert_eq!(
            nash_rev.levels.iter().map(|l| l.value).collect::<Vec<_>>(),
            vec![0.0, 5.0, 10.0]
        );
    }

    #[test]
    fn margin_table_text_and_the_linear_hook() {
        let mut records = Vec::new();
        for (i, (d, st)) in [(0, Status::Ok), (2, Status::Ok), (5, Status::Diverged)]
            .into_iter()
            .enumerate()
        {
            records.push(rec(i, |x| x.delay = Some(d), st));
            records.push(rec(
                10 + i,
                |x| {
                    x.controller = ControllerChoice::Lqr;
                    x.delay = Some(d);
                },
                if d == 0 { Status::Slack } else { Status::Ok },
            ));
        }
        // A loss block's runs at one delay: left out of the delay table.
        records.push(rec(
            20,
            |x| {
                x.delay = Some(1);
                x.loss = Some(0.3);
            },
            Status::Ok,
        ));
        let md = margin_markdown(&records, Axis::Delay, None);
        assert!(md.contains("## Delay margin"), "{md}");
        assert!(
            md.contains("| scenario | controller | execution | station | delay tested | margin (samples) | first failure |"),
            "{md}"
        );
        assert!(
            md.contains("| paper-scenario1 | nash | distributed (default) | - | 0, 2, 5 | 2 | delay = 5: 1 of 1 (diverged 1) |"),
            "{md}"
        );
        assert!(
            md.contains("| paper-scenario1 | lqr | central (default) | drone1 (default) | 0, 2, 5 | none | delay = 0: 1 of 1 (slack 1) |"),
            "{md}"
        );
        assert!(
            md.contains("1 group(s) of runs test a single `delay` value"),
            "{md}"
        );
        assert!(!md.contains("linear margin"), "{md}");
        // The hook adds the column, called with each group's configuration without its delay.
        let hook = |c: &RunConfig| {
            assert_eq!(c.delay, None);
            match c.controller {
                ControllerChoice::Lqr => Some(LinearMargin::None),
                _ => Some(LinearMargin::Samples(3)),
            }
        };
        let md = margin_markdown(&records, Axis::Delay, Some(&hook));
        assert!(
            md.contains("| first failure | linear margin (samples) |"),
            "{md}"
        );
        assert!(md.contains("(diverged 1) | 3 |"), "{md}");
        assert!(md.contains("(slack 1) | none |"), "{md}");
        assert_eq!(LinearMargin::AtLeast(500).to_string(), ">= 500");
        // The loss table never gets it.
        let md = margin_markdown(&records, Axis::Loss, Some(&hook));
        assert!(!md.contains("linear margin"), "{md}");
        assert!(
            md.contains("No group of runs tests two or more values of `loss`."),
            "{md}"
        );
    }

    #[test]
    fn splitmix_below_is_in_range() {
        let mut r = SplitMix64(1);
        let mut seen = [0usize; 3];
        for _ in 0..3000 {
            seen[r.below(3) as usize] += 1;
        }
        assert!(seen.iter().all(|&c| c > 800), "{seen:?}");
    }
}
