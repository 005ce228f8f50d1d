//! The tracking controllers of section 4 for the two-link arm, sampled every `dt`.
//!
//! DOB tracking controller (sections 4.1-4.3): per joint the DOB of Fig. 7 with
//! `P_n = 1/(Mbar s)` and `Q = 1/(tau s + 1)` (eq. 67) on the measured velocity, the
//! feedforward `u_hat_d = (M_hat - Mbar) qdd_r + C_hat qd_r + G_hat` (eq. 66, or none) and the
//! tracking law `u_a = qdd_r = qdd_d - 2 Z Lambda e_dot - Lambda^2 e` (eq. 71). The DOB is
//! realised with one state per joint: `d_hat = (Mbar/tau) v - x_f`,
//! `tau x_f' = -x_f + (Mbar/tau) v + u_dob`, `u_dob = Mbar u_a - d_hat`, so that
//! `d_hat = (Mbar s v - u_dob)/(tau s + 1)` (Fig. 3).
//!
//! Passivity-based controller (eq. 70): `u = M_hat qdd_r + C_hat qd_r + G_hat - K_v (qd - qd_r)`
//! with `qd_r' = qdd_r`. Substituting `u_dob` into the DOB state gives `x_f' = (Mbar/tau) u_a`,
//! so `x_f = K_v qd_r` with `K_v = Mbar/tau` (eq. 69) and the two torques are identical
//! (section 4.4). Sampled with zero-order hold, the DOB state steps exactly:
//! `x_f[k+1] = x_f[k] + (1 - e^(-dt/tau)) Mbar u_a[k]`; the passivity controller keeps the
//! torques equal when its integrator takes the matching step
//! `qd_r[k+1] = qd_r[k] + tau (1 - e^(-dt/tau)) u_a[k]` (not `dt u_a[k]`).

use crate::error::{check_finite, Error, Result};
use crate::robot::TwoLinkArm;

type V2 = [f64; 2];

/// Desired joint trajectory `q_d(t) = c + a sin(w t + phi)` per joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sinusoid {
    /// Offsets, rad.
    pub c: V2,
    /// Amplitudes, rad.
    pub a: V2,
    /// Angular frequencies, rad/s.
    pub w: V2,
    /// Phases, rad.
    pub phi: V2,
}

impl Sinusoid {
    /// `(q_d, qd_d, qdd_d)` at time `t`.
    pub fn eval(&self, t: f64) -> (V2, V2, V2) {
        let mut out = ([0.0; 2], [0.0; 2], [0.0; 2]);
        for i in 0..2 {
            let th = self.w[i] * t + self.phi[i];
            out.0[i] = self.c[i] + self.a[i] * th.sin();
            out.1[i] = self.a[i] * self.w[i] * th.cos();
            out.2[i] = -self.a[i] * self.w[i] * self.w[i] * th.sin();
        }
        out
    }
}

/// Gains shared by both controllers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tracking {
    /// Damping `Z` of eq. (71).
    pub zeta: V2,
    /// Bandwidth `Lambda` of eq. (71), rad/s.
    pub lam: V2,
}

fn tracking_law(g: &Tracking, q: V2, qd: V2, (q_d, qd_d, qdd_d): (V2, V2, V2)) -> V2 {
    [0, 1].map(|i| {
        qdd_d[i]
            - 2.0 * g.zeta[i] * g.lam[i] * (qd[i] - qd_d[i])
            - g.lam[i] * g.lam[i] * (q[i] - q_d[i])
    })
}

/// `(M_hat - Mbar) qdd_r + C_hat qd_r + G_hat` (eq. 66), zero without a model.
fn feedforward(model: Option<&TwoLinkArm>, mbar: V2, q: V2, qd: V2, qd_r: V2, qdd_r: V2) -> V2 {
    let Some(m) = model else { return [0.0; 2] };
    let mm = m.mass_matrix(q);
    let c = m.coriolis_matrix(q, qd);
    let g = m.gravity(q);
    [0, 1].map(|i| {
        let mut acc = g[i];
        for j in 0..2 {
            let mij = mm[i][j] - if i == j { mbar[i] } else { 0.0 };
            acc += mij * qdd_r[j] + c[i][j] * qd_r[j];
        }
        acc
    })
}

fn check_gains(mbar: V2, tau: V2, g: &Tracking, dt: f64) -> Result<()> {
    for (name, v) in [
        ("mbar", mbar),
        ("tau", tau),
        ("zeta", g.zeta),
        ("lam", g.lam),
    ] {
        check_finite(name, &v)?;
        if let Some(i) = v.iter().position(|x| *x <= 0.0) {
            return Err(Error::InvalidValue(format!(
                "{name}[{i}] must be > 0, got {}",
                v[i]
            )));
        }
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Error::InvalidValue(format!(
            "dt must be finite and > 0, got {dt}"
        )));
    }
    Ok(())
}

/// The DOB-based tracking controller of sections 4.1-4.3.
#[derive(Clone, Debug, PartialEq)]
pub struct DobTracking {
    /// `Mbar` (diagonal), eq. (64).
    pub mbar: V2,
    /// `tau` of eq. (67).
    pub tau: V2,
    /// Tracking gains of eq. (71).
    pub gains: Tracking,
    /// Estimated model for the feedforward of eq. (66); `None` is the Remark of section 4.4.
    pub model: Option<TwoLinkArm>,
    /// Sampling time.
    pub dt: f64,
    /// DOB filter states `x_f`.
    pub x_f: V2,
    /// Reference velocity `qd_r` (for the feedforward), stepped like `x_f`.
    pub qd_r: V2,
}

impl DobTracking {
    /// A controller with zero filter state (call [`DobTracking::reset`] before a run).
    pub fn new(
        mbar: V2,
        tau: V2,
        gains: Tracking,
        model: Option<TwoLinkArm>,
        dt: f64,
    ) -> Result<Self> {
        check_gains(mbar, tau, &gains, dt)?;
        Ok(Self {
            mbar,
            tau,
            gains,
            model,
            dt,
            x_f: [0.0; 2],
            qd_r: [0.0; 2],
        })
    }

    /// Starts at rest relative to the measured velocity: `qd_r = qd0`, `x_f = (Mbar/tau) qd0`
    /// (no initial disturbance estimate: `d_hat(0) = 0`).
    pub fn reset(&mut self, qd0: V2) {
        self.qd_r = qd0;
        self.x_f = [0, 1].map(|i| self.mbar[i] / self.tau[i] * qd0[i]);
    }

    /// The torque for the sample at time `t`, then the state update over one `dt`.
    pub fn step(&mut self, q: V2, qd: V2, desired: (V2, V2, V2)) -> V2 {
        let u_a = tracking_law(&self.gains, q, qd, desired);
        let mut u = feedforward(self.model.as_ref(), self.mbar, q, qd, self.qd_r, u_a);
        for i in 0..2 {
            let kv = self.mbar[i] / self.tau[i];
            let d_hat = kv * qd[i] - self.x_f[i];
            u[i] += self.mbar[i] * u_a[i] - d_hat;
            let decay = (-self.dt / self.tau[i]).exp_m1(); // e^(-dt/tau) - 1, accurate
            self.x_f[i] -= decay * self.mbar[i] * u_a[i];
            self.qd_r[i] -= decay * self.tau[i] * u_a[i];
        }
        u
    }
}

/// The passivity-based controller of eq. (70).
#[derive(Clone, Debug, PartialEq)]
pub struct Passivity {
    /// `K_v` (diagonal).
    pub kv: V2,
    /// Tracking gains of eq. (71).
    pub gains: Tracking,
    /// Estimated model (`M_hat`, `C_hat`, `G_hat`); `None` uses `M_hat = mbar`, no C, G.
    pub model: Option<TwoLinkArm>,
    /// `M_hat` used without a model (diagonal).
    pub mbar: V2,
    /// Integrator steps per joint: `qd_r[k+1] = qd_r[k] + step u_a[k]`.
    pub step_gain: V2,
    /// Reference velocity `qd_r`.
    pub qd_r: V2,
}

impl Passivity {
    /// The torque for one sample, then the integrator update.
    pub fn step(&mut self, q: V2, qd: V2, desired: (V2, V2, V2)) -> V2 {
        let qdd_r = tracking_law(&self.gains, q, qd, desired);
        let mut u = feedforward(self.model.as_ref(), self.mbar, q, qd, self.qd_r, qdd_r);
        for i in 0..2 {
            u[i] += self.mbar[i] * qdd_r[i] - self.kv[i] * (qd[i] - self.qd_r[i]);
            self.qd_r[i] += self.step_gain[i] * qdd_r[i];
        }
        u
    }
}

/// The passivity controller equal to `dob` (section 4.4): `K_v = Mbar/tau` (eq. 69), the
/// integrator step that matches the DOB's exact ZOH filter, and `qd_r` from `x_f / K_v`.
pub fn equivalent_passivity(dob: &DobTracking) -> Passivity {
    Passivity {
        kv: [0, 1].map(|i| dob.mbar[i] / dob.tau[i]),
        gains: dob.gains,
        model: dob.model,
        mbar: dob.mbar,
        step_gain: [0, 1].map(|i| -dob.tau[i] * (-dob.dt / dob.tau[i]).exp_m1()),
        qd_r: [0, 1].map(|i| dob.x_f[i] * dob.tau[i] / dob.mbar[i]),
    }
}

/// Closed-loop run of the arm with a controller, RK4 on the rigid body with the torque held
/// over each step (zero-order hold) and an input disturbance `d(q, qd)` added to the torque.
/// Returns `(q, qd, tau)` per sample. Errors on a non-finite state, naming the step.
pub fn simulate<F>(
    robot: &TwoLinkArm,
    mut controller: F,
    q0: V2,
    qd0: V2,
    dt: f64,
    steps: usize,
    disturbance: &dyn Fn(V2, V2) -> V2,
) -> Result<Vec<(V2, V2, V2)>>
where
    F: FnMut(usize, V2, V2) -> V2,
{
    let mut out = Vec::with_capacity(steps);
    let (mut q, mut qd) = (q0, qd0);
    for k in 0..steps {
        let tau = controller(k, q, qd);
        out.push((q, qd, tau));
        let f = |q: V2, qd: V2| -> (V2, V2) {
            let d = disturbance(q, qd);
            (
                qd,
                robot.forward_dynamics(q, qd, [tau[0] - d[0], tau[1] - d[1]]),
            )
        };
        let add = |a: V2, b: V2, h: f64| [a[0] + h * b[0], a[1] + h * b[1]];
        let (k1q, k1v) = f(q, qd);
        let (k2q, k2v) = f(add(q, k1q, dt / 2.0), add(qd, k1v, dt / 2.0));
        let (k3q, k3v) = f(add(q, k2q, dt / 2.0), add(qd, k2v, dt / 2.0));
        let (k4q, k4v) = f(add(q, k3q, dt), add(qd, k3v, dt));
        for i in 0..2 {
            q[i] += dt / 6.0 * (k1q[i] + 2.0 * k2q[i] + 2.0 * k3q[i] + k4q[i]);
            qd[i] += dt / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
        }
        if q.iter().chain(qd.iter()).any(|v| !v.is_finite()) {
            return Err(Error::Numerical(format!(
                "the simulation diverged at step {k} (t = {:e} s): the state is not finite",
                (k + 1) as f64 * dt
            )));
        }
    }
    Ok(out)
}

/// Joint friction opposing the motion: `coulomb sign(qd) + viscous qd`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Friction {
    /// Coulomb torques, N m.
    pub coulomb: V2,
    /// Viscous coefficients, N m s.
    pub viscous: V2,
}

impl Friction {
    /// The friction torque at velocity `qd`.
    pub fn torque(&self, qd: V2) -> V2 {
        [0, 1].map(|i| self.coulomb[i] * qd[i].signum() + self.viscous[i] * qd[i])
    }
}

/// A closed-loop tracking run: per sample `q`, `qd`, the torque and `e = q - q_d`.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackingRun {
    /// Sample times `k dt`.
    pub t: Vec<f64>,
    /// Joint positions.
    pub q: Vec<V2>,
    /// Joint velocities.
    pub qd: Vec<V2>,
    /// Torques held over each step.
    pub tau: Vec<V2>,
    /// Tracking errors `q - q_d(t)`.
    pub e: Vec<V2>,
}

/// Runs a copy of `dob` on `robot` along `traj` for `t_final`, starting at `(q0, qd0)` (the
/// trajectory's start by default), with `friction` acting on the robot.
pub fn run_tracking(
    robot: &TwoLinkArm,
    dob: &DobTracking,
    traj: &Sinusoid,
    start: Option<(V2, V2)>,
    t_final: f64,
    friction: Friction,
) -> Result<TrackingRun> {
    let dt = dob.dt;
    if !(t_final.is_finite() && t_final > 0.0) {
        return Err(Error::InvalidValue(format!(
            "t_final must be finite and > 0, got {t_final}"
        )));
    }
    let steps = (t_final / dt).round();
    if steps > 1e8 {
        return Err(Error::InvalidValue(format!(
            "t_final / dt = {steps:e} steps is too many"
        )));
    }
    let steps = steps as usize;
    let (q0, qd0) = start.unwrap_or_else(|| {
        let (q, qd, _) = traj.eval(0.0);
        (q, qd)
    });
    let mut ctl = dob.clone();
    ctl.reset(qd0);
    let run = simulate(
        robot,
        |k, q, qd| ctl.step(q, qd, traj.eval(k as f64 * dt)),
        q0,
        qd0,
        dt,
        steps,
        &|_q, qd| friction.torque(qd),
    )?;
    let t: Vec<f64> = (0..steps).map(|k| k as f64 * dt).collect();
    let e = run
        .iter()
        .zip(&t)
        .map(|(r, &tk)| {
            let qd_ = traj.eval(tk).0;
            [r.0[0] - qd_[0], r.0[1] - qd_[1]]
        })
        .collect();
    Ok(TrackingRun {
        q: run.iter().map(|r| r.0).collect(),
        qd: run.iter().map(|r| r.1).collect(),
        tau: run.iter().map(|r| r.2).collect(),
        t,
        e,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dob_and_passivity_give_the_same_torques() {
        let arm = TwoLinkArm::new([1.3, 0.8], [0.6, 0.45], [0.3, 0.2], [0.04, 0.02], 9.81).unwrap();
        let model =
            TwoLinkArm::new([1.1, 0.9], [0.6, 0.45], [0.28, 0.22], [0.05, 0.02], 9.81).unwrap();
        let traj = Sinusoid {
            c: [0.2, -0.4],
            a: [0.5, 0.3],
            w: [2.0, 3.0],
            phi: [0.0, 0.5],
        };
        let gains = Tracking {
            zeta: [0.9, 0.9],
            lam: [20.0, 25.0],
        };
        let dt = 1e-3;
        for model in [None, Some(model)] {
            let mut dob = DobTracking::new([0.5, 0.1], [0.01, 0.02], gains, model, dt).unwrap();
            let (q0, qd0, _) = traj.eval(0.0);
            dob.reset(qd0);
            let mut pas = equivalent_passivity(&dob);
            let mut worst: f64 = 0.0;
            let coulomb = |_q: V2, qd: V2| [0.3 * qd[0].signum(), 0.2 * qd[1].signum()];
            let run = simulate(
                &arm,
                |k, q, qd| {
                    let des = traj.eval(k as f64 * dt);
                    let a = dob.step(q, qd, des);
                    let b = pas.step(q, qd, des);
                    for i in 0..2 {
                        worst = worst.max((a[i] - b[i]).abs() / a[i].abs().max(1.0));
                    }
                    a
                },
                q0,
                qd0,
                dt,
                3000,
                &coulomb,
            )
            .unwrap();
            assert!(worst <= 1e-9, "{worst}");
            let (q, _, _) = run[run.len() - 1];
            let (qd_, _, _) = traj.eval(2999.0 * dt);
            assert!((q[0] - qd_[0]).abs() < 0.05, "tracking: {q:?} vs {qd_:?}");
        }
    }
}
