//! The closed loop of a two-drone [`Controller`] (conventions, "Plant simulation"): the
//! nonlinear closed-form model [`rollnash_model::Model`] integrated by RK4 with `substeps` (20)
//! equal steps per control period, the input u[j] and the disturbance w[j] held over
//! [j/f_s, (j+1)/f_s). [`simulate`] runs it through the one closed loop of
//! [`crate::fleet_sim`], the loop of every N-drone run: the same checks, flags and metrics code.
//!
//! At each sample j = 0..M-1 the loop records x[j], u[j] = controller.control(j, x[j], x_ref[j..]),
//! w[j], x_ref[j], the tensions (T_1, T_2) = `cable_tensions(x[j], u[j], w[j])`, the body positions at
//! x[j] and the wall time of the control call. The wall time is statistics only: nothing computed from
//! it enters the trajectory or the metrics, so a run is deterministic.
//!
//! Failures are flagged with their time, never hidden ([`crate::metrics::Flags`]):
//! - slack: a recorded tension <= 0; the first time and the number of such samples are kept and the
//!   run continues;
//! - diverged: a non-finite state, Drone 1 farther than `max_position_error_m` from its reference, any of
//!   the ten angles (phi_i, theta_i, psi_i, alpha_i, beta_i) farther than `max_angle_error_deg` from
//!   its reference value, or a model evaluation error (e.g. a singular mass matrix); the run stops;
//!   checked on every state x[j], j = 0..M (x[0], the start state, before the first sample; x[M]
//!   after the last);
//! - diverged also: a non-finite cable tension at a recorded sample (the sample is not recorded);
//! - controller error (e.g. no Nash solution) or a non-finite input; the run stops.
//!
//! The step loop allocates nothing: the trajectory buffers are reserved for M samples beforehand.

use crate::controller::Controller;
use crate::fleet_schedule::FleetSchedule;
use crate::fleet_sim::{LawSample, LoopControl, LoopPlan, run_loop};
pub use crate::fleet_sim::{MAX_ABS_POSITION_M, SimOptions, SolveTimeStats};
use crate::metrics::Metrics;
use crate::realize::{DesignReference, Realization};
pub use crate::trajectory::Trajectory;
use crate::trajectory::{EventFlag, Flags};
use rollnash_model::{FleetError, Model, NU, NX};
use std::sync::Arc;

/// The outcome of one closed-loop run.
#[derive(Clone, Debug, PartialEq)]
pub struct SimResult {
    /// Scenario name.
    pub scenario: String,
    /// Controller name ([`Controller::name`]).
    pub controller: String,
    /// The recorded samples.
    pub trajectory: Trajectory,
    /// The design trim data the metrics compare against.
    pub design: DesignReference,
    /// Table 2 metrics and the failure flags.
    pub metrics: Metrics,
    /// Formation and swing against the plant's own trim ([`crate::metrics::PlantTrimMetrics`]):
    /// set by the scenario runs (`rollnash_scenarios::run::run_loaded`), which know the plant's
    /// trim; `None` from [`simulate`] itself, which is given only the design's.
    pub plant_trim: Option<crate::metrics::PlantTrimMetrics>,
    /// Wall-time statistics of the control calls (not deterministic; not part of the metrics).
    pub solve_time: SolveTimeStats,
}

/// Runs the closed loop of `real` on `plant` with `controller` (module docs).
pub fn simulate<C: Controller + ?Sized>(
    plant: &Model,
    real: &Realization,
    controller: &mut C,
    opts: &SimOptions,
) -> SimResult {
    simulate_into(
        plant,
        real,
        controller,
        opts,
        Trajectory::with_capacity(real.f_s, 2, real.samples),
    )
}

/// A two-drone [`Controller`] in the one loop: it reads the whole reference from sample j on.
struct TwoDrone<'c, C: ?Sized>(&'c mut C);

impl<C: Controller + ?Sized> LoopControl for TwoDrone<'_, C> {
    fn check_sizes(&self, _n: usize, nx: usize, nu: usize) -> Result<(), FleetError> {
        if nx != NX || nu != NU {
            return Err(FleetError::Length {
                what: "two-drone controller state and input",
                expected: NX + NU,
                found: nx + nu,
            });
        }
        Ok(())
    }

    fn window(&self) -> usize {
        usize::MAX
    }

    fn schedule(&self) -> Option<&Arc<FleetSchedule>> {
        None
    }

    fn advance(&mut self, _j: usize) -> Result<(), String> {
        Ok(())
    }

    fn law(
        &mut self,
        s: &LawSample<'_>,
        x: &[f64],
        _scratch: &mut [f64],
        u: &mut [f64],
    ) -> Result<(), String> {
        let (Ok(x), Ok(u)) = (<&[f64; NX]>::try_from(x), <&mut [f64; NU]>::try_from(u)) else {
            return Err(format!(
                "a two-drone controller takes {NX} states and {NU} inputs"
            ));
        };
        let (refs, _) = s.window.as_chunks::<NX>();
        *u = self.0.control(s.j, x, refs).map_err(|e| e.to_string())?;
        Ok(())
    }
}

/// Like [`simulate`], recording into `buffer` (cleared first, its capacity reused), which is returned
/// inside the [`SimResult`]; lets a sweep reuse one set of buffers per thread.
///
/// The run is the one closed loop of [`crate::fleet_sim`] on the closed-form model, with the
/// realization's start state, reference and disturbance and its design trim.
pub fn simulate_into<C: Controller + ?Sized>(
    plant: &Model,
    real: &Realization,
    controller: &mut C,
    opts: &SimOptions,
    mut buffer: Trajectory,
) -> SimResult {
    let offsets = [[0.0; 3], real.design.drone2_offset];
    let plan = LoopPlan {
        f_s: real.f_s,
        samples: real.samples,
        x0: &real.x0,
        x_trim: &real.design.x_trim,
        u_trim: &real.design.u_eq,
        offsets: &offsets,
        refs: real.refs.as_flattened(),
        w: &real.w,
        plant_payload_kg: None,
        formation: None,
    };
    let dt = 1.0 / real.f_s;
    let (metrics, solve_time) = match run_loop(
        plant,
        &plan,
        &mut TwoDrone(controller),
        opts,
        None,
        Some(&mut buffer),
    ) {
        Ok(run) => (run.metrics, run.solve_time),
        // The plan is the closed form's own size: unreachable, but reported, not a panic.
        Err(e) => {
            buffer.clear();
            let flags = Flags {
                diverged: Some(EventFlag {
                    t_s: 0.0,
                    sample: 0,
                    reason: format!("start state: {e}"),
                }),
                ..Flags::default()
            };
            (
                crate::metrics::compute_metrics(&buffer, plan.u_trim, &offsets, flags),
                SolveTimeStats::from_times(&[], dt),
            )
        }
    };
    SimResult {
        scenario: real.name.clone(),
        controller: controller.name().to_string(),
        trajectory: buffer,
        design: real.design,
        metrics,
        plant_trim: None,
        solve_time,
    }
}
