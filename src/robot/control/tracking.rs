//! The tracking laws of eqs. (71) and (73) and the model feedforward of eq. (66), shared by the
//! controllers of section 4.

// Index loops over joint vectors and row-major matrices read as the equations they implement.
#![allow(clippy::needless_range_loop)]

pub use super::linear_law::JointLaw;
use super::{positive, same_len, Sample};
use crate::error::{Error, Result};
use crate::robot::model::Robot;

/// The tracking law that makes `u_a = qdd_r`: eq. (71) or the general linear law of eq. (73).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Tracking {
    /// Eq. (71): damping `Z` and bandwidth `Lambda` (rad/s) per joint.
    Eq71 { zeta: Vec<f64>, lam: Vec<f64> },
    /// Eq. (73): one linear law per joint, its filters sampled every `dt`.
    Eq73 { joints: Vec<JointLaw>, dt: f64 },
}

impl Tracking {
    /// Eq. (71), validated (positive, finite, equal lengths).
    pub fn new(zeta: Vec<f64>, lam: Vec<f64>) -> Result<Self> {
        same_len(zeta.len(), &[("lam", &lam)])?;
        positive("zeta", &zeta)?;
        positive("lam", &lam)?;
        Ok(Self::Eq71 { zeta, lam })
    }

    /// Eq. (73) with `F_1`, `F_2` per joint (descending `[num, den]` pairs), sampled every
    /// `dt` ([`JointLaw`]).
    pub fn linear(f1: Vec<[Vec<f64>; 2]>, f2: Vec<[Vec<f64>; 2]>, dt: f64) -> Result<Self> {
        if f1.len() != f2.len() || f1.is_empty() {
            return Err(Error::Dimension(format!(
                "eq. (73): {} F1 and {} F2 (one each per joint, at least one joint)",
                f1.len(),
                f2.len()
            )));
        }
        super::check_dt(dt)?;
        let joints = f1
            .into_iter()
            .zip(f2)
            .enumerate()
            .map(|(i, (a, b))| JointLaw::new(a, b, dt, i))
            .collect::<Result<_>>()?;
        Ok(Self::Eq73 { joints, dt })
    }

    /// The same law through its constructor, filter states carried over (decoded values).
    pub fn revalidated(self) -> Result<Self> {
        match self {
            Self::Eq71 { zeta, lam } => Self::new(zeta, lam),
            Self::Eq73 { joints, dt } => {
                super::check_dt(dt)?;
                let joints = joints
                    .into_iter()
                    .enumerate()
                    .map(|(i, j)| j.revalidated(dt, i))
                    .collect::<Result<_>>()?;
                Ok(Self::Eq73 { joints, dt })
            }
        }
    }

    /// Number of joints.
    /// The law's gain on `e_dot` per joint: `u_a` holds `-g qd` (`2 zeta lam` of eq. 71, `-a1`
    /// of eq. 73's polynomial part `a0 e + a1 e_dot`).
    pub fn velocity_gain(&self) -> Vec<f64> {
        match self {
            Self::Eq71 { zeta, lam } => zeta.iter().zip(lam).map(|(z, l)| 2.0 * z * l).collect(),
            Self::Eq73 { joints, .. } => joints.iter().map(|j| -j.e_poly()[1]).collect(),
        }
    }

    pub fn n_joints(&self) -> usize {
        match self {
            Self::Eq71 { zeta, .. } => zeta.len(),
            Self::Eq73 { joints, .. } => joints.len(),
        }
    }

    /// The sampling time of eq. (73)'s filters; `None` for eq. (71), which has no state.
    pub fn dt(&self) -> Option<f64> {
        match self {
            Self::Eq71 { .. } => None,
            Self::Eq73 { dt, .. } => Some(*dt),
        }
    }

    /// A controller sampled every `dt` may use this law (its filters' `dt`).
    pub(super) fn check_dt(&self, dt: f64) -> Result<()> {
        match self.dt() {
            Some(t) if (t - dt).abs() > 1e-12 * dt => Err(Error::InvalidValue(format!(
                "the tracking law's filters are sampled at dt = {t}, the controller at dt = {dt}"
            ))),
            _ => Ok(()),
        }
    }

    /// The number of filter states of the law in continuous time.
    pub fn n_states(&self) -> usize {
        match self {
            Self::Eq71 { .. } => 0,
            Self::Eq73 { joints, .. } => joints.iter().map(JointLaw::n_states).sum(),
        }
    }

    /// Continuous time: `u_a` into `out` at the filter state `z` ([`n_states`](Self::n_states),
    /// joint by joint) and `z'` into `zdot`.
    #[inline]
    pub(super) fn rate_into(&self, s: Sample<'_>, z: &[f64], out: &mut [f64], zdot: &mut [f64]) {
        match self {
            Self::Eq71 { zeta, lam } => eq71(zeta, lam, s, out),
            Self::Eq73 { joints, .. } => {
                let (q, qd, (q_d, qd_d, qdd_d)) = (s.q, s.qd, s.desired);
                let mut at = 0;
                for (i, j) in joints.iter().enumerate() {
                    let k = j.n_states();
                    out[i] = j.derivative(
                        q[i] - q_d[i],
                        qd[i] - qd_d[i],
                        (q_d[i], qd_d[i], qdd_d[i]),
                        &z[at..at + k],
                        &mut zdot[at..at + k],
                    );
                    at += k;
                }
            }
        }
    }

    /// The sampled filters take the continuous state `z` (at the end of a continuous run).
    pub(super) fn load_state(&mut self, z: &[f64]) {
        if let Self::Eq73 { joints, .. } = self {
            let mut at = 0;
            for j in joints.iter_mut() {
                let k = j.n_states();
                j.load_state(&z[at..at + k]);
                at += k;
            }
        }
    }

    /// The filters' states to zero for a new run.
    pub fn reset(&mut self) {
        if let Self::Eq73 { joints, .. } = self {
            joints.iter_mut().for_each(JointLaw::reset);
        }
    }

    /// `u_a = qdd_r` into `out`: eq. (71) `qdd_d - 2 Z Lambda (qd - qd_d) - Lambda^2 (q - q_d)`
    /// or eq. (73), whose filters then take their step.
    #[inline(always)]
    pub(super) fn law_into(&mut self, s: Sample<'_>, out: &mut [f64]) {
        let (q, qd, (q_d, qd_d, qdd_d)) = (s.q, s.qd, s.desired);
        match self {
            Self::Eq71 { zeta, lam } => eq71(zeta, lam, s, out),
            Self::Eq73 { joints, .. } => {
                for i in 0..q.len() {
                    out[i] =
                        joints[i].step(q[i] - q_d[i], qd[i] - qd_d[i], (q_d[i], qd_d[i], qdd_d[i]));
                }
            }
        }
    }
}

/// Eq. (71), `qdd_d - 2 Z Lambda (qd - qd_d) - Lambda^2 (q - q_d)`, into `out`.
#[inline(always)]
fn eq71(zeta: &[f64], lam: &[f64], s: Sample<'_>, out: &mut [f64]) {
    let (q, qd, (q_d, qd_d, qdd_d)) = (s.q, s.qd, s.desired);
    for i in 0..q.len() {
        out[i] = qdd_d[i]
            - 2.0 * zeta[i] * lam[i] * (qd[i] - qd_d[i])
            - lam[i] * lam[i] * (q[i] - q_d[i]);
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
pub(super) fn add_feedforward(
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
    if let Robot::Chain(chain) = m {
        // Newton-Euler passes, not M and C (C's exact derivatives cost O(n^4))
        let t = chain.reference_torque(s.q, s.qd, qd_r, qdd_r)?;
        for i in 0..n {
            u[i] += t[i] - mbar[i] * qdd_r[i];
        }
        return Ok(());
    }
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
    gains: &mut Tracking,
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
