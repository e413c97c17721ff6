//! Executing a run list: two-drone designs once per distinct design (in parallel, shared through
//! `Arc`), then every run in parallel on the current rayon pool, results collected in run order (so
//! the records do not depend on the thread count). An N-drone run computes its own design in the run
//! phase ([`backend::run_fleet`]). Progress goes to a [`Progress`] the caller supplies (the command
//! line draws bars; a test passes [`NoProgress`]).

use crate::backend::{self, Design, DesignInfo, DesignKey, FleetFailure, FleetOutcome};
use crate::record::{Extra, Record, Status, Timing, extra_of, status_of};
use crate::spec::{PlannedRun, Spec, SpecError};
use rayon::prelude::*;
use rollnash_scenarios::controllers::DesignError;
use rollnash_scenarios::{Metrics, Scenario, SimResult, SolveTimeStats};
use std::collections::HashMap;
use std::sync::Arc;
use std::time::Instant;

/// A phase of [`execute`], for progress reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Phase {
    /// Computing the distinct designs.
    Designs,
    /// Running the closed loops.
    Runs,
}

impl Phase {
    /// A short label (`designs`, `runs`).
    pub fn label(self) -> &'static str {
        match self {
            Phase::Designs => "designs",
            Phase::Runs => "runs",
        }
    }
}

/// Receives the progress of [`execute`]; called from the worker threads.
pub trait Progress: Sync {
    /// `phase` starts with `len` items.
    fn start(&self, phase: Phase, len: u64);
    /// One item of the current phase is done.
    fn inc(&self);
    /// The current phase is over.
    fn finish(&self);
}

/// Reports nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoProgress;

impl Progress for NoProgress {
    fn start(&self, _: Phase, _: u64) {}
    fn inc(&self) {}
    fn finish(&self) {}
}

/// Why a run's record has no design or no closed loop: its text is the record's `error` (after
/// `design: ` for a design failure).
#[derive(Debug, thiserror::Error)]
enum Failure {
    /// A two-drone design failed (the scenarios crate's error, shared by every run of the design).
    #[error("{0}")]
    Design(Arc<DesignError>),
    /// A two-drone closed loop could not be run (the scenarios crate's error).
    #[error("{0}")]
    Run(DesignError),
    /// An N-drone design or set-up failed (the text of [`FleetFailure`]).
    #[error("{0}")]
    Fleet(String),
    /// No closed loop because the design failed (the record shows the design's error only).
    #[error("")]
    NoDesign,
    /// A two-drone run whose design is not among the computed ones (never: every design index
    /// is computed).
    #[error("internal: design missing")]
    MissingDesign,
}

/// What a run gave, from either pipeline, for its record.
struct Outcome {
    /// Wall time of the run's design (s; a two-drone design's is shared with its other runs).
    design_s: f64,
    /// The design's statistics, or the design error.
    design: Result<Option<DesignInfo>, Failure>,
    /// Metrics, control-call times and the extra statistics, or the set-up error.
    run: Result<(Metrics, SolveTimeStats, Extra), Failure>,
}

impl Outcome {
    /// A two-drone run with its shared design.
    fn pair(design: &DesignResult, out: Result<SimResult, Failure>) -> Self {
        Outcome {
            design_s: design.wall_s,
            design: match &design.design {
                Ok(d) => Ok(Some(backend::design_info(d))),
                Err(DesignFailure::Failed(e)) => Err(Failure::Design(Arc::clone(e))),
                Err(DesignFailure::Missing) => Err(Failure::MissingDesign),
            },
            run: out.map(|r| {
                let extra = extra_of(&r.trajectory, &r.design.x_trim);
                (r.metrics, r.solve_time, extra)
            }),
        }
    }

    /// An N-drone run.
    fn fleet(o: FleetOutcome) -> Self {
        let (design, run) = match o.result {
            Ok(done) => {
                let extra = extra_of(&done.trajectory, &done.trim_x);
                (
                    Ok(o.design),
                    Ok((done.run.metrics, done.run.solve_time, extra)),
                )
            }
            Err(FleetFailure::Design(e)) => (Err(Failure::Fleet(e)), Err(Failure::NoDesign)),
            Err(FleetFailure::SetUp(e)) => (Ok(o.design), Err(Failure::Fleet(e))),
        };
        Outcome {
            design_s: o.design_s,
            design,
            run,
        }
    }
}

fn record_of(p: &PlannedRun, o: Outcome, run_s: f64) -> Record {
    let mut rec = Record {
        id: p.id,
        key: p.key.clone(),
        blocks: p.blocks.clone(),
        config: p.config.clone(),
        status: Status::DesignError,
        stable: false,
        error: None,
        metrics: None,
        extra: None,
        design: None,
        timing: Timing {
            run_s,
            design_s: o.design_s,
            solve: None,
        },
    };
    match o.design {
        Ok(d) => rec.design = d,
        Err(e) => {
            rec.error = Some(format!("design: {e}"));
            return rec;
        }
    }
    match o.run {
        Err(e) => {
            rec.status = Status::RunError;
            rec.error = Some(e.to_string());
        }
        Ok((metrics, solve, extra)) => {
            rec.status = status_of(&metrics);
            rec.stable = matches!(rec.status, Status::Ok | Status::Slack);
            rec.extra = Some(extra);
            rec.timing.solve = Some(solve);
            rec.metrics = Some(metrics);
        }
    }
    rec
}

/// Why a two-drone run has no design to use.
enum DesignFailure {
    /// The design failed (shared by the runs of the design).
    Failed(Arc<DesignError>),
    /// The design was not computed (never: see [`Failure::MissingDesign`]).
    Missing,
}

struct DesignResult {
    design: Result<Arc<Design>, DesignFailure>,
    wall_s: f64,
}

/// Statistics of an execution.
#[derive(Clone, Debug, Default)]
pub struct ExecStats {
    /// Distinct two-drone designs computed (in the design phase).
    pub designs: usize,
    /// N-drone runs; each computes its own design, in the run phase.
    pub fleet_runs: usize,
    /// Wall time of the design phase (s; the two-drone designs).
    pub design_s: f64,
    /// Wall time of the run phase (s).
    pub run_s: f64,
    /// CPU time each worker thread spent in the run phase (s; empty where the OS does not report
    /// per-thread CPU time). Their sum over their maximum is the speed-up the run phase would have
    /// on idle cores (load balance and serial parts included, memory contention not).
    pub worker_cpu_s: Vec<f64>,
}

impl ExecStats {
    /// The throughput of an execution of `runs` runs on `threads` threads, as text: one line of
    /// wall times and runs per minute, and (where per-thread CPU time is known) one line of the
    /// run phase's CPU time per thread and the ideal speed-up, CPU sum / busiest thread.
    pub fn report(&self, runs: usize, threads: usize) -> Vec<String> {
        let rate = if self.run_s > 0.0 {
            runs as f64 / self.run_s * 60.0
        } else {
            f64::INFINITY
        };
        let mut first = format!(
            "{} designs in {:.2} s, {runs} runs in {:.2} s ({rate:.0} runs/min) on {threads} threads",
            self.designs, self.design_s, self.run_s
        );
        if self.fleet_runs > 0 {
            first.push_str(&format!(
                "; {} N-drone runs, each with its own design (in the run phase)",
                self.fleet_runs
            ));
        }
        let mut lines = vec![first];
        let cpu = &self.worker_cpu_s;
        let (sum, max) = (
            cpu.iter().sum::<f64>(),
            cpu.iter().copied().fold(0.0, f64::max),
        );
        if !cpu.is_empty() && max > 0.0 {
            lines.push(format!(
                "run phase CPU {sum:.2} s ({:.1} ms per run), per thread [{}] s: ideal speed-up {:.2}x (CPU sum / busiest thread: what idle cores would give; the wall time above also reflects other load)",
                1e3 * sum / runs.max(1) as f64,
                cpu.iter()
                    .map(|c| format!("{c:.2}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                sum / max
            ));
        }
        lines
    }
}

/// CPU time of the calling thread (s), from /proc/thread-self/schedstat (Linux); None elsewhere.
fn thread_cpu_s() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

/// The CPU time of every thread of the current rayon pool.
fn pool_cpu_s() -> Option<Vec<f64>> {
    rayon::broadcast(|_| thread_cpu_s()).into_iter().collect()
}

/// Checks every block's drone counts and coalitions against its scenarios
/// ([`backend::check_blocks`]) and builds every run's scenario (so that a bad combination fails
/// before any run), computes each distinct two-drone design once, runs everything on the current
/// rayon pool and returns the records in the order of `runs`.
pub fn execute(
    spec: &Spec,
    runs: &[PlannedRun],
    progress: &dyn Progress,
) -> Result<(Vec<Record>, ExecStats), SpecError> {
    let bases = backend::load_scenarios(spec)?;
    backend::check_blocks(spec, &bases)?;
    let mut scenarios: Vec<Scenario> = Vec::with_capacity(runs.len());
    for p in runs {
        let s = backend::scenario_for(spec, &bases, &p.config).map_err(|e| SpecError::Field {
            origin: String::new(),
            field: format!("block \"{}\"", p.blocks.first().map_or("", String::as_str)),
            context: format!(" (run {}, {})", p.id, p.key),
            reason: e.to_string(),
        })?;
        scenarios.push(s);
    }
    // Distinct two-drone designs in first-use order (the order does not matter for the results);
    // None for an N-drone run, which designs in the run phase.
    let mut keys: Vec<DesignKey> = Vec::new();
    let mut first_use: HashMap<DesignKey, usize> = HashMap::new();
    let mut run_design: Vec<Option<usize>> = Vec::with_capacity(runs.len());
    for (i, s) in scenarios.iter().enumerate() {
        if backend::is_fleet(s) {
            run_design.push(None);
            continue;
        }
        let k = backend::design_key(s);
        let idx = *first_use.entry(k.clone()).or_insert_with(|| {
            keys.push(k);
            i
        });
        run_design.push(Some(idx));
    }
    let fleet_runs = run_design.iter().filter(|d| d.is_none()).count();
    let mut stats = ExecStats {
        designs: keys.len(),
        fleet_runs,
        ..ExecStats::default()
    };
    let t0 = Instant::now();
    let design_runs: Vec<usize> = {
        let mut v: Vec<usize> = first_use.values().copied().collect();
        v.sort_unstable();
        v
    };
    progress.start(Phase::Designs, design_runs.len() as u64);
    let computed: Vec<(usize, DesignResult)> = design_runs
        .par_iter()
        .map(|&i| {
            let t = Instant::now();
            let design = backend::design_for(&scenarios[i])
                .map(Arc::new)
                .map_err(|e| DesignFailure::Failed(Arc::new(e)));
            progress.inc();
            (
                i,
                DesignResult {
                    design,
                    wall_s: t.elapsed().as_secs_f64(),
                },
            )
        })
        .collect();
    progress.finish();
    stats.design_s = t0.elapsed().as_secs_f64();
    let designs: HashMap<usize, DesignResult> = computed.into_iter().collect();

    let cpu0 = pool_cpu_s();
    let t1 = Instant::now();
    progress.start(Phase::Runs, runs.len() as u64);
    let records: Vec<Record> = runs
        .par_iter()
        .zip(scenarios.par_iter())
        .zip(run_design.par_iter())
        .map(|((p, s), di)| {
            let t = Instant::now();
            let rec = match di {
                // An N-drone run: its design and closed loop here (run_s includes the design).
                None => {
                    let o = Outcome::fleet(backend::run_fleet(s));
                    record_of(p, o, t.elapsed().as_secs_f64())
                }
                // Every two-drone run's design index is a key of `designs` by construction.
                Some(di) => match designs.get(di) {
                    Some(d) => {
                        let out = match &d.design {
                            Ok(design) => backend::run(s, design).map_err(Failure::Run),
                            Err(_) => Err(Failure::NoDesign),
                        };
                        record_of(p, Outcome::pair(d, out), t.elapsed().as_secs_f64())
                    }
                    None => {
                        let missing = DesignResult {
                            design: Err(DesignFailure::Missing),
                            wall_s: 0.0,
                        };
                        record_of(p, Outcome::pair(&missing, Err(Failure::NoDesign)), 0.0)
                    }
                },
            };
            progress.inc();
            rec
        })
        .collect();
    progress.finish();
    stats.run_s = t1.elapsed().as_secs_f64();
    if let (Some(a), Some(b)) = (cpu0, pool_cpu_s()) {
        stats.worker_cpu_s = b.iter().zip(&a).map(|(b, a)| b - a).collect();
    }
    Ok((records, stats))
}

/// Why [`execute_on`] could not run the matrix.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ExecuteError {
    /// `--threads` out of range ([`crate::limits::check_threads`]).
    #[error(transparent)]
    Threads(#[from] crate::limits::ThreadsError),
    /// The worker pool could not be started.
    #[error("cannot start the thread pool")]
    Pool(#[from] rayon::ThreadPoolBuildError),
    /// A run's scenario or design could not be built ([`execute`]).
    #[error(transparent)]
    Spec(#[from] SpecError),
}

/// What [`execute_on`] ran: the records as JSON lines, in run order, and the throughput report.
#[derive(Clone, Debug)]
pub struct MatrixRun {
    /// One JSON line per record ([`Record::to_line`]).
    pub lines: Vec<String>,
    /// [`ExecStats::report`] of the execution.
    pub report: Vec<String>,
}

/// [`execute`] on a pool of `threads` worker threads (rayon's default when `None`), the spec's
/// errors named as coming from `origin` (the spec file).
///
/// # Errors
/// [`ExecuteError`]: the thread count, the pool, a run's scenario or design.
pub fn execute_on(
    spec: &Spec,
    runs: &[PlannedRun],
    threads: Option<usize>,
    origin: &str,
    progress: &dyn Progress,
) -> Result<MatrixRun, ExecuteError> {
    crate::limits::check_threads(threads)?;
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        builder = builder.num_threads(t);
    }
    let pool = builder.build()?;
    let (records, stats) = pool
        .install(|| execute(spec, runs, progress))
        .map_err(|e| e.in_origin(origin))?;
    Ok(MatrixRun {
        lines: records.iter().map(Record::to_line).collect(),
        report: stats.report(records.len(), pool.current_num_threads()),
    })
}
