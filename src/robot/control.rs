//! The tracking controllers of section 4 for any robot ([`Robot`]), sampled every `dt`, and
//! the closed-loop simulation with the torque held over each step.
//!
//! DOB tracking controller (sections 4.1-4.3): per joint the DOB of Fig. 7 with
//! `P_n = 1/(Mbar s)` and `Q = 1/(tau s + 1)` (eq. 67) on the measured velocity, the
//! feedforward `u_hat_d = (M_hat - Mbar) qdd_r + C_hat qd_r + G_hat` (eq. 66, or none) and the
//! tracking law `u_a = qdd_r = qdd_d - 2 Z Lambda e_dot - Lambda^2 e` (eq. 71). In continuous
//! time the DOB is `d_hat = K v - x_f`, `tau x_f' = -x_f + K v + u_dob` with `K = Mbar/tau`,
//! `u_dob = Mbar u_a - d_hat`, so that `d_hat = (Mbar s v - u_dob)/(tau s + 1)` (Fig. 3).
//!
//! Sampled, the DOB is designed on the zero-order-hold sampled nominal plant
//! `P_n(z) = dt / (Mbar (z - 1))` (exact for the held torque) with
//! `Q(z) = (1 - a)/(z - a)`, `a = e^(-dt/tau)` (the ZOH image of eq. 67):
//! `d_hat = Q(z) (P_n(z)^-1 v - u_dob)` is `d_hat[k] = c v[k] - x_f[k]`,
//! `x_f[k+1] = x_f[k] + (1 - a) Mbar u_a[k]` with the velocity gain
//! `c = Mbar (1 - a) / dt` (`-> Mbar/tau` as `dt -> 0`). With `K = Mbar/tau` instead, the
//! estimate on the nominal plant is biased by about `(dt / 2 tau) Mbar u_a`; with `c` it is zero.
//!
//! Passivity-based controller (eq. 70): `u = M_hat qdd_r + C_hat qd_r + G_hat - K_v (qd - qd_r)`
//! with `qd_r' = qdd_r`. Substituting `u_dob` into the DOB state gives `x_f = K_v qd_r` with
//! `K_v = Mbar/tau` (eq. 69) and identical torques (section 4.4). Sampled, `x_f = c qd_r`
//! holds exactly when the passivity controller uses `K_v = c` and the forward-Euler step
//! `qd_r[k+1] = qd_r[k] + dt u_a[k]`: [`equivalent_passivity`] builds that controller.
//!
//! With a torque limit the DOB is told the applied torque ([`Controller::applied`]): its state
//! then sees the plant's real input and does not wind up (the passivity equivalence holds only
//! while the limit is inactive).
//!
//! Baselines: computed torque `u = M_hat (qdd_d - 2 Z Lambda e_dot - Lambda^2 e) + C_hat qd +
//! G_hat` (the same tracking law, no DOB), and PD `u = -K_p e - K_d e_dot (+ G_hat)`.

// Index loops over joint vectors and row-major matrices read as the equations they implement.
#![allow(clippy::needless_range_loop)]

use std::mem::MaybeUninit;

use crate::error::{check_finite, Error, Result};
use crate::robot::integrate::{JointVec, Stages};
use crate::robot::model::Robot;
use crate::robot::trajectory::{Desired, Trajectory};

pub use crate::robot::integrate::Integrator;

fn positive(name: &str, v: &[f64]) -> Result<()> {
    check_finite(name, v)?;
    if let Some(i) = v.iter().position(|x| *x <= 0.0) {
        return Err(Error::InvalidValue(format!(
            "{name}[{i}] must be > 0, got {}",
            v[i]
        )));
    }
    Ok(())
}

fn same_len(n: usize, items: &[(&str, &[f64])]) -> Result<()> {
    for (name, v) in items {
        if v.len() != n {
            return Err(Error::Dimension(format!(
                "{name} has {} entries, expected {n} (one per joint)",
                v.len()
            )));
        }
    }
    Ok(())
}

/// `(q_d, qd_d, qdd_d)` borrowed.
pub type DesiredRef<'a> = (&'a [f64], &'a [f64], &'a [f64]);

fn as_ref(d: &Desired) -> DesiredRef<'_> {
    (&d.0, &d.1, &d.2)
}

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
    fn law_into(&self, q: &[f64], qd: &[f64], (q_d, qd_d, qdd_d): DesiredRef<'_>, out: &mut [f64]) {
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
    m: Vec<f64>,
    c: Vec<f64>,
    g: Vec<f64>,
}

/// Scratch of one controller step: `u_a` and the model terms.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Work {
    u_a: Vec<f64>,
    mcg: Mcg,
}

impl Work {
    fn new(n: usize) -> Self {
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
#[allow(clippy::too_many_arguments)]
#[inline]
fn add_feedforward(
    model: Option<&Robot>,
    mbar: &[f64],
    q: &[f64],
    qd: &[f64],
    qd_r: &[f64],
    qdd_r: &[f64],
    w: &mut Mcg,
    u: &mut [f64],
) -> Result<()> {
    let Some(m) = model else { return Ok(()) };
    let n = q.len();
    m.mcg_into(q, qd, &mut w.m, &mut w.c, &mut w.g)?;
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
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn tracking_feedforward(
    gains: &Tracking,
    model: Option<&Robot>,
    mbar: &[f64],
    qd_r: &[f64],
    q: &[f64],
    qd: &[f64],
    desired: DesiredRef<'_>,
    w: &mut Work,
    u: &mut [f64],
) -> Result<()> {
    gains.law_into(q, qd, desired, &mut w.u_a);
    u.fill(0.0);
    add_feedforward(model, mbar, q, qd, qd_r, &w.u_a, &mut w.mcg, u)
}

/// A controller's model must have its joint count.
fn check_model(model: Option<&Robot>, n: usize) -> Result<()> {
    match model {
        Some(m) if m.n_joints() != n => Err(Error::Dimension(format!(
            "the model has {} joints, the gains {n}",
            m.n_joints()
        ))),
        _ => Ok(()),
    }
}

fn check_dt(dt: f64) -> Result<()> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Error::InvalidValue(format!(
            "dt must be finite and > 0, got {dt}"
        )));
    }
    Ok(())
}

/// The DOB-based tracking controller of sections 4.1-4.3.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DobTracking {
    /// `Mbar` (diagonal), eq. (64).
    pub mbar: Vec<f64>,
    /// `tau` of eq. (67).
    pub tau: Vec<f64>,
    /// Tracking gains of eq. (71).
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
    /// sufficient, for a stable sampled loop on a real robot: see [`fast_mode_gain`].
    pub fn new(
        mbar: Vec<f64>,
        tau: Vec<f64>,
        gains: Tracking,
        model: Option<Robot>,
        dt: f64,
    ) -> Result<Self> {
        let n = mbar.len();
        same_len(n, &[("tau", &tau), ("zeta", &gains.zeta)])?;
        positive("mbar", &mbar)?;
        positive("tau", &tau)?;
        check_dt(dt)?;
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
        self.qd_r = qd0.to_vec();
        self.x_f = (0..qd0.len()).map(|i| self.kv[i] * qd0[i]).collect();
        self.d_hat = vec![0.0; qd0.len()];
    }

    /// The torque for the sample into `u`, then the state update over one `dt`.
    #[inline]
    pub fn step_into(
        &mut self,
        q: &[f64],
        qd: &[f64],
        desired: DesiredRef<'_>,
        u: &mut [f64],
    ) -> Result<()> {
        let w = &mut self.work;
        let model = self.model.as_ref();
        tracking_feedforward(
            &self.gains,
            model,
            &self.mbar,
            &self.qd_r,
            q,
            qd,
            desired,
            w,
            u,
        )?;
        for i in 0..q.len() {
            let d_hat = self.kv[i] * qd[i] - self.x_f[i];
            self.d_hat[i] = d_hat;
            u[i] += self.mbar[i] * w.u_a[i] - d_hat;
            self.x_f[i] += self.gain[i] * self.mbar[i] * w.u_a[i];
            self.qd_r[i] += self.dt * w.u_a[i];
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

/// The passivity-based controller of eq. (70).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Passivity {
    /// `K_v` (diagonal).
    pub kv: Vec<f64>,
    /// Tracking gains of eq. (71).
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
        same_len(n, &[("mbar", &mbar), ("zeta", &gains.zeta)])?;
        positive("Kv", &kv)?;
        positive("mbar", &mbar)?;
        check_dt(dt)?;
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
        self.qd_r = qd0.to_vec();
    }

    /// The torque for one sample into `u`, then the integrator update.
    #[inline]
    pub fn step_into(
        &mut self,
        q: &[f64],
        qd: &[f64],
        desired: DesiredRef<'_>,
        u: &mut [f64],
    ) -> Result<()> {
        let w = &mut self.work;
        let model = self.model.as_ref();
        tracking_feedforward(
            &self.gains,
            model,
            &self.mbar,
            &self.qd_r,
            q,
            qd,
            desired,
            w,
            u,
        )?;
        let qdd_r = &w.u_a;
        for i in 0..q.len() {
            u[i] += self.mbar[i] * qdd_r[i] - self.kv[i] * (qd[i] - self.qd_r[i]);
            self.qd_r[i] += self.dt * qdd_r[i];
        }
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

/// The sampled velocity feedback's fast mode on `robot` at `q`: `mu = lambda_max(M(q)^-1 D)`
/// with `D = dt K` for the per-joint velocity gains `K` (the DOB's `c = Mbar (1 - e^(-dt/tau))
/// / dt`, or eq. 70's `K_v`). The loop is stable only for `mu < 2`.
///
/// Derivation: over one sample the held torque contains `-K qd[k]` (the DOB's `-d_hat =
/// -c qd + x_f`, eq. 70's `-K_v (qd - qd_r)`), so with the other terms frozen
/// `qd[k+1] = (I - dt M^-1 K) qd[k] + ...`. `M^-1 D` is similar to the symmetric
/// `D^1/2 M^-1 D^1/2`: its eigenvalues `mu_i` are real and positive, and `1 - mu_i` lie in the
/// unit circle iff `mu_max < 2`. With `M = Mbar` (decoupled, exact) `mu = 1 - e^(-dt/tau) < 1`
/// for any `dt`; coupling and `Mbar` above `M`'s diagonal raise it (the two-link arm of the
/// tests with `Mbar = (0.5, 0.1)`, `tau = 2 ms`, `dt = 1 ms` reaches 2.4 and chatters). This
/// is frozen-`q` analysis: keep a margin (the same arm is clean at `mu <= 1.75`).
pub fn fast_mode_gain(robot: &Robot, q: &[f64], k: &[f64], dt: f64) -> Result<f64> {
    robot.check("q", q)?;
    if k.len() != q.len() {
        return Err(Error::Dimension(format!(
            "{} velocity gains for a robot of {} joints",
            k.len(),
            q.len()
        )));
    }
    let chol = robot.mass_matrix(q)?.cholesky().ok_or_else(|| {
        Error::Numerical("the mass matrix is not positive definite at this q".into())
    })?;
    let m_inv = chol.inverse();
    let d: Vec<f64> = k.iter().map(|ki| (ki * dt).sqrt()).collect();
    let sym = nalgebra::DMatrix::from_fn(q.len(), q.len(), |i, j| d[i] * m_inv[(i, j)] * d[j]);
    Ok(sym.symmetric_eigenvalues().max())
}

impl Controller {
    /// [`fast_mode_gain`] of the controller's sampled velocity feedback on `robot` at `q`:
    /// `None` for controllers without one (computed torque, PD).
    pub fn fast_mode_gain(&self, robot: &Robot, q: &[f64]) -> Result<Option<f64>> {
        let (k, dt) = match self {
            Controller::Dob(c) => (&c.kv, c.dt),
            Controller::Passivity(c) => (&c.kv, c.dt),
            Controller::ComputedTorque(_) | Controller::Pd(_) => return Ok(None),
        };
        if robot.n_joints() != k.len() {
            return Err(Error::Dimension(format!(
                "the robot has {} joints, the controller {}",
                robot.n_joints(),
                k.len()
            )));
        }
        fast_mode_gain(robot, q, k, dt).map(Some)
    }
}

/// Computed torque without a DOB: `u = M_hat u_a + C_hat qd + G_hat` with the tracking law of
/// eq. (71) as `u_a`.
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
        let n = gains.zeta.len();
        check_model(Some(&model), n)?;
        Ok(Self {
            gains,
            model,
            work: Work::new(n),
        })
    }

    /// The torque for one sample into `u`.
    #[inline]
    pub fn step_into(
        &mut self,
        q: &[f64],
        qd: &[f64],
        desired: DesiredRef<'_>,
        u: &mut [f64],
    ) -> Result<()> {
        let n = q.len();
        let w = &mut self.work;
        self.gains.law_into(q, qd, desired, &mut w.u_a);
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
    pub fn step_into(
        &self,
        q: &[f64],
        qd: &[f64],
        (q_d, qd_d, _): DesiredRef<'_>,
        u: &mut [f64],
    ) -> Result<()> {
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

/// Any of the controllers, with the interface `reset(q0, qd0)`, `step(q, qd, desired)`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Controller {
    /// Sections 4.1-4.3.
    Dob(DobTracking),
    /// Eq. (70).
    Passivity(Passivity),
    /// Computed torque, no DOB.
    ComputedTorque(ComputedTorque),
    /// PD.
    Pd(Pd),
}

impl Controller {
    /// The same controller rebuilt through its validating constructor (every invariant
    /// checked, derived quantities recomputed), with its state (filter states, `qd_r`,
    /// `d_hat`) carried over after a length and finiteness check: for values that did not
    /// come from a constructor (decoded from a pickle). A failed check names the field.
    pub fn revalidated(self) -> Result<Self> {
        let state = |name: &str, v: Vec<f64>, n: usize| -> Result<Vec<f64>> {
            if v.len() != n {
                return Err(Error::Dimension(format!(
                    "controller state: {name} has {} entries, expected {n}",
                    v.len()
                )));
            }
            check_finite(name, &v)?;
            Ok(v)
        };
        let gains = |g: Tracking| Tracking::new(g.zeta, g.lam);
        let model = |m: Option<Robot>| m.map(Robot::revalidated).transpose();
        Ok(match self {
            Controller::Dob(c) => {
                let n = c.mbar.len();
                let mut fresh =
                    DobTracking::new(c.mbar, c.tau, gains(c.gains)?, model(c.model)?, c.dt)?;
                fresh.x_f = state("x_f", c.x_f, n)?;
                fresh.qd_r = state("qd_r", c.qd_r, n)?;
                fresh.d_hat = state("d_hat", c.d_hat, n)?;
                Controller::Dob(fresh)
            }
            Controller::Passivity(c) => {
                let n = c.kv.len();
                let mut fresh =
                    Passivity::new(c.kv, gains(c.gains)?, model(c.model)?, c.mbar, c.dt)?;
                fresh.qd_r = state("qd_r", c.qd_r, n)?;
                Controller::Passivity(fresh)
            }
            Controller::ComputedTorque(c) => Controller::ComputedTorque(ComputedTorque::new(
                gains(c.gains)?,
                c.model.revalidated()?,
            )?),
            Controller::Pd(c) => Controller::Pd(Pd::new(c.kp, c.kd, model(c.model)?)?),
        })
    }

    /// Number of joints the controller is built for.
    pub fn n_joints(&self) -> usize {
        match self {
            Controller::Dob(c) => c.mbar.len(),
            Controller::Passivity(c) => c.kv.len(),
            Controller::ComputedTorque(c) => c.gains.zeta.len(),
            Controller::Pd(c) => c.kp.len(),
        }
    }

    /// Resets the controller state for a run starting at `(q0, qd0)`.
    pub fn reset(&mut self, _q0: &[f64], qd0: &[f64]) {
        match self {
            Controller::Dob(c) => c.reset(qd0),
            Controller::Passivity(c) => c.reset(qd0),
            Controller::ComputedTorque(_) | Controller::Pd(_) => {}
        }
    }

    /// The torque for one sample into `u` (and the controller's state update).
    #[inline]
    pub fn step_into(
        &mut self,
        q: &[f64],
        qd: &[f64],
        desired: DesiredRef<'_>,
        u: &mut [f64],
    ) -> Result<()> {
        match self {
            Controller::Dob(c) => c.step_into(q, qd, desired, u),
            Controller::Passivity(c) => c.step_into(q, qd, desired, u),
            Controller::ComputedTorque(c) => c.step_into(q, qd, desired, u),
            Controller::Pd(c) => c.step_into(q, qd, desired, u),
        }
    }

    /// The torque for one sample (and the controller's state update).
    pub fn step(&mut self, q: &[f64], qd: &[f64], desired: &Desired) -> Result<Vec<f64>> {
        let mut u = vec![0.0; q.len()];
        self.step_into(q, qd, as_ref(desired), &mut u)?;
        Ok(u)
    }

    /// Tells the controller the torque actually applied (after a limit): the DOB's anti-windup.
    pub fn applied(&mut self, computed: &[f64], applied: &[f64], scratch: &mut [f64]) {
        if let Controller::Dob(c) = self {
            for i in 0..computed.len() {
                scratch[i] = applied[i] - computed[i];
            }
            c.applied(scratch);
        }
    }

    /// The sampling time a controller with internal state was built for.
    pub fn dt(&self) -> Option<f64> {
        match self {
            Controller::Dob(c) => Some(c.dt),
            Controller::Passivity(c) => Some(c.dt),
            Controller::ComputedTorque(_) | Controller::Pd(_) => None,
        }
    }

    /// The DOB's last estimate into `out` (zeros for controllers without one).
    #[inline]
    pub fn d_hat_into(&self, out: &mut [f64]) {
        match self {
            Controller::Dob(c) => out.copy_from_slice(&c.d_hat),
            _ => out.fill(0.0),
        }
    }

    /// The DOB's last estimate (zeros for controllers without one).
    pub fn d_hat(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.n_joints()];
        self.d_hat_into(&mut out);
        out
    }
}

/// Disturbances acting on the robot: `tau_robot = u - d` with
/// `d = constant + coulomb sign(qd) + viscous qd` (friction opposes the motion; a constant
/// `d` is a load torque). Model error is a controller model different from the robot.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Disturbance {
    /// Constant torques.
    pub constant: Vec<f64>,
    /// Coulomb friction levels (>= 0).
    pub coulomb: Vec<f64>,
    /// Viscous coefficients (>= 0).
    pub viscous: Vec<f64>,
}

impl Disturbance {
    fn validate(&self, n: usize) -> Result<()> {
        for (name, v) in [
            ("constant", &self.constant),
            ("coulomb", &self.coulomb),
            ("viscous", &self.viscous),
        ] {
            if !v.is_empty() && v.len() != n {
                return Err(Error::Dimension(format!(
                    "disturbance {name} has {} entries, the robot has {n} joints",
                    v.len()
                )));
            }
            check_finite(name, v)?;
        }
        for (name, v) in [("coulomb", &self.coulomb), ("viscous", &self.viscous)] {
            if let Some(i) = v.iter().position(|x| *x < 0.0) {
                return Err(Error::InvalidValue(format!(
                    "disturbance {name}[{i}] must be >= 0, got {}",
                    v[i]
                )));
            }
        }
        Ok(())
    }

    /// `tau_robot = u - d(qd)` into `out`.
    #[inline]
    fn apply(&self, u: &[f64], qd: &[f64], out: &mut [f64]) {
        let at = |v: &[f64], i: usize| v.get(i).copied().unwrap_or(0.0);
        for i in 0..qd.len() {
            let sgn = if qd[i] > 0.0 {
                1.0
            } else if qd[i] < 0.0 {
                -1.0
            } else {
                0.0
            };
            out[i] = u[i]
                - at(&self.constant, i)
                - at(&self.coulomb, i) * sgn
                - at(&self.viscous, i) * qd[i];
        }
    }
}

/// Options of one closed-loop run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSpec {
    /// Duration, s (`round(t_final / dt)` samples).
    pub t_final: f64,
    /// Start state; the trajectory's start by default.
    pub start: Option<(Vec<f64>, Vec<f64>)>,
    /// Disturbances on the robot.
    pub disturbance: Disturbance,
    /// Integrator.
    pub integrator: Integrator,
    /// Symmetric torque limits per joint (the applied torque is clipped).
    pub torque_limit: Option<Vec<f64>>,
    /// Which of [`SIGNALS`] to record (the others come back empty): a large batch that needs
    /// only the tracking errors keeps a fifth of the memory.
    pub record: [bool; 5],
    /// Cancellation (Ctrl-C), looked at every few thousand steps.
    pub stop: crate::sim::Stop,
}

/// The recorded signals of a run, in the order of [`RunSpec::record`].
pub const SIGNALS: [&str; 5] = ["q", "qd", "tau", "e", "d_hat"];

/// Closed-loop tracking runs sampled at `t = k dt`: each signal flat, run-major, then
/// joint-major (`x[(r * n + i) * N + k]` is run `r`, joint `i`, sample `k`: numpy's
/// `(n_runs, n_joints, N)` layout; a single run has `runs = 1`). Signals not recorded
/// ([`RunSpec::record`]) are empty.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackingRun {
    /// Number of runs.
    pub runs: usize,
    /// Number of joints.
    pub n: usize,
    /// Sample times `k dt` (shared by the runs).
    pub t: Vec<f64>,
    /// Joint positions.
    pub q: Vec<f64>,
    /// Joint velocities.
    pub qd: Vec<f64>,
    /// Torques applied over each step (after the limit).
    pub tau: Vec<f64>,
    /// Tracking errors `q - q_d(t)`.
    pub e: Vec<f64>,
    /// The DOB's estimates (zeros without a DOB).
    pub d_hat: Vec<f64>,
}

impl TrackingRun {
    /// Room for the outputs of `runs` runs of `steps` samples at `dt` (none for the signals
    /// not recorded), allocated fallibly (an error instead of an abort) and not initialised:
    /// the runs write every entry once, so nothing clears megabytes first (serially, before
    /// a batch's workers start).
    fn alloc(runs: usize, n: usize, steps: usize, dt: f64, record: &[bool; 5]) -> Result<Self> {
        let len = runs * n * steps;
        let room = |recorded: bool| -> Result<Vec<f64>> {
            let mut v = Vec::new();
            if recorded {
                v.try_reserve_exact(len).map_err(|_| {
                    Error::OutOfMemory(format!(
                        "not enough memory for the outputs of {runs} run(s) of {steps} steps of {n} joints ({:.1} MB per signal); shorten the runs or record fewer signals",
                        len as f64 * 8.0 / 1e6
                    ))
                })?;
            }
            Ok(v)
        };
        let [q, qd, tau, e, d_hat] = *record;
        Ok(Self {
            runs,
            n,
            t: (0..steps).map(|k| k as f64 * dt).collect(),
            q: room(q)?,
            qd: room(qd)?,
            tau: room(tau)?,
            e: room(e)?,
            d_hat: room(d_hat)?,
        })
    }

    fn fields(&mut self) -> [&mut Vec<f64>; 5] {
        [
            &mut self.q,
            &mut self.qd,
            &mut self.tau,
            &mut self.e,
            &mut self.d_hat,
        ]
    }

    /// One `(n_joints, N)` block per run and recorded signal (empty for the others), for the
    /// runs to write in parallel.
    fn blocks(&mut self, record: &[bool; 5]) -> Vec<Block<'_>> {
        let (runs, size) = (self.runs, self.n * self.t.len());
        // arrays map in order: `keep` walks the record alongside
        let mut keep = record.iter();
        let fields = self.fields().map(|v| {
            let len = if *keep.next().expect("five signals") {
                runs * size
            } else {
                0
            };
            &mut v.spare_capacity_mut()[..len]
        });
        split_blocks(fields, runs, size)
    }

    /// The recorded signals hold their values.
    ///
    /// # Safety
    /// Every entry of every block of [`TrackingRun::blocks`] has been written: each run's
    /// [`simulate_into`] returned `Ok` (it writes all `n_joints x N` entries of each recorded
    /// signal before it returns `Ok`).
    unsafe fn set_written(&mut self, record: &[bool; 5]) {
        let len = self.runs * self.n * self.t.len();
        for (v, keep) in self.fields().into_iter().zip(record) {
            if *keep {
                // SAFETY: capacity >= len (alloc), the entries are initialised (the caller)
                unsafe { v.set_len(len) };
            }
        }
    }
}

/// Each recorded signal (`fields[s]`, empty when not recorded) cut into one block per run.
fn split_blocks(fields: [&mut [MaybeUninit<f64>]; 5], runs: usize, size: usize) -> Vec<Block<'_>> {
    let mut blocks: Vec<Block<'_>> = (0..runs).map(|_| [(); 5].map(|_| &mut [][..])).collect();
    for (s, v) in fields.into_iter().enumerate() {
        if !v.is_empty() && size > 0 {
            for (r, chunk) in v.chunks_mut(size).enumerate() {
                blocks[r][s] = chunk;
            }
        }
    }
    blocks
}

/// One run's part of a [`TrackingRun`]: its signals in the order of [`SIGNALS`].
type Block<'a> = [&'a mut [MaybeUninit<f64>]; 5];

/// A checked run: its number of samples and its start state.
struct Start {
    steps: usize,
    q0: Vec<f64>,
    qd0: Vec<f64>,
}

/// Checks a run's input.
fn prepare(
    robot: &Robot,
    controller: &Controller,
    traj: &Trajectory,
    dt: f64,
    spec: &RunSpec,
) -> Result<Start> {
    let n = robot.n_joints();
    check_dt(dt)?;
    if controller.n_joints() != n || traj.n_joints() != n {
        return Err(Error::Dimension(format!(
            "the robot has {n} joints, the controller {}, the trajectory {}",
            controller.n_joints(),
            traj.n_joints()
        )));
    }
    if let Some(cdt) = controller.dt() {
        if (cdt - dt).abs() > 1e-12 * dt {
            return Err(Error::InvalidValue(format!(
                "the controller samples at dt = {cdt}, the simulation at dt = {dt}"
            )));
        }
    }
    if !(spec.t_final.is_finite() && spec.t_final > 0.0) {
        return Err(Error::InvalidValue(format!(
            "t_final must be finite and > 0, got {}",
            spec.t_final
        )));
    }
    let steps = (spec.t_final / dt).round();
    if steps > 1e8 {
        return Err(Error::InvalidValue(format!(
            "t_final / dt = {steps:e} steps is too many"
        )));
    }
    if steps < 1.0 {
        return Err(Error::InvalidValue(format!(
            "t_final = {} is shorter than one sample (dt = {dt})",
            spec.t_final
        )));
    }
    spec.disturbance.validate(n)?;
    if let Some(l) = &spec.torque_limit {
        if l.len() != n {
            return Err(Error::Dimension(format!(
                "torque_limit has {} entries, the robot has {n} joints",
                l.len()
            )));
        }
        positive("torque_limit", l)?;
    }
    let (q0, qd0) = match &spec.start {
        Some((q0, qd0)) => {
            robot.check("q0", q0)?;
            robot.check("qd0", qd0)?;
            (q0.clone(), qd0.clone())
        }
        None => {
            let (q0, qd0, _) = traj.eval(0.0);
            (q0, qd0)
        }
    };
    Ok(Start {
        steps: steps as usize,
        q0,
        qd0,
    })
}

/// An `(n_joints, N)` output per run and recorded signal: refuse what cannot be allocated
/// instead of aborting.
fn check_output_size(runs: usize, n: usize, steps: usize, record: &[bool; 5]) -> Result<()> {
    let signals = record.iter().filter(|r| **r).count();
    let bytes = runs as f64 * steps as f64 * (signals * n) as f64 * 8.0;
    if bytes > 16e9 {
        return Err(Error::InvalidValue(format!(
            "{runs} run(s) of {steps} steps of {n} joints need {:.1} GB of output; shorten the runs or use a larger dt",
            bytes / 1e9
        )));
    }
    Ok(())
}

/// Runs a copy of `controller` on `robot` along `traj` with sampling time `dt`. The inner
/// loop allocates nothing for the two-link arm (a serial chain's dynamics allocate).
pub fn run(
    robot: &Robot,
    controller: &Controller,
    traj: &Trajectory,
    dt: f64,
    spec: &RunSpec,
) -> Result<TrackingRun> {
    let start = prepare(robot, controller, traj, dt, spec)?;
    let n = robot.n_joints();
    check_output_size(1, n, start.steps, &spec.record)?;
    let mut out = TrackingRun::alloc(1, n, start.steps, dt, &spec.record)?;
    let block = out.blocks(&spec.record).pop().expect("one block");
    run_into(robot, controller, traj, dt, spec, &start, block)?;
    // SAFETY: the run returned Ok, so it wrote its whole block
    unsafe { out.set_written(&spec.record) };
    Ok(out)
}

/// Many runs in parallel (rayon), all with the same joint count and number of samples, their
/// outputs stacked (`runs = jobs.len()`). Each run is sequential and writes its own block, so
/// the results do not depend on the number of threads. The first failing run's error names it.
pub fn run_batch(
    jobs: &[(&Robot, &Controller, &Trajectory, f64, &RunSpec)],
    threads: Option<usize>,
) -> Result<TrackingRun> {
    let batch = prepare_batch(jobs)?;
    let (runs, n, steps, dt, record) = (jobs.len(), batch.n, batch.steps, batch.dt, batch.record);
    check_output_size(runs, n, steps, &record)?;
    let mut out = TrackingRun::alloc(runs, n, steps, dt, &record)?;
    run_blocks(jobs, &batch.starts, out.blocks(&record), threads)?;
    // SAFETY: every run returned Ok, so each wrote its whole block
    unsafe { out.set_written(&record) };
    Ok(out)
}

/// [`run_batch`] into caller-owned arrays (in the order of [`SIGNALS`]; each `(n_runs,
/// n_joints, N)` flat for a recorded signal, empty for the others), e.g. arrays reused from
/// one batch to the next: their memory is already mapped, so no page is faulted in.
/// Returns the sample times. On an error the arrays hold the runs' partial results.
pub fn run_batch_into(
    jobs: &[(&Robot, &Controller, &Trajectory, f64, &RunSpec)],
    threads: Option<usize>,
    out: [&mut [f64]; 5],
) -> Result<Vec<f64>> {
    let batch = prepare_batch(jobs)?;
    let len = jobs.len() * batch.n * batch.steps;
    for (s, v) in out.iter().enumerate() {
        let want = if batch.record[s] { len } else { 0 };
        if v.len() != want {
            return Err(Error::Dimension(format!(
                "the output for {} has {} entries, the batch writes {want} ({} runs x {} joints x {} samples{})",
                SIGNALS[s],
                v.len(),
                jobs.len(),
                batch.n,
                batch.steps,
                if batch.record[s] { "" } else { ": not recorded" }
            )));
        }
    }
    // SAFETY: `MaybeUninit<f64>` has the layout of `f64`, and the runs only ever write
    // initialised values through these views (`MaybeUninit::write`), so the caller's arrays
    // stay initialised.
    let fields = out.map(|v| unsafe { &mut *(v as *mut [f64] as *mut [MaybeUninit<f64>]) });
    run_blocks(
        jobs,
        &batch.starts,
        split_blocks(fields, jobs.len(), batch.n * batch.steps),
        threads,
    )?;
    Ok((0..batch.steps).map(|k| k as f64 * batch.dt).collect())
}

/// A checked batch: the runs' starts and what they share.
struct Batch {
    starts: Vec<Start>,
    n: usize,
    steps: usize,
    dt: f64,
    record: [bool; 5],
}

/// Checks every run of a batch and that they can be stacked.
fn prepare_batch(jobs: &[(&Robot, &Controller, &Trajectory, f64, &RunSpec)]) -> Result<Batch> {
    let Some(&(robot0, _, _, dt0, spec0)) = jobs.first() else {
        return Err(Error::Dimension("a batch needs at least one run".into()));
    };
    let mut starts = Vec::with_capacity(jobs.len());
    for (i, &(r, c, tr, dt, s)) in jobs.iter().enumerate() {
        let ctx = |e: Error| e.context(&format!("run {i}"));
        let start = prepare(r, c, tr, dt, s).map_err(ctx)?;
        let steps = start.steps;
        if let Some(steps0) = starts.first().map(|s: &Start| s.steps) {
            if r.n_joints() != robot0.n_joints() || steps != steps0 || dt != dt0 {
                return Err(ctx(Error::Dimension(format!(
                    "the runs of a batch share the joint count, dt and the number of samples: {} joints, dt = {dt}, {steps} samples against run 0's {}, {dt0}, {steps0}",
                    r.n_joints(),
                    robot0.n_joints(),
                ))));
            }
        }
        if s.record != spec0.record {
            return Err(ctx(Error::InvalidValue(
                "the runs of a batch record the same signals".into(),
            )));
        }
        starts.push(start);
    }
    let steps = starts[0].steps;
    Ok(Batch {
        starts,
        n: robot0.n_joints(),
        steps,
        dt: dt0,
        record: spec0.record,
    })
}

/// The runs of a checked batch into their blocks, in parallel.
fn run_blocks(
    jobs: &[(&Robot, &Controller, &Trajectory, f64, &RunSpec)],
    starts: &[Start],
    blocks: Vec<Block<'_>>,
    threads: Option<usize>,
) -> Result<()> {
    use rayon::prelude::*;
    let pool = crate::sim::thread_pool(threads)?;
    let results: Vec<Result<()>> = pool.install(|| {
        blocks
            .into_par_iter()
            .zip(jobs.par_iter().zip(starts))
            .map(|(block, (&(r, c, tr, dt, s), start))| run_into(r, c, tr, dt, s, start, block))
            .collect()
    });
    for (i, r) in results.into_iter().enumerate() {
        r.map_err(|e| e.context(&format!("run {i}")))?;
    }
    Ok(())
}

/// One checked run into its block.
fn run_into(
    robot: &Robot,
    controller: &Controller,
    traj: &Trajectory,
    dt: f64,
    spec: &RunSpec,
    start: &Start,
    out: Block<'_>,
) -> Result<()> {
    let Start { steps, q0, qd0 } = start;
    let (steps, q0, qd0) = (*steps, &q0[..], &qd0[..]);
    let mut ctl = controller.clone();
    ctl.reset(q0, qd0);
    match robot {
        // fixed-size joint vectors: the step unrolls over the two joints (the inner loop)
        Robot::TwoLink(arm) => simulate_into::<[f64; 2], _>(
            q0,
            qd0,
            &mut ctl,
            traj,
            dt,
            spec,
            out,
            steps,
            #[inline(always)]
            |q, qd, tau, a| {
                a.copy_from_slice(&arm.forward_dynamics(
                    [q[0], q[1]],
                    [qd[0], qd[1]],
                    [tau[0], tau[1]],
                ));
                Ok(())
            },
        ),
        Robot::Chain(_) => simulate_into::<Vec<f64>, _>(
            q0,
            qd0,
            &mut ctl,
            traj,
            dt,
            spec,
            out,
            steps,
            |q, qd, tau, a| robot.forward_dynamics_into(q, qd, tau, a),
        ),
    }
}

/// The loop of [`run`] on validated input, `fd(q, qd, tau, qdd)` the robot's forward dynamics.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn simulate_into<V, F>(
    q0: &[f64],
    qd0: &[f64],
    ctl: &mut Controller,
    traj: &Trajectory,
    dt: f64,
    spec: &RunSpec,
    mut out: Block<'_>,
    steps: usize,
    fd: F,
) -> Result<()>
where
    V: JointVec,
    F: Fn(&[f64], &[f64], &[f64], &mut [f64]) -> Result<()>,
{
    let rec = out.each_ref().map(|b| !b.is_empty());
    // every recorded block is written in full below (what `set_written` relies on)
    for b in &out {
        assert!(
            b.is_empty() || b.len() == q0.len() * steps,
            "block of the wrong size"
        );
    }
    let (mut q, mut qd) = (V::from_slice(q0), V::from_slice(qd0));
    // a compile-time constant for fixed-size vectors
    let n = q.as_ref().len();
    let z = || V::from_slice(&vec![0.0; n]);
    let (mut q_d, mut qd_d, mut qdd_d) = (z(), z(), z());
    let (mut u, mut u_lim, mut tr, mut dh) = (z(), z(), z(), z());
    let mut stages = Stages::new(&q);
    let disturbed = !(spec.disturbance.constant.is_empty()
        && spec.disturbance.coulomb.is_empty()
        && spec.disturbance.viscous.is_empty());
    for k in 0..steps {
        spec.stop.check(k)?;
        let tk = k as f64 * dt;
        traj.eval_into(tk, q_d.as_mut(), qd_d.as_mut(), qdd_d.as_mut());
        ctl.step_into(
            q.as_ref(),
            qd.as_ref(),
            (q_d.as_ref(), qd_d.as_ref(), qdd_d.as_ref()),
            u.as_mut(),
        )?;
        if let Some(l) = &spec.torque_limit {
            for i in 0..n {
                u_lim[i] = u[i].clamp(-l[i], l[i]);
            }
            ctl.applied(u.as_ref(), u_lim.as_ref(), dh.as_mut());
            u.as_mut().copy_from_slice(u_lim.as_ref());
        }
        ctl.d_hat_into(dh.as_mut());
        for i in 0..n {
            let j = i * steps + k;
            let [oq, oqd, otau, oe, odh] = &mut out;
            if rec[0] {
                oq[j].write(q[i]);
            }
            if rec[1] {
                oqd[j].write(qd[i]);
            }
            if rec[2] {
                otau[j].write(u[i]);
            }
            if rec[3] {
                oe[j].write(q[i] - q_d[i]);
            }
            if rec[4] {
                odh[j].write(dh[i]);
            }
        }
        // the command is held over the step; friction follows the stage velocity
        // (inlined at the four stages: the two-link arm's dynamics are a few dozen flops)
        #[rustfmt::skip]
        stages.step(spec.integrator, &mut q, &mut qd, dt, #[inline(always)] |q, v, a| {
            if !disturbed {
                return fd(q, v, u.as_ref(), a);
            }
            spec.disturbance.apply(u.as_ref(), v, tr.as_mut());
            fd(q, v, tr.as_ref(), a)
        })?;
        if (0..n)
            .any(|i| !(q[i].is_finite() && qd[i].is_finite()) || q[i].abs().max(qd[i].abs()) > 1e12)
        {
            return Err(Error::Numerical(format!(
                "the simulation diverged at step {} (t = {:e} s): |q| or |qd| left 1e12 or is not finite",
                k + 1,
                (k + 1) as f64 * dt
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::TwoLinkArm;

    fn arm(m: [f64; 2], lc: [f64; 2], i: [f64; 2]) -> Robot {
        Robot::TwoLink(TwoLinkArm::new(m, [0.6, 0.45], lc, i, 9.81).unwrap())
    }

    fn traj() -> Trajectory {
        Trajectory::sinusoid(
            vec![0.2, -0.4],
            vec![0.5, 0.3],
            vec![2.0, 3.0],
            vec![0.0, 0.5],
        )
        .unwrap()
    }

    #[test]
    fn dob_and_passivity_give_the_same_torques() {
        let robot = arm([1.3, 0.8], [0.3, 0.2], [0.04, 0.02]);
        let model = arm([1.1, 0.9], [0.28, 0.22], [0.05, 0.02]);
        let gains = Tracking::new(vec![0.9, 0.9], vec![20.0, 25.0]).unwrap();
        let dt = 1e-3;
        let tr = traj();
        for model in [None, Some(model)] {
            let mut d =
                DobTracking::new(vec![0.5, 0.1], vec![0.01, 0.02], gains.clone(), model, dt)
                    .unwrap();
            let (q0, qd0, _) = tr.eval(0.0);
            d.reset(&qd0);
            let mut pas = Controller::Passivity(equivalent_passivity(&d));
            let mut dob = Controller::Dob(d);
            let (mut q, mut qd) = (q0, qd0);
            let mut worst: f64 = 0.0;
            for k in 0..3000 {
                let des = tr.eval(k as f64 * dt);
                let a = dob.step(&q, &qd, &des).unwrap();
                let b = pas.step(&q, &qd, &des).unwrap();
                for i in 0..2 {
                    worst = worst.max((a[i] - b[i]).abs() / a[i].abs().max(1.0));
                }
                let acc = robot.forward_dynamics(&q, &qd, &a).unwrap();
                for i in 0..2 {
                    qd[i] += dt * acc[i];
                    q[i] += dt * qd[i];
                }
            }
            assert!(worst <= 1e-9, "{worst}");
            let qd_ = tr.eval(3000.0 * dt).0;
            assert!((q[0] - qd_[0]).abs() < 0.05, "tracking: {q:?} vs {qd_:?}");
        }
    }

    /// The two storage paths of [`run`]: the closed-form arm on fixed-size vectors and the same
    /// arm as a serial chain (RNEA, composite rigid bodies, `Vec`s) give the same closed loop,
    /// with friction, a load, an active torque limit and both integrators.
    #[test]
    fn fixed_size_and_chain_paths_agree() {
        let arm = TwoLinkArm::new([1.3, 0.8], [0.6, 0.45], [0.3, 0.2], [0.04, 0.02], 9.81).unwrap();
        let chain = Robot::Chain(crate::test_util::planar(&arm));
        let arm = Robot::TwoLink(arm);
        let gains = Tracking::new(vec![0.9, 0.9], vec![20.0, 25.0]).unwrap();
        let dt = 1e-3;
        let c = Controller::Dob(
            DobTracking::new(vec![0.5, 0.1], vec![0.01, 0.02], gains, None, dt).unwrap(),
        );
        for integrator in [Integrator::Rk4, Integrator::SemiImplicitEuler] {
            let spec = RunSpec {
                t_final: 2.0,
                start: None,
                disturbance: Disturbance {
                    constant: vec![0.3, -0.2],
                    coulomb: vec![0.5, 0.2],
                    viscous: vec![0.1, 0.05],
                },
                integrator,
                torque_limit: Some(vec![4.0, 1.5]),
                record: [true; 5],
                stop: crate::sim::Stop::default(),
            };
            let a = run(&arm, &c, &traj(), dt, &spec).unwrap();
            let b = run(&chain, &c, &traj(), dt, &spec).unwrap();
            let clipped = a
                .tau
                .iter()
                .filter(|t| t.abs() == 4.0 || t.abs() == 1.5)
                .count();
            assert!(clipped > 10, "the limit must act: {clipped}");
            let dev = |x: &[f64], y: &[f64]| {
                x.iter()
                    .zip(y)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max)
            };
            for (name, x, y, tol) in [
                ("q", &a.q, &b.q, 1e-12),
                ("e", &a.e, &b.e, 1e-12),
                ("qd", &a.qd, &b.qd, 1e-10),
                ("tau", &a.tau, &b.tau, 1e-8),
                ("d_hat", &a.d_hat, &b.d_hat, 1e-8),
            ] {
                assert!(dev(x, y) < tol, "{integrator:?}: {name} {}", dev(x, y));
            }
        }
    }

    /// A batch writes each run's block: bit-identical to the single runs on any number of
    /// threads; runs that cannot be stacked are refused naming the run.
    #[test]
    fn batch_blocks_are_the_single_runs() {
        let robot = arm([1.3, 0.8], [0.3, 0.2], [0.04, 0.02]);
        let gains = Tracking::new(vec![0.9, 0.9], vec![20.0, 25.0]).unwrap();
        let dt = 1e-3;
        let ctls: Vec<Controller> = [0.005, 0.01, 0.02]
            .iter()
            .map(|t| {
                Controller::Dob(
                    DobTracking::new(vec![0.5, 0.1], vec![*t, 2.0 * t], gains.clone(), None, dt)
                        .unwrap(),
                )
            })
            .collect();
        let spec = RunSpec {
            t_final: 0.3,
            start: None,
            disturbance: Disturbance {
                coulomb: vec![0.4, 0.1],
                ..Disturbance::default()
            },
            integrator: Integrator::Rk4,
            torque_limit: None,
            record: [true; 5],
            stop: crate::sim::Stop::default(),
        };
        let tr = traj();
        let jobs: Vec<_> = ctls.iter().map(|c| (&robot, c, &tr, dt, &spec)).collect();
        for threads in [1, 2] {
            let b = run_batch(&jobs, Some(threads)).unwrap();
            assert_eq!((b.runs, b.n, b.t.len()), (3, 2, 300));
            for (r, c) in ctls.iter().enumerate() {
                let one = run(&robot, c, &tr, dt, &spec).unwrap();
                let block = |v: &[f64]| v[r * 600..(r + 1) * 600].to_vec();
                assert_eq!(block(&b.q), one.q);
                assert_eq!(block(&b.d_hat), one.d_hat);
                assert_eq!(b.t, one.t);
            }
        }
        // only the tracking errors: the same numbers, the other signals empty
        let e_only = RunSpec {
            record: [false, false, false, true, false],
            ..spec.clone()
        };
        let jobs_e: Vec<_> = ctls.iter().map(|c| (&robot, c, &tr, dt, &e_only)).collect();
        let (all, e) = (
            run_batch(&jobs, None).unwrap(),
            run_batch(&jobs_e, None).unwrap(),
        );
        assert_eq!(e.e, all.e);
        assert!(e.q.is_empty() && e.qd.is_empty() && e.tau.is_empty() && e.d_hat.is_empty());
        // into caller-owned arrays (reused, so filled with garbage first): the same numbers
        let mut bufs: Vec<Vec<f64>> = (0..5).map(|_| vec![f64::NAN; 3 * 600]).collect();
        let [q, qd, tau, e_, d_hat] = &mut bufs[..] else {
            unreachable!()
        };
        let t = run_batch_into(&jobs, Some(2), [q, qd, tau, e_, d_hat]).unwrap();
        assert_eq!(t, all.t);
        assert_eq!((&bufs[0], &bufs[3], &bufs[4]), (&all.q, &all.e, &all.d_hat));
        let mut short_buf = vec![0.0; 10];
        let [q, qd, tau, _, d_hat] = &mut bufs[..] else {
            unreachable!()
        };
        let wrong = run_batch_into(&jobs, None, [q, qd, tau, &mut short_buf, d_hat]);
        assert!(matches!(wrong, Err(Error::Dimension(m)) if m.contains("for e has 10 entries")));
        let mixed_record = [jobs[0], jobs_e[1]];
        assert!(
            matches!(run_batch(&mixed_record, None), Err(Error::InvalidValue(m)) if m.starts_with("run 1:"))
        );
        let short = RunSpec {
            t_final: 0.2,
            ..spec.clone()
        };
        let mixed = [jobs[0], (&robot, &ctls[1], &tr, dt, &short)];
        assert!(
            matches!(run_batch(&mixed, None), Err(Error::Dimension(m)) if m.starts_with("run 1:"))
        );
        assert!(matches!(run_batch(&[], None), Err(Error::Dimension(_))));
    }

    /// The fast mode against the closed-form eigenvalue of the 2x2 `M^-1 D` (trace and
    /// determinant), and its meaning: above 2 the sampled loop chatters, below it is clean.
    #[test]
    fn fast_mode_gain_closed_form_and_stability() {
        let robot = arm([1.3, 0.8], [0.3, 0.2], [0.04, 0.02]);
        let gains = Tracking::new(vec![0.9, 0.9], vec![20.0, 25.0]).unwrap();
        let dt = 1e-3;
        let q = [0.3, -0.5];
        let m = robot.mass_matrix(&q).unwrap();
        let (m11, m12, m22) = (m[(0, 0)], m[(0, 1)], m[(1, 1)]);
        let det_m = m11 * m22 - m12 * m12;
        let mut rms = Vec::new();
        for tau in [2e-3, 4e-3] {
            let c = Controller::Dob(
                DobTracking::new(vec![0.5, 0.1], vec![tau; 2], gains.clone(), None, dt).unwrap(),
            );
            let Controller::Dob(dob) = &c else {
                unreachable!()
            };
            let (d1, d2) = (dob.kv[0] * dt, dob.kv[1] * dt);
            let (tr, det) = ((m22 * d1 + m11 * d2) / det_m, d1 * d2 / det_m);
            let expected = 0.5 * (tr + (tr * tr - 4.0 * det).sqrt());
            let mu = c.fast_mode_gain(&robot, &q).unwrap().unwrap();
            assert!(
                (mu - expected).abs() < 1e-12 * expected,
                "{mu} vs {expected}"
            );
            let spec = RunSpec {
                t_final: 2.0,
                start: None,
                disturbance: Disturbance::default(),
                integrator: Integrator::Rk4,
                torque_limit: None,
                record: [false, false, true, false, false],
                stop: crate::sim::Stop::default(),
            };
            let tau_max = run(&robot, &c, &traj(), dt, &spec)
                .unwrap()
                .tau
                .iter()
                .fold(0.0_f64, |a, t| a.max(t.abs()));
            rms.push((mu, tau_max));
        }
        // 2 ms: mu > 2, the torque chatters to 1e5 N m; 4 ms: mu < 2, about 11 N m
        assert!(rms[0].0 > 2.0 && rms[0].1 > 1e3, "{rms:?}");
        assert!(rms[1].0 < 2.0 && rms[1].1 < 20.0, "{rms:?}");
        let pd = Controller::Pd(Pd::new(vec![1.0; 2], vec![1.0; 2], None).unwrap());
        assert_eq!(pd.fast_mode_gain(&robot, &q).unwrap(), None);
    }

    /// One closed-loop RK4 step with friction against an explicit reference step: the
    /// command held, Coulomb + viscous friction and the load evaluated at each stage's
    /// velocity (the two-link arm's closed form called directly).
    #[test]
    fn friction_follows_the_stage_velocity() {
        let arm = TwoLinkArm::new([1.3, 0.8], [0.6, 0.45], [0.3, 0.2], [0.04, 0.02], 9.81).unwrap();
        let gains = Tracking::new(vec![0.9, 0.9], vec![20.0, 25.0]).unwrap();
        let dt = 1e-3;
        let c = Controller::Dob(
            DobTracking::new(vec![0.5, 0.1], vec![0.01, 0.02], gains, None, dt).unwrap(),
        );
        // joint 2 starts at rest: its Coulomb sign is decided by the stage velocities
        let (q0, qd0) = (vec![0.3, -0.2], vec![0.8, 0.0]);
        let (load, coulomb, viscous) = ([0.3, -0.2], [0.5, 0.4], [0.1, 0.05]);
        let spec = RunSpec {
            t_final: 2.0 * dt,
            start: Some((q0.clone(), qd0.clone())),
            disturbance: Disturbance {
                constant: load.to_vec(),
                coulomb: coulomb.to_vec(),
                viscous: viscous.to_vec(),
            },
            integrator: Integrator::Rk4,
            torque_limit: None,
            record: [true; 5],
            stop: crate::sim::Stop::default(),
        };
        let out = run(&Robot::TwoLink(arm), &c, &traj(), dt, &spec).unwrap();
        let u = [out.tau[0], out.tau[2]]; // the command of step 0 (joint-major, N = 2)
        let f = |q: [f64; 2], v: [f64; 2]| {
            let t = [0, 1].map(|i| {
                let sign = if v[i] > 0.0 {
                    1.0
                } else if v[i] < 0.0 {
                    -1.0
                } else {
                    0.0
                };
                u[i] - load[i] - coulomb[i] * sign - viscous[i] * v[i]
            });
            arm.forward_dynamics(q, v, t)
        };
        let add = |x: [f64; 2], y: [f64; 2], h: f64| [x[0] + h * y[0], x[1] + h * y[1]];
        let (q, v) = ([q0[0], q0[1]], [qd0[0], qd0[1]]);
        let k1 = f(q, v);
        let (q2, v2) = (add(q, v, dt / 2.0), add(v, k1, dt / 2.0));
        let k2 = f(q2, v2);
        let (q3, v3) = (add(q, v2, dt / 2.0), add(v, k2, dt / 2.0));
        let k3 = f(q3, v3);
        let (q4, v4) = (add(q, v3, dt), add(v, k3, dt));
        let k4 = f(q4, v4);
        for i in 0..2 {
            let q1 = q[i] + dt / 6.0 * (v[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
            let v1 = v[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            assert!((out.q[2 * i + 1] - q1).abs() < 1e-15, "q[{i}]");
            assert!((out.qd[2 * i + 1] - v1).abs() < 1e-13, "qd[{i}]");
        }
        // with friction at the start velocity instead, joint 2 would differ visibly
        assert!(k2[1] != f(q2, v)[1]);
    }

    #[test]
    fn revalidated_refuses_what_a_constructor_would() {
        let gains = Tracking::new(vec![0.9, 0.9], vec![20.0, 25.0]).unwrap();
        let good =
            DobTracking::new(vec![0.5, 0.1], vec![0.01, 0.02], gains.clone(), None, 1e-3).unwrap();
        assert_eq!(
            Controller::Dob(good.clone()).revalidated().unwrap(),
            Controller::Dob(good.clone())
        );
        // gains for one joint on a two-joint controller (stepping it used to index out of
        // bounds), dt above tau, a non-finite state, a negative Kv
        let mut short = good.clone();
        short.gains = Tracking::new(vec![0.9], vec![20.0]).unwrap();
        assert!(Controller::Dob(short).revalidated().is_err());
        let mut slow = good.clone();
        slow.dt = 0.05;
        assert!(Controller::Dob(slow).revalidated().is_err());
        let mut nan = good.clone();
        nan.x_f[1] = f64::NAN;
        assert!(Controller::Dob(nan).revalidated().is_err());
        let mut p = equivalent_passivity(&good);
        p.kv[0] = -1.0;
        assert!(Controller::Passivity(p).revalidated().is_err());
        // derived quantities are recomputed, not trusted
        let mut forged = good.clone();
        forged.kv = vec![1e9, 1e9];
        match Controller::Dob(forged).revalidated().unwrap() {
            Controller::Dob(c) => assert_eq!(c.kv, good.kv),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn dt_bound_and_dimensions() {
        let gains = Tracking::new(vec![0.9, 0.9], vec![20.0, 25.0]).unwrap();
        let e = DobTracking::new(vec![0.5, 0.1], vec![0.01, 0.002], gains.clone(), None, 5e-3);
        assert!(matches!(e, Err(Error::InvalidValue(m)) if m.contains("tau[1]")));
        let c = Controller::Dob(
            DobTracking::new(vec![0.5, 0.1], vec![0.01, 0.02], gains, None, 1e-3).unwrap(),
        );
        let tr =
            Trajectory::sinusoid(vec![0.0; 3], vec![0.1; 3], vec![1.0; 3], vec![0.0; 3]).unwrap();
        let spec = RunSpec {
            t_final: 1.0,
            start: None,
            disturbance: Disturbance::default(),
            integrator: Integrator::Rk4,
            torque_limit: None,
            record: [true; 5],
            stop: crate::sim::Stop::default(),
        };
        let robot = arm([1.3, 0.8], [0.3, 0.2], [0.04, 0.02]);
        assert!(matches!(
            run(&robot, &c, &tr, 1e-3, &spec),
            Err(Error::Dimension(_))
        ));
    }
}
