//! The 13-DOF Euler-Lagrange model: G(q) ddq = g(F, q, dq) + g_w(w) in closed form
//! (derivation: docs/model.md; conventions: docs/conventions.md).

use crate::error::{ModelError, ParamError};
use crate::index::{
    ALPHA1, ALPHA2, ATTITUDE1, ATTITUDE2, BETA1, BETA2, COORD_NAMES, DISTURBANCE_NAMES,
    INPUT_NAMES, STATE_NAMES, TRANSLATION_BLOCK, X1, Y1, Z1,
};
use crate::linalg::{check_pivot, ldl_solve};
use crate::params::Params;
use crate::{NQ, NU, NW, NX, Scalar, join_state, split_state};
use serde::Serialize;

pub(crate) type V3<T> = [T; 3];

#[inline(always)]
pub(crate) fn k<T: Scalar>(v: f64) -> T {
    T::from(v)
}
#[inline(always)]
pub(crate) fn dot<T: Scalar>(a: &V3<T>, b: &V3<T>) -> T {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline(always)]
pub(crate) fn cross<T: Scalar>(a: &V3<T>, b: &V3<T>) -> V3<T> {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
#[inline(always)]
fn scale3<T: Scalar>(v: &V3<T>, s: f64) -> V3<T> {
    [v[0] * s, v[1] * s, v[2] * s]
}
#[inline(always)]
pub(crate) fn mat_vec<T: Scalar>(m: &[[f64; 3]; 3], v: &V3<T>) -> V3<T> {
    [
        v[0] * m[0][0] + v[1] * m[0][1] + v[2] * m[0][2],
        v[0] * m[1][0] + v[1] * m[1][1] + v[2] * m[1][2],
        v[0] * m[2][0] + v[1] * m[2][1] + v[2] * m[2][2],
    ]
}
/// W^T v for the 3x3 W stored by rows.
#[inline(always)]
pub(crate) fn mat_t_vec<T: Scalar>(m: &[[T; 3]; 3], v: &V3<T>) -> V3<T> {
    [
        m[0][0] * v[0] + m[1][0] * v[1] + m[2][0] * v[2],
        m[0][1] * v[0] + m[1][1] * v[1] + m[2][1] * v[2],
        m[0][2] * v[0] + m[1][2] * v[1] + m[2][2] * v[2],
    ]
}

/// Rz(angle) v for the angle's cosine and sine (the formation turn of both models).
#[inline(always)]
pub(crate) fn rot_z<T: Scalar>(cos: f64, sin: f64, v: V3<T>) -> V3<T> {
    [v[0] * cos - v[1] * sin, v[0] * sin + v[1] * cos, v[2]]
}

/// Cable kinematics (docs/model.md, section 1): the unit vector rho_i and its partial derivatives
/// with respect to (alpha_i, beta_i), all in the ground frame (already rotated by Rz(alpha_F)).
struct Cable<T> {
    /// rho_i.
    rho: V3<T>,
    /// d rho_i / d alpha_i.
    ra: V3<T>,
    /// d rho_i / d beta_i.
    rb: V3<T>,
    /// cos(beta_i): |ra| = cos(beta_i), used for the closed-form diagonal of G.
    cb: T,
    sa: T,
    ca: T,
    sb: T,
    /// +1 for rho1, -1 for rho2 (the conventions' sign flip of the horizontal part).
    sign: f64,
}

/// Attitude kinematics of one drone (docs/model.md, section 2).
pub(crate) struct Attitude<T> {
    /// W(phi, theta): Omega = W deta, rows.
    pub(crate) w: [[T; 3]; 3],
    /// Omega = W deta, body rates.
    pub(crate) omega: V3<T>,
    /// (dW/dt) deta, the velocity-product part of dOmega/dt.
    pub(crate) wdot_deta: V3<T>,
    /// R e3 = third column of R = Rz(psi) Ry(theta) Rx(phi): the thrust direction in the ground frame.
    pub(crate) thrust_dir: V3<T>,
}

pub(crate) fn attitude<T: Scalar>(eta: [T; 3], deta: [T; 3]) -> Attitude<T> {
    let (sphi, cphi) = eta[0].sin_cos();
    let (sth, cth) = eta[1].sin_cos();
    let (spsi, cpsi) = eta[2].sin_cos();
    let (dphi, dth, dpsi) = (deta[0], deta[1], deta[2]);
    let zero = k::<T>(0.0);
    let one = k::<T>(1.0);
    let w = [
        [one, zero, -sth],
        [zero, cphi, sphi * cth],
        [zero, -sphi, cphi * cth],
    ];
    let omega = [
        dphi - dpsi * sth,
        dth * cphi + dpsi * sphi * cth,
        -dth * sphi + dpsi * cphi * cth,
    ];
    // dW/dt deta, differentiating each entry of W along (dphi, dtheta).
    let wdot_deta = [
        -cth * dth * dpsi,
        -sphi * dphi * dth + (cphi * cth * dphi - sphi * sth * dth) * dpsi,
        -cphi * dphi * dth - (sphi * cth * dphi + cphi * sth * dth) * dpsi,
    ];
    let thrust_dir = [
        cpsi * sth * cphi + spsi * sphi,
        spsi * sth * cphi - cpsi * sphi,
        cth * cphi,
    ];
    Attitude {
        w,
        omega,
        wdot_deta,
        thrust_dir,
    }
}

/// Ground-frame positions of the three bodies (m).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BodyPositions {
    /// xi_Q1 = (x1, y1, z1).
    pub drone1: [f64; 3],
    /// xi_P = xi_Q1 - L_r rho1.
    pub payload: [f64; 3],
    /// xi_Q2 = xi_P + L_r rho2.
    pub drone2: [f64; 3],
}

/// Ground-frame velocities of the three bodies (m/s).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BodyVelocities {
    /// d xi_Q1 / dt.
    pub drone1: [f64; 3],
    /// d xi_P / dt.
    pub payload: [f64; 3],
    /// d xi_Q2 / dt.
    pub drone2: [f64; 3],
}

/// Mechanical energy (J): kinetic T and potential U of the conventions.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Energy {
    /// T = 1/2 m_P |dxi_P|^2 + sum_i (1/2 m_Qi |dxi_Qi|^2 + 1/2 Omega_i^T I_Qi Omega_i).
    pub kinetic: f64,
    /// U = g (m_Q1 z_Q1 + m_P z_P + m_Q2 z_Q2).
    pub potential: f64,
}

impl Energy {
    /// T + U.
    pub fn total(&self) -> f64 {
        self.kinetic + self.potential
    }
}

/// Validated parameters plus the formation angle alpha_F (radians) that enters
/// rho_i = Rz(alpha_F) [...] (conventions, "Frames and kinematics").
#[derive(Clone, Debug)]
pub struct Model {
    params: Params,
    alpha_f: f64,
    cos_f: f64,
    sin_f: f64,
    /// Constants of the block elimination in [`Model::translation_solve`].
    tc: TranslationConsts,
}

/// Parameter-only constants of the translation/cable solve (docs/model.md, section 6).
#[derive(Clone, Debug)]
struct TranslationConsts {
    /// m = m_Q1 + m_P + m_Q2.
    m: f64,
    /// 1 / m.
    inv_m: f64,
    /// L_r^2 (m_P + m_Q2) m_Q1 / m: the Schur complement's (beta1, beta1) entry.
    s1: f64,
    /// L_r^2 m_Q2 (m_Q1 + m_P) / m: its (beta2, beta2) entry.
    s2: f64,
    /// -L_r^2 m_Q1 m_Q2 / m: the factor of its cable-1/cable-2 coupling entries.
    s12: f64,
    /// -(m_P + m_Q2) L_r and m_Q2 L_r: the couplings G[x][alpha1, beta1] and G[x][alpha2, beta2].
    b1: f64,
    b2: f64,
    /// Largest diagonal entry of the 7x7 block, max(m, (m_P + m_Q2) L_r^2), for the pivot test.
    scale: f64,
}

impl TranslationConsts {
    fn new(p: &Params) -> Self {
        let l = p.l_r;
        let m = p.m_q1 + p.m_p + p.m_q2;
        let m_p2 = p.m_p + p.m_q2;
        let inv_m = 1.0 / m;
        Self {
            m,
            inv_m,
            s1: l * l * m_p2 * p.m_q1 * inv_m,
            s2: l * l * p.m_q2 * (p.m_q1 + p.m_p) * inv_m,
            s12: -(l * l * p.m_q1 * p.m_q2 * inv_m),
            b1: -m_p2 * l,
            b2: p.m_q2 * l,
            scale: m.max(m_p2 * l * l),
        }
    }
}

impl Model {
    /// Validates `params` (see [`Params::validate`]) and fixes the formation angle `alpha_f` (rad).
    pub fn new(params: Params, alpha_f: f64) -> Result<Self, ParamError> {
        params.validate()?;
        if !alpha_f.is_finite() {
            return Err(ParamError::NonFiniteFormationAngle { value: alpha_f });
        }
        let (sin_f, cos_f) = alpha_f.sin_cos();
        let tc = TranslationConsts::new(&params);
        Ok(Self {
            tc,
            params,
            alpha_f,
            cos_f,
            sin_f,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Changes the payload mass m_P (kg) in place, allocation-free (a payload picked up or
    /// released during a run; the state is unchanged, as [`crate::Fleet::set_payload_mass`]).
    ///
    /// # Errors
    /// [`ParamError::NonPositive`] for a mass that is not finite and > 0 (nothing is changed).
    pub fn set_payload_mass(&mut self, m_p: f64) -> Result<(), ParamError> {
        if !(m_p.is_finite() && m_p > 0.0) {
            return Err(ParamError::NonPositive {
                field: "m_p",
                value: m_p,
            });
        }
        self.params.m_p = m_p;
        self.tc = TranslationConsts::new(&self.params);
        Ok(())
    }

    /// The formation angle alpha_F (rad).
    pub fn alpha_f(&self) -> f64 {
        self.alpha_f
    }

    /// Rz(alpha_F) v.
    #[inline(always)]
    fn rot_f<T: Scalar>(&self, v: V3<T>) -> V3<T> {
        rot_z(self.cos_f, self.sin_f, v)
    }

    /// rho = Rz(alpha_F) [sign cb ca, sign cb sa, sb] and its partials (docs/model.md eq. (1.2)).
    #[inline(always)]
    fn cable<T: Scalar>(&self, sign: f64, alpha: T, beta: T) -> Cable<T> {
        let (sa, ca) = alpha.sin_cos();
        let (sb, cb) = beta.sin_cos();
        let zero = k::<T>(0.0);
        let rho = self.rot_f([cb * ca * sign, cb * sa * sign, sb]);
        let ra = self.rot_f([-(cb * sa) * sign, cb * ca * sign, zero]);
        let rb = self.rot_f([-(sb * ca) * sign, -(sb * sa) * sign, cb]);
        Cable {
            rho,
            ra,
            rb,
            cb,
            sa,
            ca,
            sb,
            sign,
        }
    }

    /// Velocity-product second derivative of rho: d2rho/dt2 - ra ddalpha - rb ddbeta
    /// = raa da^2 + 2 rab da db + rbb db^2 (docs/model.md eq. (1.4)).
    #[inline(always)]
    fn cable_vp<T: Scalar>(&self, c: &Cable<T>, da: T, db: T) -> V3<T> {
        let s = c.sign;
        let da2 = da * da;
        let db2 = db * db;
        let dadb2 = da * db * 2.0;
        // raa = [-s cb ca, -s cb sa, 0], rab = [s sb sa, -s sb ca, 0], rbb = -rho (local frame).
        let h = (da2 + db2) * c.cb;
        self.rot_f([
            (-(h * c.ca) + dadb2 * c.sb * c.sa) * s,
            (-(h * c.sa) - dadb2 * c.sb * c.ca) * s,
            -(c.sb * db2),
        ])
    }

    /// The 7x7 translation/cable block of G over (x1, y1, z1, alpha1, beta1, alpha2, beta2)
    /// (docs/model.md eq. (4.2)).
    #[inline(always)]
    fn translation_mass<T: Scalar>(&self, c1: &Cable<T>, c2: &Cable<T>) -> [[T; 7]; 7] {
        let p = &self.params;
        let l = p.l_r;
        let m_tot = p.m_q1 + p.m_p + p.m_q2;
        let m_p2 = p.m_p + p.m_q2; // mass hanging below cable 1 (payload and drone 2)
        let zero = k::<T>(0.0);
        let mut g = [[zero; 7]; 7];
        for i in 0..3 {
            g[i][i] = k(m_tot);
            g[i][3] = c1.ra[i] * (-m_p2 * l);
            g[i][4] = c1.rb[i] * (-m_p2 * l);
            g[i][5] = c2.ra[i] * (p.m_q2 * l);
            g[i][6] = c2.rb[i] * (p.m_q2 * l);
        }
        // ra.ra = cos^2 beta, rb.rb = 1, ra.rb = 0 for each cable.
        g[3][3] = c1.cb * c1.cb * (m_p2 * l * l);
        g[4][4] = k(m_p2 * l * l);
        let c = -p.m_q2 * l * l;
        g[3][5] = dot(&c1.ra, &c2.ra) * c;
        g[3][6] = dot(&c1.ra, &c2.rb) * c;
        g[4][5] = dot(&c1.rb, &c2.ra) * c;
        g[4][6] = dot(&c1.rb, &c2.rb) * c;
        g[5][5] = c2.cb * c2.cb * (p.m_q2 * l * l);
        g[6][6] = k(p.m_q2 * l * l);
        for i in 0..7 {
            for j in (i + 1)..7 {
                g[j][i] = g[i][j];
            }
        }
        g
    }

    /// Translation/cable part of g(F, q, dq) + g_w(w): J^T of each body's applied force minus its
    /// weight minus m (dJ/dt dq) (docs/model.md eq. (5.3)).
    #[inline(always)]
    fn translation_rhs<T: Scalar>(
        &self,
        c1: &Cable<T>,
        c2: &Cable<T>,
        vp1: &V3<T>,
        vp2: &V3<T>,
        f1: &V3<T>,
        f2: &V3<T>,
        w: &V3<T>,
    ) -> [T; 7] {
        let p = &self.params;
        let l = p.l_r;
        let zero = k::<T>(0.0);
        let mut f_q1 = *f1;
        let mut f_p = *w;
        let mut f_q2 = *f2;
        f_q1[2] -= p.m_q1 * p.g;
        f_p[2] -= p.m_p * p.g;
        f_q2[2] -= p.m_q2 * p.g;
        for i in 0..3 {
            // a_P = -L vp1, a_Q2 = -L vp1 + L vp2 (velocity-product accelerations; a_Q1 = 0).
            f_p[i] += vp1[i] * (p.m_p * l);
            f_q2[i] += (vp1[i] - vp2[i]) * (p.m_q2 * l);
        }
        let below1 = [f_p[0] + f_q2[0], f_p[1] + f_q2[1], f_p[2] + f_q2[2]];
        let mut h = [zero; 7];
        for i in 0..3 {
            h[i] = f_q1[i] + below1[i];
        }
        h[3] = dot(&c1.ra, &below1) * (-l);
        h[4] = dot(&c1.rb, &below1) * (-l);
        h[5] = dot(&c2.ra, &f_q2) * l;
        h[6] = dot(&c2.rb, &f_q2) * l;
        h
    }

    /// Solves the 7x7 translation/cable block G_x ddq_x = h by eliminating (x1, y1, z1) first
    /// (docs/model.md, section 6). With m = m_Q1 + m_P + m_Q2 the leading 3x3 block is m I and
    /// the Schur complement S = G_cc - B^T B / m over (alpha1, beta1, alpha2, beta2) is, in closed
    /// form (using |ra_i| = cos beta_i, |rb_i| = 1, ra_i . rb_i = 0),
    ///   S = L_r^2 / m [[m_Q1 (m_P + m_Q2) D_1, -m_Q1 m_Q2 R^T], [-m_Q1 m_Q2 R, m_Q2 (m_Q1 + m_P) D_2]],
    /// D_i = diag(cos^2 beta_i, 1), R = [[ra2.ra1, ra2.rb1], [rb2.ra1, rb2.rb1]]: its 2x2 diagonal
    /// blocks are diagonal, so its LDL^T needs only the 2x2 Schur complement of cable 2. The pivots
    /// are those of the Cholesky factorization of G_x (same test, same coordinate on failure).
    #[inline(always)]
    fn translation_solve<T: Scalar>(
        &self,
        c1: &Cable<T>,
        c2: &Cable<T>,
        h: &[T; 7],
    ) -> Result<[T; 7], (usize, f64)> {
        let tc = &self.tc;
        // Columns of the coupling block B = G_x[0..3][3..7].
        let b = [
            scale3(&c1.ra, tc.b1),
            scale3(&c1.rb, tc.b1),
            scale3(&c2.ra, tc.b2),
            scale3(&c2.rb, tc.b2),
        ];
        let h1 = [h[0], h[1], h[2]];
        // Reduced right-hand side r = h_c - B^T h_x / m.
        let r: [T; 4] = core::array::from_fn(|j| h[3 + j] - dot(&b[j], &h1) * tc.inv_m);
        // S's entries.
        let d0 = c1.cb * c1.cb * tc.s1;
        let d1 = k::<T>(tc.s1);
        let e20 = dot(&c2.ra, &c1.ra) * tc.s12;
        let e21 = dot(&c2.ra, &c1.rb) * tc.s12;
        let e30 = dot(&c2.rb, &c1.ra) * tc.s12;
        let e31 = dot(&c2.rb, &c1.rb) * tc.s12;
        let s22 = c2.cb * c2.cb * tc.s2;
        let s33 = k::<T>(tc.s2);
        // Pivots 0..3 of G_x are m (positive by validation, checked like the others).
        check_pivot(0, tc.m, tc.scale)?;
        // LDL^T of S; pivots 0 and 1 are d0, d1 (l10 = 0).
        check_pivot(3, d0.re(), tc.scale)?;
        check_pivot(4, d1.re(), tc.scale)?;
        let i0 = d0.recip();
        let i1 = d1.recip();
        let (l20, l21, l30, l31) = (e20 * i0, e21 * i1, e30 * i0, e31 * i1);
        let d2 = s22 - l20 * e20 - l21 * e21;
        check_pivot(5, d2.re(), tc.scale)?;
        let i2 = d2.recip();
        let l32 = -(l30 * e20 + l31 * e21) * i2;
        let d3 = s33 - l30 * e30 - l31 * e31 - l32 * l32 * d2;
        check_pivot(6, d3.re(), tc.scale)?;
        let i3 = d3.recip();
        // L y = r, then L^T z = D^-1 y.
        let y2 = r[2] - l20 * r[0] - l21 * r[1];
        let y3 = r[3] - l30 * r[0] - l31 * r[1] - l32 * y2;
        let z3 = y3 * i3;
        let z2 = y2 * i2 - l32 * z3;
        let z1 = r[1] * i1 - l21 * z2 - l31 * z3;
        let z0 = r[0] * i0 - l20 * z2 - l30 * z3;
        let z = [z0, z1, z2, z3];
        // Back to the positions: ddxi_Q1 = (h_x - B z) / m.
        let mut out = [z0; 7];
        for i in 0..3 {
            let bz = b[0][i] * z0 + b[1][i] * z1 + b[2][i] * z2 + b[3][i] * z3;
            out[i] = (h1[i] - bz) * tc.inv_m;
        }
        out[3..].copy_from_slice(&z);
        Ok(out)
    }

    /// W^T I W (docs/model.md eq. (4.3)).
    #[inline(always)]
    pub(crate) fn attitude_mass<T: Scalar>(
        inertia: &[[f64; 3]; 3],
        a: &Attitude<T>,
    ) -> [[T; 3]; 3] {
        // I W, column by column.
        let zero = k::<T>(0.0);
        let mut iw = [[zero; 3]; 3];
        for c in 0..3 {
            let col = [a.w[0][c], a.w[1][c], a.w[2][c]];
            let v = mat_vec(inertia, &col);
            for r in 0..3 {
                iw[r][c] = v[r];
            }
        }
        let mut g = [[zero; 3]; 3];
        for r in 0..3 {
            for c in r..3 {
                let s = a.w[0][r] * iw[0][c] + a.w[1][r] * iw[1][c] + a.w[2][r] * iw[2][c];
                g[r][c] = s;
                g[c][r] = s;
            }
        }
        g
    }

    /// W^T (M - I (dW/dt) deta - Omega x I Omega) (docs/model.md eq. (5.4)).
    #[inline(always)]
    pub(crate) fn attitude_rhs<T: Scalar>(
        inertia: &[[f64; 3]; 3],
        a: &Attitude<T>,
        m: &V3<T>,
    ) -> [T; 3] {
        let i_om = mat_vec(inertia, &a.omega);
        let i_wd = mat_vec(inertia, &a.wdot_deta);
        let gyro = cross(&a.omega, &i_om);
        let net = [
            m[0] - i_wd[0] - gyro[0],
            m[1] - i_wd[1] - gyro[1],
            m[2] - i_wd[2] - gyro[2],
        ];
        mat_t_vec(&a.w, &net)
    }

    #[inline(always)]
    fn cables<T: Scalar>(&self, q: &[T; NQ]) -> (Cable<T>, Cable<T>) {
        (
            self.cable(1.0, q[ALPHA1], q[BETA1]),
            self.cable(-1.0, q[ALPHA2], q[BETA2]),
        )
    }

    #[inline(always)]
    fn attitudes<T: Scalar>(q: &[T; NQ], dq: &[T; NQ]) -> (Attitude<T>, Attitude<T>) {
        let pick = |v: &[T; NQ], idx: [usize; 3]| [v[idx[0]], v[idx[1]], v[idx[2]]];
        (
            attitude(pick(q, ATTITUDE1), pick(dq, ATTITUDE1)),
            attitude(pick(q, ATTITUDE2), pick(dq, ATTITUDE2)),
        )
    }

    /// The mass matrix G(q) (13x13, symmetric positive definite away from the singularities
    /// theta_i = +-90 deg and beta_i = +-90 deg). Block diagonal: the translation/cable block over
    /// (x1, y1, z1, alpha1, beta1, alpha2, beta2) and one W_i^T I_Qi W_i block per drone attitude.
    pub fn mass_matrix<T: Scalar>(&self, q: &[T; NQ]) -> [[T; NQ]; NQ] {
        let zero = k::<T>(0.0);
        let (c1, c2) = self.cables(q);
        let (a1, a2) = Self::attitudes(q, &[zero; NQ]);
        let gx = self.translation_mass(&c1, &c2);
        let ga1 = Self::attitude_mass(&self.params.inertia_q1, &a1);
        let ga2 = Self::attitude_mass(&self.params.inertia_q2, &a2);
        let mut g = [[zero; NQ]; NQ];
        for (r, &qr) in TRANSLATION_BLOCK.iter().enumerate() {
            for (c, &qc) in TRANSLATION_BLOCK.iter().enumerate() {
                g[qr][qc] = gx[r][c];
            }
        }
        for r in 0..3 {
            for c in 0..3 {
                g[ATTITUDE1[r]][ATTITUDE1[c]] = ga1[r][c];
                g[ATTITUDE2[r]][ATTITUDE2[c]] = ga2[r][c];
            }
        }
        g
    }

    /// Everything but the solve: the cable kinematics (the translation block of G is formed inside
    /// [`Model::translation_solve`]), the attitude blocks of G and the right-hand side g + g_w.
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    fn blocks<T: Scalar>(
        &self,
        q: &[T; NQ],
        dq: &[T; NQ],
        u: &[T; NU],
        w: &[T; NW],
    ) -> (Cable<T>, Cable<T>, [T; 7], [[[T; 3]; 3]; 2], [[T; 3]; 2]) {
        let (c1, c2) = self.cables(q);
        let (a1, a2) = Self::attitudes(q, dq);
        let vp1 = self.cable_vp(&c1, dq[ALPHA1], dq[BETA1]);
        let vp2 = self.cable_vp(&c2, dq[ALPHA2], dq[BETA2]);
        let f1 = [
            a1.thrust_dir[0] * u[0],
            a1.thrust_dir[1] * u[0],
            a1.thrust_dir[2] * u[0],
        ];
        let f2 = [
            a2.thrust_dir[0] * u[4],
            a2.thrust_dir[1] * u[4],
            a2.thrust_dir[2] * u[4],
        ];
        let hx = self.translation_rhs(&c1, &c2, &vp1, &vp2, &f1, &f2, w);
        let p = &self.params;
        let ga = [
            Self::attitude_mass(&p.inertia_q1, &a1),
            Self::attitude_mass(&p.inertia_q2, &a2),
        ];
        let ha = [
            Self::attitude_rhs(&p.inertia_q1, &a1, &[u[1], u[2], u[3]]),
            Self::attitude_rhs(&p.inertia_q2, &a2, &[u[5], u[6], u[7]]),
        ];
        (c1, c2, hx, ga, ha)
    }

    /// The forcing g(F, q, dq): generalized thrusts J_Qi^T R_i [0, 0, Fz_i] and moments W_i^T M_i,
    /// gravity -dU/dq and the velocity-product (Coriolis/centrifugal/gyroscopic) terms, so that
    /// G ddq = g + g_w.
    pub fn forcing<T: Scalar>(&self, q: &[T; NQ], dq: &[T; NQ], u: &[T; NU]) -> [T; NQ] {
        let zero = k::<T>(0.0);
        let (_, _, hx, _, ha) = self.blocks(q, dq, u, &[zero; NW]);
        scatter(&hx, &ha)
    }

    /// The disturbance forcing g_w(w) = (d xi_P / dq)^T w.
    pub fn disturbance_forcing<T: Scalar>(&self, q: &[T; NQ], w: &[T; NW]) -> [T; NQ] {
        let zero = k::<T>(0.0);
        let (c1, _) = self.cables(q);
        let l = self.params.l_r;
        let mut h = [zero; NQ];
        h[X1] = w[0];
        h[Y1] = w[1];
        h[Z1] = w[2];
        h[ALPHA1] = dot(&c1.ra, w) * (-l);
        h[BETA1] = dot(&c1.rb, w) * (-l);
        h
    }

    /// ddq = G^-1 (g + g_w) by an LDL^T factorization of each diagonal block of G (no allocation).
    pub fn accelerations<T: Scalar>(
        &self,
        q: &[T; NQ],
        dq: &[T; NQ],
        u: &[T; NU],
        w: &[T; NW],
    ) -> Result<[T; NQ], ModelError> {
        check_finite(q, dq, u, w)?;
        let (c1, c2, hx, ga, ha) = self.blocks(q, dq, u, w);
        let fail = |pivot: usize, value: f64| ModelError::MassMatrixNotPositiveDefinite {
            pivot,
            coordinate: COORD_NAMES[pivot],
            value,
        };
        let ddx = self
            .translation_solve(&c1, &c2, &hx)
            .map_err(|(j, v)| fail(TRANSLATION_BLOCK[j], v))?;
        let dd1 = ldl_solve(&ga[0], &ha[0], diag_scale(&ga[0]))
            .map_err(|(j, v)| fail(ATTITUDE1[j], v))?;
        let dd2 = ldl_solve(&ga[1], &ha[1], diag_scale(&ga[1]))
            .map_err(|(j, v)| fail(ATTITUDE2[j], v))?;
        Ok(scatter(&ddx, &[dd1, dd2]))
    }

    /// The state-space dynamics dx = f(x, u) + f_w(w), state order of [`crate::index::STATE_NAMES`].
    pub fn dynamics<T: Scalar>(
        &self,
        x: &[T; NX],
        u: &[T; NU],
        w: &[T; NW],
    ) -> Result<[T; NX], ModelError> {
        let (q, dq) = split_state(x);
        let ddq = self.accelerations(&q, &dq, u, w)?;
        Ok(join_state(&dq, &ddq))
    }

    /// Ground-frame positions of Drone 1, the payload and Drone 2.
    pub fn positions(&self, q: &[f64; NQ]) -> BodyPositions {
        let (c1, c2) = self.cables(q);
        let l = self.params.l_r;
        let d1 = [q[X1], q[Y1], q[Z1]];
        let p = [
            d1[0] - l * c1.rho[0],
            d1[1] - l * c1.rho[1],
            d1[2] - l * c1.rho[2],
        ];
        let d2 = [
            p[0] + l * c2.rho[0],
            p[1] + l * c2.rho[1],
            p[2] + l * c2.rho[2],
        ];
        BodyPositions {
            drone1: d1,
            payload: p,
            drone2: d2,
        }
    }

    /// Ground-frame velocities of Drone 1, the payload and Drone 2.
    pub fn velocities(&self, x: &[f64; NX]) -> BodyVelocities {
        let (q, dq) = split_state(x);
        let (c1, c2) = self.cables(&q);
        let l = self.params.l_r;
        let v1 = [dq[X1], dq[Y1], dq[Z1]];
        let mut vp = v1;
        let mut v2 = v1;
        for i in 0..3 {
            let r1 = c1.ra[i] * dq[ALPHA1] + c1.rb[i] * dq[BETA1];
            let r2 = c2.ra[i] * dq[ALPHA2] + c2.rb[i] * dq[BETA2];
            vp[i] -= l * r1;
            v2[i] = vp[i] + l * r2;
        }
        BodyVelocities {
            drone1: v1,
            payload: vp,
            drone2: v2,
        }
    }

    /// Cable tensions [T_1, T_2] (N, > 0 when taut) from the payload's equation of motion
    /// m_P a_P = T_1 rho1 + T_2 rho2 - m_P g e_z + w, solved in the least-squares sense over its three
    /// components (2x2 normal equations; exact when the model is consistent).
    pub fn cable_tensions(
        &self,
        x: &[f64; NX],
        u: &[f64; NU],
        w: &[f64; NW],
    ) -> Result<[f64; 2], ModelError> {
        let (q, dq) = split_state(x);
        let ddq = self.accelerations(&q, &dq, u, w)?;
        let (c1, c2) = self.cables(&q);
        let vp1 = self.cable_vp(&c1, dq[ALPHA1], dq[BETA1]);
        let p = &self.params;
        let l = p.l_r;
        // b = m_P a_P + m_P g e_z - w with a_P = J_P ddq + (dJ_P/dt) dq.
        let mut b = [0.0; 3];
        for i in 0..3 {
            let a_p = ddq[X1 + i] - l * (c1.ra[i] * ddq[ALPHA1] + c1.rb[i] * ddq[BETA1] + vp1[i]);
            b[i] = p.m_p * a_p - w[i];
        }
        b[2] += p.m_p * p.g;
        let c = dot(&c1.rho, &c2.rho);
        let det = 1.0 - c * c;
        if det.is_nan() || det <= 1e-12 {
            return Err(ModelError::CablesParallel { cosine: c });
        }
        let r1 = dot(&c1.rho, &b);
        let r2 = dot(&c2.rho, &b);
        Ok([(r1 - c * r2) / det, (r2 - c * r1) / det])
    }

    /// Kinetic and potential energy of the conventions, computed from body velocities and rates
    /// (not from G, so that it checks G).
    pub fn energy(&self, x: &[f64; NX]) -> Energy {
        let (q, dq) = split_state(x);
        let p = &self.params;
        let pos = self.positions(&q);
        let vel = self.velocities(x);
        let (a1, a2) = Self::attitudes(&q, &dq);
        let sq = |v: &[f64; 3]| v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
        let rot = |i: &[[f64; 3]; 3], om: &[f64; 3]| dot(om, &mat_vec(i, om));
        let kinetic = 0.5
            * (p.m_q1 * sq(&vel.drone1)
                + p.m_p * sq(&vel.payload)
                + p.m_q2 * sq(&vel.drone2)
                + rot(&p.inertia_q1, &a1.omega)
                + rot(&p.inertia_q2, &a2.omega));
        let potential =
            p.g * (p.m_q1 * pos.drone1[2] + p.m_p * pos.payload[2] + p.m_q2 * pos.drone2[2]);
        Energy { kinetic, potential }
    }
}

/// Largest |diagonal entry| (real part): the scale of the relative pivot test.
#[inline(always)]
fn diag_scale<T: Scalar, const N: usize>(a: &[[T; N]; N]) -> f64 {
    (0..N).fold(0.0_f64, |m, j| m.max(a[j][j].re().abs()))
}

/// Blocks back into q's order.
#[inline(always)]
fn scatter<T: Scalar>(x7: &[T; 7], att: &[[T; 3]; 2]) -> [T; NQ] {
    let mut out = [x7[0]; NQ];
    for (j, &qi) in TRANSLATION_BLOCK.iter().enumerate() {
        out[qi] = x7[j];
    }
    for j in 0..3 {
        out[ATTITUDE1[j]] = att[0][j];
        out[ATTITUDE2[j]] = att[1][j];
    }
    out
}

#[inline(always)]
fn check_finite<T: Scalar>(
    q: &[T; NQ],
    dq: &[T; NQ],
    u: &[T; NU],
    w: &[T; NW],
) -> Result<(), ModelError> {
    for i in 0..NQ {
        if !q[i].re().is_finite() {
            let index = crate::index::pos(i);
            return Err(ModelError::NonFiniteState {
                index,
                name: STATE_NAMES[index],
            });
        }
        if !dq[i].re().is_finite() {
            let index = crate::index::vel(i);
            return Err(ModelError::NonFiniteState {
                index,
                name: STATE_NAMES[index],
            });
        }
    }
    for i in 0..NU {
        if !u[i].re().is_finite() {
            return Err(ModelError::NonFiniteInput {
                index: i,
                name: INPUT_NAMES[i],
            });
        }
    }
    for i in 0..NW {
        if !w[i].re().is_finite() {
            return Err(ModelError::NonFiniteDisturbance {
                index: i,
                name: DISTURBANCE_NAMES[i],
            });
        }
    }
    Ok(())
}
