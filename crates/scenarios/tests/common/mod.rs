//! Test helpers: the conventions' closed-form trim and trivial controllers.
#![allow(dead_code)]

use rollnash_model::index::{BETA1, BETA2, FZ1, FZ2, PSI1, PSI2, THETA1, THETA2, pos};
use rollnash_model::{NU, NX, Params};
use rollnash_scenarios::{Controller, ControllerError};

/// The conventions' closed-form trim (equal drone masses): Drone 1 at the origin,
/// theta1 = atan((m_P/(2 tan beta)) / (m_Q + m_P/2)) = -theta2, psi_i = alpha_F, beta_i = beta,
/// Fz_i = g sqrt((m_Q + m_P/2)^2 + (m_P/(2 tan beta))^2).
pub fn closed_form_trim(p: &Params, alpha_f: f64, beta: f64) -> ([f64; NX], [f64; NU]) {
    let a = p.m_p / (2.0 * beta.tan());
    let b = p.m_q1 + p.m_p / 2.0;
    let theta = (a / b).atan();
    let mut x = [0.0; NX];
    x[pos(THETA1)] = theta;
    x[pos(THETA2)] = -theta;
    x[pos(PSI1)] = alpha_f;
    x[pos(PSI2)] = alpha_f;
    x[pos(BETA1)] = beta;
    x[pos(BETA2)] = beta;
    let mut u = [0.0; NU];
    u[FZ1] = p.g * (a * a + b * b).sqrt();
    u[FZ2] = u[FZ1];
    (x, u)
}

/// Applies a constant input.
pub struct Constant(pub [f64; NU]);

impl Controller for Constant {
    fn name(&self) -> &str {
        "constant"
    }
    fn control(
        &mut self,
        _j: usize,
        _x: &[f64; NX],
        refs: &[[f64; NX]],
    ) -> Result<[f64; NU], ControllerError> {
        if refs.is_empty() {
            return Err(ControllerError::InvalidInput(
                "empty reference window".into(),
            ));
        }
        Ok(self.0)
    }
}

/// u = u_eq + K_row (x - x_ref) on one input and one state: a destabilizing positive feedback when
/// gain > 0, plus a constant bias.
pub struct PositiveFeedback {
    pub u_eq: [f64; NU],
    pub input: usize,
    pub state: usize,
    pub gain: f64,
    pub bias: f64,
}

impl Controller for PositiveFeedback {
    fn name(&self) -> &str {
        "positive-feedback"
    }
    fn control(
        &mut self,
        _j: usize,
        x: &[f64; NX],
        refs: &[[f64; NX]],
    ) -> Result<[f64; NU], ControllerError> {
        let mut u = self.u_eq;
        u[self.input] += self.gain * (x[self.state] - refs[0][self.state]) + self.bias;
        Ok(u)
    }
}

/// Returns the trim input until sample `fail_at`, then fails.
pub struct FailsAt {
    pub u_eq: [f64; NU],
    pub fail_at: usize,
}

impl Controller for FailsAt {
    fn name(&self) -> &str {
        "fails"
    }
    fn control(
        &mut self,
        j: usize,
        _x: &[f64; NX],
        _refs: &[[f64; NX]],
    ) -> Result<[f64; NU], ControllerError> {
        if j >= self.fail_at {
            Err(ControllerError::NoNashSolution {
                stage: 3,
                reason: "test".into(),
            })
        } else {
            Ok(self.u_eq)
        }
    }
}
