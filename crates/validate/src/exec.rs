//! Executing a run list: designs once per distinct design (in parallel, shared through `Arc`), then
//! every run in parallel on the current rayon pool, results collected in run order (so the records
//! do not depend on the thread count). Progress goes to a [`Progress`] the caller supplies (the
//! command line draws bars; a test passes [`NoProgress`]).

use crate::backend::{self, Design, DesignKey};
use crate::record::{Record, Status, Timing, extra_of, status_of};
use crate::spec::{PlannedRun, Spec, SpecError};
use rayon::prelude::*;
use rollnash_scenarios::{Scenario, SimResult};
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

fn record_of(
    p: &PlannedRun,
    design: &DesignResult,
    out: Result<SimResult, String>,
    run_s: f64,
) -> Record {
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
            design_s: design.wall_s,
            solve: None,
        },
    };
    let d = match &design.design {
        Ok(d) => d,
        Err(e) => {
            rec.error = Some(format!("design: {e}"));
            return rec;
        }
    };
    rec.design = Some(backend::design_info(d));
    match out {
        Err(e) => {
            rec.status = Status::RunError;
            rec.error = Some(e);
        }
        Ok(r) => {
            rec.status = status_of(&r.metrics);
            rec.stable = matches!(rec.status, Status::Ok | Status::Slack);
            rec.extra = Some(extra_of(&r));
            rec.timing.solve = Some(r.solve_time.clone());
            rec.metrics = Some(r.metrics);
        }
    }
    rec
}

struct DesignResult {
    design: Result<Arc<Design>, String>,
    wall_s: f64,
}

/// Statistics of an execution.
#[derive(Clone, Debug, Default)]
pub struct ExecStats {
    /// Distinct designs computed.
    pub designs: usize,
    /// Wall time of the design phase (s).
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
        let mut lines = vec![format!(
            "{} designs in {:.2} s, {runs} runs in {:.2} s ({rate:.0} runs/min) on {threads} threads",
            self.designs, self.design_s, self.run_s
        )];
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

/// Builds every run's scenario (so that a bad combination fails before any run), computes each
/// distinct design once, runs everything on the current rayon pool and returns the records in the
/// order of `runs`.
pub fn execute(
    spec: &Spec,
    runs: &[PlannedRun],
    progress: &dyn Progress,
) -> Result<(Vec<Record>, ExecStats), SpecError> {
    let bases = backend::load_scenarios(spec)?;
    let mut scenarios: Vec<Scenario> = Vec::with_capacity(runs.len());
    for p in runs {
        let s =
            backend::scenario_for(spec, &bases, &p.config).map_err(|reason| SpecError::Field {
                origin: String::new(),
                field: format!("block \"{}\"", p.blocks.first().map_or("", String::as_str)),
                context: format!(" (run {}, {})", p.id, p.key),
                reason,
            })?;
        scenarios.push(s);
    }
    // Distinct designs in first-use order (the order does not matter for the results).
    let mut keys: Vec<DesignKey> = Vec::new();
    let mut first_use: HashMap<DesignKey, usize> = HashMap::new();
    let mut run_design: Vec<usize> = Vec::with_capacity(runs.len());
    for (i, s) in scenarios.iter().enumerate() {
        let k = backend::design_key(s);
        let idx = *first_use.entry(k.clone()).or_insert_with(|| {
            keys.push(k);
            i
        });
        run_design.push(idx);
    }
    let mut stats = ExecStats {
        designs: keys.len(),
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
            let design = backend::design_for(&scenarios[i]).map(Arc::new);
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
            // Every run's design index is a key of `designs` by construction.
            let rec = match designs.get(di) {
                Some(d) => {
                    let out = match &d.design {
                        Ok(design) => backend::run(s, design),
                        Err(_) => Err(String::new()),
                    };
                    record_of(p, d, out, t.elapsed().as_secs_f64())
                }
                None => record_of(
                    p,
                    &DesignResult {
                        design: Err("internal: design missing".into()),
                        wall_s: 0.0,
                    },
                    Err(String::new()),
                    0.0,
                ),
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
