//! The NSGA-II driver on test problems with known fronts: ZDT1 reached within a stated distance,
//! bit-identical archives for 1 and 2 threads, a resumed search equal to an uninterrupted one,
//! infeasible designs recorded and never in the front.

use rollnash_tune::search::{Archive, Budget, Evaluated, Outcome, Problem, nsga2};

/// ZDT1 (Zitzler, Deb and Thiele, 2000) with `n` variables: f1 = x1,
/// g = 1 + 9 sum_{i>=2} x_i / (n - 1), f2 = g (1 - sqrt(f1 / g)). Pareto front: g = 1, i.e.
/// f2 = 1 - sqrt(f1), f1 in [0, 1]. With `forbid_below`, designs with x1 < it are infeasible.
struct Zdt1 {
    n: usize,
    forbid_below: f64,
}

impl Problem for Zdt1 {
    fn variables(&self) -> usize {
        self.n
    }
    fn objectives(&self) -> usize {
        2
    }
    fn evaluate(&self, x: &[f64]) -> Outcome {
        let f1 = x[0];
        let g = 1.0 + 9.0 * x[1..].iter().sum::<f64>() / (self.n - 1) as f64;
        let f2 = g * (1.0 - (f1 / g).sqrt());
        let feasible = f1 >= self.forbid_below;
        Outcome {
            feasible,
            reason: (!feasible).then(|| format!("x1 = {f1} < {}", self.forbid_below)),
            objectives: vec![Some(f1), Some(f2)],
            detail: serde_json::Value::Null,
        }
    }
}

fn run(
    p: &Zdt1,
    budget: &Budget,
    seed: u64,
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
        nsga2(p, budget, seed, &mut archive, &mut |b: &[Evaluated]| {
            new += b.len();
            Ok(())
        })
    })
    .unwrap();
    (archive, new)
}

/// Distance of an objective point to the true ZDT1 front (f2 = 1 - sqrt(f1)), by a dense sampling
/// of the front (1e5 points: the sampling adds < 1e-5 to the distance).
fn distance_to_front(p: &[f64]) -> f64 {
    (0..=100_000)
        .map(|i| {
            let f1 = i as f64 / 100_000.0;
            let f2 = 1.0 - f1.sqrt();
            ((p[0] - f1).powi(2) + (p[1] - f2).powi(2)).sqrt()
        })
        .fold(f64::INFINITY, f64::min)
}

fn front_of(a: &Archive) -> Vec<Vec<f64>> {
    a.front()
        .iter()
        .map(|&i| {
            a.items()[i]
                .outcome
                .objectives
                .iter()
                .map(|v| v.unwrap())
                .collect()
        })
        .collect()
}

const BUDGET: Budget = Budget {
    population: 40,
    generations: 80,
    offspring: None,
};

#[test]
fn zdt1_front_is_reached() {
    let p = Zdt1 {
        n: 5,
        forbid_below: 0.0,
    };
    let (a, new) = run(&p, &BUDGET, 7, 2, Vec::new());
    assert!(new <= BUDGET.max_evaluations(), "{new} evaluations");
    let front = front_of(&a);
    let gd = front
        .iter()
        .map(|q| distance_to_front(q))
        .fold(0.0, f64::max);
    let spread = front.iter().map(|q| q[0]).fold(0.0, f64::max)
        - front.iter().map(|q| q[0]).fold(1.0, f64::min);
    println!(
        "ZDT1 n=5, NSGA-II 40 x 80 generations, seed 7: {} evaluations, front of {} points, \
         largest distance to the true front {gd:.2e}, f1 spread {spread:.3}",
        a.items().len(),
        front.len()
    );
    // Stated distance: every front point within 0.02 of the true front (the true front spans
    // f2 in [0, 1]; 2 % of its range), and the front covers most of f1's range.
    assert!(gd < 0.02, "largest distance {gd}");
    assert!(spread > 0.8, "f1 spread {spread}");
    // Hypervolume against (1, 1): the true front's is 2/3 (integral of sqrt(f1)); within 3 %.
    let hv = rollnash_tune::pareto::hypervolume(&front, &[1.0, 1.0]);
    println!("hypervolume {hv:.4} (true front 0.6667)");
    assert!(hv > 0.97 * 2.0 / 3.0 && hv <= 2.0 / 3.0 + 1e-12, "hv {hv}");
}

#[test]
fn same_seed_same_archive_for_1_and_2_threads() {
    let p = Zdt1 {
        n: 4,
        forbid_below: 0.1,
    };
    let b = Budget {
        population: 16,
        generations: 6,
        offspring: Some(12),
    };
    let (a1, _) = run(&p, &b, 3, 1, Vec::new());
    let (a2, _) = run(&p, &b, 3, 2, Vec::new());
    assert_eq!(a1.items(), a2.items());
    assert_eq!(a1.front(), a2.front());
    let (a3, _) = run(&p, &b, 4, 2, Vec::new());
    assert_ne!(a1.items(), a3.items(), "another seed gives other designs");
}

#[test]
fn resumed_equals_uninterrupted() {
    let p = Zdt1 {
        n: 4,
        forbid_below: 0.0,
    };
    let b = Budget {
        population: 16,
        generations: 6,
        offspring: None,
    };
    let (whole, whole_new) = run(&p, &b, 11, 2, Vec::new());
    // "Interrupted": the first 30 records survive; the resumed search evaluates the rest only.
    let part: Vec<Evaluated> = whole.items()[..30].to_vec();
    let (resumed, new) = run(&p, &b, 11, 2, part);
    assert_eq!(resumed.items(), whole.items());
    assert_eq!(resumed.front(), whole.front());
    assert_eq!(new, whole_new - 30);
    // A complete replay evaluates nothing.
    let (_, none) = run(&p, &b, 11, 1, whole.items().to_vec());
    assert_eq!(none, 0);
}

#[test]
fn infeasible_designs_are_recorded_and_never_in_the_front() {
    let p = Zdt1 {
        n: 4,
        forbid_below: 0.3,
    };
    let b = Budget {
        population: 20,
        generations: 10,
        offspring: None,
    };
    let (a, _) = run(&p, &b, 5, 2, Vec::new());
    let infeasible: Vec<&Evaluated> = a.items().iter().filter(|e| !e.outcome.feasible).collect();
    assert!(
        !infeasible.is_empty(),
        "the random start has x1 < 0.3 designs"
    );
    assert!(infeasible.iter().all(|e| {
        e.outcome
            .reason
            .as_deref()
            .is_some_and(|r| r.contains("< 0.3"))
    }));
    let front = a.front();
    assert!(!front.is_empty());
    for i in front {
        assert!(a.items()[i].outcome.feasible && a.items()[i].x[0] >= 0.3);
    }
    // An infeasible design with better objectives than the whole front still stays out: ZDT1's
    // f1 = x1 is smallest there.
    let best_f1 = infeasible
        .iter()
        .map(|e| e.outcome.objectives[0].unwrap())
        .fold(f64::INFINITY, f64::min);
    assert!(best_f1 < 0.3);
}
