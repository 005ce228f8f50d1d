//! The DOB-based tracking controller of sections 4.1-4.3, sampled (module docs of
//! [`super`]).

// Index loops over joint vectors and row-major matrices read as the equations they implement.
#![allow(clippy::needless_range_loop)]

use super::tracking::{add_feedforward, tracking_feedforward, Tracking, Work};
use super::{check_dt, check_law, check_model, positive, same_len, Sample};
use crate::error::{Error, Result};
use crate::robot::model::Robot;

/// The continuous DOB's velocity gain `K = Mbar/tau` (Fig. 3, eq. 69).
fn continuous_gain(mbar: f64, tau: f64) -> f64 {
    mbar / tau
}

/// The DOB-based tracking controller of sections 4.1-4.3.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DobTracking {
    /// `Mbar` (diagonal), eq. (64).
    pub mbar: Vec<f64>,
    /// `tau` of eq. (67).
    pub tau: Vec<f64>,
    /// The tracking law, eq. (71) or (73).
    pub gains: Tracking,
    /// Estimated model for the feedforward of eq. (66); `None` is the Remark of section 4.4.
    pub model: Option<Robot>,
    /// Sampling time.
    pub dt: f64,
    /// DOB filter states `x_f`.
    pub x_f: Vec<f64>,
    /// Reference velocity `qd_r` (for the feedforward), stepped like `x_f`.
    pub qd_r: Vec<f64>,
    /// The last disturbance estimate `d_hat`.
    pub d_hat: Vec<f64>,
    /// `1 - e^(-dt/tau)` per joint.
    gain: Vec<f64>,
    /// The sampled velocity gain `c = Mbar (1 - e^(-dt/tau)) / dt` (module docs).
    pub kv: Vec<f64>,
    work: Work,
}

impl DobTracking {
    /// A controller with zero filter state (call [`DobTracking::reset`] before a run). The
    /// filter is stepped exactly (ZOH) for any `dt`; `dt` above `tau` is refused: the DOB then
    /// updates more slowly than it is meant to estimate. `dt <= tau` is necessary, not
    /// sufficient, for a stable sampled loop on a real robot: see [`super::fast_mode_gain`].
    pub fn new(
        mbar: Vec<f64>,
        tau: Vec<f64>,
        gains: Tracking,
        model: Option<Robot>,
        dt: f64,
    ) -> Result<Self> {
        let n = mbar.len();
        same_len(n, &[("tau", &tau)])?;
        check_law(&gains, n)?;
        positive("mbar", &mbar)?;
        positive("tau", &tau)?;
        check_dt(dt)?;
        gains.check_dt(dt)?;
        if let Some(i) = tau.iter().position(|t| dt > *t) {
            return Err(Error::InvalidValue(format!(
                "dt = {dt} exceeds the DOB filter's tau[{i}] = {}: the filter must be sampled at least once per time constant (dt <= tau)",
                tau[i]
            )));
        }
        check_model(model.as_ref(), n)?;
        // 1 - e^(-dt/tau) by expm1: accurate for small dt/tau
        let gain: Vec<f64> = tau.iter().map(|t| -(-dt / t).exp_m1()).collect();
        let kv = mbar.iter().zip(&gain).map(|(m, g)| m * g / dt).collect();
        Ok(Self {
            mbar,
            tau,
            gains,
            model,
            dt,
            x_f: vec![0.0; n],
            qd_r: vec![0.0; n],
            d_hat: vec![0.0; n],
            gain,
            kv,
            work: Work::new(n),
        })
    }

    /// Starts at rest relative to the measured velocity: `qd_r = qd0`, `x_f = c qd0`
    /// (no initial disturbance estimate: `d_hat(0) = 0`).
    pub fn reset(&mut self, qd0: &[f64]) {
        self.gains.reset();
        self.qd_r = qd0.to_vec();
        self.x_f = (0..qd0.len()).map(|i| self.kv[i] * qd0[i]).collect();
        self.d_hat = vec![0.0; qd0.len()];
    }

    /// The torque for the sample into `u`, then the state update over one `dt`.
    #[inline(always)]
    pub fn step_into(&mut self, s: Sample<'_>, u: &mut [f64]) -> Result<()> {
        let w = &mut self.work;
        let model = self.model.as_ref();
        tracking_feedforward(&mut self.gains, model, &self.mbar, &self.qd_r, s, w, u)?;
        let (q, qd) = (s.q, s.qd);
        for i in 0..q.len() {
            let d_hat = self.kv[i] * qd[i] - self.x_f[i];
            self.d_hat[i] = d_hat;
            u[i] += self.mbar[i] * w.u_a[i] - d_hat;
            self.x_f[i] += self.gain[i] * self.mbar[i] * w.u_a[i];
            self.qd_r[i] += self.dt * w.u_a[i];
        }
        Ok(())
    }

    /// `1 - e^(-dt/tau)` per joint: the sampled filter's step (`x_f += gain Mbar u_a`).
    pub(crate) fn filter_gain(&self) -> &[f64] {
        &self.gain
    }

    /// Continuous time's velocity gain `K = Mbar/tau` of joint `i` (the sampled one is `kv`).
    pub(crate) fn continuous_gain(&self, i: usize) -> f64 {
        continuous_gain(self.mbar[i], self.tau[i])
    }

    /// Continuous time: the state `z = (x_f, qd_r, the law's filters)`.
    pub(super) fn n_states(&self) -> usize {
        2 * self.mbar.len() + self.gains.n_states()
    }

    /// The continuous state at the start of a run: `x_f = K qd0` (`d_hat(0) = 0`), `qd_r = qd0`.
    pub(super) fn init(&self, qd0: &[f64], z: &mut [f64]) {
        let n = qd0.len();
        z.fill(0.0);
        for i in 0..n {
            z[i] = self.continuous_gain(i) * qd0[i];
            z[n + i] = qd0[i];
        }
    }

    /// Continuous time (Fig. 3 unsampled): `d_hat = K qd - x_f` with `K = Mbar/tau` and, from
    /// `tau x_f' = -x_f + K qd + u_dob`, `u_dob = Mbar u_a - d_hat`, the rate `x_f' = K u_a`;
    /// `qd_r' = u_a`. The torque into `u`, `z'` into `zdot`.
    pub(super) fn rate_into(
        &mut self,
        s: Sample<'_>,
        z: &[f64],
        u: &mut [f64],
        zdot: &mut [f64],
    ) -> Result<()> {
        let n = s.q.len();
        let (x_f, rest) = z.split_at(n);
        let (qd_r, law) = rest.split_at(n);
        let (dx_f, rest) = zdot.split_at_mut(n);
        let (dqd_r, dlaw) = rest.split_at_mut(n);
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
            let k = continuous_gain(self.mbar[i], self.tau[i]);
            let d_hat = k * s.qd[i] - x_f[i];
            self.d_hat[i] = d_hat;
            u[i] += self.mbar[i] * w.u_a[i] - d_hat;
            dx_f[i] = k * w.u_a[i];
            dqd_r[i] = w.u_a[i];
        }
        Ok(())
    }

    /// The applied torque differed from the computed one by `excess` (a torque limit): the
    /// filter state takes the plant's real input, `x_f += (1 - a) excess` (anti-windup).
    pub fn applied(&mut self, excess: &[f64]) {
        for i in 0..excess.len() {
            self.x_f[i] += self.gain[i] * excess[i];
        }
    }
}
