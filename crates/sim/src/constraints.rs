//! The practical constraints of one N-drone run at run time (docs/robustness.md): between the
//! plant's true state and the inputs the plant receives, in this order at every control sample:
//!
//! 1. sensors ([`crate::sensors`]): y = x + bias + noise;
//! 2. estimator: the measurement itself, or a Kalman filter's estimate on the design's discrete
//!    linear model (`rollnash_estimation`), updated with y;
//! 3. communication ([`crate::network`]): each receiver's view of that estimate (own states at once,
//!    the others delayed and lossy);
//! 4. execution: `distributed`, every drone evaluates the whole control law on its own view and
//!    keeps its own inputs; `central`, the station (drone 1 or the ground) evaluates it on its
//!    view and sends every other drone its inputs over the command links;
//! 5. actuators ([`crate::actuators`]): the commanded inputs clamped into the limits (the
//!    controllers do not know them); the filter's time update uses the commanded inputs.
//!
//! Wind acts in the plant itself ([`crate::fleet_sim`] adds the drag at every RK4 stage).
//!
//! [`Constraints::none`] changes nothing: the closed loop then takes exactly the arithmetic of a run
//! without constraints.

use crate::actuators::Saturation;
use crate::network::{CommandLink, Network};
use crate::practical::{Execution, Station};
use crate::sensors::SensorNoise;
use rollnash_estimation::{InnovationStats, KalmanFilter};
use rollnash_model::{FleetError, Plant};
use serde::Serialize;

/// How the controllers are connected to the drones (step 3 and 4 of the module docs).
#[derive(Clone, Debug)]
pub struct Links {
    /// The state links.
    pub network: Network,
    /// Where the controller runs.
    pub execution: Execution,
    /// The station of a central controller.
    pub station: Station,
    /// The command links of a central controller.
    pub commands: Option<CommandLink>,
}

impl Links {
    /// True when the state links and the command links (if any) are transparent
    /// ([`Network::is_transparent`], [`CommandLink::is_transparent`]).
    pub fn is_transparent(&self) -> bool {
        self.network.is_transparent()
            && self
                .commands
                .as_ref()
                .is_none_or(CommandLink::is_transparent)
    }
}

/// The runtime state of a run's practical constraints (module docs). Allocation-free per sample.
#[derive(Clone, Debug, Default)]
pub struct Constraints {
    /// Sensor noise, if any.
    pub sensors: Option<SensorNoise>,
    /// The Kalman filter, if the sensors have one.
    pub estimator: Option<Estimator>,
    /// The links, if communication is modelled.
    pub links: Option<Links>,
    /// The actuator limits, if any.
    pub saturation: Option<Saturation>,
    /// The wind, if any (applied by the plant integration, not by [`Constraints::decide`]).
    pub wind: Option<WindLoad>,
    drones: usize,
    /// The measurement (or the estimate) of the last sample: what the links carry.
    y: Vec<f64>,
    u_tmp: Vec<f64>,
    u_cmd: Vec<f64>,
}

impl Constraints {
    /// No constraint: the closed loop runs exactly as without.
    pub fn none() -> Self {
        Self::default()
    }

    /// The constraints of `sensors` and `links` for `drones` drones (n states, 4N inputs).
    pub fn new(
        layout: &rollnash_model::FleetLayout,
        sensors: Option<SensorNoise>,
        estimator: Option<Estimator>,
        links: Option<Links>,
        saturation: Option<Saturation>,
        wind: Option<WindLoad>,
    ) -> Self {
        Self {
            sensors,
            estimator,
            links,
            saturation,
            wind,
            drones: layout.drones(),
            y: vec![0.0; layout.nx()],
            u_tmp: vec![0.0; layout.nu()],
            u_cmd: vec![0.0; layout.nu()],
        }
    }

    /// What the sensors (and the estimator) gave at the last sample: the state the links carry
    /// (the true state when there are no sensors).
    pub fn estimate(&self) -> &[f64] {
        &self.y
    }

    /// The inputs the controllers commanded at the last sample, before the actuator limits.
    pub fn commanded(&self) -> &[f64] {
        &self.u_cmd
    }

    /// True when nothing is modelled.
    pub fn is_none(&self) -> bool {
        self.sensors.is_none()
            && self.links.is_none()
            && self.saturation.is_none()
            && self.wind.is_none()
    }

    /// What the run's constraints measured: the fraction of samples each input was clamped, the
    /// filter's innovation statistics.
    pub fn report(&self) -> ConstraintsReport {
        ConstraintsReport {
            saturated_fraction: self.saturation.as_ref().map(Saturation::fractions),
            innovation: self.estimator.as_ref().map(|e| e.filter.innovation_stats()),
        }
    }

    /// The inputs the plant receives at this sample, into `u`, from the true state `x` through the
    /// pipeline of the module docs; `law(x_seen, out)` is the control law.
    ///
    /// # Errors
    /// The control law's error.
    pub fn decide(
        &mut self,
        x: &[f64],
        law: &mut impl FnMut(&[f64], &mut [f64]) -> Result<(), String>,
        u: &mut [f64],
    ) -> Result<(), String> {
        if self.y.len() != x.len() || self.u_cmd.len() != u.len() {
            return Err(format!(
                "constraints sized for {} states and {} inputs, the run has {} and {}",
                self.y.len(),
                self.u_cmd.len(),
                x.len(),
                u.len()
            ));
        }
        match &mut self.sensors {
            Some(s) => s.measure(x, &mut self.y),
            None => self.y.copy_from_slice(x),
        }
        if let Some(e) = &mut self.estimator {
            e.update(&mut self.y)?;
        }
        match &mut self.links {
            // Links that neither delay nor lose (a `[communication]` table at its neutral
            // value) give every drone and station the sent state and every drone the sent
            // command: the law once on it is what each would compute (the same bits), at the
            // cost of no link.
            None => law(&self.y, &mut self.u_cmd)?,
            Some(l) if l.is_transparent() => law(&self.y, &mut self.u_cmd)?,
            Some(l) => {
                l.network.exchange(&self.y);
                match l.execution {
                    Execution::Distributed => {
                        for i in 0..self.drones {
                            law(l.network.view(i), &mut self.u_tmp)?;
                            self.u_cmd[4 * i..4 * i + 4]
                                .copy_from_slice(&self.u_tmp[4 * i..4 * i + 4]);
                        }
                    }
                    Execution::Central => {
                        let r = match l.station {
                            Station::Drone1 => 0,
                            Station::Ground => self.drones,
                        };
                        law(l.network.view(r), &mut self.u_tmp)?;
                        match &mut l.commands {
                            Some(c) => c.send(&self.u_tmp, &mut self.u_cmd),
                            None => self.u_cmd.copy_from_slice(&self.u_tmp),
                        }
                    }
                }
            }
        }
        match &mut self.saturation {
            Some(sat) => sat.apply(&self.u_cmd, u),
            None => u.copy_from_slice(&self.u_cmd),
        }
        if let Some(e) = &mut self.estimator {
            e.predict(&self.u_cmd)?;
        }
        Ok(())
    }
}

/// The wind of a run: the air velocity of every sample and the drag factors, with the drag of the
/// last evaluation at a control sample.
#[derive(Clone, Debug)]
pub struct WindLoad {
    /// The air velocity held over each sample (m/s, ground frame).
    pub air: Vec<[f64; 3]>,
    /// 1/2 rho_air C_D A of the payload and of each drone (kg/m).
    k_payload: f64,
    k_drone: f64,
    /// The drag on the payload at the last recorded state (N).
    pub payload: [f64; 3],
    /// The drag on each drone at the last recorded state (N).
    pub drones: Vec<[f64; 3]>,
}

impl WindLoad {
    /// The wind of `air` (one value per sample) with the drag model of `spec` for `drones` drones.
    pub fn new(air: Vec<[f64; 3]>, spec: &crate::practical::DragSpec, drones: usize) -> Self {
        let k = |cda: f64| 0.5 * spec.air_density_kg_m3 * cda;
        Self {
            air,
            k_payload: k(spec.payload_cd_area_m2),
            k_drone: k(spec.drone_cd_area_m2),
            payload: [0.0; 3],
            drones: vec![[0.0; 3]; drones],
        }
    }

    /// Sets sample j's air on the plant's workspace: every evaluation of the period (each RK4
    /// stage) then adds the drag at its own state ([`Plant::set_air_drag`]).
    ///
    /// # Errors
    /// A sample past the wind's end, or the plant's error (a non-finite value; a plant without
    /// air drag), as the text of a divergence flag.
    pub fn set<P: Plant>(
        &self,
        plant: &P,
        j: usize,
        work: &mut P::Workspace,
    ) -> Result<(), String> {
        let Some(&air) = self.air.get(j) else {
            return Err(FleetError::Length {
                what: "wind samples",
                expected: j + 1,
                found: self.air.len(),
            }
            .to_string());
        };
        plant
            .set_air_drag(work, air, self.k_payload, self.k_drone)
            .map_err(|e| e.to_string())
    }

    /// Keeps the drag of the plant's last evaluation ([`Plant::drag`]) for the trajectory.
    pub fn record(&mut self, drag: Option<&[[f64; 3]]>) {
        if let Some((payload, drones)) = drag.and_then(|d| d.split_first()) {
            self.payload = *payload;
            for (out, v) in self.drones.iter_mut().zip(drones) {
                *out = *v;
            }
        }
    }
}

/// The Kalman filter of a run, about the design trim: it filters z = y - x_trim with the design's
/// discrete model and its time update uses the commanded v = u - u_trim.
#[derive(Clone, Debug)]
pub struct Estimator {
    /// The filter.
    pub filter: KalmanFilter,
    trim_x: Vec<f64>,
    trim_u: Vec<f64>,
    z_meas: Vec<f64>,
    z: Vec<f64>,
    v: Vec<f64>,
    started: bool,
}

impl Estimator {
    /// The filter `filter` about the trim (`trim_x`, `trim_u`).
    pub fn new(filter: KalmanFilter, trim_x: &[f64], trim_u: &[f64]) -> Self {
        Self {
            filter,
            trim_x: trim_x.to_vec(),
            trim_u: trim_u.to_vec(),
            z_meas: vec![0.0; trim_x.len()],
            z: vec![0.0; trim_x.len()],
            v: vec![0.0; trim_u.len()],
            started: false,
        }
    }

    /// Replaces the measurement `y` by the filter's estimate (the first measurement is also the
    /// prior: the drones start at rest where they are measured).
    fn update(&mut self, y: &mut [f64]) -> Result<(), String> {
        for i in 0..y.len() {
            self.z_meas[i] = y[i] - self.trim_x[i];
        }
        let fail = |e: rollnash_estimation::EstimationError| format!("Kalman filter: {e}");
        if !self.started {
            self.filter.reset(&self.z_meas).map_err(fail)?;
            self.started = true;
        }
        self.filter
            .update(&self.z_meas, &mut self.z)
            .map_err(fail)?;
        for i in 0..y.len() {
            y[i] = self.z[i] + self.trim_x[i];
        }
        Ok(())
    }

    fn predict(&mut self, u_cmd: &[f64]) -> Result<(), String> {
        for i in 0..self.v.len() {
            self.v[i] = u_cmd[i] - self.trim_u[i];
        }
        self.filter
            .predict(&self.v)
            .map_err(|e| format!("Kalman filter: {e}"))
    }
}

/// What a run's constraints measured (metrics.json's `constraints`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ConstraintsReport {
    /// With actuator limits: per input (drone order), the fraction of the samples at which the
    /// commanded value was outside its limits and was clamped.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub saturated_fraction: Option<Vec<f64>>,
    /// With the Kalman filter: its innovation statistics (the mean normalized innovation squared
    /// is the number of states for a consistent filter).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub innovation: Option<InnovationStats>,
}
