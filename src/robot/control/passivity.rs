//! The passivity-based controller of eq. (70) and its equivalence with the DOB controller
//! (section 4.4).

// Index loops over joint vectors and row-major matrices read as the equations they implement.
#![allow(clippy::needless_range_loop)]

use super::dob::DobTracking;
use super::tracking::{add_feedforward, tracking_feedforward, Tracking, Work};
use super::{check_dt, check_law, check_model, positive, same_len, Sample};
use crate::error::Result;
use crate::robot::model::Robot;

/// The passivity-based controller of eq. (70).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Passivity {
    /// `K_v` (diagonal).
    pub kv: Vec<f64>,
    /// The tracking law, eq. (71) or (73).
    pub gains: Tracking,
    /// Estimated model (`M_hat`, `C_hat`, `G_hat`); `None` uses `M_hat = mbar`, no C, G.
    pub model: Option<Robot>,
    /// `M_hat` used without a model (diagonal).
    pub mbar: Vec<f64>,
    /// Sampling time: `qd_r[k+1] = qd_r[k] + dt u_a[k]`.
    pub dt: f64,
    /// Reference velocity `qd_r`.
    pub qd_r: Vec<f64>,
    work: Work,
}

impl Passivity {
    /// Eq. (70) with the integrator step `dt` (forward Euler of `qd_r' = qdd_r`).
    pub fn new(
        kv: Vec<f64>,
        gains: Tracking,
        model: Option<Robot>,
        mbar: Vec<f64>,
        dt: f64,
    ) -> Result<Self> {
        let n = kv.len();
        same_len(n, &[("mbar", &mbar)])?;
        check_law(&gains, n)?;
        positive("Kv", &kv)?;
        positive("mbar", &mbar)?;
        check_dt(dt)?;
        gains.check_dt(dt)?;
        check_model(model.as_ref(), n)?;
        Ok(Self {
            kv,
            gains,
            model,
            mbar,
            dt,
            qd_r: vec![0.0; n],
            work: Work::new(n),
        })
    }

    /// Starts with `qd_r = qd0`.
    pub fn reset(&mut self, qd0: &[f64]) {
        self.gains.reset();
        self.qd_r = qd0.to_vec();
    }

    /// The torque for one sample into `u`, then the integrator update.
    #[inline]
    pub fn step_into(&mut self, s: Sample<'_>, u: &mut [f64]) -> Result<()> {
        let w = &mut self.work;
        let model = self.model.as_ref();
        tracking_feedforward(&mut self.gains, model, &self.mbar, &self.qd_r, s, w, u)?;
        let (q, qd) = (s.q, s.qd);
        let qdd_r = &w.u_a;
        for i in 0..q.len() {
            u[i] += self.mbar[i] * qdd_r[i] - self.kv[i] * (qd[i] - self.qd_r[i]);
            self.qd_r[i] += self.dt * qdd_r[i];
        }
        Ok(())
    }
}

impl Passivity {
    /// Continuous time: the state `z = (qd_r, the law's filters)`.
    pub(super) fn n_states(&self) -> usize {
        self.kv.len() + self.gains.n_states()
    }

    /// The continuous state at the start of a run: `qd_r = qd0`.
    pub(super) fn init(&self, qd0: &[f64], z: &mut [f64]) {
        z.fill(0.0);
        z[..qd0.len()].copy_from_slice(qd0);
    }

    /// Eq. (70) in continuous time, `qd_r' = u_a`: the torque into `u`, `z'` into `zdot`.
    pub(super) fn rate_into(
        &mut self,
        s: Sample<'_>,
        z: &[f64],
        u: &mut [f64],
        zdot: &mut [f64],
    ) -> Result<()> {
        let n = s.q.len();
        let (qd_r, law) = z.split_at(n);
        let (dqd_r, dlaw) = zdot.split_at_mut(n);
        let w = &mut self.work;
        self.gains.rate_into(s, law, &mut w.u_a, dlaw);
        u.fill(0.0);
        add_feedforward(
            self.model.as_ref(),
            &self.mbar,
            s,
            qd_r,
            &w.u_a,
            &mut w.mcg,
            u,
        )?;
        for i in 0..n {
            u[i] += self.mbar[i] * w.u_a[i] - self.kv[i] * (s.qd[i] - qd_r[i]);
        }
        dqd_r.copy_from_slice(&w.u_a);
        Ok(())
    }
}

/// The passivity controller equal to `dob` (section 4.4, sampled): `K_v = c`, the DOB's
/// sampled velocity gain (`Mbar/tau` of eq. 69 as `dt -> 0`), forward-Euler `qd_r`, and
/// `qd_r = x_f / c` so that the two give the same torques from the current state on.
pub fn equivalent_passivity(dob: &DobTracking) -> Passivity {
    let n = dob.mbar.len();
    Passivity {
        kv: dob.kv.clone(),
        gains: dob.gains.clone(),
        model: dob.model.clone(),
        mbar: dob.mbar.clone(),
        dt: dob.dt,
        qd_r: (0..n).map(|i| dob.x_f[i] / dob.kv[i]).collect(),
        work: Work::new(n),
    }
}
