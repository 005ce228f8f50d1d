//! The tracking law of eq. (71) and the model feedforward of eq. (66), shared by the
//! controllers of section 4.

// Index loops over joint vectors and row-major matrices read as the equations they implement.
#![allow(clippy::needless_range_loop)]

use super::{positive, same_len, Sample};
use crate::error::Result;
use crate::robot::model::Robot;

/// Gains of the tracking law of eq. (71): damping `Z` and bandwidth `Lambda` per joint.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Tracking {
    /// `Z` of eq. (71).
    pub zeta: Vec<f64>,
    /// `Lambda` of eq. (71), rad/s.
    pub lam: Vec<f64>,
}

impl Tracking {
    /// Validated gains (positive, finite, equal lengths).
    pub fn new(zeta: Vec<f64>, lam: Vec<f64>) -> Result<Self> {
        same_len(zeta.len(), &[("lam", &lam)])?;
        positive("zeta", &zeta)?;
        positive("lam", &lam)?;
        Ok(Self { zeta, lam })
    }

    /// `qdd_d - 2 Z Lambda (qd - qd_d) - Lambda^2 (q - q_d)` (eq. 71) into `out`.
    #[inline(always)]
    pub(super) fn law_into(&self, s: Sample<'_>, out: &mut [f64]) {
        let (q, qd, (q_d, qd_d, qdd_d)) = (s.q, s.qd, s.desired);
        for i in 0..q.len() {
            out[i] = qdd_d[i]
                - 2.0 * self.zeta[i] * self.lam[i] * (qd[i] - qd_d[i])
                - self.lam[i] * self.lam[i] * (q[i] - q_d[i]);
        }
    }
}

/// Scratch for the model's `M`, `C` (row-major) and `G`, allocated once.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Mcg {
    pub(super) m: Vec<f64>,
    pub(super) c: Vec<f64>,
    pub(super) g: Vec<f64>,
}

/// Scratch of one controller step: `u_a` and the model terms.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Work {
    pub(super) u_a: Vec<f64>,
    pub(super) mcg: Mcg,
}

impl Work {
    pub(super) fn new(n: usize) -> Self {
        Self {
            u_a: vec![0.0; n],
            mcg: Mcg {
                m: vec![0.0; n * n],
                c: vec![0.0; n * n],
                g: vec![0.0; n],
            },
        }
    }
}

/// `u += (M_hat - Mbar) qdd_r + C_hat qd_r + G_hat` (eq. 66); nothing without a model.
#[inline]
fn add_feedforward(
    model: Option<&Robot>,
    mbar: &[f64],
    s: Sample<'_>,
    qd_r: &[f64],
    qdd_r: &[f64],
    w: &mut Mcg,
    u: &mut [f64],
) -> Result<()> {
    let Some(m) = model else { return Ok(()) };
    let n = s.q.len();
    m.mcg_into(s.q, s.qd, &mut w.m, &mut w.c, &mut w.g)?;
    for i in 0..n {
        let mut acc = w.g[i] - mbar[i] * qdd_r[i];
        for j in 0..n {
            acc += w.m[n * i + j] * qdd_r[j] + w.c[n * i + j] * qd_r[j];
        }
        u[i] += acc;
    }
    Ok(())
}

/// What the DOB and the passivity controller share: `u_a = qdd_r` of eq. (71) into `w.u_a`,
/// and `u` = the feedforward of eq. (66) (zero without a model).
#[inline(always)]
pub(super) fn tracking_feedforward(
    gains: &Tracking,
    model: Option<&Robot>,
    mbar: &[f64],
    qd_r: &[f64],
    s: Sample<'_>,
    w: &mut Work,
    u: &mut [f64],
) -> Result<()> {
    gains.law_into(s, &mut w.u_a);
    u.fill(0.0);
    add_feedforward(model, mbar, s, qd_r, &w.u_a, &mut w.mcg, u)
}
