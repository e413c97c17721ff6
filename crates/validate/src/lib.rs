//! # rollnash-validate
//!
//! The validation matrix of rollnash and its reports: every controller on every scenario across
//! weights, formation angles, disturbance strengths, noise seeds, plant mismatch and the practical
//! constraints (delay, packet loss, sensor noise and estimator, turbulence, saturation, execution;
//! their delay and loss margins), as a library
//! (`cargo xtask validate` is its command line; docs/validate.md describes both). Also the
//! paper's Table 2 report text.
//!
//! What it does, one module a step:
//! - [`spec`]: the TOML spec with typed [`Axis`] and controller values, its validation (every
//!   limit of [`limits`] checked before anything is allocated) and its expansion into an ordered,
//!   de-duplicated run list; [`Shard`]s of that list;
//! - [`backend`]: a run's scenario from its configuration, its design and one closed-loop run
//!   (the scenarios crate's designs and simulation);
//! - [`exec`]: every distinct design once, every run on the current rayon pool, records in run
//!   order (independent of the thread count), progress reported through a callback;
//! - [`record`]: one line of runs.jsonl and the check that a record read back is possible;
//! - [`manifest`]: what a run directory holds besides its records, and the merge of shard
//!   directories back into the whole matrix;
//! - [`plot_names`]: the names of the plot files a spec yields (the planned files of a run
//!   directory), which `rollnash_viz::matrix` draws;
//! - [`outputs`]: the spec read from its file with its scenarios checked, the inputs a run or a
//!   merge reads and the summaries (with the linear delay margins) and criteria of a complete run
//!   list, for the caller to stage;
//! - [`summary`]: statistics, paired ratios with bootstrap intervals, criteria, summary.md and
//!   summary.csv as text;
//! - [`paper`]: the text of the paper's Table 2 report (markdown table, claims, runs, timing) and
//!   the names of its figure files.
//!
//! What it does NOT do: no drawing (the summary's plots and the paper's figures are
//! `rollnash_viz::matrix` and `rollnash_viz::figures`, which read this crate's summary; this
//! crate depends on no plotting library); no command line, no progress bars, no output-directory
//! discipline. Functions return text or records; the caller (the `xtask` binary) stages the
//! files, renames them as a set and writes manifest.json.
//!
//! ```
//! use rollnash_validate::{Axis, Shard, Spec};
//!
//! let spec = Spec::from_toml_str(
//!     "name = \"doc\"\n[[block]]\nname = \"b\"\ncontroller = [\"nash\", \"lqr\"]\nseed = [1, 2]\n",
//!     "doc.toml",
//! )?;
//! let runs = spec.expand();
//! assert_eq!(runs.len(), 4);
//! assert_eq!(spec.varied_axes("b"), vec![Axis::Controller, Axis::Seed]);
//! let half: Vec<_> = runs.iter().filter(|r| Shard { k: 1, n: 2 }.contains(r.id)).collect();
//! assert_eq!(half.len(), 2);
//! # Ok::<(), rollnash_validate::SpecError>(())
//! ```

#![cfg_attr(not(test), warn(unused_crate_dependencies))]

pub mod backend;
pub mod exec;
pub mod limits;
pub mod manifest;
pub mod outputs;
pub mod paper;
pub mod plot_names;
pub mod record;
pub mod spec;
pub mod summary;

pub use exec::{ExecStats, Progress, execute};
pub use manifest::{Manifest, MergeError, Merged};
pub use record::{Record, Status};
pub use spec::{Axis, PlannedRun, RunConfig, Shard, ShardError, Spec, SpecError};
pub use summary::{ReportError, Summary};
