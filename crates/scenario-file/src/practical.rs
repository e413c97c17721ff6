//! The practical constraints of a scenario (docs/robustness.md): sensors and estimation,
//! communication delay and loss, actuator limits and wind. Every table is optional and absent
//! by default, so a scenario without them runs exactly as before (bit for bit).
//!
//! This module holds the scenario-file form of each constraint and its validation; what each one
//! does at run time lives in `rollnash-sim` (its modules `sensors`, `network`, `actuators`,
//! `wind`) and the `rollnash-estimation` crate, and the closed loop that applies them in
//! `rollnash_sim::fleet_sim`.
//!
//! Conventions fixed here (the paper and the spec say nothing of them):
//! - Ownership: drone 1 owns its position, attitude and cable 1's angles (coordinates x1, y1, z1,
//!   phi1, theta1, psi1, alpha1, beta1, with their rates); drone j >= 2 owns its cable's angles and
//!   its attitude (alpha_j, beta_j, phi_j, theta_j, psi_j, with rates). These partition the state.
//! - Measurement groups: positions (x1, y1, z1), velocities (their rates), attitudes (phi, theta,
//!   psi of every drone), attitude rates (their rates: Euler-angle rates, within round-off of the
//!   body rates near hover), cable angles (alpha, beta of every cable) and cable rates.

use crate::error::{ScenarioError, fmt_num};
use serde::{Deserialize, Serialize};

fn invalid(field: &str, value: impl std::fmt::Display, reason: &str) -> ScenarioError {
    ScenarioError::InvalidField {
        field: field.to_string(),
        value: value.to_string(),
        reason: reason.to_string(),
    }
}

fn check(field: &str, v: f64, ok: bool, reason: &str) -> Result<(), ScenarioError> {
    if v.is_finite() && ok {
        Ok(())
    } else {
        Err(invalid(field, fmt_num(v), reason))
    }
}

/// One value per measurement group (module docs), in the group's unit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorGroups {
    /// Drone 1's position x1, y1, z1 (m).
    pub position_m: f64,
    /// Drone 1's velocity dx1, dy1, dz1 (m/s).
    pub velocity_m_s: f64,
    /// Every drone's roll, pitch, yaw (deg).
    pub attitude_deg: f64,
    /// Every drone's Euler-angle rates (deg/s).
    pub attitude_rate_deg_s: f64,
    /// Every cable's alpha, beta (deg).
    pub cable_angle_deg: f64,
    /// Every cable's alpha, beta rates (deg/s).
    pub cable_rate_deg_s: f64,
}

impl SensorGroups {
    /// The sensor suite of docs/robustness.md ("Sensors"), one standard deviation per sample:
    /// motion capture for position (1 mm) and velocity (0.01 m/s, differentiated and filtered),
    /// attitude (0.2 deg); a MEMS gyro for the rates (0.1 deg/s: a noise density of
    /// 0.014 deg/s/sqrt(Hz), as in Bosch's BMI088 datasheet, over a 25 Hz bandwidth is 0.07 deg/s);
    /// a magnetic cable-angle encoder (0.1 deg: a 14-bit AS5048A resolves 0.022 deg, the rest is
    /// mounting) and its filtered derivative (1 deg/s).
    pub const SUITE: SensorGroups = SensorGroups {
        position_m: 0.001,
        velocity_m_s: 0.01,
        attitude_deg: 0.2,
        attitude_rate_deg_s: 0.1,
        cable_angle_deg: 0.1,
        cable_rate_deg_s: 1.0,
    };

    /// Zero in every group.
    pub const ZERO: SensorGroups = SensorGroups {
        position_m: 0.0,
        velocity_m_s: 0.0,
        attitude_deg: 0.0,
        attitude_rate_deg_s: 0.0,
        cable_angle_deg: 0.0,
        cable_rate_deg_s: 0.0,
    };

    /// (field name, value) of each group, in the order above.
    pub fn named(&self) -> [(&'static str, f64); 6] {
        [
            ("position_m", self.position_m),
            ("velocity_m_s", self.velocity_m_s),
            ("attitude_deg", self.attitude_deg),
            ("attitude_rate_deg_s", self.attitude_rate_deg_s),
            ("cable_angle_deg", self.cable_angle_deg),
            ("cable_rate_deg_s", self.cable_rate_deg_s),
        ]
    }
}

/// What the controllers get instead of the true state.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EstimatorKind {
    /// The measurements themselves.
    #[default]
    None,
    /// A Kalman filter on the design's discrete linear model (`rollnash-estimation`).
    Kalman,
}

impl EstimatorKind {
    /// The name in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            EstimatorKind::None => "none",
            EstimatorKind::Kalman => "kalman",
        }
    }
}

fn one() -> f64 {
    1.0
}
fn suite() -> SensorGroups {
    SensorGroups::SUITE
}
fn zero_groups() -> SensorGroups {
    SensorGroups::ZERO
}
fn seed_sensors() -> u64 {
    2
}
fn seed_network() -> u64 {
    3
}
fn seed_wind() -> u64 {
    4
}

/// `[sensors]`: measured state = true state + bias + noise_scale * sigma * n[j], n[j] standard
/// normal, drawn per sample and per state. Absent table: the controllers see the true state. An
/// empty table means the suite's noise ([`SensorGroups::SUITE`]) and no bias.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Multiplies every `sigma` (default 1; 0 gives exact measurements with the bias).
    #[serde(default = "one")]
    pub noise_scale: f64,
    /// Standard deviation per group at noise_scale 1 (default the suite's).
    #[serde(default = "suite")]
    pub sigma: SensorGroups,
    /// Constant bias per group (default 0), added to every state of the group.
    #[serde(default = "zero_groups")]
    pub bias: SensorGroups,
    /// `none` (default) or `kalman`.
    #[serde(default)]
    pub estimator: EstimatorKind,
    /// Seed of the measurement noise (default 2); its stream is its own, so the disturbance's
    /// seed does not change it.
    #[serde(default = "seed_sensors")]
    pub seed: u64,
    /// The Kalman filter's model-error floor: a process noise of this standard deviation per
    /// sample on every state (state units: m, m/s, rad, rad/s; default 1e-4), added to the
    /// disturbance's. It sets how fast the filter follows what its model does not predict (the
    /// positions and yaws are integrators the payload force does not excite).
    #[serde(default = "default_floor")]
    pub process_noise_floor: f64,
}

fn default_floor() -> f64 {
    1e-4
}

impl Default for SensorSpec {
    fn default() -> Self {
        Self {
            noise_scale: 1.0,
            sigma: SensorGroups::SUITE,
            bias: SensorGroups::ZERO,
            estimator: EstimatorKind::None,
            seed: seed_sensors(),
            process_noise_floor: default_floor(),
        }
    }
}

impl SensorSpec {
    /// Checks every value, naming the field.
    ///
    /// # Errors
    /// [`ScenarioError::InvalidField`].
    pub fn validate(&self) -> Result<(), ScenarioError> {
        check(
            "sensors.noise_scale",
            self.noise_scale,
            self.noise_scale >= 0.0,
            "must be finite and >= 0",
        )?;
        for (name, v) in self.sigma.named() {
            check(
                &format!("sensors.sigma.{name}"),
                v,
                v >= 0.0,
                "must be finite and >= 0",
            )?;
        }
        for (name, v) in self.bias.named() {
            check(&format!("sensors.bias.{name}"), v, true, "must be finite")?;
        }
        use crate::limits::{PROCESS_NOISE_FLOOR_MAX, PROCESS_NOISE_FLOOR_MIN};
        check(
            "sensors.process_noise_floor",
            self.process_noise_floor,
            (PROCESS_NOISE_FLOOR_MIN..=PROCESS_NOISE_FLOOR_MAX).contains(&self.process_noise_floor),
            &format!(
                "must be in [{}, {}] (PROCESS_NOISE_FLOOR_MIN, PROCESS_NOISE_FLOOR_MAX; a standard deviation per sample, whose square the filter keeps)",
                fmt_num(PROCESS_NOISE_FLOOR_MIN),
                fmt_num(PROCESS_NOISE_FLOOR_MAX)
            ),
        )?;
        if self.estimator == EstimatorKind::Kalman {
            for (name, v) in self.sigma.named() {
                if v * self.noise_scale <= 0.0 {
                    return Err(invalid(
                        &format!("sensors.sigma.{name}"),
                        fmt_num(v),
                        &format!(
                            "the Kalman filter needs a noise > 0 in every group (its measurement covariance must be positive definite); here sigma * noise_scale = {}",
                            fmt_num(v * self.noise_scale)
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}

/// `[communication]`: what each drone hears of the others (docs/robustness.md, "Execution").
/// Each drone's own states reach its controller at once; every other drone's states, and the
/// commands a central controller sends to a drone, arrive `delay_samples` samples late, and each
/// packet (one per sender, receiver and sample) is lost with probability `loss`; a lost packet
/// leaves the receiver with the last value it received. Before the first packet arrives a
/// receiver holds the sample-0 states (exchanged before take-off) and a drone applies its trim
/// input.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommSpec {
    /// Delay d in control samples (default 0), at most [`MAX_DELAY_SAMPLES`].
    #[serde(default)]
    pub delay_samples: usize,
    /// Packet-loss probability p in [0, 1] (default 0).
    #[serde(default)]
    pub loss: f64,
    /// Seed of the packet losses (default 3).
    #[serde(default = "seed_network")]
    pub seed: u64,
}

impl Default for CommSpec {
    fn default() -> Self {
        Self {
            delay_samples: 0,
            loss: 0.0,
            seed: seed_network(),
        }
    }
}

/// Largest communication delay (samples): 10 s at the paper's 50 Hz.
pub const MAX_DELAY_SAMPLES: usize = 500;

impl CommSpec {
    /// Checks every value, naming the field.
    ///
    /// # Errors
    /// [`ScenarioError::InvalidField`].
    pub fn validate(&self) -> Result<(), ScenarioError> {
        if self.delay_samples > MAX_DELAY_SAMPLES {
            return Err(invalid(
                "communication.delay_samples",
                self.delay_samples,
                &format!(
                    "must be at most {MAX_DELAY_SAMPLES} (rollnash_scenarios::practical::MAX_DELAY_SAMPLES)"
                ),
            ));
        }
        check(
            "communication.loss",
            self.loss,
            (0.0..=1.0).contains(&self.loss),
            "must be a probability in [0, 1]",
        )
    }

    /// True when the channel changes nothing (no delay, no loss).
    pub fn is_ideal(&self) -> bool {
        self.delay_samples == 0 && self.loss == 0.0
    }
}

/// Where the controller runs (`controller.execution`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Execution {
    /// Every drone runs the whole controller on its own information and applies its own inputs
    /// (the default for rolling Nash).
    Distributed,
    /// One place runs the controller and sends every drone its inputs (the default for the LQR).
    Central,
}

impl Execution {
    /// The name in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            Execution::Distributed => "distributed",
            Execution::Central => "central",
        }
    }
}

/// Where a central controller runs (`controller.station`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Station {
    /// On drone 1: its own states and inputs without delay (default).
    #[default]
    Drone1,
    /// On the ground: every state and every command delayed.
    Ground,
}

impl Station {
    /// The name in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            Station::Drone1 => "drone1",
            Station::Ground => "ground",
        }
    }
}

/// `[actuators]`: per-drone input limits applied in the plant (the controllers do not know them).
/// Derived from a rotor model of an X quadrotor with four rotors of thrust in
/// [rotor_thrust_min_n, rotor_thrust_max_n], arm length `arm_m` (centre to rotor) and torque
/// coefficient `torque_coefficient_m` (rotor drag torque per unit thrust):
/// Fz in [4 f_min, 4 f_max]; at drone j's trim thrust per rotor f_h = Fz_trim,j / 4 the
/// headroom is delta = min(f_h - f_min, f_max - f_h) and |Mx|, |My| <= 4 (arm / sqrt 2) delta,
/// |Mz| <= 4 k_tau delta. Any explicit `fz_min_n`, `fz_max_n`, `moment_max_nm` replaces the
/// derived value for every drone.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorSpec {
    /// Arm length, centre to rotor (m, default 0.12).
    #[serde(default = "default_arm")]
    pub arm_m: f64,
    /// Largest thrust of one rotor (N, default 4.0: four give 16 N, 2.5 times the trim thrust).
    #[serde(default = "default_rotor_max")]
    pub rotor_thrust_max_n: f64,
    /// Smallest thrust of one rotor (N, default 0: rotors do not push).
    #[serde(default)]
    pub rotor_thrust_min_n: f64,
    /// Rotor drag torque per unit thrust (m, default 0.016).
    #[serde(default = "default_torque_coefficient")]
    pub torque_coefficient_m: f64,
    /// Explicit lower thrust limit (N) for every drone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fz_min_n: Option<f64>,
    /// Explicit upper thrust limit (N) for every drone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fz_max_n: Option<f64>,
    /// Explicit moment limits |Mx|, |My|, |Mz| (N m) for every drone.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "rollnash_infile::strict::option_array"
    )]
    pub moment_max_nm: Option<[f64; 3]>,
}

fn default_arm() -> f64 {
    0.12
}
fn default_rotor_max() -> f64 {
    4.0
}
fn default_torque_coefficient() -> f64 {
    0.016
}

impl Default for ActuatorSpec {
    fn default() -> Self {
        Self {
            arm_m: default_arm(),
            rotor_thrust_max_n: default_rotor_max(),
            rotor_thrust_min_n: 0.0,
            torque_coefficient_m: default_torque_coefficient(),
            fz_min_n: None,
            fz_max_n: None,
            moment_max_nm: None,
        }
    }
}

impl ActuatorSpec {
    /// Checks every value, naming the field.
    ///
    /// # Errors
    /// [`ScenarioError::InvalidField`].
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let pos = "must be finite and > 0";
        check("actuators.arm_m", self.arm_m, self.arm_m > 0.0, pos)?;
        check(
            "actuators.rotor_thrust_max_n",
            self.rotor_thrust_max_n,
            self.rotor_thrust_max_n > 0.0,
            pos,
        )?;
        check(
            "actuators.rotor_thrust_min_n",
            self.rotor_thrust_min_n,
            self.rotor_thrust_min_n >= 0.0 && self.rotor_thrust_min_n < self.rotor_thrust_max_n,
            &format!(
                "must be finite, >= 0 and below actuators.rotor_thrust_max_n = {}",
                fmt_num(self.rotor_thrust_max_n)
            ),
        )?;
        check(
            "actuators.torque_coefficient_m",
            self.torque_coefficient_m,
            self.torque_coefficient_m > 0.0,
            pos,
        )?;
        if let Some(v) = self.fz_min_n {
            check("actuators.fz_min_n", v, v >= 0.0, "must be finite and >= 0")?;
        }
        if let Some(v) = self.fz_max_n {
            let lo = self.fz_min_n.unwrap_or(4.0 * self.rotor_thrust_min_n);
            check(
                "actuators.fz_max_n",
                v,
                v > lo,
                &format!(
                    "must be finite and above the lower thrust limit {}",
                    fmt_num(lo)
                ),
            )?;
        }
        if let Some(m) = self.moment_max_nm {
            for (i, v) in m.iter().enumerate() {
                check(&format!("actuators.moment_max_nm[{i}]"), *v, *v > 0.0, pos)?;
            }
        }
        Ok(())
    }
}

/// `[wind]`: the air velocity (ground frame, m/s) as steady + gust + turbulence, held over each
/// control period, and the drag it puts on the payload and on every drone:
/// F = 1/2 rho_air C_D A |v_air - v_body| (v_air - v_body), evaluated at every RK4 stage.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindSpec {
    /// Steady wind (m/s, ground frame; default 0).
    #[serde(default, deserialize_with = "rollnash_infile::strict::array")]
    pub steady_m_s: [f64; 3],
    /// A 1-cosine discrete gust (absent: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gust: Option<GustSpec>,
    /// Dryden turbulence (absent: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turbulence: Option<TurbulenceSpec>,
    /// The drag model.
    #[serde(default)]
    pub drag: DragSpec,
}

/// The 1-cosine discrete gust (EASA CS-25.341(a), MIL-F-8785C 3.7.3 in time):
/// v(t) = amplitude / 2 (1 - cos(pi (t - start_s) / gradient_s)) for start_s <= t <= start_s +
/// 2 gradient_s, else 0.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GustSpec {
    /// Start time (s, default 1).
    #[serde(default = "one")]
    pub start_s: f64,
    /// Time from the start to the peak, H / V (s, default 1); the gust lasts twice that.
    #[serde(default = "one")]
    pub gradient_s: f64,
    /// Peak air velocity (m/s, ground frame; default [0, 3, 0]).
    #[serde(
        default = "default_gust",
        deserialize_with = "rollnash_infile::strict::array"
    )]
    pub amplitude_m_s: [f64; 3],
}

fn default_gust() -> [f64; 3] {
    [0.0, 3.0, 0.0]
}

impl Default for GustSpec {
    fn default() -> Self {
        Self {
            start_s: 1.0,
            gradient_s: 1.0,
            amplitude_m_s: default_gust(),
        }
    }
}

/// The intensities of MIL-HDBK-1797's low-altitude turbulence, by the wind speed at 6 m (20 ft).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Intensity {
    /// W20 = 15 knots.
    Light,
    /// W20 = 30 knots.
    Moderate,
    /// W20 = 45 knots.
    Severe,
}

/// One knot in m/s.
pub const KNOT_M_S: f64 = 1852.0 / 3600.0;

impl Intensity {
    /// The wind speed at 6 m, W20 (m/s).
    pub fn wind_speed_6m_m_s(self) -> f64 {
        KNOT_M_S
            * match self {
                Intensity::Light => 15.0,
                Intensity::Moderate => 30.0,
                Intensity::Severe => 45.0,
            }
    }

    /// The name in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            Intensity::Light => "light",
            Intensity::Moderate => "moderate",
            Intensity::Severe => "severe",
        }
    }
}

/// Dryden turbulence, MIL-F-8785C low-altitude form (h < 1000 ft), frozen and carried past the
/// formation at `airspeed_m_s` (Taylor's hypothesis). Give `intensity` or `wind_speed_6m_m_s`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TurbulenceSpec {
    /// light, moderate or severe (sets the wind speed at 6 m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub intensity: Option<Intensity>,
    /// Wind speed at 6 m, W20 (m/s); sigma_w = 0.1 W20.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wind_speed_6m_m_s: Option<f64>,
    /// Altitude h above ground (m, default 10), in (0, 304.8] (1000 ft).
    #[serde(default = "default_altitude")]
    pub altitude_m: f64,
    /// Speed at which the frozen field passes (m/s; default the wind speed at 6 m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub airspeed_m_s: Option<f64>,
    /// Heading of the longitudinal (u) axis in the ground frame (deg from +x toward +y, default 0).
    #[serde(default)]
    pub heading_deg: f64,
    /// Seed of the turbulence (default 4).
    #[serde(default = "seed_wind")]
    pub seed: u64,
}

fn default_altitude() -> f64 {
    10.0
}

/// Largest altitude of the low-altitude forms: 1000 ft.
pub const MAX_TURBULENCE_ALTITUDE_M: f64 = 304.8;

impl TurbulenceSpec {
    /// The turbulence of a named intensity, other fields at their defaults.
    pub fn of(intensity: Intensity) -> Self {
        Self {
            intensity: Some(intensity),
            wind_speed_6m_m_s: None,
            altitude_m: default_altitude(),
            airspeed_m_s: None,
            heading_deg: 0.0,
            seed: seed_wind(),
        }
    }

    /// W20 (m/s): from `wind_speed_6m_m_s`, else from `intensity` (validation requires one).
    pub fn w20(&self) -> f64 {
        self.wind_speed_6m_m_s
            .or(self.intensity.map(Intensity::wind_speed_6m_m_s))
            .unwrap_or(f64::NAN)
    }

    /// The speed the frozen field passes at (m/s).
    pub fn airspeed(&self) -> f64 {
        self.airspeed_m_s.unwrap_or_else(|| self.w20())
    }
}

/// Quadratic drag, isotropic: C_D A per body.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DragSpec {
    /// Air density (kg/m^3, default 1.225, ISA sea level).
    #[serde(default = "default_rho_air")]
    pub air_density_kg_m3: f64,
    /// The payload's C_D A (m^2, default 0.0037: a 0.1 m sphere, C_D = 0.47).
    #[serde(default = "default_payload_cda")]
    pub payload_cd_area_m2: f64,
    /// Each drone's C_D A (m^2, default 0.02: C_D = 1.2 over a 0.017 m^2 frontal area).
    #[serde(default = "default_drone_cda")]
    pub drone_cd_area_m2: f64,
}

fn default_rho_air() -> f64 {
    1.225
}
fn default_payload_cda() -> f64 {
    0.0037
}
fn default_drone_cda() -> f64 {
    0.02
}

impl Default for DragSpec {
    fn default() -> Self {
        Self {
            air_density_kg_m3: default_rho_air(),
            payload_cd_area_m2: default_payload_cda(),
            drone_cd_area_m2: default_drone_cda(),
        }
    }
}

impl WindSpec {
    /// Checks every value, naming the field.
    ///
    /// # Errors
    /// [`ScenarioError::InvalidField`].
    pub fn validate(&self) -> Result<(), ScenarioError> {
        for (i, v) in self.steady_m_s.iter().enumerate() {
            check(&format!("wind.steady_m_s[{i}]"), *v, true, "must be finite")?;
        }
        if let Some(g) = &self.gust {
            check(
                "wind.gust.start_s",
                g.start_s,
                g.start_s >= 0.0,
                "must be finite and >= 0",
            )?;
            check(
                "wind.gust.gradient_s",
                g.gradient_s,
                g.gradient_s > 0.0,
                "must be finite and > 0",
            )?;
            for (i, v) in g.amplitude_m_s.iter().enumerate() {
                check(
                    &format!("wind.gust.amplitude_m_s[{i}]"),
                    *v,
                    true,
                    "must be finite",
                )?;
            }
        }
        if let Some(t) = &self.turbulence {
            match (t.intensity, t.wind_speed_6m_m_s) {
                (Some(i), Some(w)) => {
                    return Err(invalid(
                        "wind.turbulence.wind_speed_6m_m_s",
                        fmt_num(w),
                        &format!(
                            "give either wind.turbulence.intensity (here \"{}\") or wind_speed_6m_m_s, not both",
                            i.name()
                        ),
                    ));
                }
                (None, None) => {
                    return Err(invalid(
                        "wind.turbulence",
                        "{}",
                        "needs `intensity` (light, moderate, severe) or `wind_speed_6m_m_s`",
                    ));
                }
                (None, Some(w)) => check(
                    "wind.turbulence.wind_speed_6m_m_s",
                    w,
                    w > 0.0,
                    "must be finite and > 0",
                )?,
                (Some(_), None) => {}
            }
            check(
                "wind.turbulence.altitude_m",
                t.altitude_m,
                t.altitude_m > 0.0 && t.altitude_m <= MAX_TURBULENCE_ALTITUDE_M,
                &format!(
                    "must be in (0, {MAX_TURBULENCE_ALTITUDE_M}] m (the low-altitude forms hold below 1000 ft)"
                ),
            )?;
            if let Some(v) = t.airspeed_m_s {
                check(
                    "wind.turbulence.airspeed_m_s",
                    v,
                    v > 0.0,
                    "must be finite and > 0",
                )?;
            }
            check(
                "wind.turbulence.heading_deg",
                t.heading_deg,
                true,
                "must be finite",
            )?;
        }
        let d = &self.drag;
        check(
            "wind.drag.air_density_kg_m3",
            d.air_density_kg_m3,
            d.air_density_kg_m3 > 0.0,
            "must be finite and > 0",
        )?;
        for (name, v) in [
            ("payload_cd_area_m2", d.payload_cd_area_m2),
            ("drone_cd_area_m2", d.drone_cd_area_m2),
        ] {
            check(
                &format!("wind.drag.{name}"),
                v,
                v >= 0.0,
                "must be finite and >= 0",
            )?;
        }
        Ok(())
    }
}

/// The owner (0-based drone) of each state of an N-drone state vector (module docs).
pub fn state_owner(layout: &rollnash_model::FleetLayout) -> Vec<usize> {
    let mut owner = vec![0; layout.nx()];
    for j in 1..layout.drones() {
        let c = layout.cable(j);
        let a = layout.attitude(j);
        for coord in [c, c + 1, a, a + 1, a + 2] {
            owner[2 * coord] = j;
            owner[2 * coord + 1] = j;
        }
    }
    owner
}

/// The measurement group (index into [`SensorGroups::named`]) of each state.
pub fn state_group(layout: &rollnash_model::FleetLayout) -> Vec<usize> {
    let mut group = vec![0; layout.nx()];
    for j in 0..layout.drones() {
        let c = layout.cable(j);
        let a = layout.attitude(j);
        for coord in [c, c + 1] {
            group[2 * coord] = 4;
            group[2 * coord + 1] = 5;
        }
        for coord in [a, a + 1, a + 2] {
            group[2 * coord] = 2;
            group[2 * coord + 1] = 3;
        }
    }
    for coord in 0..3 {
        group[2 * coord] = 0;
        group[2 * coord + 1] = 1;
    }
    group
}

#[cfg(test)]
mod tests {
    use super::*;
    use rollnash_model::FleetLayout;

    #[test]
    fn ownership_partitions_the_state() {
        for n in 2..=5 {
            let lay = FleetLayout::new(n);
            let owner = state_owner(&lay);
            for j in 0..n {
                let owned = owner.iter().filter(|&&o| o == j).count();
                assert_eq!(owned, if j == 0 { 16 } else { 10 }, "N = {n}, drone {j}");
            }
            let names = lay.state_names();
            assert_eq!(owner[names.iter().position(|s| s == "alpha1").unwrap()], 0);
            assert_eq!(owner[names.iter().position(|s| s == "dpsi2").unwrap()], 1);
            let group = state_group(&lay);
            assert_eq!(group[names.iter().position(|s| s == "dz1").unwrap()], 1);
            assert_eq!(group[names.iter().position(|s| s == "theta2").unwrap()], 2);
            assert_eq!(group[names.iter().position(|s| s == "dbeta2").unwrap()], 5);
        }
    }

    #[test]
    fn bad_values_name_their_field() {
        let s = SensorSpec {
            noise_scale: -1.0,
            ..SensorSpec::default()
        };
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("sensors.noise_scale"), "{e}");
        let s = SensorSpec {
            estimator: EstimatorKind::Kalman,
            sigma: SensorGroups {
                cable_rate_deg_s: 0.0,
                ..SensorGroups::SUITE
            },
            ..SensorSpec::default()
        };
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("sensors.sigma.cable_rate_deg_s"), "{e}");
        let c = CommSpec {
            loss: 1.5,
            ..CommSpec::default()
        };
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("communication.loss")
        );
        let c = CommSpec {
            delay_samples: MAX_DELAY_SAMPLES + 1,
            ..CommSpec::default()
        };
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("MAX_DELAY_SAMPLES")
        );
        let a = ActuatorSpec {
            rotor_thrust_min_n: 5.0,
            ..ActuatorSpec::default()
        };
        assert!(
            a.validate()
                .unwrap_err()
                .to_string()
                .contains("rotor_thrust_min_n")
        );
        let w = WindSpec {
            turbulence: Some(TurbulenceSpec {
                intensity: None,
                ..TurbulenceSpec::of(Intensity::Light)
            }),
            ..WindSpec::default()
        };
        assert!(
            w.validate()
                .unwrap_err()
                .to_string()
                .contains("wind.turbulence")
        );
        let w = WindSpec {
            turbulence: Some(TurbulenceSpec {
                altitude_m: 400.0,
                ..TurbulenceSpec::of(Intensity::Light)
            }),
            ..WindSpec::default()
        };
        assert!(w.validate().unwrap_err().to_string().contains("altitude_m"));
    }

    #[test]
    fn intensities_follow_the_handbook() {
        assert!((Intensity::Light.wind_speed_6m_m_s() - 7.7167).abs() < 1e-4);
        assert!((Intensity::Severe.wind_speed_6m_m_s() - 23.15).abs() < 1e-2);
    }
}
