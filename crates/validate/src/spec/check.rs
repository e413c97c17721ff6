//! Checking a parsed spec: every value and limit before anything is allocated or run
//! ([`Spec::validate`]: the run count first, with checked arithmetic, then every list of every
//! block and criterion through the axis table), and a given `summary.ratio` against the
//! controllers the matrix runs.

use super::axes::{AXES, List};
use super::{
    Axis, BUILTIN_SCENARIOS, Block, Execution, MAX_DELAY_SAMPLES, RunConfig, SeedAxis, Spec,
    SpecError, canonical_coalitions, coalitions_text,
};
use crate::limits::{
    MAX_BOOTSTRAP_RESAMPLES, MAX_DURATION_S, MAX_RUNS, MIN_BOOTSTRAP_RESAMPLES, num,
};
use rollnash_scenarios::ControllerChoice;
use std::collections::HashSet;
use std::fmt;
use std::hash::Hash;
use std::path::PathBuf;

/// Controllers as text for messages: "`nash`, `lqr`" (or "no controller").
fn controller_list(controllers: &[ControllerChoice]) -> String {
    if controllers.is_empty() {
        return "no controller".into();
    }
    controllers
        .iter()
        .map(|c| format!("`{}`", c.name()))
        .collect::<Vec<_>>()
        .join(", ")
}

fn field_err(
    field: impl Into<String>,
    context: impl Into<String>,
    reason: impl Into<String>,
) -> SpecError {
    SpecError::Field {
        origin: String::new(),
        field: field.into(),
        context: context.into(),
        reason: reason.into(),
    }
}

/// Checks one value of a real axis; `field` is its dotted path.
fn check_real(field: &str, ctx: &str, axis: Axis, v: f64) -> Result<(), SpecError> {
    let bad = |why: &str| Err(field_err(field, ctx, format!("{} {why}", num(v))));
    if !v.is_finite() {
        return bad("is not finite");
    }
    match (axis.def().domain)(v) {
        Some(why) => bad(why),
        None => Ok(()),
    }
}

impl List<'_> {
    /// Checks the list of `axis` at dotted path `field` (the block or criterion `ctx`): not
    /// empty, no value twice, every value in its domain (reals finite and in the axis's domain,
    /// delays at most [`MAX_DELAY_SAMPLES`], drone counts and coalitions in range, scenario names
    /// known to `spec`).
    fn check(&self, spec: &Spec, axis: Axis, field: &str, ctx: &str) -> Result<(), SpecError> {
        let named = |v: &str| format!("`{v}`");
        match *self {
            List::Controllers(v) => check_names_list(field, ctx, v),
            List::Names(v) => {
                check_names_list(field, ctx, v)?;
                spec.check_names(ctx, &|i| format!("{field}[{i}]"), v)
            }
            List::Drones(v) => check_drones(field, ctx, v),
            List::Coalitions(v) => check_coalitions(field, ctx, v),
            List::Adaptations(v) => check_list(field, ctx, v, |a| *a, |a| named(a.name())),
            List::Schedules(v) => check_names_list(field, ctx, v),
            List::Reals(v) | List::OptReals(v) => check_reals(field, ctx, axis, v),
            List::Executions(v) => check_list(field, ctx, v, |e| *e, |e| named(e.name())),
            List::Stations(v) => check_list(field, ctx, v, |e| *e, |e| named(e.name())),
            List::Delays(v) => {
                for (i, &d) in v.iter().enumerate() {
                    if d > MAX_DELAY_SAMPLES {
                        return Err(field_err(
                            format!("{field}[{i}]"),
                            ctx,
                            format!(
                                "{d} samples is more than the limit of {MAX_DELAY_SAMPLES} samples (rollnash_scenarios::practical::MAX_DELAY_SAMPLES)"
                            ),
                        ));
                    }
                }
                check_list(field, ctx, v, |d| *d, |d| d.to_string())
            }
            List::Estimators(v) => check_list(field, ctx, v, |e| *e, |e| named(e.name())),
            List::Turbulences(v) => check_names_list(field, ctx, v),
            List::Saturations(v) => check_names_list(field, ctx, v),
            List::Seeds(s) => check_seeds(field, ctx, s),
        }
    }
}

/// A grid must list at least one value and none twice (`key` identifies equal values; hashing
/// keeps this linear for long lists).
fn check_list<T, K: Hash + Eq>(
    field: &str,
    ctx: &str,
    v: &[T],
    key: impl Fn(&T) -> K,
    show: impl Fn(&T) -> String,
) -> Result<(), SpecError> {
    if v.is_empty() {
        return Err(field_err(
            field,
            ctx,
            "the grid is empty (list at least one value)",
        ));
    }
    let mut seen = HashSet::with_capacity(v.len());
    for (i, a) in v.iter().enumerate() {
        if !seen.insert(key(a)) {
            return Err(field_err(
                format!("{field}[{i}]"),
                ctx,
                format!("value {} is listed twice", show(a)),
            ));
        }
    }
    Ok(())
}

/// Equal reals (0 and -0 too) have equal keys.
fn real_key(v: &f64) -> u64 {
    if *v == 0.0 { 0 } else { v.to_bits() }
}

fn check_reals(field: &str, ctx: &str, axis: Axis, list: &[f64]) -> Result<(), SpecError> {
    for (i, &v) in list.iter().enumerate() {
        check_real(&format!("{field}[{i}]"), ctx, axis, v)?;
    }
    check_list(field, ctx, list, real_key, |v| num(*v))
}

fn check_names_list<T: Clone + Hash + Eq + fmt::Display>(
    field: &str,
    ctx: &str,
    list: &[T],
) -> Result<(), SpecError> {
    check_list(field, ctx, list, |s| s.clone(), |s| format!("`{s}`"))
}

fn check_seeds(field: &str, ctx: &str, seed: &SeedAxis) -> Result<(), SpecError> {
    match seed {
        SeedAxis::List(l) => check_list(field, ctx, l, |s| *s, |s| s.to_string()),
        SeedAxis::Range { from, to } if from > to => Err(field_err(
            field,
            ctx,
            format!("the range {{ from = {from}, to = {to} }} is empty (from > to)"),
        )),
        SeedAxis::Range { .. } => Ok(()),
    }
}

/// Checks the drone counts of a `drones` grid (2..=MAX_DRONES, none twice).
fn check_drones(field: &str, ctx: &str, list: &[usize]) -> Result<(), SpecError> {
    let max = rollnash_model::MAX_DRONES;
    for (i, &n) in list.iter().enumerate() {
        if !(2..=max).contains(&n) {
            return Err(field_err(
                format!("{field}[{i}]"),
                ctx,
                format!(
                    "{n} drones: the N-drone model takes 2..={max} drones (rollnash_model::MAX_DRONES)"
                ),
            ));
        }
    }
    check_list(field, ctx, list, |n| *n, |n| n.to_string())
}

/// Checks what a coalition structure is on its own (no empty coalition, drones numbered
/// 1..=MAX_DRONES, no drone twice) and that a grid lists no structure twice (equal canonical
/// forms). Whether a structure fits a run's drone count is checked with the scenarios
/// (`backend::check_blocks`, by the scenario's own validation).
/// A coalition as an error message shows it: at most 20 drones, then how many more (a long
/// list would make the message unreadable).
fn members_text(members: &[usize]) -> String {
    const SHOWN: usize = 20;
    if members.len() <= SHOWN {
        format!("{members:?}")
    } else {
        let head: Vec<String> = members[..SHOWN].iter().map(|d| d.to_string()).collect();
        format!("[{}, ... ({} drones)]", head.join(", "), members.len())
    }
}

fn check_coalitions(field: &str, ctx: &str, list: &[Vec<Vec<usize>>]) -> Result<(), SpecError> {
    let max = rollnash_model::MAX_DRONES;
    for (i, structure) in list.iter().enumerate() {
        let mut seen: Vec<Option<usize>> = vec![None; max + 1];
        for (c, members) in structure.iter().enumerate() {
            let at = format!("{field}[{i}][{c}]");
            if members.is_empty() {
                return Err(field_err(
                    at,
                    ctx,
                    "the coalition [] is empty: a coalition needs at least one drone (write the structure as [] for every drone alone)",
                ));
            }
            for &d in members {
                if d == 0 || d > max {
                    return Err(field_err(
                        at,
                        ctx,
                        format!(
                            "{} names drone {d}: drones are numbered from 1, and no run has more than {max} (rollnash_model::MAX_DRONES)",
                            members_text(members)
                        ),
                    ));
                }
                if let Some(other) = seen[d] {
                    let where_ = if other == c {
                        "twice in this coalition".to_string()
                    } else {
                        format!("already in {field}[{i}][{other}]")
                    };
                    return Err(field_err(
                        at,
                        ctx,
                        format!(
                            "{} names drone {d}, {where_} (a drone belongs to one coalition)",
                            members_text(members)
                        ),
                    ));
                }
                seen[d] = Some(c);
            }
        }
    }
    check_list(
        field,
        ctx,
        list,
        |s| canonical_coalitions(s),
        |s| format!("`{}`", coalitions_text(s)),
    )
}

impl Spec {
    /// The controllers the matrix runs, in [`ControllerChoice::ALL`] order: every block's `controller`
    /// list, and the nominal controller for a block that lists none.
    pub fn controllers_run(&self) -> Vec<ControllerChoice> {
        ControllerChoice::ALL
            .into_iter()
            .filter(|c| {
                self.blocks.iter().any(|b| match &b.controller {
                    Some(list) => list.contains(c),
                    None => self.nominal.controller == *c,
                })
            })
            .collect()
    }

    /// A given `summary.ratio` must name two controllers the matrix runs
    /// ([`Spec::controllers_run`]): a ratio of a controller that no block runs pairs no run, and
    /// its table would be empty without a word. The default (nash / lqr) is not checked, so a
    /// matrix of one controller needs no `[summary]`.
    pub(super) fn check_ratio_run(&self) -> Result<(), SpecError> {
        let run = self.controllers_run();
        for (c, role) in self.summary.ratio.iter().zip(["numerator", "denominator"]) {
            if !run.contains(c) {
                return Err(field_err(
                    "summary.ratio",
                    "",
                    format!(
                        "the {role} `{}` is a controller the matrix does not run (its blocks run {}): name two of those, or add `{}` to a block's `controller`",
                        c.name(),
                        controller_list(&run),
                        c.name()
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The path of scenario file `name` of `[scenarios]`, resolved against the spec's directory.
    pub fn scenario_path(&self, name: &str) -> Option<PathBuf> {
        let p = self.scenarios.get(name)?;
        Some(match &self.base_dir {
            Some(base) if p.is_relative() => base.join(p),
            _ => p.clone(),
        })
    }

    fn known_scenario(&self, name: &str) -> bool {
        BUILTIN_SCENARIOS.contains(&name) || self.scenarios.contains_key(name)
    }

    /// Checks scenario names (controllers are typed: the parser checks them); `field(i)` is the
    /// dotted path of value `i`.
    pub(super) fn check_names(
        &self,
        ctx: &str,
        field: &dyn Fn(usize) -> String,
        scenarios: &[String],
    ) -> Result<(), SpecError> {
        for (i, s) in scenarios.iter().enumerate() {
            if !self.known_scenario(s) {
                let mut known: Vec<String> =
                    BUILTIN_SCENARIOS.iter().map(|s| s.to_string()).collect();
                known.extend(self.scenarios.keys().cloned());
                return Err(field_err(
                    field(i),
                    ctx,
                    format!(
                        "unknown scenario `{s}` (known: {}; more can be listed in [scenarios])",
                        known.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Checks every value and limit before anything is allocated or run; the error names the
    /// dotted field, the block or criterion, the value and what is accepted. The origin of the
    /// error is left empty ([`Spec::from_toml_str`] sets it).
    pub fn validate(&self) -> Result<(), SpecError> {
        if self.name.trim().is_empty() {
            return Err(field_err("name", "", "must not be empty"));
        }
        if let Some(d) = self.max_duration_s
            && !(d.is_finite() && d > 0.0 && d <= MAX_DURATION_S)
        {
            return Err(field_err(
                "max_duration_s",
                "",
                format!(
                    "{} must be finite, > 0 and at most the limit of {} s",
                    num(d),
                    num(MAX_DURATION_S)
                ),
            ));
        }
        for (name, path) in self.scenarios.iter() {
            if BUILTIN_SCENARIOS.contains(&name.as_str()) {
                return Err(field_err(
                    format!("scenarios.{name}"),
                    "",
                    "shadows a built-in scenario; choose another name",
                ));
            }
            if path.as_os_str().is_empty() {
                return Err(field_err(
                    format!("scenarios.{name}"),
                    "",
                    "the path is empty (a scenario TOML file, relative to the spec file)",
                ));
            }
        }
        let n = &self.nominal;
        self.check_names(
            "",
            &|_| "nominal.scenario".into(),
            std::slice::from_ref(&n.scenario),
        )?;
        for (axis, v) in Axis::REALS.into_iter().zip(n.reals()) {
            check_real(&format!("nominal.{axis}"), "", axis, v)?;
        }
        let s = &self.summary;
        if s.ratio[0] == s.ratio[1] {
            return Err(field_err(
                "summary.ratio",
                "",
                format!(
                    "numerator and denominator are both `{}`; they must differ (the matrix runs {})",
                    s.ratio[0].name(),
                    controller_list(&self.controllers_run())
                ),
            ));
        }
        if !(MIN_BOOTSTRAP_RESAMPLES..=MAX_BOOTSTRAP_RESAMPLES).contains(&s.bootstrap_resamples) {
            return Err(field_err(
                "summary.bootstrap_resamples",
                "",
                format!(
                    "{} is outside the accepted {MIN_BOOTSTRAP_RESAMPLES}..={MAX_BOOTSTRAP_RESAMPLES} (limit MAX_BOOTSTRAP_RESAMPLES)",
                    s.bootstrap_resamples
                ),
            ));
        }
        if !(s.confidence > 0.0 && s.confidence < 1.0) {
            return Err(field_err(
                "summary.confidence",
                "",
                format!("{} must be in (0, 1)", num(s.confidence)),
            ));
        }
        if self.blocks.is_empty() {
            return Err(field_err("block", "", "the spec has no [[block]]"));
        }
        // The run count first, with checked arithmetic, before any list is looked at or built.
        let mut total: u128 = 0;
        for (bi, b) in self.blocks.iter().enumerate() {
            let size = Self::block_size(b);
            match size.and_then(|s| total.checked_add(s)) {
                Some(t) if t <= MAX_RUNS as u128 => total = t,
                _ => {
                    // Exact below 1e15, else in exponent form; never a saturated count.
                    let n = match size.and_then(|s| total.checked_add(s)) {
                        Some(t) if t < 1_000_000_000_000_000 => t.to_string(),
                        // Three significant digits: `about 2.77e19`.
                        Some(t) => {
                            let r = format!("{:.2e}", t as f64).parse().unwrap_or(t as f64);
                            format!("about {}", num(r))
                        }
                        None => "more than 2^128".into(),
                    };
                    return Err(field_err(
                        format!("block[{bi}]"),
                        format!(" (block \"{}\")", b.name),
                        format!(
                            "the blocks up to this one expand to {n} runs, more than the limit of {MAX_RUNS} runs in a matrix (MAX_RUNS); shorten its grids or seed range"
                        ),
                    ));
                }
            }
        }
        for (bi, b) in self.blocks.iter().enumerate() {
            if b.name.trim().is_empty() {
                return Err(field_err(
                    format!("block[{bi}].name"),
                    "",
                    "must not be empty",
                ));
            }
            if self.blocks[..bi].iter().any(|o| o.name == b.name) {
                return Err(field_err(
                    format!("block[{bi}].name"),
                    "",
                    format!("`{}` is used twice", b.name),
                ));
            }
            let ctx = format!(" (block \"{}\")", b.name);
            let at = |axis: &str| format!("block[{bi}].{axis}");
            for d in &AXES {
                // The station rule runs where it always ran: after the practical axes, before the
                // seed (a spec with several errors reports the same one first).
                if d.axis == Axis::Seed {
                    self.check_station(b, &at, &ctx)?;
                }
                if let Some(list) = (d.block)(b) {
                    list.check(self, d.axis, &at(d.name), &ctx)?;
                }
            }
        }
        for (ci, c) in self.criteria.iter().enumerate() {
            let at = |f: &str| format!("criterion[{ci}].{f}");
            if c.name.trim().is_empty() {
                return Err(field_err(at("name"), "", "must not be empty"));
            }
            if self.criteria[..ci].iter().any(|o| o.name == c.name) {
                return Err(field_err(
                    at("name"),
                    "",
                    format!("`{}` is used twice", c.name),
                ));
            }
            let ctx = format!(" (criterion \"{}\")", c.name);
            if c.require.is_empty() {
                return Err(field_err(at("require"), &ctx, "lists no requirement"));
            }
            if let Some(bl) = &c.blocks {
                if bl.is_empty() {
                    return Err(field_err(at("blocks"), &ctx, "is empty"));
                }
                for (i, b) in bl.iter().enumerate() {
                    if !self.blocks.iter().any(|x| &x.name == b) {
                        return Err(field_err(
                            format!("criterion[{ci}].blocks[{i}]"),
                            &ctx,
                            format!("no block named `{b}`"),
                        ));
                    }
                }
            }
            let w = &c.filter;
            let at = |axis: &str| format!("criterion[{ci}].where.{axis}");
            for d in &AXES {
                if let Some(list) = (d.filter)(w) {
                    list.check(self, d.axis, &at(d.name), &ctx)?;
                }
            }
        }
        Ok(())
    }

    /// A configuration of the nominal values (every axis without a `[nominal]` entry at the base
    /// scenario's own), for checks that need one.
    pub(super) fn nominal_config(&self) -> RunConfig {
        let mut c = RunConfig::default();
        for d in &AXES {
            (d.set)(&mut c, (d.nominal)(&self.nominal));
        }
        c
    }

    /// A station applies to a central controller only: a block whose every run is distributed
    /// would drop it from every run (RunConfig::normalize) without a word.
    fn check_station(
        &self,
        b: &Block,
        at: &dyn Fn(&str) -> String,
        ctx: &str,
    ) -> Result<(), SpecError> {
        let n = &self.nominal;
        if b.station.is_some() {
            let controllers = b.controller.clone().unwrap_or_else(|| vec![n.controller]);
            let central = controllers.iter().any(|&c| {
                let probe = |execution| {
                    RunConfig {
                        controller: c,
                        execution,
                        ..self.nominal_config()
                    }
                    .execution_or_default()
                        == Execution::Central
                };
                match &b.execution {
                    Some(v) => v.iter().any(|e| probe(Some(*e))),
                    None => probe(None),
                }
            });
            if !central {
                return Err(field_err(
                    at("station"),
                    ctx,
                    "every run of the block is distributed (rolling Nash is by default), and a station applies to a central controller only: list execution = [\"central\"] (or the LQR) in the block, or drop `station`",
                ));
            }
        }
        Ok(())
    }
}
