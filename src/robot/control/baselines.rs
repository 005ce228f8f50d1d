//! Baselines without a DOB: computed torque with the tracking law of eq. (71), and PD.

// Index loops over joint vectors and row-major matrices read as the equations they implement.
#![allow(clippy::needless_range_loop)]

use super::tracking::{Tracking, Work};
use super::{check_model, same_len, Sample};
use crate::error::{check_finite, Error, Result};
use crate::robot::model::Robot;

/// Computed torque without a DOB: `u = M_hat u_a + C_hat qd + G_hat` with the tracking law of
/// eq. (71) or (73) as `u_a`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ComputedTorque {
    /// Tracking gains.
    pub gains: Tracking,
    /// The (estimated) model.
    pub model: Robot,
    work: Work,
}

impl ComputedTorque {
    /// A computed-torque controller for `model`.
    pub fn new(gains: Tracking, model: Robot) -> Result<Self> {
        let n = gains.n_joints();
        check_model(Some(&model), n)?;
        Ok(Self {
            gains,
            model,
            work: Work::new(n),
        })
    }

    /// The torque for one sample into `u`.
    #[inline]
    pub fn step_into(&mut self, s: Sample<'_>, u: &mut [f64]) -> Result<()> {
        self.gains.law_into(s, &mut self.work.u_a);
        self.torque(s, u)
    }

    /// Continuous time: the state is the law's filters.
    pub(super) fn n_states(&self) -> usize {
        self.gains.n_states()
    }

    /// The torque at the law's filter state `z` into `u`, `z'` into `zdot`.
    pub(super) fn rate_into(
        &mut self,
        s: Sample<'_>,
        z: &[f64],
        u: &mut [f64],
        zdot: &mut [f64],
    ) -> Result<()> {
        self.gains.rate_into(s, z, &mut self.work.u_a, zdot);
        self.torque(s, u)
    }

    /// `u = M_hat u_a + C_hat qd + G_hat` for the `u_a` in the scratch.
    #[inline]
    fn torque(&mut self, s: Sample<'_>, u: &mut [f64]) -> Result<()> {
        let (q, qd, n) = (s.q, s.qd, s.q.len());
        let w = &mut self.work;
        if let Robot::Chain(chain) = &self.model {
            u.copy_from_slice(&chain.reference_torque(q, qd, qd, &w.u_a)?);
            return Ok(());
        }
        let t = &mut w.mcg;
        self.model.mcg_into(q, qd, &mut t.m, &mut t.c, &mut t.g)?;
        for i in 0..n {
            let mut acc = t.g[i];
            for j in 0..n {
                acc += t.m[n * i + j] * w.u_a[j] + t.c[n * i + j] * qd[j];
            }
            u[i] = acc;
        }
        Ok(())
    }
}

/// Independent-joint PD: `u = K_p (q_d - q) + K_d (qd_d - qd)`, plus `G_hat(q)` with a model.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Pd {
    /// Proportional gains.
    pub kp: Vec<f64>,
    /// Derivative gains.
    pub kd: Vec<f64>,
    /// Model for gravity compensation.
    pub model: Option<Robot>,
}

impl Pd {
    /// Validated gains (finite, >= 0; a model with as many joints).
    pub fn new(kp: Vec<f64>, kd: Vec<f64>, model: Option<Robot>) -> Result<Self> {
        let n = kp.len();
        same_len(n, &[("kd", &kd)])?;
        for (name, v) in [("kp", &kp), ("kd", &kd)] {
            check_finite(name, v)?;
            if let Some(i) = v.iter().position(|x| *x < 0.0) {
                return Err(Error::InvalidValue(format!(
                    "{name}[{i}] must be >= 0, got {}",
                    v[i]
                )));
            }
        }
        check_model(model.as_ref(), n)?;
        Ok(Self { kp, kd, model })
    }

    /// The torque for one sample into `u`.
    #[inline]
    pub fn step_into(&self, s: Sample<'_>, u: &mut [f64]) -> Result<()> {
        let (q, qd, (q_d, qd_d, _)) = (s.q, s.qd, s.desired);
        match &self.model {
            Some(m) => u.copy_from_slice(&m.gravity(q)?),
            None => u.fill(0.0),
        }
        for i in 0..q.len() {
            u[i] += self.kp[i] * (q_d[i] - q[i]) + self.kd[i] * (qd_d[i] - qd[i]);
        }
        Ok(())
    }
}
