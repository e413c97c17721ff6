//! # rollnash-tune
//!
//! Tuning of the cost weights of rolling Nash and of the LQR baseline (`cargo xtask tune`,
//! docs/tuning.md): the tuning factors `rho_wj` and per-block scalings of `Q_1`, `Q_2`
//! (`rollnash_scenarios::weights::QScaling`) on log scales, with the same budget and seed for
//! both controllers. NSGA-II (the `moors` crate) finds the Pareto fronts of the objectives (Table 2
//! metrics over scenarios and noise seeds); Bayesian optimization (`egobox-ego`) minimizes one
//! scalarization of them (Chebyshev or weighted sum) with a small budget. Infeasible designs
//! (unstable, slack cable, no game) are recorded with their reason and never enter a front or
//! count as best.
//!
//! - [`spec`]: the TOML spec, checked before any work;
//! - [`bayes`]: Bayesian optimization (EGO with a GP surrogate, the `egobox-ego` crate) of a
//!   scalarized objective with a small evaluation budget, through the same archive;
//! - [`search`]: the NSGA-II driver, its archive of distinct designs (parallel, deterministic for
//!   a seed whatever the thread count, replayable from records);
//! - [`eval`]: one design on the scenarios and seeds (the scenarios crate's design and run);
//! - [`pareto`]: non-dominated sets and the exact hypervolume;
//! - [`report`]: records (JSONL), fronts (CSV), hypervolumes, the Nash-versus-LQR answer, and the
//!   report of a whole search ([`report::write_report`]: summary.md, summary.json, the design
//!   files, the Bayesian optimization's section and files, the figures staged into the set);
//! - [`records`]: the records on disk: reading back those of `--out` and of `--from DIR` (checked
//!   before any output is written), the checkpoint appended to as batches finish, evaluations.jsonl;
//! - [`run`]: one run's steps between the command line and the report: the planned files, the
//!   fingerprint, the base LQR scale, the scalarization, each controller's searches with their
//!   progress reported to the caller ([`run::search_all`]), and evaluations.jsonl and the report
//!   staged from them ([`run::Searches::stage`]);
//! - [`plots`]: the pairwise front plots, the parallel-coordinates plot and the Bayesian
//!   optimization's convergence (svg + png, plotters, in the shipped font of
//!   `rollnash_viz::font`).
//!
//! What it does NOT do: no command line, no progress bar and no printing (the xtask binary parses
//! the flags, draws [`run::Progress`] and prints); it writes into an output directory the caller
//! prepared and commits (`rollnash-outdir`); no N-drone weights; no multi-objective Bayesian
//! optimization (the fronts are NSGA-II's); no validation matrix (it runs its own designs, not
//! `rollnash-validate`'s) and no other report's figures (those are `rollnash-viz`'s).

#![cfg_attr(not(test), warn(unused_crate_dependencies))]

pub mod bayes;
pub mod eval;
pub mod pareto;
pub mod plots;
pub mod records;
pub mod report;
pub mod run;
pub mod search;
pub mod spec;
