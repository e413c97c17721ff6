//! The plant interface of the closed loop: what a simulation asks of a model, implemented by the
//! closed-form two-drone [`Model`] and the N-drone [`Fleet`].
//!
//! The closed loop (`rollnash-scenarios`, module `fleet_sim`) is generic over [`Plant`] and
//! monomorphized for each model (static dispatch, no virtual call in the RK4 stages). Both models
//! use the same state order for two drones (q = [x1, y1, z1, phi1, theta1, psi1, alpha1, beta1,
//! alpha2, beta2, phi2, theta2, psi2], each coordinate followed by its rate; inputs
//! [Fz1, Mx1, My1, Mz1, Fz2, ...]), so a loop written over slices runs either; the closed form
//! costs about half the N-drone model's evaluation for N = 2 (docs/performance.md), which is why
//! the loop takes it whenever it applies ([`two_drone_params`]).
//!
//! What the interface does NOT cover: linearization (`rollnash-linearize` differentiates each
//! model's own `dynamics`, generic over dual numbers), and the closed form has no air drag
//! ([`Plant::set_air_drag`] returns [`ModelError::NoAirDrag`]): a wind run takes the N-drone model.

use crate::fleet::{Fleet, FleetError, FleetLayout, FleetParams, FleetWork};
use crate::integrate::{Rk4Scratch, rk4_slice};
use crate::model::Model;
use crate::{ModelError, NQ, NU, NW, NX, Params};

/// A plant model the closed loop integrates: state derivative, cable tensions and body positions
/// over slices in the layout of [`FleetLayout`] (n = 6 + 10 N states, 4 N inputs, 3 disturbance
/// components on the payload).
pub trait Plant: Clone + Send + Sync {
    /// Buffers of one evaluation, made once before a run ([`Plant::workspace`]); also carries
    /// the air drag set for the current period.
    type Workspace: Send;
    /// Why an evaluation failed.
    type Error: std::error::Error + Send + Sync + 'static;

    /// The layout of coordinates, states and inputs.
    fn layout(&self) -> FleetLayout;
    /// Fresh evaluation buffers (the only allocation a run's model needs).
    fn workspace(&self) -> Self::Workspace;
    /// The payload mass m_P (kg).
    fn payload_mass(&self) -> f64;
    /// Changes m_P in place, allocation-free; the state is unchanged.
    ///
    /// # Errors
    /// A mass that is not finite and > 0 (nothing is changed).
    fn set_payload_mass(&mut self, m_p: f64) -> Result<(), Self::Error>;
    /// `dx = f(x, u) + f_w(w)` into `dx`.
    ///
    /// # Errors
    /// A slice of the wrong length, a non-finite entry, a singular mass matrix.
    fn dynamics(
        &self,
        x: &[f64],
        u: &[f64],
        w: &[f64; NW],
        work: &mut Self::Workspace,
        dx: &mut [f64],
    ) -> Result<(), Self::Error>;
    /// The cable tensions T_1..T_N (N, > 0 taut) at (x, u, w) into `tensions`.
    ///
    /// # Errors
    /// As [`Plant::dynamics`]; tensions the model cannot determine (parallel cables).
    fn cable_tensions(
        &self,
        x: &[f64],
        u: &[f64],
        w: &[f64; NW],
        work: &mut Self::Workspace,
        tensions: &mut [f64],
    ) -> Result<(), Self::Error>;
    /// Ground-frame positions at coordinates `q`: Drone 1..N into `drones`; returns the payload's.
    ///
    /// # Errors
    /// A slice of the wrong length.
    fn positions(&self, q: &[f64], drones: &mut [[f64; 3]]) -> Result<[f64; 3], Self::Error>;
    /// Sets the air velocity `air` (m/s, ground frame) and the drag constants (0.5 rho C_d A, kg/m)
    /// of the payload and of each drone for every later evaluation with `work`.
    ///
    /// # Errors
    /// A non-finite value; [`ModelError::NoAirDrag`] for the closed-form two-drone model.
    fn set_air_drag(
        &self,
        work: &mut Self::Workspace,
        air: [f64; 3],
        k_payload: f64,
        k_drone: f64,
    ) -> Result<(), Self::Error>;
    /// The drag of the last evaluation with `work` (N, ground frame): the payload's, then Drone
    /// 1..N's; `None` without air drag.
    fn drag(work: &Self::Workspace) -> Option<&[[f64; 3]]>;

    /// Integrates `x` over one control period `dt` with `u` and `w` held: classical RK4 in
    /// `substeps` equal steps ([`rk4_slice`]; the closed form overrides it with the fixed-size
    /// [`crate::integrate::rk4`], the same arithmetic on stack arrays).
    ///
    /// # Errors
    /// The first failing evaluation's error (the state is then partly advanced).
    #[allow(clippy::too_many_arguments)]
    fn rk4(
        &self,
        x: &mut [f64],
        u: &[f64],
        w: &[f64; NW],
        dt: f64,
        substeps: usize,
        work: &mut Self::Workspace,
        scratch: &mut Rk4Scratch,
    ) -> Result<(), Self::Error> {
        rk4_slice(
            |s, dx| self.dynamics(s, u, w, work, dx),
            x,
            dt,
            substeps,
            scratch,
        )
    }
}

/// The two-drone parameters that give exactly `p`'s physics in closed form, or `None` when the
/// closed form cannot represent `p`: two drones at azimuths 0 and 180 deg (the regular formation
/// of [`FleetParams::regular`]) on cables of one length.
pub fn two_drone_params(p: &FleetParams) -> Option<Params> {
    let [d1, d2] = p.drones.as_slice() else {
        return None;
    };
    (d1.azimuth_deg == 0.0 && d2.azimuth_deg == 180.0 && d1.l_r == d2.l_r).then_some(Params {
        m_q1: d1.m_q,
        m_q2: d2.m_q,
        m_p: p.m_p,
        l_r: d1.l_r,
        inertia_q1: d1.inertia_q,
        inertia_q2: d2.inertia_q,
        g: p.g,
        f_s: p.f_s,
    })
}

/// `s` as a fixed-size array, or the length error naming `what`.
fn sized<'a, const N: usize>(s: &'a [f64], what: &'static str) -> Result<&'a [f64; N], ModelError> {
    s.try_into().map_err(|_| ModelError::Length {
        what,
        expected: N,
        found: s.len(),
    })
}

/// Checks that `s` has `n` entries.
fn check(what: &'static str, n: usize, found: usize) -> Result<(), ModelError> {
    if n == found {
        Ok(())
    } else {
        Err(ModelError::Length {
            what,
            expected: n,
            found,
        })
    }
}

impl Plant for Model {
    type Workspace = ();
    type Error = ModelError;

    fn layout(&self) -> FleetLayout {
        FleetLayout::new(2)
    }

    fn workspace(&self) -> Self::Workspace {}

    fn payload_mass(&self) -> f64 {
        self.params().m_p
    }

    fn set_payload_mass(&mut self, m_p: f64) -> Result<(), Self::Error> {
        Ok(Model::set_payload_mass(self, m_p)?)
    }

    fn dynamics(
        &self,
        x: &[f64],
        u: &[f64],
        w: &[f64; NW],
        _work: &mut (),
        dx: &mut [f64],
    ) -> Result<(), Self::Error> {
        check("state derivative", NX, dx.len())?;
        let out = Model::dynamics(self, sized::<NX>(x, "state")?, sized::<NU>(u, "input")?, w)?;
        dx.copy_from_slice(&out);
        Ok(())
    }

    fn cable_tensions(
        &self,
        x: &[f64],
        u: &[f64],
        w: &[f64; NW],
        _work: &mut (),
        tensions: &mut [f64],
    ) -> Result<(), Self::Error> {
        check("tensions", 2, tensions.len())?;
        let t = Model::cable_tensions(self, sized::<NX>(x, "state")?, sized::<NU>(u, "input")?, w)?;
        tensions.copy_from_slice(&t);
        Ok(())
    }

    fn positions(&self, q: &[f64], drones: &mut [[f64; 3]]) -> Result<[f64; 3], Self::Error> {
        check("drone positions", 2, drones.len())?;
        let b = Model::positions(self, sized::<NQ>(q, "coordinates")?);
        drones[0] = b.drone1;
        drones[1] = b.drone2;
        Ok(b.payload)
    }

    fn set_air_drag(
        &self,
        _work: &mut (),
        _air: [f64; 3],
        _k_payload: f64,
        _k_drone: f64,
    ) -> Result<(), Self::Error> {
        Err(ModelError::NoAirDrag)
    }

    fn drag(_work: &()) -> Option<&[[f64; 3]]> {
        None
    }

    fn rk4(
        &self,
        x: &mut [f64],
        u: &[f64],
        w: &[f64; NW],
        dt: f64,
        substeps: usize,
        _work: &mut (),
        _scratch: &mut Rk4Scratch,
    ) -> Result<(), Self::Error> {
        let u = sized::<NU>(u, "input")?;
        let next = crate::integrate::rk4(
            |s| Model::dynamics(self, s, u, w),
            sized::<NX>(x, "state")?,
            dt,
            substeps,
        )?;
        x.copy_from_slice(&next);
        Ok(())
    }
}

impl Plant for Fleet {
    type Workspace = FleetWork<f64>;
    type Error = FleetError;

    fn layout(&self) -> FleetLayout {
        Fleet::layout(self)
    }

    fn workspace(&self) -> Self::Workspace {
        Fleet::workspace(self)
    }

    fn payload_mass(&self) -> f64 {
        self.params().m_p
    }

    fn set_payload_mass(&mut self, m_p: f64) -> Result<(), Self::Error> {
        Fleet::set_payload_mass(self, m_p)
    }

    fn dynamics(
        &self,
        x: &[f64],
        u: &[f64],
        w: &[f64; NW],
        work: &mut Self::Workspace,
        dx: &mut [f64],
    ) -> Result<(), Self::Error> {
        Fleet::dynamics(self, x, u, w, work, dx)
    }

    fn cable_tensions(
        &self,
        x: &[f64],
        u: &[f64],
        w: &[f64; NW],
        work: &mut Self::Workspace,
        tensions: &mut [f64],
    ) -> Result<(), Self::Error> {
        self.cable_tensions_into(x, u, w, work, tensions)
    }

    fn positions(&self, q: &[f64], drones: &mut [[f64; 3]]) -> Result<[f64; 3], Self::Error> {
        self.positions_into(q, drones)
    }

    fn set_air_drag(
        &self,
        work: &mut Self::Workspace,
        air: [f64; 3],
        k_payload: f64,
        k_drone: f64,
    ) -> Result<(), Self::Error> {
        work.set_air_drag(air, k_payload, k_drone)
    }

    fn drag(work: &Self::Workspace) -> Option<&[[f64; 3]]> {
        work.drag()
    }
}
