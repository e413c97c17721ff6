//! The Bayesian-optimization driver (egobox's EGO) on test problems with known minima: the
//! Branin function reached within a stated distance on a small budget, bit-identical archives
//! for 1 and 2 threads, a resumed search equal to an uninterrupted one, infeasible designs
//! recorded and never best, and the two scalarizations.

use rollnash_tune::bayes::{
    BayesBudget, Scalarization, Scalarizer, bayes, best, best_of, best_so_far,
};
use rollnash_tune::search::{Archive, Evaluated, Outcome, Problem};

/// The Branin-Hoo function (Dixon and Szego, 1978) on x1 in [-5, 10], x2 in [0, 15], mapped
/// from `[0, 1]^2`. Global minimum 0.397887357729738 at (-pi, 12.275), (pi, 2.275) and
/// (9.42478, 2.475).
struct Branin {
    /// Designs with u1 above it are infeasible (1 for none).
    forbid_above: f64,
}

const BRANIN_MIN: f64 = 0.397_887_357_729_738;

fn branin(u: &[f64]) -> f64 {
    let (x1, x2) = (-5.0 + 15.0 * u[0], 15.0 * u[1]);
    let pi = std::f64::consts::PI;
    let b = 5.1 / (4.0 * pi * pi);
    let c = 5.0 / pi;
    let t = 1.0 / (8.0 * pi);
    (x2 - b * x1 * x1 + c * x1 - 6.0).powi(2) + 10.0 * (1.0 - t) * x1.cos() + 10.0
}

impl Problem for Branin {
    fn variables(&self) -> usize {
        2
    }
    fn objectives(&self) -> usize {
        1
    }
    fn evaluate(&self, x: &[f64]) -> Outcome {
        let feasible = x[0] <= self.forbid_above;
        Outcome {
            feasible,
            reason: (!feasible).then(|| format!("u1 = {} > {}", x[0], self.forbid_above)),
            objectives: vec![feasible.then(|| branin(x))],
            detail: serde_json::Value::Null,
        }
    }
}

fn identity() -> Scalarizer {
    Scalarizer {
        kind: Scalarization::Chebyshev,
        weights: vec![1.0],
        scale: vec![1.0],
    }
}

fn run(
    p: &impl Problem,
    s: &Scalarizer,
    budget: &BayesBudget,
    threads: usize,
    pre: Vec<Evaluated>,
) -> (Archive, usize) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let mut archive = Archive::preloaded(pre);
    let mut new = 0usize;
    pool.install(|| {
        bayes(p, s, budget, 7, &mut archive, &mut |b: &[Evaluated]| {
            new += b.len();
            Ok(())
        })
    })
    .unwrap();
    (archive, new)
}

fn bits(a: &Archive) -> Vec<(Vec<u64>, Vec<Option<u64>>)> {
    a.items()
        .iter()
        .map(|e| {
            (
                e.x.iter().map(|v| v.to_bits()).collect(),
                e.outcome
                    .objectives
                    .iter()
                    .map(|v| v.map(f64::to_bits))
                    .collect(),
            )
        })
        .collect()
}

const BUDGET: BayesBudget = BayesBudget {
    evaluations: 30,
    initial: 10,
    batch: 1,
};

#[test]
fn branin_minimum_within_stated_distance_in_30_evaluations() {
    let p = Branin { forbid_above: 1.0 };
    let (a, new) = run(&p, &identity(), &BUDGET, 2, Vec::new());
    let (i, j) = best(&a, &identity()).expect("a feasible design");
    let minima = [
        (-std::f64::consts::PI, 12.275),
        (std::f64::consts::PI, 2.275),
        (9.424_78, 2.475),
    ];
    let x = &a.items()[i].x;
    let (x1, x2) = (-5.0 + 15.0 * x[0], 15.0 * x[1]);
    let d = minima
        .iter()
        .map(|(a, b)| ((x1 - a).powi(2) + (x2 - b).powi(2)).sqrt())
        .fold(f64::INFINITY, f64::min);
    println!(
        "Branin: {} evaluations, best f = {j:.6} (min {BRANIN_MIN:.6}) at ({x1:.4}, {x2:.4}), {d:.4} from the nearest minimizer",
        a.items().len()
    );
    assert_eq!(new, a.items().len());
    assert!(a.items().len() <= BUDGET.max_evaluations());
    assert!(a.items().len() >= BUDGET.max_evaluations() - 2);
    // Stated accuracy on 30 evaluations: within 1e-3 of the minimum value, 0.05 of a minimizer.
    assert!(j - BRANIN_MIN < 1e-3, "best {j}");
    assert!(d < 0.05, "distance {d}");
    // A random search of the same budget (the initial Latin hypercube alone) is far worse.
    let initial = best_of(&a.items()[..BUDGET.initial], &identity())
        .unwrap()
        .1;
    assert!(initial > j + 0.1, "initial design {initial}, after EGO {j}");
}

#[test]
fn same_seed_same_bits_for_one_and_two_threads() {
    let p = Branin { forbid_above: 1.0 };
    let (a1, _) = run(&p, &identity(), &BUDGET, 1, Vec::new());
    let (a2, _) = run(&p, &identity(), &BUDGET, 2, Vec::new());
    assert_eq!(bits(&a1), bits(&a2));
}

#[test]
fn resumed_search_equals_uninterrupted_and_evaluates_only_the_rest() {
    let p = Branin { forbid_above: 1.0 };
    let (whole, _) = run(&p, &identity(), &BUDGET, 2, Vec::new());
    let cut = 17;
    let (resumed, new) = run(&p, &identity(), &BUDGET, 2, whole.items()[..cut].to_vec());
    assert_eq!(bits(&whole), bits(&resumed));
    assert_eq!(new, whole.items().len() - cut);
    // A complete record set replays without one evaluation.
    let (again, none) = run(&p, &identity(), &BUDGET, 1, whole.items().to_vec());
    assert_eq!(none, 0);
    assert_eq!(bits(&whole), bits(&again));
}

#[test]
fn infeasible_designs_are_recorded_and_never_best() {
    // u1 > 0.6 (x1 > 4) is forbidden: two of the three minimizers are left, (-pi, 12.275) and
    // (pi, 2.275) at u1 = 0.124 and 0.543.
    let p = Branin { forbid_above: 0.6 };
    let (a, _) = run(&p, &identity(), &BUDGET, 2, Vec::new());
    let infeasible: Vec<&Evaluated> = a.items().iter().filter(|e| !e.outcome.feasible).collect();
    println!(
        "{} of {} designs infeasible",
        infeasible.len(),
        a.items().len()
    );
    assert!(!infeasible.is_empty(), "the initial design covers u1 > 0.6");
    assert!(infeasible.iter().all(|e| e.outcome.reason.is_some()));
    let (i, j) = best(&a, &identity()).unwrap();
    assert!(a.items()[i].outcome.feasible && a.items()[i].x[0] <= 0.6);
    assert!(j - BRANIN_MIN < 0.1, "best {j}");
    let so_far = best_so_far(a.items(), &identity());
    assert_eq!(so_far.last().copied().flatten(), Some(j));
}

#[test]
fn scalarizations() {
    let c = Scalarizer {
        kind: Scalarization::Chebyshev,
        weights: vec![1.0, 2.0],
        scale: vec![0.5, 4.0],
    };
    // max(1 * 1 / 0.5, 2 * 2 / 4) = 2.
    assert_eq!(c.value(&[1.0, 2.0]), 2.0);
    let w = Scalarizer {
        kind: Scalarization::WeightedSum,
        ..c.clone()
    };
    // (2 + 1) / 3 = 1.
    assert_eq!(w.value(&[1.0, 2.0]), 1.0);
    let ok = Outcome {
        feasible: true,
        reason: None,
        objectives: vec![Some(1.0), Some(2.0)],
        detail: serde_json::Value::Null,
    };
    assert_eq!(c.of(&ok), Some(2.0));
    let missing = Outcome {
        objectives: vec![Some(1.0), None],
        ..ok.clone()
    };
    assert_eq!(c.of(&missing), None);
    let infeasible = Outcome {
        feasible: false,
        ..ok
    };
    assert_eq!(c.of(&infeasible), None);
}

#[test]
fn batches_stay_within_budget_and_deterministic() {
    let p = Branin { forbid_above: 1.0 };
    let budget = BayesBudget {
        evaluations: 20,
        initial: 8,
        batch: 3,
    };
    assert_eq!(budget.iterations(), 4);
    assert_eq!(budget.max_evaluations(), 20);
    let (a1, _) = run(&p, &identity(), &budget, 1, Vec::new());
    let (a2, _) = run(&p, &identity(), &budget, 2, Vec::new());
    assert_eq!(bits(&a1), bits(&a2));
    assert!(a1.items().len() <= 20 && a1.items().len() > budget.initial);
    let j = best(&a1, &identity()).unwrap().1;
    println!(
        "batches of 3: {} evaluations, best {j:.6}",
        a1.items().len()
    );
    assert!(j - BRANIN_MIN < 0.1, "best {j}");
}

#[test]
fn a_failing_sink_stops_the_search_at_once_and_keeps_the_batch() {
    let p = Branin { forbid_above: 1.0 };
    let mut archive = Archive::default();
    let mut calls = 0usize;
    let r = bayes(
        &p,
        &identity(),
        &BUDGET,
        7,
        &mut archive,
        &mut |_: &[Evaluated]| {
            calls += 1;
            Err("disk full".to_string())
        },
    );
    match r {
        Err(rollnash_tune::search::SearchError::Sink(m)) => assert_eq!(m, "disk full"),
        other => panic!("{other:?}"),
    }
    assert_eq!(calls, 1);
    assert_eq!(archive.items().len(), BUDGET.initial);
}
