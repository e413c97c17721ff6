//! The records of a search (one JSONL line per evaluated design), the non-dominated set of each
//! controller (CSV), the hypervolumes against a common reference point, and the answer to "is
//! there a Nash weighting at least as good as the best LQR weighting on every objective?".
//!
//! Definitions (all objectives minimized):
//! - common reference point `r`: the spec's, else 1.1 x the component-wise worst value over the
//!   union of both fronts; hypervolumes are of the fronts scaled by `1/r` (so each is the fraction
//!   of the box `[0, r]` the front dominates, comparable across controllers);
//! - the LQR ideal `L*`: the component-wise best of the LQR front; the **best LQR weighting** is
//!   the LQR front point minimizing `max_k L_k / L*_k` (the most balanced one);
//! - the **closest Nash weighting** is the feasible Nash design minimizing
//!   `gap = max_k N_k / B_k` against that best LQR point `B`; `gap <= 1` means it is at least as
//!   good on every objective at once, and `gap - 1` is how far it falls short otherwise.

use crate::eval::Detail;
use crate::search::{Archive, Evaluated};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// Which search evaluated a record.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// NSGA-II ([`crate::search::nsga2`]).
    #[default]
    Nsga2,
    /// Bayesian optimization ([`crate::bayes::bayes`]).
    Bayes,
    /// The baseline that scales the Bayesian optimization's objective (`scale = "base-lqr"`).
    Baseline,
}

impl Method {
    /// The name in records and file names.
    pub fn name(self) -> &'static str {
        match self {
            Method::Nsga2 => "nsga2",
            Method::Bayes => "bayes",
            Method::Baseline => "baseline",
        }
    }
}

/// One line of evaluations.jsonl.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// The spec's fingerprint ([`crate::spec::TuneSpec::fingerprint`]) and budget (`full` or
    /// `quick`): records of another spec or budget are refused on resume.
    pub fingerprint: String,
    /// `nash` or `lqr`.
    pub controller: String,
    /// The search that evaluated it (absent: `nsga2`); `index` counts within a controller's
    /// search.
    #[serde(default)]
    pub search: Method,
    /// Position in the evaluation order of the controller's search (`search`), 0-based: each
    /// (controller, search) pair counts on its own.
    pub index: usize,
    /// The design and what it gave.
    #[serde(flatten)]
    pub evaluated: Evaluated,
}

/// Why records could not be read back.
#[derive(Debug, thiserror::Error)]
#[error("{file}, line {line}: {message}")]
pub struct RecordError {
    /// The file.
    pub file: String,
    /// The 1-based line.
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

/// Parses evaluations.jsonl text. A last line without its newline (an interrupted write) is
/// skipped; any other bad line is an error.
///
/// # Errors
/// [`RecordError`] naming the file and line.
pub fn parse_records(text: &str, file: &str) -> Result<Vec<Record>, RecordError> {
    let complete = text.ends_with('\n');
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    for (i, l) in lines.iter().enumerate() {
        if l.trim().is_empty() {
            continue;
        }
        match serde_json::from_str::<Record>(l) {
            Ok(r) => out.push(r),
            Err(_) if i + 1 == lines.len() && !complete => break,
            Err(e) => {
                return Err(RecordError {
                    file: file.to_string(),
                    line: i + 1,
                    message: e.to_string(),
                });
            }
        }
    }
    Ok(out)
}

/// The front points (objective vectors) of an archive, in front order.
pub fn front_points(a: &Archive) -> Vec<(usize, Vec<f64>)> {
    a.front()
        .into_iter()
        .filter_map(|i| {
            let e = a.items().get(i)?;
            let v: Option<Vec<f64>> = e.outcome.objectives.iter().copied().collect();
            v.map(|v| (i, v))
        })
        .collect()
}

/// The common reference point: `given`, else 1.1 x the worst value of each objective over the
/// union of the fronts (1 where there is no point at all).
pub fn reference_point(fronts: &[Vec<Vec<f64>>], n_obj: usize, given: Option<&[f64]>) -> Vec<f64> {
    if let Some(g) = given {
        return g.to_vec();
    }
    (0..n_obj)
        .map(|k| {
            let worst = fronts
                .iter()
                .flatten()
                .map(|p| p[k])
                .fold(f64::NEG_INFINITY, f64::max);
            if worst.is_finite() { 1.1 * worst } else { 1.0 }
        })
        .collect()
}

/// The hypervolume of `front` scaled by `1 / reference` against the unit point.
pub fn normalized_hypervolume(front: &[Vec<f64>], reference: &[f64]) -> f64 {
    let scaled: Vec<Vec<f64>> = front
        .iter()
        .map(|p| p.iter().zip(reference).map(|(x, r)| x / r).collect())
        .collect();
    crate::pareto::hypervolume(&scaled, &vec![1.0; reference.len()])
}

/// The answer to the Nash-versus-LQR question (module docs give the definitions).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Answer {
    /// Archive index of the best LQR weighting.
    pub best_lqr: usize,
    /// Its objectives.
    pub best_lqr_objectives: Vec<f64>,
    /// Archive index of the closest Nash weighting.
    pub closest_nash: usize,
    /// Its objectives.
    pub closest_nash_objectives: Vec<f64>,
    /// `max_k N_k / B_k` (<= 1: at least as good everywhere).
    pub gap: f64,
    /// The objective where the gap is largest.
    pub worst_objective: usize,
    /// LQR front points that some feasible Nash design weakly dominates.
    pub lqr_front_covered: usize,
    /// Size of the LQR front.
    pub lqr_front_len: usize,
}

/// The answer, or None when either controller has no feasible design.
pub fn answer(nash: &Archive, lqr: &Archive) -> Option<Answer> {
    let lf = front_points(lqr);
    let nf: Vec<(usize, Vec<f64>)> = nash
        .items()
        .iter()
        .enumerate()
        .filter(|(_, e)| e.outcome.feasible)
        .filter_map(|(i, e)| {
            let v: Option<Vec<f64>> = e.outcome.objectives.iter().copied().collect();
            v.map(|v| (i, v))
        })
        .collect();
    if lf.is_empty() || nf.is_empty() {
        return None;
    }
    let n_obj = lf[0].1.len();
    let ideal: Vec<f64> = (0..n_obj)
        .map(|k| lf.iter().map(|(_, p)| p[k]).fold(f64::INFINITY, f64::min))
        .collect();
    let ratio = |p: &[f64], q: &[f64]| -> (f64, usize) {
        let mut best = (f64::NEG_INFINITY, 0);
        for k in 0..p.len() {
            let r = p[k] / q[k];
            if r > best.0 {
                best = (r, k);
            }
        }
        best
    };
    let (bi, bp) = lf
        .iter()
        .min_by(|a, b| ratio(&a.1, &ideal).0.total_cmp(&ratio(&b.1, &ideal).0))?
        .clone();
    let (ni, np) = nf
        .iter()
        .min_by(|a, b| ratio(&a.1, &bp).0.total_cmp(&ratio(&b.1, &bp).0))?
        .clone();
    let (gap, worst) = ratio(&np, &bp);
    let covered = lf
        .iter()
        .filter(|(_, l)| {
            nf.iter()
                .any(|(_, n)| crate::pareto::weakly_dominates(n, l))
        })
        .count();
    Some(Answer {
        best_lqr: bi,
        best_lqr_objectives: bp,
        closest_nash: ni,
        closest_nash_objectives: np,
        gap,
        worst_objective: worst,
        lqr_front_covered: covered,
        lqr_front_len: lf.len(),
    })
}

/// The detail of a record (parameters and per-scenario Table 2 medians).
pub fn detail(e: &Evaluated) -> Option<Detail> {
    serde_json::from_value(e.outcome.detail.clone()).ok()
}

/// The CSV of a front: archive index, the parameters, the objectives, then every scenario's
/// Table 2 medians (`<scenario>.<metric>`).
pub fn front_csv(a: &Archive, objectives: &[String], parameters: &[String]) -> String {
    let front = a.front();
    let scen: Vec<String> = front
        .first()
        .and_then(|&i| a.items().get(i))
        .and_then(detail)
        .map(|d| {
            d.scenarios
                .iter()
                .flat_map(|s| s.median.keys().map(move |m| format!("{}.{m}", s.scenario)))
                .collect()
        })
        .unwrap_or_default();
    let mut out = String::new();
    let mut header = vec!["index".to_string()];
    header.extend(parameters.iter().cloned());
    header.extend(objectives.iter().cloned());
    header.extend(scen.iter().cloned());
    let _ = writeln!(out, "{}", header.join(","));
    for i in front {
        let Some(e) = a.items().get(i) else { continue };
        let d = detail(e);
        let mut row = vec![i.to_string()];
        for p in parameters {
            row.push(
                d.as_ref()
                    .and_then(|d| d.params.get(p))
                    .map(|v| format!("{v}"))
                    .unwrap_or_default(),
            );
        }
        for o in &e.outcome.objectives {
            row.push(o.map(|v| format!("{v}")).unwrap_or_default());
        }
        if let Some(d) = &d {
            for s in &d.scenarios {
                for v in s.median.values() {
                    row.push(format!("{v}"));
                }
            }
        }
        let _ = writeln!(out, "{}", row.join(","));
    }
    out
}
