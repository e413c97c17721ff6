//! The JSON output forms of `cargo xtask solve-game --json`: [`SolutionFile`], one form for a
//! finite-horizon solution of either equilibrium; [`StationaryFile`], for a stationary feedback
//! equilibrium; and [`CertificateJson`], either equilibrium's certificate or the reason it is not
//! available. The keys are documented in docs/dgame.md ("JSON output of solve-game").
//!
//! Matrices are arrays of rows ([`dgame::json::rows`], as in a game file). These are views of
//! dgame's results for the CLI, not part of dgame: a project using dgame alone serializes what it
//! needs from [`dgame::Solution`] and [`dgame::Equilibrium`] itself.

use dgame::json::{Rows, rows};
use dgame::{
    Diagnostics, Equilibrium, FeedbackCertificate, InformationStructure, NashCertificate, Solution,
    StationaryFeedback,
};
use serde::{Deserialize, Serialize};

fn col_vec(c: dgame::faer::ColRef<'_, f64>) -> Vec<f64> {
    c.iter().copied().collect()
}

/// A certificate's JSON form: its fields (the `players` key) with `"available": true`, or
/// `"available": false` and the reason it is not available. `C` is [`NashCertificate`] or
/// [`FeedbackCertificate`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CertificateJson<C> {
    /// Whether the certificate was computed.
    pub available: bool,
    /// The certificate, when available.
    #[serde(flatten)]
    pub certificate: Option<C>,
    /// Why it is not available.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

impl<C: Clone> CertificateJson<C> {
    /// An available certificate.
    pub fn available(c: &C) -> Self {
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
    /// The certificate, or the error's message as the reason.
    pub fn of<E: std::fmt::Display>(c: Result<&C, &E>) -> Self {
        c.map_or_else(|e| Self::unavailable(e.to_string()), Self::available)
    }
}

/// The conditioning of a solution's stage systems, and (open-loop) its certificate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DiagnosticsFile {
    /// Smallest smallest/largest |pivot| over the stages.
    pub min_pivot_ratio: f64,
    /// Its stage.
    pub min_pivot_stage: usize,
    /// Smallest reciprocal 1-norm condition number over the stages.
    pub min_rcond: f64,
    /// Its stage.
    pub min_rcond_stage: usize,
    /// The open-loop Nash certificate; for a feedback solution always unavailable with the reason
    /// "feedback: see the top-level certificate".
    pub certificate: CertificateJson<NashCertificate>,
}

impl From<Diagnostics> for DiagnosticsFile {
    fn from(d: Diagnostics) -> Self {
        DiagnosticsFile {
            min_pivot_ratio: d.min_pivot_ratio,
            min_pivot_stage: d.min_pivot_stage,
            min_rcond: d.min_rcond,
            min_rcond_stage: d.min_rcond_stage,
            certificate: CertificateJson::unavailable("not computed"),
        }
    }
}

/// The JSON form of a finite-horizon solution, open-loop or feedback, with its equilibrium for an
/// x\[0\] when given. The gains are the solution's: u_i\[k\] = -H_i\[k\] x\[k\] - h_i\[k\] (the
/// feedback K_i, k_i). The two equilibria differ in two keys only: a feedback form has
/// `"equilibrium": "feedback"` first and its certificate at the top level (`certificate`); an
/// open-loop form has neither, and its certificate is `diagnostics.certificate`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolutionFile {
    /// `"feedback"` for a feedback solution; absent for an open-loop one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub equilibrium: Option<String>,
    /// Number of players P.
    pub players: usize,
    /// State dimension n.
    pub n: usize,
    /// Input sizes m_i.
    pub input_dims: Vec<usize>,
    /// Horizon N.
    pub horizon: usize,
    /// First-stage gains [H_1\[0\], ..., H_P\[0\]] (m_i x n each).
    #[serde(rename = "H0")]
    pub h0: Vec<Rows>,
    /// First-stage feedforward [h_1\[0\], ...].
    pub h0_feedforward: Vec<Vec<f64>>,
    /// All gains, `H[i][k]` = H_i\[k\] (with `all_stages`).
    #[serde(rename = "H", default, skip_serializing_if = "Option::is_none")]
    pub h: Option<Vec<Vec<Rows>>>,
    /// All feedforward terms, `h[i][k]` = h_i\[k\] (with `all_stages`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub feedforward: Option<Vec<Vec<Vec<f64>>>>,
    /// `P[i][k]` = P_i\[k\], k = 0..N (with `all_stages`): the open-loop costate matrices (not
    /// symmetric) or the feedback value matrices (symmetric).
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
    /// The feedback certificate (always present in a feedback form, absent in an open-loop one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub certificate: Option<CertificateJson<FeedbackCertificate>>,
    /// Conditioning, and the open-loop certificate.
    pub diagnostics: DiagnosticsFile,
}

impl SolutionFile {
    /// The form of `sol` (and of `eq`, when given); `all_stages` adds H, h and P for every stage.
    /// The certificate of the solution's equilibrium says "not computed": set it with
    /// [`SolutionFile::set_open_loop_certificate`] or [`SolutionFile::set_feedback_certificate`].
    pub fn new(sol: &Solution, eq: Option<&Equilibrium>, all_stages: bool) -> SolutionFile {
        let (np, nh) = (sol.players(), sol.horizon());
        let feedback = sol.equilibrium() == InformationStructure::Feedback;
        let mut diagnostics = DiagnosticsFile::from(sol.diagnostics());
        if feedback {
            diagnostics.certificate =
                CertificateJson::unavailable("feedback: see the top-level certificate");
        }
        let per_stage = |f: &dyn Fn(usize, usize) -> Rows, stages: usize| {
            (0..np)
                .map(|i| (0..stages).map(|k| f(i, k)).collect())
                .collect()
        };
        SolutionFile {
            equilibrium: feedback.then(|| sol.equilibrium().name().to_string()),
            players: np,
            n: sol.state_dim(),
            input_dims: (0..np).map(|i| sol.gain(i, 0).nrows()).collect(),
            horizon: nh,
            h0: (0..np).map(|i| rows(sol.gain(i, 0))).collect(),
            h0_feedforward: (0..np).map(|i| col_vec(sol.feedforward(i, 0))).collect(),
            h: all_stages.then(|| per_stage(&|i, k| rows(sol.gain(i, k)), nh)),
            feedforward: all_stages.then(|| {
                (0..np)
                    .map(|i| (0..nh).map(|k| col_vec(sol.feedforward(i, k))).collect())
                    .collect()
            }),
            p: all_stages.then(|| per_stage(&|i, k| rows(sol.cost_to_go(i, k)), nh + 1)),
            u: eq.map(|e| (0..np).map(|i| rows(e.input(i).transpose())).collect()),
            x: eq.map(|e| rows(e.states().transpose())),
            costs: eq.map(|e| e.costs().to_vec()),
            certificate: feedback.then(|| CertificateJson::unavailable("not computed")),
            diagnostics,
        }
    }
    /// Sets the open-loop certificate (`diagnostics.certificate`): the certificate, or the error's
    /// message as the reason it is unavailable.
    pub fn set_open_loop_certificate<E: std::fmt::Display>(
        &mut self,
        c: Result<&NashCertificate, &E>,
    ) {
        self.diagnostics.certificate = CertificateJson::of(c);
    }
    /// Sets the feedback certificate (the top-level `certificate`), likewise.
    pub fn set_feedback_certificate<E: std::fmt::Display>(
        &mut self,
        c: Result<&FeedbackCertificate, &E>,
    ) {
        self.certificate = Some(CertificateJson::of(c));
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
    /// The method that converged: `lyapunov` or `fixed-point` ([`dgame::StationaryMethod::name`]).
    pub method: String,
    /// Steps of that method.
    pub iterations: usize,
    /// Relative residual of the coupled algebraic Riccati equations.
    pub residual: f64,
    /// Spectral radius of A - sum_j B_j H_j.
    pub spectral_radius: f64,
    /// The stationary certificate (always present, possibly unavailable).
    pub certificate: CertificateJson<FeedbackCertificate>,
}

impl StationaryFile {
    /// The form of `st` with its certificate, or the error's message as the reason it is
    /// unavailable.
    pub fn new<E: std::fmt::Display>(
        st: &StationaryFeedback,
        certificate: Result<&FeedbackCertificate, &E>,
    ) -> Self {
        StationaryFile {
            equilibrium: "feedback-stationary".to_string(),
            h: st.gains.iter().map(|h| rows(h.as_ref())).collect(),
            p: st.cost_to_go.iter().map(|p| rows(p.as_ref())).collect(),
            method: st.method.name().to_string(),
            iterations: st.iterations,
            residual: st.residual,
            spectral_radius: st.spectral_radius,
            certificate: CertificateJson::of(certificate),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dgame::faer::Mat;
    use dgame::{Game, Player, SolveError, Solver, SolverSettings, stationary_feedback_nash};

    /// A two-player, two-state game with a cross weight and a reference (so h and P are not
    /// trivial).
    fn game() -> Game {
        let a = Mat::from_fn(2, 2, |i, j| match (i, j) {
            (0, 0) | (1, 1) => 1.0,
            (0, 1) => 0.1,
            _ => 0.0,
        });
        let b = |v: f64| Mat::from_fn(2, 1, |i, _| if i == 1 { v } else { 0.05 });
        let eye = Mat::<f64>::identity(2, 2);
        let r = |v: f64| Mat::from_fn(1, 1, |_, _| v);
        Game::builder(6)
            .dynamics(a)
            .player(
                Player::new(b(0.1))
                    .state_weight(eye.clone())
                    .terminal_weight(eye.clone())
                    .input_weight(r(1.0))
                    .reference(dgame::faer::Col::from_fn(2, |i| i as f64)),
            )
            .player(
                Player::new(b(0.2))
                    .state_weight(eye.clone() * 2.0)
                    .terminal_weight(eye)
                    .input_weight(r(0.5))
                    .cross_weight(0, r(0.1)),
            )
            .build()
            .unwrap()
    }

    fn solved(settings: SolverSettings) -> Solver {
        let mut s = Solver::new(game(), settings).unwrap();
        s.solve().unwrap();
        s
    }

    /// Both equilibria's forms have the documented keys, only the feedback form has
    /// `equilibrium` and a top-level `certificate`, and each reads back equal.
    #[test]
    fn one_form_for_both_equilibria() {
        let x0 = [1.0, -0.5];
        for settings in [SolverSettings::default(), SolverSettings::feedback()] {
            let mut s = solved(settings);
            let cert = s.certificate(&x0).unwrap();
            let eq = s.equilibrium(&x0).unwrap().clone();
            let mut out = SolutionFile::new(s.solution().unwrap(), Some(&eq), true);
            let feedback = settings.equilibrium == InformationStructure::Feedback;
            match (&cert.open_loop(), &cert.feedback()) {
                (Some(c), None) => out.set_open_loop_certificate::<SolveError>(Ok(c)),
                (None, Some(c)) => out.set_feedback_certificate::<SolveError>(Ok(c)),
                _ => panic!("one certificate of the solver's kind"),
            }
            let v = serde_json::to_value(&out).unwrap();
            for key in [
                "H0",
                "h0_feedforward",
                "H",
                "feedforward",
                "P",
                "u",
                "x",
                "costs",
            ] {
                assert!(v.get(key).is_some(), "missing {key}");
            }
            assert_eq!(v["u"][0].as_array().unwrap().len(), 6);
            assert_eq!(v["x"].as_array().unwrap().len(), 7);
            assert_eq!(v["P"][1].as_array().unwrap().len(), 7);
            assert_eq!(v.get("equilibrium").is_some(), feedback);
            assert_eq!(v.get("certificate").is_some(), feedback);
            let top = if feedback {
                &v["certificate"]
            } else {
                &v["diagnostics"]["certificate"]
            };
            assert_eq!(top["available"], true);
            assert_eq!(top["players"].as_array().unwrap().len(), 2);
            if feedback {
                assert_eq!(v["equilibrium"], "feedback");
                assert_eq!(
                    v["diagnostics"]["certificate"]["reason"],
                    "feedback: see the top-level certificate"
                );
            }
            let back: SolutionFile = serde_json::from_value(v).unwrap();
            assert_eq!(back, out);
        }
    }

    /// An unavailable certificate carries the error's message; the stationary form has its keys.
    #[test]
    fn unavailable_certificates_say_why_and_the_stationary_form_has_its_keys() {
        let s = solved(SolverSettings::default());
        let mut out = SolutionFile::new(s.solution().unwrap(), None, false);
        out.set_open_loop_certificate(Err(&SolveError::NotSolved));
        let v = serde_json::to_value(&out).unwrap();
        assert_eq!(v["diagnostics"]["certificate"]["available"], false);
        assert_eq!(
            v["diagnostics"]["certificate"]["reason"],
            SolveError::NotSolved.to_string()
        );
        for key in ["H", "P", "u", "x", "costs"] {
            assert!(v.get(key).is_none(), "{key} without all_stages or x0");
        }
        let st = stationary_feedback_nash(&game(), SolverSettings::feedback()).unwrap();
        let sf = StationaryFile::new::<SolveError>(&st, Err(&SolveError::EigenvaluesFailed));
        let v = serde_json::to_value(&sf).unwrap();
        for key in [
            "H",
            "P",
            "method",
            "iterations",
            "residual",
            "spectral_radius",
        ] {
            assert!(v.get(key).is_some(), "missing {key}");
        }
        assert_eq!(v["equilibrium"], "feedback-stationary");
        assert_eq!(v["certificate"]["available"], false);
        let back: StationaryFile = serde_json::from_value(v).unwrap();
        assert_eq!(back, sf);
    }
}
