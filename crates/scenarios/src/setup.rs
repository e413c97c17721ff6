//! What `cargo xtask simulate` says before its runs: the set-up ([`crate::output::setup_text`]),
//! one line per controller naming every setting that decides how it flies (kind, equilibrium,
//! mode, execution and station, communication, sensors and estimator, wind, actuators, seeds),
//! and a warning for a combination known to fail: a delay at or beyond the linear delay margin of
//! the controller's execution (docs/robustness.md, "Linear delay margins"), naming the setting
//! and the alternative. The warning does not stop the run. [`Said::of`] makes them once per run;
//! [`setup_report`] prints them and the run's scenario.json records them
//! ([`crate::describe::resolved_scenario`]).

use crate::config::{ControllerKind, Scenario};
use crate::practical::Execution;

/// The line of one controller's settings, e.g. `controller lqr: execution central (drone1);
/// communication delay 2 samples, loss 0 (seed 3); sensors: true state; wind: still air;
/// actuators: no limits`. Absent tables are named by what they mean.
pub fn controller_line(s: &Scenario) -> String {
    let c = &s.controller;
    let name = c.output_name();
    let kind = match c.kind {
        ControllerKind::Nash => format!(
            "{} equilibrium, mode {}, horizon {} steps",
            c.equilibrium.name(),
            c.mode.name(),
            c.horizon_steps
        ),
        ControllerKind::Lqr => "infinite-horizon LQR on the summed weights".to_string(),
    };
    let execution = match c.execution() {
        Execution::Distributed => "distributed".to_string(),
        Execution::Central => format!("central ({})", c.station.name()),
    };
    let default_execution = if c.execution.is_none() {
        format!(" (the default for {})", c.kind.name())
    } else {
        String::new()
    };
    let communication = match &s.communication {
        Some(m) => format!(
            "delay {} samples, loss {} (seed {})",
            m.delay_samples, m.loss, m.seed
        ),
        None => "ideal ([communication] absent: no delay, no loss)".to_string(),
    };
    let sensors = match &s.sensors {
        Some(x) => format!(
            "noise scale {}, estimator {} (seed {})",
            x.noise_scale,
            x.estimator.name(),
            x.seed
        ),
        None => "true state ([sensors] absent)".to_string(),
    };
    let wind = match &s.wind {
        Some(w) => format!(
            "steady {:?} m/s{}{}",
            w.steady_m_s,
            if w.gust.is_some() { ", gust" } else { "" },
            if w.turbulence.is_some() {
                ", turbulence"
            } else {
                ""
            }
        ),
        None => "still air, no drag ([wind] absent)".to_string(),
    };
    let actuators = if s.actuators.is_some() {
        "limited ([actuators])"
    } else {
        "no limits ([actuators] absent)"
    };
    format!(
        "controller {name}: {kind}; execution {execution}{default_execution}; communication \
         {communication}; sensors {sensors}; wind {wind}; actuators {actuators}"
    )
}

/// The warning for `s` when its communication delay d is at or beyond the linear delay margin of
/// its controller and execution: the delay-augmented linear closed loop is unstable at some delay
/// up to d ([`crate::robustness::first_unstable_delays`], one design for both executions, each
/// stopping at its first unstable delay). It names the setting, the first unstable delay and its
/// spectral radius, and the other execution when that one is stable up to d. `None` without a
/// delay or when the loop is stable. A margin that cannot be computed is said as such.
pub fn delay_warning(s: &Scenario) -> Option<String> {
    let d = s.communication.as_ref()?.delay_samples;
    if d == 0 {
        return None;
    }
    let name = s.controller.output_name();
    let checked = d.min(crate::delay_margin::MAX_MARGIN_DELAY);
    let execution = s.controller.execution();
    let (other, setting) = match execution {
        Execution::Central => (Execution::Distributed, "distributed"),
        Execution::Distributed => (Execution::Central, "central"),
    };
    let (own, alt) = match crate::robustness::first_unstable_delays(s, &[execution, other], checked)
    {
        Ok(v) => (v[0], v[1]),
        Err(e) => {
            return Some(format!(
                "note: the linear delay margin of {name} could not be computed ({e}); the run goes ahead"
            ));
        }
    };
    let (first, radius) = own?;
    let alternative = match alt {
        None => format!(
            "controller.execution = \"{setting}\", whose linear closed loop is stable at every \
             delay up to {}",
            samples(checked)
        ),
        Some(_) => format!(
            "controller.execution = \"{setting}\" is not stable at this delay either: lower \
             communication.delay_samples"
        ),
    };
    let margin = first
        .checked_sub(1)
        .map_or_else(|| "none".to_string(), samples);
    Some(format!(
        "warning: {name} with execution {} and communication.delay_samples = {d}: its linear closed \
         loop is unstable from a delay of {} (spectral radius {radius:.5} >= 1; linear delay margin \
         {margin}; docs/robustness.md): expect divergence. The alternative: {alternative}. The run \
         goes ahead.",
        execution.name(),
        samples(first),
    ))
}

fn samples(k: usize) -> String {
    if k == 1 {
        "1 sample".to_string()
    } else {
        format!("{k} samples")
    }
}

/// What is said before one run: the set-up ([`crate::output::setup_text`]), the controller's
/// line ([`controller_line`]) and its [`delay_warning`]. Made once per run ([`Said::of`]), then
/// printed ([`setup_report`]) and recorded in the run's scenario.json.
#[derive(Clone, Debug, PartialEq)]
pub struct Said {
    /// The set-up lines (length, sampling, disturbance, plant).
    pub setup: String,
    /// The controller's settings.
    pub controller: String,
    /// The warning of a known failing combination, if any.
    pub warning: Option<String>,
}

impl Said {
    /// What is said before the run of `s`.
    pub fn of(s: &Scenario) -> Self {
        Self {
            setup: crate::output::setup_text(s),
            controller: controller_line(s),
            warning: delay_warning(s),
        }
    }

    /// Its lines, in order (scenario.json's `said`).
    pub fn lines(&self) -> Vec<&str> {
        let mut v: Vec<&str> = self.setup.lines().collect();
        v.push(&self.controller);
        v.extend(self.warning.as_deref());
        v
    }
}

/// What is printed before the runs of one scenario with several controllers, from each run's
/// [`Said`]: the set-up of the first (the variants differ only in the controller), every
/// controller line, then every warning.
pub fn setup_report(said: &[Said]) -> String {
    let mut lines: Vec<&str> = said.first().map(|s| s.setup.as_str()).into_iter().collect();
    lines.extend(said.iter().map(|s| s.controller.as_str()));
    lines.extend(said.iter().filter_map(|s| s.warning.as_deref()));
    lines.join("\n")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::practical::CommSpec;

    fn delayed(kind: ControllerKind, execution: Option<Execution>, d: usize) -> Scenario {
        let mut s = crate::paper_scenario1();
        s.controller.kind = kind;
        s.controller.execution = execution;
        s.communication = Some(CommSpec {
            delay_samples: d,
            ..CommSpec::default()
        });
        s
    }

    /// The central LQR (its default execution) is unstable at any delay, and the warning names
    /// the setting, the margin and the distributed alternative; a stable combination, no delay or
    /// no [communication] table says nothing.
    #[test]
    fn a_delay_beyond_the_linear_margin_is_announced_with_the_alternative() {
        let w = delay_warning(&delayed(ControllerKind::Lqr, None, 2)).expect("a warning");
        for part in [
            "warning: lqr with execution central and communication.delay_samples = 2",
            "unstable from a delay of 1 sample (spectral radius 1.21",
            "linear delay margin 0 samples",
            "controller.execution = \"distributed\", whose linear closed loop is stable at every delay up to 2 samples",
            "The run goes ahead.",
        ] {
            assert!(w.contains(part), "{part:?} not in {w}");
        }
        assert_eq!(delay_warning(&delayed(ControllerKind::Nash, None, 2)), None);
        assert_eq!(
            delay_warning(&delayed(
                ControllerKind::Lqr,
                Some(Execution::Distributed),
                2
            )),
            None
        );
        assert_eq!(delay_warning(&delayed(ControllerKind::Lqr, None, 0)), None);
        assert_eq!(delay_warning(&crate::paper_scenario1()), None);
    }

    /// Each controller's line names its execution (and whether it is the default), the channel,
    /// the sensors, the wind and the actuators, also when their tables are absent.
    #[test]
    fn the_controller_line_names_every_setting() {
        let s = delayed(ControllerKind::Lqr, None, 2);
        let line = controller_line(&s);
        for part in [
            "controller lqr:",
            "execution central (drone1) (the default for lqr)",
            "communication delay 2 samples, loss 0 (seed 3)",
            "sensors true state ([sensors] absent)",
            "wind still air, no drag ([wind] absent)",
            "actuators no limits ([actuators] absent)",
        ] {
            assert!(line.contains(part), "{part:?} not in {line}");
        }
        let line = controller_line(&crate::paper_scenario1());
        assert!(
            line.contains(
                "controller nash: open-loop equilibrium, mode resolve, horizon 100 steps"
            ) && line.contains("communication ideal ([communication] absent: no delay, no loss)"),
            "{line}"
        );
        let said = [Said::of(&crate::paper_scenario1()), Said::of(&s)];
        assert_eq!(said[1].lines().len(), 5, "{:?}", said[1]);
        let report = setup_report(&said);
        assert_eq!(
            report
                .lines()
                .filter(|l| l.starts_with("controller "))
                .count(),
            2
        );
        assert_eq!(
            report
                .lines()
                .filter(|l| l.starts_with("warning: "))
                .count(),
            1
        );
    }
}
