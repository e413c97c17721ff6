//! JSON (serde) output forms of the feedback equilibria, for `solve-game --equilibrium feedback`:
//! [`FeedbackFile`] (`{"H0", "h0", "u", "x", "costs", "certificate", ...}`) and [`StationaryFile`]
//! (`{"H", "method", "iterations", "residual", "spectral_radius", ...}`). Matrices are arrays of rows, as in
//! [`crate::json`].

use serde::{Deserialize, Serialize};

use super::{FeedbackCertificate, StationaryFeedback};
use crate::equilibrium::Equilibrium;
use crate::json::{DiagnosticsFile, Rows, rows};
use crate::solution::Solution;

fn col_vec(c: faer::ColRef<'_, f64>) -> Vec<f64> {
    c.iter().copied().collect()
}

/// The `certificate` key: the certificate's fields with `"available": true`, or
/// `"available": false` and the reason.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FeedbackCertificateJson {
    /// Whether the certificate was computed.
    pub available: bool,
    /// The certificate (its `players` key), when available.
    #[serde(flatten)]
    pub certificate: Option<FeedbackCertificate>,
    /// Why it is not available.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

impl FeedbackCertificateJson {
    /// An available certificate.
    pub fn available(c: &FeedbackCertificate) -> Self {
        Self {
            available: true,
            certificate: Some(c.clone()),
            reason: None,
        }
    }
    /// No certificate, and why.
    pub fn unavailable(reason: impl Into<String>) -> Self {
        Self {
            available: false,
            certificate: None,
            reason: Some(reason.into()),
        }
    }
}

/// The JSON form of a finite-horizon feedback equilibrium.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FeedbackFile {
    /// The solution's equilibrium (`"feedback"` for the feedback solutions this form is for).
    pub equilibrium: String,
    /// Number of players P.
    pub players: usize,
    /// State dimension n.
    pub n: usize,
    /// Input sizes m_i.
    pub input_dims: Vec<usize>,
    /// Horizon N.
    pub horizon: usize,
    /// First-stage gains [K_1\[0\], ..., K_P\[0\]] (m_i x n each): u_i\[0\] = -K_i\[0\] x0 - k_i\[0\].
    #[serde(rename = "H0")]
    pub h0: Vec<Rows>,
    /// First-stage feedforward [k_1\[0\], ...].
    pub h0_feedforward: Vec<Vec<f64>>,
    /// All gains, `H[i][k]` = K_i\[k\] (present when requested).
    #[serde(rename = "H", default, skip_serializing_if = "Option::is_none")]
    pub h: Option<Vec<Vec<Rows>>>,
    /// All feedforward terms, `h[i][k]` = k_i\[k\] (present when requested).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub feedforward: Option<Vec<Vec<Vec<f64>>>>,
    /// Value matrices, `P[i][k]` = P_i\[k\], k = 0..N (present when requested; symmetric).
    #[serde(rename = "P", default, skip_serializing_if = "Option::is_none")]
    pub p: Option<Vec<Vec<Rows>>>,
    /// Equilibrium inputs, `u[i]` is N x m_i (row k = u_i\[k\]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub u: Option<Vec<Rows>>,
    /// Equilibrium states, (N+1) x n (row k = x\[k\]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x: Option<Rows>,
    /// Costs Gamma_i.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub costs: Option<Vec<f64>>,
    /// The feedback certificate (always present, possibly unavailable).
    pub certificate: FeedbackCertificateJson,
    /// Conditioning of the stage systems (its `certificate` key says "see the top-level key").
    pub diagnostics: DiagnosticsFile,
}

impl FeedbackFile {
    /// Builds the JSON form. `all_stages` adds H, h and P for every stage; without a certificate
    /// the `certificate` key is `{"available": false, "reason": "not computed"}` (replace it with
    /// [`FeedbackCertificateJson::unavailable`] to give the reason).
    pub fn new(
        sol: &Solution,
        eq: Option<&Equilibrium>,
        certificate: Option<&FeedbackCertificate>,
        all_stages: bool,
    ) -> FeedbackFile {
        let (np, nh) = (sol.players(), sol.horizon());
        let mut diagnostics = DiagnosticsFile::from(sol.diagnostics());
        diagnostics.certificate =
            crate::json::CertificateJson::unavailable("feedback: see the top-level certificate");
        FeedbackFile {
            equilibrium: sol.equilibrium().name().to_string(),
            players: np,
            n: sol.state_dim(),
            input_dims: (0..np).map(|i| sol.gain(i, 0).nrows()).collect(),
            horizon: nh,
            h0: (0..np).map(|i| rows(sol.gain(i, 0))).collect(),
            h0_feedforward: (0..np).map(|i| col_vec(sol.feedforward(i, 0))).collect(),
            h: all_stages.then(|| {
                (0..np)
                    .map(|i| (0..nh).map(|k| rows(sol.gain(i, k))).collect())
                    .collect()
            }),
            feedforward: all_stages.then(|| {
                (0..np)
                    .map(|i| (0..nh).map(|k| col_vec(sol.feedforward(i, k))).collect())
                    .collect()
            }),
            p: all_stages.then(|| {
                (0..np)
                    .map(|i| (0..=nh).map(|k| rows(sol.cost_to_go(i, k))).collect())
                    .collect()
            }),
            u: eq.map(|e| (0..np).map(|i| rows(e.input(i).transpose())).collect()),
            x: eq.map(|e| rows(e.states().transpose())),
            costs: eq.map(|e| e.costs().to_vec()),
            certificate: certificate.map_or_else(
                || FeedbackCertificateJson::unavailable("not computed"),
                FeedbackCertificateJson::available,
            ),
            diagnostics,
        }
    }
}

/// The JSON form of a stationary feedback equilibrium.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StationaryFile {
    /// Always `"feedback-stationary"`.
    pub equilibrium: String,
    /// Stationary gains H_i (m_i x n each): u_i = -H_i x.
    #[serde(rename = "H")]
    pub h: Vec<Rows>,
    /// Value matrices P_i (n x n each).
    #[serde(rename = "P")]
    pub p: Vec<Rows>,
    /// The method that converged: `lyapunov` or `fixed-point` ([`super::StationaryMethod::name`]).
    pub method: String,
    /// Steps of that method.
    pub iterations: usize,
    /// Relative residual of the coupled algebraic Riccati equations.
    pub residual: f64,
    /// Spectral radius of A - sum_j B_j H_j.
    pub spectral_radius: f64,
    /// The stationary certificate (always present, possibly unavailable).
    pub certificate: FeedbackCertificateJson,
}

impl StationaryFile {
    /// Builds the JSON form.
    pub fn new(st: &StationaryFeedback, certificate: Option<&FeedbackCertificate>) -> Self {
        StationaryFile {
            equilibrium: "feedback-stationary".to_string(),
            h: st.gains.iter().map(|h| rows(h.as_ref())).collect(),
            p: st.cost_to_go.iter().map(|p| rows(p.as_ref())).collect(),
            method: st.method.name().to_string(),
            iterations: st.iterations,
            residual: st.residual,
            spectral_radius: st.spectral_radius,
            certificate: certificate.map_or_else(
                || FeedbackCertificateJson::unavailable("not computed"),
                FeedbackCertificateJson::available,
            ),
        }
    }
}
