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

mod adaptive;
mod baselines;
mod dob;
mod linear_law;
mod passivity;
mod tracking;

pub use adaptive::AdaptivePassivity;
pub use baselines::{ComputedTorque, Pd};
pub use dob::DobTracking;
pub use passivity::{equivalent_passivity, Passivity};
pub use tracking::{JointLaw, Tracking};

use crate::error::{check_finite, Error, Result};
use crate::robot::model::Robot;
use crate::robot::trajectory::Desired;

pub(crate) fn positive(name: &str, v: &[f64]) -> Result<()> {
    check_finite(name, v)?;
    if let Some(i) = v.iter().position(|x| *x <= 0.0) {
        return Err(Error::InvalidValue(format!(
            "{name}[{i}] must be > 0, got {}",
            v[i]
        )));
    }
    Ok(())
}

pub(super) fn same_len(n: usize, items: &[(&str, &[f64])]) -> Result<()> {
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

/// What a controller gets at one sample: the measured `q`, `qd` and the desired motion
/// `(q_d, qd_d, qdd_d)` at that instant, borrowed.
#[derive(Clone, Copy, Debug)]
pub struct Sample<'a> {
    /// Measured joint positions.
    pub q: &'a [f64],
    /// Measured joint velocities.
    pub qd: &'a [f64],
    /// Desired positions, velocities and accelerations.
    pub desired: (&'a [f64], &'a [f64], &'a [f64]),
}

/// A controller's tracking law must have its joint count.
pub(super) fn check_law(law: &Tracking, n: usize) -> Result<()> {
    if law.n_joints() != n {
        return Err(Error::Dimension(format!(
            "the tracking law has {} joints, the controller {n}",
            law.n_joints()
        )));
    }
    Ok(())
}

/// A controller's model must have its joint count.
pub(super) fn check_model(model: Option<&Robot>, n: usize) -> Result<()> {
    match model {
        Some(m) if m.n_joints() != n => Err(Error::Dimension(format!(
            "the model has {} joints, the gains {n}",
            m.n_joints()
        ))),
        _ => Ok(()),
    }
}

pub(crate) fn check_dt(dt: f64) -> Result<()> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Error::InvalidValue(format!(
            "dt must be finite and > 0, got {dt}"
        )));
    }
    Ok(())
}

/// The fast mode of a sampled velocity feedback alone on `robot` at `q` (the controllers'
/// [`Controller::fast_mode_gain`] adds their tracking law's own gain): `mu = lambda_max(M(q)^-1 D)`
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

/// `max |lambda_i(dt M(q)^-1 D)|`: the fast mode of a held torque whose velocity feedback is
/// `-D qd` (`D` row-major, `n x n`), on `robot` at `q`.
fn held_torque_mode(robot: &Robot, q: &[f64], d: nalgebra::DMatrix<f64>, dt: f64) -> Result<f64> {
    let chol = robot.mass_matrix(q)?.cholesky().ok_or_else(|| {
        Error::Numerical("the mass matrix is not positive definite at this q".into())
    })?;
    Ok((chol.solve(&d) * dt)
        .complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max))
}

impl Controller {
    /// The fast mode of the controller's sampled loop on `robot` at `q`: `None` for
    /// controllers without a velocity feedback of their own (computed torque, PD).
    ///
    /// Over one sample the held torque holds `-D qd`, with the other terms frozen, so the
    /// velocity is multiplied by `I - dt M^-1 D`; the loop is stable only for
    /// `max |lambda_i(dt M^-1 D)| < 2` (frozen-`q` analysis: keep a margin).
    /// - DOB and passivity (eqs. 66, 70): `D = K + M_ff G`, `K` the velocity gains (the DOB's
    ///   `c`, eq. 70's `K_v`), `G` the law's own gain on `e_dot` (`2 Z Lambda` of eq. 71, `-a1`
    ///   of eq. 73's polynomial part), and `M_ff` what multiplies `u_a`: `M_hat(q)` with a model
    ///   (`(M_hat - Mbar) u_a + Mbar u_a`), `Mbar` without.
    /// - Adaptive: `Y theta_hat` holds `M_hat qdd_r` with `qdd_r = qdd_d - Lambda (qd - qd_d)`,
    ///   so `D = K_d + M_hat Lambda` (`dt (lambda_max(M^-1 K_d) + Lambda)` when `M_hat = M`).
    pub fn fast_mode_gain(&self, robot: &Robot, q: &[f64]) -> Result<Option<f64>> {
        robot.check("q", q)?;
        let n = q.len();
        if self.n_joints() != n {
            return Err(Error::Dimension(format!(
                "the robot has {n} joints, the controller {}",
                self.n_joints()
            )));
        }
        let (kv, gains, mbar, model, dt) = match self {
            Controller::Dob(c) => (&c.kv, &c.gains, &c.mbar, c.model.as_ref(), c.dt),
            Controller::Passivity(c) => (&c.kv, &c.gains, &c.mbar, c.model.as_ref(), c.dt),
            Controller::Adaptive(c) => {
                let m_hat = c.model.mass_matrix(q)?;
                let d = nalgebra::DMatrix::from_fn(n, n, |i, j| {
                    m_hat[(i, j)] * c.lam[j] + if i == j { c.kd[i] } else { 0.0 }
                });
                return held_torque_mode(robot, q, d, c.dt).map(Some);
            }
            Controller::ComputedTorque(_) | Controller::Pd(_) => return Ok(None),
        };
        let m_ff = match model {
            Some(m) => m.mass_matrix(q)?,
            None => nalgebra::DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(mbar)),
        };
        let g = gains.velocity_gain();
        let d = nalgebra::DMatrix::from_fn(n, n, |i, j| {
            m_ff[(i, j)] * g[j] + if i == j { kv[i] } else { 0.0 }
        });
        held_torque_mode(robot, q, d, dt).map(Some)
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
    /// The Slotine-Li adaptive passivity controller.
    Adaptive(AdaptivePassivity),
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
        let gains = Tracking::revalidated;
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
            Controller::Adaptive(c) => Controller::Adaptive(c.revalidated()?),
        })
    }

    /// Number of joints the controller is built for.
    pub fn n_joints(&self) -> usize {
        match self {
            Controller::Dob(c) => c.mbar.len(),
            Controller::Passivity(c) => c.kv.len(),
            Controller::ComputedTorque(c) => c.gains.n_joints(),
            Controller::Pd(c) => c.kp.len(),
            Controller::Adaptive(c) => c.kd.len(),
        }
    }

    /// Resets the controller state for a run starting at `(q0, qd0)`.
    pub fn reset(&mut self, _q0: &[f64], qd0: &[f64]) {
        match self {
            Controller::Dob(c) => c.reset(qd0),
            Controller::Passivity(c) => c.reset(qd0),
            Controller::Adaptive(c) => c.reset(),
            Controller::ComputedTorque(c) => c.gains.reset(),
            Controller::Pd(_) => {}
        }
    }

    /// The torque for one sample into `u` (and the controller's state update).
    #[inline(always)]
    pub fn step_into(&mut self, s: Sample<'_>, u: &mut [f64]) -> Result<()> {
        match self {
            Controller::Dob(c) => c.step_into(s, u),
            Controller::Passivity(c) => c.step_into(s, u),
            Controller::ComputedTorque(c) => c.step_into(s, u),
            Controller::Pd(c) => c.step_into(s, u),
            Controller::Adaptive(c) => c.step_into(s, u),
        }
    }

    /// The torque for one sample (and the controller's state update).
    pub fn step(&mut self, q: &[f64], qd: &[f64], desired: &Desired) -> Result<Vec<f64>> {
        let mut u = vec![0.0; q.len()];
        let desired = (&desired.0[..], &desired.1[..], &desired.2[..]);
        self.step_into(Sample { q, qd, desired }, &mut u)?;
        Ok(u)
    }

    /// Continuous time (the controller unsampled, its state integrated with the robot's): the
    /// length of its state (DOB `x_f, qd_r`, passivity `qd_r`, adaptive `theta_hat`, and the
    /// filters of an eq. (73) law).
    pub fn n_states(&self) -> usize {
        match self {
            Controller::Dob(c) => c.n_states(),
            Controller::Passivity(c) => c.n_states(),
            Controller::ComputedTorque(c) => c.n_states(),
            Controller::Pd(_) => 0,
            Controller::Adaptive(c) => c.n_states(),
        }
    }

    /// Continuous time: the state at the start of a run from `(q0, qd0)`, as [`reset`] sets
    /// the sampled one.
    ///
    /// [`reset`]: Controller::reset
    pub fn init_state(&self, _q0: &[f64], qd0: &[f64], z: &mut [f64]) {
        match self {
            Controller::Dob(c) => c.init(qd0, z),
            Controller::Passivity(c) => c.init(qd0, z),
            Controller::Adaptive(c) => c.init(z),
            Controller::ComputedTorque(_) | Controller::Pd(_) => z.fill(0.0),
        }
    }

    /// The controller takes the continuous state `z` at the velocity `qd` as its own (the end
    /// of a continuous run, so that the run's controller holds its final state: `x_f` moved to
    /// the sampled DOB's coordinates so that `d_hat` is the same, `qd_r`, `theta_hat`).
    pub fn load_state(&mut self, qd: &[f64], z: &[f64]) {
        let n = self.n_joints();
        match self {
            Controller::Dob(c) => {
                // the same estimate in the sampled coordinates: continuous d_hat = K qd - x_f
                // (K = Mbar/tau), sampled d_hat = c qd - x_f (c = Mbar (1 - e^(-dt/tau))/dt)
                for i in 0..n {
                    let k = c.continuous_gain(i);
                    c.d_hat[i] = k * qd[i] - z[i];
                    c.x_f[i] = z[i] + (c.kv[i] - k) * qd[i];
                }
                c.qd_r.copy_from_slice(&z[n..2 * n]);
                c.gains.load_state(&z[2 * n..]);
            }
            Controller::Passivity(c) => {
                c.qd_r.copy_from_slice(&z[..n]);
                c.gains.load_state(&z[n..]);
            }
            Controller::ComputedTorque(c) => c.gains.load_state(z),
            Controller::Pd(_) => {}
            Controller::Adaptive(c) => c.theta_hat.copy_from_slice(z),
        }
    }

    /// Continuous time: the torque at the state `z` into `u`, and `z'` into `zdot`.
    #[inline]
    pub fn rate_into(
        &mut self,
        s: Sample<'_>,
        z: &[f64],
        u: &mut [f64],
        zdot: &mut [f64],
    ) -> Result<()> {
        match self {
            Controller::Dob(c) => c.rate_into(s, z, u, zdot),
            Controller::Passivity(c) => c.rate_into(s, z, u, zdot),
            Controller::ComputedTorque(c) => c.rate_into(s, z, u, zdot),
            Controller::Pd(c) => c.step_into(s, u),
            Controller::Adaptive(c) => {
                c.rate_into(s, z, u, zdot);
                Ok(())
            }
        }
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
            Controller::Adaptive(c) => Some(c.dt),
            Controller::ComputedTorque(c) => c.gains.dt(),
            Controller::Pd(_) => None,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::tests::{arm, traj};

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
}
