//! Solving a game file and rendering the result (what `cargo xtask solve-game` does between its
//! flags and its output): read and parse the JSON game (dgame's schema, docs/dgame.md), check the
//! work of repeated solves, solve the open-loop, finite-horizon feedback or stationary feedback
//! equilibrium, certify it and render the text or the JSON of [`crate::game`].
//!
//! The result is the printed text and the [`Verdict`]; a verdict that is not "verified" is not an
//! error (everything is printed), the caller flags it ([`Solved::flag`]).

use crate::game::{self as view, SolveReport, Verdict};
use dgame::json::{GameFile, ReadError};
use dgame::{
    BuildError, DgameError, Game, Num, SolveError, Solver, SolverSettings, certify_stationary,
    solve_flops, stationary_feedback_nash,
};
use std::path::{Path, PathBuf};

/// Largest total work of repeated solves: K times the flops of one solve ([`dgame::solve_flops`]),
/// about ten minutes on the project's machine.
pub const MAX_REPEAT_FLOPS: f64 = 1e13;

/// What to solve and how (the flags of `solve-game`).
#[derive(Clone, Debug)]
pub struct SolveOptions<'a> {
    /// The game file (JSON).
    pub file: &'a Path,
    /// Solve K times and report the median wall time of one solve.
    pub repeat: Option<u64>,
    /// Render one JSON object instead of the text summary.
    pub json: bool,
    /// With `json`, every stage's H_i[k], h_i[k] and P_i[k] too.
    pub all_stages: bool,
    /// A stage system whose reciprocal 1-norm condition number is at or below this is refused.
    pub rcond_tolerance: f64,
    /// Largest relative certificate gap of the verdict "verified".
    pub certificate_tol: f64,
    /// Solve the full recursion even when the game splits into independent sub-games.
    pub no_decouple: bool,
    /// The feedback (stagewise) equilibrium instead of the open-loop one.
    pub feedback: bool,
    /// With `feedback`: the stationary (infinite-horizon) equilibrium.
    pub stationary: bool,
}

/// A solved game, rendered.
#[derive(Clone, Debug)]
pub struct Solved {
    /// What is printed on stdout (the text summary with its verdict line, or one JSON line).
    pub stdout: String,
    /// The certificate's verdict.
    pub verdict: Verdict,
    /// The game's name in the text (the file as given).
    pub name: String,
}

impl Solved {
    /// The one-line flag of a verdict that is not "verified" (`FILE: Nash equilibrium: NOT
    /// verified (...)`), `None` when verified.
    pub fn flag(&self) -> Option<String> {
        (!self.verdict.verified()).then(|| format!("{}: {}", self.name, self.verdict.line()))
    }
}

/// A field of the game file that does not parse: the element's path (`A[0][0]`, `x0[1]`) and
/// serde's message with the line and column.
#[derive(Debug, thiserror::Error)]
#[error("field `{path}`: {message}")]
pub struct FieldError {
    /// The element's path in the JSON document.
    pub path: String,
    /// serde_json's message.
    pub message: serde_json::Error,
}

/// Why a game could not be solved or rendered (the solve's own errors are [`DgameError`]s, named
/// with the step that failed).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SolveGameError {
    /// The file could not be read (missing, over its size limit, not UTF-8).
    #[error(transparent)]
    Read(#[from] ReadError),
    /// The file is not a game file of dgame's schema.
    #[error("parsing {} as a game", file.display())]
    Parse {
        /// The file.
        file: PathBuf,
        /// The field that does not parse.
        #[source]
        source: FieldError,
    },
    /// The file parses but is not a valid game (sizes, symmetry, x0's length).
    #[error("invalid game in {}", file.display())]
    Invalid {
        /// The file.
        file: PathBuf,
        /// What is wrong.
        #[source]
        source: BuildError,
    },
    /// K repeated solves would do more than [`MAX_REPEAT_FLOPS`] flops.
    #[error(
        "--repeat {k} would take {} flops for this game ({} per solve), over the limit {} \
         (about ten minutes); use a smaller K",
        Num(*work),
        Num(work / *k as f64),
        Num(MAX_REPEAT_FLOPS)
    )]
    RepeatTooLarge {
        /// The number of solves asked for.
        k: u64,
        /// Their total flops.
        work: f64,
    },
    /// A step of the solve failed; `step` says which (`solving the game`, `the equilibrium of
    /// FILE for its x0`, ...).
    #[error("{step}")]
    Solve {
        /// The step, as printed.
        step: String,
        /// dgame's error.
        #[source]
        source: DgameError,
    },
    /// A solve of the timing loop failed (dgame's error as it is).
    #[error(transparent)]
    Timing(SolveError),
    /// The JSON object could not be rendered.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
}

fn step<E: Into<DgameError>>(step: impl Into<String>) -> impl FnOnce(E) -> SolveGameError {
    let step = step.into();
    move |source| SolveGameError::Solve {
        step,
        source: source.into(),
    }
}

/// Reads, parses and solves the game of `opts.file` and renders it. `note` receives the stderr
/// lines said before a long solve (the stationary iteration cap of the work limit).
///
/// # Errors
/// [`SolveGameError`]: the file, the game, the work limit or the step of the solve that failed.
pub fn solve_game_file(
    opts: &SolveOptions<'_>,
    note: &mut dyn FnMut(&str),
) -> Result<Solved, SolveGameError> {
    let text = dgame::json::read_game_text(opts.file)?;
    // The error names the element (`A[0][0]`, `x0[1]`) as well as the line and column.
    let mut de = serde_json::Deserializer::from_str(&text);
    let file: GameFile =
        serde_path_to_error::deserialize(&mut de).map_err(|e| SolveGameError::Parse {
            file: opts.file.to_path_buf(),
            source: FieldError {
                path: e.path().to_string(),
                message: e.into_inner(),
            },
        })?;
    // Text after the game (a second object, stray brackets) is an error, not ignored.
    de.end().map_err(|message| SolveGameError::Parse {
        file: opts.file.to_path_buf(),
        source: FieldError {
            path: "(after the game)".to_string(),
            message,
        },
    })?;
    let (game, x0) = file.to_game().map_err(|source| SolveGameError::Invalid {
        file: opts.file.to_path_buf(),
        source,
    })?;
    let n = game.state_dim();
    let x0_given = x0.is_some();
    let x0 = x0.unwrap_or_else(|| vec![0.0; n]);
    // A stationary solve's work is its iteration cap's (checked in `feedback`).
    if let (Some(k), false) = (opts.repeat, opts.stationary) {
        let work = k as f64 * solve_flops(n, game.total_inputs(), game.players(), game.horizon());
        if work > MAX_REPEAT_FLOPS {
            return Err(SolveGameError::RepeatTooLarge { k, work });
        }
    }
    let name = opts.file.display().to_string();
    if opts.feedback {
        return feedback(opts, name, game, &x0, note);
    }
    let settings = SolverSettings::default()
        .with_rcond_tolerance(opts.rcond_tolerance)
        .with_decouple(!opts.no_decouple);
    let mut solver =
        Solver::new(game, settings).map_err(step(format!("setting up the solver for {name}")))?;
    solver
        .solve()
        .map_err(step(format!("solving the game {name}")))?;
    let timing = match opts.repeat {
        Some(k) => Some((
            k,
            view::median_solve_seconds(&mut solver, k).map_err(SolveGameError::Timing)?,
        )),
        None => None,
    };
    let eq = solver
        .equilibrium(&x0)
        .map_err(step(format!("the equilibrium of {name} for its x0")))?
        .clone();
    // The open-loop certificate itself (the solver's would wrap it in `dgame::Certificate`).
    let certificate = dgame::certify(solver.game(), &eq);
    let tol = opts.certificate_tol;
    let verdict = view::open_loop_verdict(&certificate, tol);
    let sol = solver
        .solution()
        .map_err(step("solution missing after solve"))?;
    let stdout = if opts.json {
        let value = view::open_loop_json(
            &solver,
            sol,
            &eq,
            &certificate,
            &verdict,
            tol,
            &x0,
            opts.all_stages,
            timing,
        )?;
        serde_json::to_string(&value)? + "\n"
    } else {
        let report = SolveReport {
            name: &name,
            game: solver.game(),
            blocks: solver.blocks(),
            solution: sol,
            equilibrium: &eq,
            certificate: &certificate,
            x0_given,
        };
        let mut s = format!("{report}{}\n", verdict.line());
        if let Some((k, med)) = timing {
            s += &format!("{}\n", view::timing_line(k, med));
        }
        s
    };
    Ok(Solved {
        stdout,
        verdict,
        name,
    })
}

/// The feedback equilibrium (finite horizon, or stationary).
fn feedback(
    opts: &SolveOptions<'_>,
    name: String,
    game: Game,
    x0: &[f64],
    note: &mut dyn FnMut(&str),
) -> Result<Solved, SolveGameError> {
    let tol = opts.certificate_tol;
    let settings = SolverSettings::feedback()
        .with_rcond_tolerance(opts.rcond_tolerance)
        .with_decouple(!opts.no_decouple);
    if opts.stationary {
        // The iteration count is capped so the solve and its certificate fit the work limit:
        // a large game that converges in a few hundred steps still solves, and one that does
        // not converge stops within seconds ("did not converge after K iterations").
        use dgame::feedback::{stationary_iteration_cap, stationary_worst_iteration_flops};
        let (n, m, p) = (game.state_dim(), game.total_inputs(), game.players());
        let cap = stationary_iteration_cap(n, m, p, settings.stationary.max_iterations);
        let settings = match cap {
            Some(k) => {
                let per = stationary_worst_iteration_flops(n, m, p);
                note(&view::stationary_cap_line(
                    k,
                    settings.stationary.max_iterations,
                    per,
                ));
                settings.with_max_iterations(k)
            }
            None => settings,
        };
        // K repeated solves may do at most K times one solve's worst case (its iteration cap).
        if let Some(k) = opts.repeat {
            let per_solve = settings.stationary.max_iterations as f64
                * stationary_worst_iteration_flops(n, m, p);
            let work = k as f64 * per_solve;
            if work > MAX_REPEAT_FLOPS {
                return Err(SolveGameError::RepeatTooLarge { k, work });
            }
        }
        let capped = match cap {
            Some(k) => format!(" (iterations capped at {k} by the work limit)"),
            None => String::new(),
        };
        let st = stationary_feedback_nash(&game, settings).map_err(step(format!(
            "the stationary feedback Nash equilibrium of {name}{capped}"
        )))?;
        let timing = match opts.repeat {
            Some(k) => Some((
                k,
                view::median_stationary_solve_seconds(&game, settings, k)
                    .map_err(step("the stationary feedback Nash equilibrium"))?,
            )),
            None => None,
        };
        let cert = certify_stationary(&game, &st, settings);
        let verdict = view::feedback_verdict(cert.as_ref(), tol);
        let stdout = if opts.json {
            let value = view::stationary_json(&st, cert.as_ref(), &verdict, tol, timing)?;
            serde_json::to_string(&value)? + "\n"
        } else {
            view::stationary_text(&name, &game, &st, cert.as_ref(), &verdict, timing)
        };
        return Ok(Solved {
            stdout,
            verdict,
            name,
        });
    }
    let mut solver = Solver::new(game, settings)
        .map_err(step(format!("setting up the feedback solver for {name}")))?;
    solver
        .solve()
        .map_err(step(format!("solving the feedback game {name}")))?;
    let timing = match opts.repeat {
        Some(k) => Some((
            k,
            view::median_solve_seconds(&mut solver, k)
                .map_err(step("solving the feedback game"))?,
        )),
        None => None,
    };
    let eq = solver
        .equilibrium(x0)
        .map_err(step(format!(
            "the feedback equilibrium of {name} for its x0"
        )))?
        .clone();
    let sol = solver
        .solution()
        .map_err(step("solution missing after solve"))?;
    let cert = dgame::certify_feedback(solver.game(), sol);
    let verdict = view::feedback_verdict(cert.as_ref(), tol);
    let stdout = if opts.json {
        let value = view::feedback_json(
            sol,
            &eq,
            cert.as_ref(),
            &verdict,
            tol,
            x0,
            opts.all_stages,
            timing,
        )?;
        serde_json::to_string(&value)? + "\n"
    } else {
        view::feedback_text(&name, &solver, &eq, cert.as_ref(), &verdict, timing)
    };
    Ok(Solved {
        stdout,
        verdict,
        name,
    })
}

/// A combination of solve-game's flags that does not apply (a usage error).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum OptionsError {
    /// `--stationary` without the feedback equilibrium.
    #[error("--stationary needs --equilibrium feedback")]
    StationaryNeedsFeedback,
    /// `--all-stages` with `--stationary` (a stationary solve has one gain per player, no stages).
    #[error("--all-stages does not apply to --stationary (its gains are the same at every stage)")]
    StationaryAllStages,
}

impl SolveOptions<'_> {
    /// Checks that the options combine: `stationary` needs `feedback` and does not take
    /// `all_stages`.
    ///
    /// # Errors
    /// [`OptionsError`]: the first combination that does not apply.
    pub fn check(&self) -> Result<(), OptionsError> {
        if self.stationary && !self.feedback {
            return Err(OptionsError::StationaryNeedsFeedback);
        }
        if self.stationary && self.all_stages {
            return Err(OptionsError::StationaryAllStages);
        }
        Ok(())
    }
}

/// A certificate tolerance (`--certificate-tol`) that is not a finite number >= 0.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ToleranceError {
    /// Not a number (the parser's message).
    #[error("{0}")]
    NotANumber(std::num::ParseFloatError),
    /// Negative, infinite or NaN (the text given).
    #[error("{0} is not a finite number >= 0")]
    OutOfRange(String),
}

/// Parses a certificate tolerance: a finite number >= 0 (the largest relative certificate gap of
/// the verdict "verified").
///
/// # Errors
/// [`ToleranceError`] for any other text.
pub fn parse_certificate_tol(s: &str) -> Result<f64, ToleranceError> {
    let v: f64 = s.parse().map_err(ToleranceError::NotANumber)?;
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(ToleranceError::OutOfRange(s.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opts(file: &Path) -> SolveOptions<'_> {
        SolveOptions {
            file,
            repeat: None,
            json: false,
            all_stages: false,
            rcond_tolerance: SolverSettings::default().rcond_tolerance,
            certificate_tol: dgame::DEFAULT_CERTIFICATE_TOLERANCE,
            no_decouple: false,
            feedback: false,
            stationary: false,
        }
    }

    fn example() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/examples/two_player_game.json")
    }

    #[test]
    fn the_shipped_example_is_verified_open_loop_and_feedback() {
        let file = example();
        let mut notes = Vec::new();
        let s = solve_game_file(&opts(&file), &mut |l| notes.push(l.to_string())).unwrap();
        assert!(s.verdict.verified() && s.flag().is_none(), "{}", s.stdout);
        assert!(s.stdout.contains("Nash equilibrium: verified"));
        let fb = SolveOptions {
            feedback: true,
            json: true,
            ..opts(&file)
        };
        let s = solve_game_file(&fb, &mut |l| notes.push(l.to_string())).unwrap();
        let v: serde_json::Value = serde_json::from_str(&s.stdout).unwrap();
        assert_eq!(v["certificate"]["verified"], serde_json::json!(true));
        assert!(notes.is_empty());
    }

    #[test]
    fn a_bad_file_and_a_large_repeat_are_errors_naming_them() {
        let dir = tempfile::tempdir().unwrap();
        let bad = dir.path().join("g.json");
        std::fs::write(&bad, r#"{"A": "x"}"#).unwrap();
        let e = solve_game_file(&opts(&bad), &mut |_| {}).unwrap_err();
        assert!(matches!(e, SolveGameError::Parse { .. }), "{e}");
        let src = std::error::Error::source(&e).unwrap().to_string();
        assert!(src.starts_with("field `A`: "), "{src}");
        let file = example();
        // A valid game followed by more text is refused, naming where.
        let trailing = dir.path().join("t.json");
        let mut text = std::fs::read_to_string(&file).unwrap();
        text.push_str(" {\"horizon\": 0}");
        std::fs::write(&trailing, text).unwrap();
        let e = solve_game_file(&opts(&trailing), &mut |_| {}).unwrap_err();
        assert!(matches!(e, SolveGameError::Parse { .. }), "{e}");
        let src = std::error::Error::source(&e).unwrap().to_string();
        assert!(
            src.starts_with("field `(after the game)`: trailing characters"),
            "{src}"
        );
        let many = SolveOptions {
            repeat: Some(u64::MAX),
            ..opts(&file)
        };
        let e = solve_game_file(&many, &mut |_| {}).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("--repeat 18446744073709551615 would take")
        );
    }

    /// `--repeat K` with `--stationary`: the K solves are timed (text and JSON), the work limit is
    /// the iteration cap's, and `--all-stages` is still refused.
    #[test]
    fn stationary_solves_repeat_within_their_work_limit() {
        let file = example();
        let st = SolveOptions {
            feedback: true,
            stationary: true,
            repeat: Some(3),
            ..opts(&file)
        };
        let s = solve_game_file(&st, &mut |_| {}).unwrap();
        assert!(s.verdict.verified(), "{}", s.stdout);
        let last = s.stdout.lines().last().unwrap();
        assert!(
            last.starts_with("median wall time of one solve over 3 solves: "),
            "{}",
            s.stdout
        );
        let json = SolveOptions { json: true, ..st };
        let s = solve_game_file(&json, &mut |_| {}).unwrap();
        let v: serde_json::Value = serde_json::from_str(&s.stdout).unwrap();
        assert_eq!(v["timing"]["repeat"], serde_json::json!(3));
        assert!(v["timing"]["median_solve_seconds"].as_f64().unwrap() > 0.0);
        // Without --repeat the output has no timing (as before).
        let plain = SolveOptions {
            repeat: None,
            ..json
        };
        let s = solve_game_file(&plain, &mut |_| {}).unwrap();
        let v: serde_json::Value = serde_json::from_str(&s.stdout).unwrap();
        assert!(v.get("timing").is_none());
        let many = SolveOptions {
            repeat: Some(u64::MAX),
            ..st
        };
        let e = solve_game_file(&many, &mut |_| {}).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("--repeat 18446744073709551615 would take"),
            "{e}"
        );
        let stages = SolveOptions {
            all_stages: true,
            json: true,
            repeat: None,
            ..st
        };
        assert_eq!(stages.check(), Err(OptionsError::StationaryAllStages));
    }
}
