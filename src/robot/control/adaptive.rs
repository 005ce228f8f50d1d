//! The adaptive passivity-based controller of Slotine and Li (ref. [8] of the paper): the
//! extension section 4.4 points to, a parameter update law on top of the passivity form.
//!
//! With `e = q - q_d`, the reference velocity `qd_r = qd_d - Lambda e`, its derivative
//! `qdd_r = qdd_d - Lambda e_dot` and `s = qd - qd_r = e_dot + Lambda e`:
//! `tau = Y(q, qd, qd_r, qdd_r) theta_hat + A qdd_r - K_d s` and `theta_hat' = -Gamma Y^T s`,
//! `Y` the regressor of [`SerialChain::regressor`] (`Y theta = M qdd_r + C qd_r + G`, the
//! Christoffel `C`) and `A` the model's armature (known, not adapted). With the true `theta`,
//! `M s' + (C + K_d) s = -Y theta_tilde`, and `V = (s^T M s + theta_tilde^T Gamma^-1
//! theta_tilde) / 2` has `V' = -s^T K_d s` because `Mdot - 2 C` is skew: `s -> 0`, so `e -> 0`
//! (Slotine and Li, 1987). The parameters converge to the truth only in the directions the
//! trajectory excites; `Y theta_hat` converges to the torque along it.
//!
//! Sampled like the other controllers: the torque is computed from the sample at `t_k` and
//! held, and the update integrates the held `-Gamma Y^T s` over the step exactly,
//! `theta_hat[k+1] = theta_hat[k] - dt Gamma Y_k^T s_k`.

// Index loops over joint vectors and row-major matrices read as the equations they implement.
#![allow(clippy::needless_range_loop)]

use nalgebra::DMatrix;

use super::{check_dt, positive, same_len, Sample};
use crate::error::{check_finite, Error, Result};
use crate::robot::regressor::PER_LINK;
use crate::robot::SerialChain;

/// The Slotine-Li adaptive controller (module docs).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AdaptivePassivity {
    /// The model: kinematics, gravity and armature; its inertial parameters are the initial
    /// estimate `theta_hat(0)`.
    pub model: SerialChain,
    /// `Lambda` (diagonal), 1/s.
    pub lam: Vec<f64>,
    /// `K_d` (diagonal), N m s/rad.
    pub kd: Vec<f64>,
    /// The adaptation gain `Gamma`, `10 n x 10 n` row-major, symmetric positive definite.
    pub gamma: Vec<f64>,
    /// Sampling time.
    pub dt: f64,
    /// The current estimate.
    pub theta_hat: Vec<f64>,
    #[serde(skip)]
    work: Work,
}

/// Scratch of one step, allocated once.
#[derive(Clone, Debug, Default, PartialEq)]
struct Work {
    y: Vec<f64>,
    qd_r: Vec<f64>,
    qdd_r: Vec<f64>,
    s: Vec<f64>,
    yts: Vec<f64>,
    /// `theta_hat'` of the sampled step.
    rate: Vec<f64>,
    armature: Vec<f64>,
    /// `Gamma` is diagonal: the update costs `10 n`, not `(10 n)^2`.
    diagonal: bool,
}

impl Work {
    fn new(model: &SerialChain, gamma: &[f64]) -> Self {
        let n = model.n_joints();
        let p = PER_LINK * n;
        Self {
            y: vec![0.0; n * p],
            qd_r: vec![0.0; n],
            qdd_r: vec![0.0; n],
            s: vec![0.0; n],
            yts: vec![0.0; p],
            rate: vec![0.0; p],
            armature: model.joints().iter().map(|j| j.armature).collect(),
            diagonal: (0..p).all(|i| (0..p).all(|j| i == j || gamma[i * p + j] == 0.0)),
        }
    }
}

impl AdaptivePassivity {
    /// The controller with gains `lam`, `kd` (one per joint, > 0), the adaptation gain
    /// `gamma` (`(10 n)^2` row-major, symmetric positive definite) and sampling time `dt`.
    pub fn new(
        model: SerialChain,
        lam: Vec<f64>,
        kd: Vec<f64>,
        gamma: Vec<f64>,
        dt: f64,
    ) -> Result<Self> {
        let n = model.n_joints();
        same_len(n, &[("lam", &lam), ("K_d", &kd)])?;
        positive("lam", &lam)?;
        positive("K_d", &kd)?;
        check_dt(dt)?;
        let p = PER_LINK * n;
        if gamma.len() != p * p {
            return Err(Error::Dimension(format!(
                "Gamma has {} entries, a model of {n} links needs {p} x {p} (10 parameters per link)",
                gamma.len()
            )));
        }
        check_finite("Gamma", &gamma)?;
        let g = DMatrix::from_row_slice(p, p, &gamma);
        let asym = (&g - g.transpose()).amax();
        if asym > 1e-12 * g.amax() {
            return Err(Error::InvalidValue(format!(
                "Gamma must be symmetric, |Gamma - Gamma^T| = {asym:.1e}"
            )));
        }
        if g.cholesky().is_none() {
            return Err(Error::InvalidValue(
                "Gamma must be positive definite (its Cholesky factorisation fails)".into(),
            ));
        }
        let work = Work::new(&model, &gamma);
        Ok(Self {
            theta_hat: model.parameters(),
            model,
            lam,
            kd,
            gamma,
            dt,
            work,
        })
    }

    /// The same controller through [`new`](Self::new), with the estimate `theta_hat`
    /// carried over (checked): for a decoded value.
    pub fn revalidated(self) -> Result<Self> {
        let theta_hat = self.theta_hat;
        let mut fresh = Self::new(
            self.model.revalidated()?,
            self.lam,
            self.kd,
            self.gamma,
            self.dt,
        )?;
        if theta_hat.len() != fresh.theta_hat.len() {
            return Err(Error::Dimension(format!(
                "controller state: theta_hat has {} entries, expected {}",
                theta_hat.len(),
                fresh.theta_hat.len()
            )));
        }
        check_finite("theta_hat", &theta_hat)?;
        fresh.theta_hat = theta_hat;
        Ok(fresh)
    }

    /// Starts a run from the model's parameters.
    pub fn reset(&mut self) {
        self.theta_hat = self.model.parameters();
    }

    /// The torque for one sample into `u`, then the parameter update.
    #[inline]
    pub fn step_into(&mut self, smp: Sample<'_>, u: &mut [f64]) -> Result<()> {
        let theta = std::mem::take(&mut self.theta_hat);
        let mut rate = std::mem::take(&mut self.work.rate);
        rate.resize(theta.len(), 0.0);
        self.torque_and_rate(smp, &theta, u, &mut rate);
        self.theta_hat = theta;
        // a step that overflows leaves the estimate as it was (the caller gets the error)
        let bad = u.iter().chain(&rate).position(|v| !v.is_finite());
        if bad.is_none() {
            for (t, r) in self.theta_hat.iter_mut().zip(&rate) {
                *t += self.dt * r;
            }
        }
        self.work.rate = rate;
        match bad {
            None => Ok(()),
            Some(_) => Err(Error::Numerical(
                "adaptive step: the torque or the parameter update is not finite (the state or the gains overflow); theta_hat is unchanged".into(),
            )),
        }
    }

    /// Continuous time: the state is `theta_hat`.
    pub(super) fn n_states(&self) -> usize {
        self.theta_hat.len()
    }

    /// The continuous state at the start of a run: the model's parameters.
    pub(super) fn init(&self, z: &mut [f64]) {
        z.copy_from_slice(&self.model.parameters());
    }

    /// The torque at `theta_hat = z` into `u` and `z' = -Gamma Y^T s` into `zdot`.
    pub(super) fn rate_into(
        &mut self,
        smp: Sample<'_>,
        z: &[f64],
        u: &mut [f64],
        zdot: &mut [f64],
    ) {
        self.torque_and_rate(smp, z, u, zdot);
    }

    /// `tau = Y theta + A qdd_r - K_d s` into `u` and `-Gamma Y^T s` into `rate`.
    #[inline]
    fn torque_and_rate(&mut self, smp: Sample<'_>, theta: &[f64], u: &mut [f64], rate: &mut [f64]) {
        let (q, qd, (q_d, qd_d, qdd_d)) = (smp.q, smp.qd, smp.desired);
        let n = q.len();
        let p = PER_LINK * n;
        let w = &mut self.work;
        for i in 0..n {
            let (e, e_dot) = (q[i] - q_d[i], qd[i] - qd_d[i]);
            w.qd_r[i] = qd_d[i] - self.lam[i] * e;
            w.qdd_r[i] = qdd_d[i] - self.lam[i] * e_dot;
            w.s[i] = qd[i] - w.qd_r[i];
        }
        let frames = self.model.frames(q);
        self.model
            .regressor_into(&frames, qd, &w.qd_r, &w.qdd_r, &mut w.y);
        w.yts.fill(0.0);
        for i in 0..n {
            let row = &w.y[i * p..(i + 1) * p];
            let ff: f64 = row.iter().zip(theta).map(|(a, b)| a * b).sum();
            u[i] = ff + w.armature[i] * w.qdd_r[i] - self.kd[i] * w.s[i];
            for (acc, y) in w.yts.iter_mut().zip(row) {
                *acc += y * w.s[i];
            }
        }
        if w.diagonal {
            for c in 0..p {
                rate[c] = -self.gamma[c * p + c] * w.yts[c];
            }
        } else {
            for r in 0..p {
                rate[r] = -(0..p)
                    .map(|c| self.gamma[r * p + c] * w.yts[c])
                    .sum::<f64>();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::exec::Stop;
    use crate::robot::control::Controller;
    use crate::robot::run::{run_final, Disturbance, Integrator, RunSpec};
    use crate::robot::serial::tests::seven_dof;
    use crate::robot::{Robot, Trajectory, TwoLinkArm};
    use nalgebra::DVector;

    fn identity_gain(p: usize, g: f64) -> Vec<f64> {
        (0..p * p)
            .map(|k| if k % (p + 1) == 0 { g } else { 0.0 })
            .collect()
    }

    #[test]
    fn one_step_is_the_slotine_li_law() {
        // the torque from M, C (Christoffel) and G of the model by their own algorithms, and
        // the update -dt Gamma Y^T s, with a full (non-diagonal) Gamma
        let model = seven_dof();
        let p: usize = 70;
        let gamma: Vec<f64> = (0..p * p)
            .map(|k| {
                let (i, j) = (k / p, k % p);
                if i == j {
                    2.0
                } else if i.abs_diff(j) == 1 {
                    0.5
                } else {
                    0.0
                }
            })
            .collect();
        let (lam, kd) = (vec![4.0; 7], vec![3.0; 7]);
        let mut c = AdaptivePassivity::new(model.clone(), lam, kd, gamma.clone(), 1e-3).unwrap();
        assert!(!c.work.diagonal);
        let q = [0.1, -0.4, 0.7, 1.2, -0.3, 0.5, 0.9];
        let qd = [0.5, -1.0, 0.3, 0.8, -0.6, 1.5, -0.2];
        let (q_d, qd_d, qdd_d) = ([0.2; 7], [0.1; 7], [-0.5; 7]);
        let mut u = [0.0; 7];
        let smp = Sample {
            q: &q,
            qd: &qd,
            desired: (&q_d, &qd_d, &qdd_d),
        };
        c.step_into(smp, &mut u).unwrap();
        let qd_r: Vec<f64> = (0..7).map(|i| qd_d[i] - 4.0 * (q[i] - q_d[i])).collect();
        let qdd_r: Vec<f64> = (0..7).map(|i| qdd_d[i] - 4.0 * (qd[i] - qd_d[i])).collect();
        let s = DVector::from_iterator(7, (0..7).map(|i| qd[i] - qd_r[i]));
        let want = model.mass_matrix(&q).unwrap() * DVector::from_column_slice(&qdd_r)
            + model.coriolis_matrix(&q, &qd).unwrap() * DVector::from_column_slice(&qd_r)
            + DVector::from_vec(model.gravity(&q).unwrap())
            - &s * 3.0;
        for i in 0..7 {
            assert!(
                (u[i] - want[i]).abs() < 1e-12 * want.amax(),
                "{i}: {u:?} {want}"
            );
        }
        let y = model.regressor(&q, &qd, &qd_r, &qdd_r).unwrap();
        let g = DMatrix::from_row_slice(p, p, &gamma);
        let step = g * y.transpose() * &s * 1e-3;
        for k in 0..p {
            let moved = c.theta_hat[k] - model.parameters()[k];
            assert!((moved + step[k]).abs() < 1e-14, "{k}");
        }
        c.reset();
        assert_eq!(c.theta_hat, model.parameters());
    }

    #[test]
    fn learns_the_two_link_arm_and_tracks() {
        let arm =
            TwoLinkArm::new([1.0, 1.0], [0.5, 0.5], [0.25, 0.25], [0.02, 0.02], 9.81).unwrap();
        let truth = arm.to_chain().unwrap();
        let theta: Vec<f64> = truth.parameters();
        let guess = truth
            .from_parameters(&theta.iter().map(|v| 0.7 * v).collect::<Vec<_>>())
            .unwrap();
        let traj = Trajectory::sinusoid(vec![0.0; 2], vec![0.8, 0.6], vec![2.0, 3.1], vec![0.0; 2])
            .unwrap();
        let dt = 1e-3;
        let spec = RunSpec {
            t_final: 30.0,
            start: None,
            disturbance: Disturbance::default(),
            integrator: Integrator::RK4,
            torque_limit: None,
            record: [false, false, false, true, false],
            continuous: false,
        };
        let robot = Robot::TwoLink(arm);
        let run = |gain: f64| {
            let c = AdaptivePassivity::new(
                guess.clone(),
                vec![10.0; 2],
                vec![5.0; 2],
                identity_gain(20, gain),
                dt,
            )
            .unwrap();
            run_final(
                &robot,
                &Controller::Adaptive(c),
                &traj,
                dt,
                &spec,
                &Stop::default(),
            )
            .unwrap()
        };
        let late = |e: &[f64]| {
            let n = e.len() / 2;
            e[n - 5000..n]
                .iter()
                .chain(&e[2 * n - 5000..])
                .fold(0.0f64, |m, x| m.max(x.abs()))
        };
        let (fixed, _) = run(1e-12);
        let (adaptive, last) = run(2.0);
        let (e_fixed, e_adaptive) = (late(&fixed.e), late(&adaptive.e));
        assert!(e_fixed > 3e-3, "{e_fixed}");
        assert!(e_adaptive < e_fixed / 50.0, "{e_adaptive} vs {e_fixed}");
        // Y theta_hat against the true torque along the last seconds of the motion
        let Controller::Adaptive(c) = last else {
            panic!()
        };
        let (mut worst, mut before) = (0.0f64, 0.0f64);
        for k in 0..100 {
            let (q, qd, qdd) = traj.eval(25.0 + 0.05 * k as f64);
            let y = truth.regressor(&q, &qd, &qd, &qdd).unwrap();
            let tau = DVector::from_vec(truth.inverse_dynamics(&q, &qd, &qdd).unwrap());
            worst = worst.max((&y * DVector::from_vec(c.theta_hat.clone()) - &tau).amax());
            before = before.max((&y * DVector::from_vec(guess.parameters()) - &tau).amax());
        }
        // 0.12 here: the slow directions are still converging (the 7-DOF test in Python runs
        // longer)
        assert!(worst < 0.2 * before, "{worst} vs {before}");
    }

    #[test]
    fn bad_gains_are_named() {
        let m = seven_dof();
        let ok =
            |g: Vec<f64>| AdaptivePassivity::new(m.clone(), vec![1.0; 7], vec![1.0; 7], g, 1e-3);
        assert!(matches!(ok(vec![1.0; 70]), Err(Error::Dimension(s)) if s.contains("70 x 70")));
        let mut asym = identity_gain(70, 1.0);
        asym[1] = 0.5;
        assert!(matches!(ok(asym), Err(Error::InvalidValue(s)) if s.contains("symmetric")));
        assert!(
            matches!(ok(identity_gain(70, -1.0)), Err(Error::InvalidValue(s)) if s.contains("positive definite"))
        );
        let e = AdaptivePassivity::new(
            m.clone(),
            vec![1.0; 7],
            vec![0.0; 7],
            identity_gain(70, 1.0),
            1e-3,
        );
        assert!(matches!(e, Err(Error::InvalidValue(s)) if s.contains("K_d[0]")));
        let mut c =
            AdaptivePassivity::new(m, vec![1.0; 7], vec![1.0; 7], identity_gain(70, 1.0), 1e-3)
                .unwrap();
        assert!(c.work.diagonal);
        c.theta_hat[3] = f64::NAN;
        assert!(Controller::Adaptive(c).revalidated().is_err());
    }
}
