//! # rollnash-tune
//!
//! Multi-objective tuning of the cost weights of rolling Nash and of the LQR baseline
//! (`cargo xtask tune`, docs/tuning.md): the tuning factors `rho_wj` and per-block scalings of
//! `Q_1`, `Q_2` (`rollnash_scenarios::weights::QScaling`), searched on log scales by NSGA-II
//! (the `moors` crate), and a scalarization of them by Bayesian optimization (`egobox-ego`), with the same budget and seed for both controllers; objectives are Table 2
//! metrics over scenarios and noise seeds; infeasible designs (unstable, slack cable, no game) are
//! recorded with their reason and never enter a front.
//!
//! - [`spec`]: the TOML spec, checked before any work;
//! - [`bayes`]: Bayesian optimization (EGO with a GP surrogate, the `egobox-ego` crate) of a
//!   scalarized objective with a small evaluation budget, through the same archive;
//! - [`search`]: the NSGA-II driver, its archive of distinct designs (parallel, deterministic for
//!   a seed whatever the thread count, replayable from records);
//! - [`eval`]: one design on the scenarios and seeds (the validation backend's design and run);
//! - [`pareto`]: non-dominated sets and the exact hypervolume;
//! - [`report`]: records (JSONL), fronts (CSV), hypervolumes, the Nash-versus-LQR answer;
//! - [`plots`]: the pairwise front plots and the parallel-coordinates plot (svg + png).
//!
//! What it does NOT do: no command line, progress bar or output-directory discipline (the xtask
//! binary has them); no N-drone weights; no multi-objective Bayesian optimization (the fronts are NSGA-II's).

#![cfg_attr(not(test), warn(unused_crate_dependencies))]

pub mod bayes;
pub mod eval;
pub mod pareto;
pub mod plots;
pub mod report;
pub mod search;
pub mod spec;
