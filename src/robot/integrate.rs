//! One integration step of `qdd = f(q, qd)` with the torque held (zero-order hold), written
//! once for every robot. The joint vectors are generic ([`JointVec`]): a fixed-size array for
//! the closed-form two-link arm, so that the step unrolls over its two joints and stays in
//! registers (the simulation's inner loop), a `Vec` for serial chains of any length.

// Index loops read as the RK4 formulas.
#![allow(clippy::needless_range_loop)]

use std::ops::{Index, IndexMut};

use crate::error::Result;

/// Integration of the robot between samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integrator {
    /// Classical RK4 with the torque held (MuJoCo's `integrator="RK4"`).
    Rk4,
    /// Semi-implicit (symplectic) Euler: `qd += dt qdd(q, qd)`, then `q += dt qd` (MuJoCo's
    /// default `Euler` without damping).
    SemiImplicitEuler,
}

/// A vector with one entry per joint: `[f64; N]` or `Vec<f64>`.
pub trait JointVec:
    Clone + Index<usize, Output = f64> + IndexMut<usize> + AsRef<[f64]> + AsMut<[f64]>
{
    /// A copy of `v` (whose length the caller has checked).
    fn from_slice(v: &[f64]) -> Self;
}

impl<const N: usize> JointVec for [f64; N] {
    #[inline]
    fn from_slice(v: &[f64]) -> Self {
        let mut a = [0.0; N];
        a.copy_from_slice(v);
        a
    }
}

impl JointVec for Vec<f64> {
    #[inline]
    fn from_slice(v: &[f64]) -> Self {
        v.to_vec()
    }
}

/// Scratch of one step: the RK4 stage slopes and states, allocated once per run.
#[derive(Clone, Debug)]
pub struct Stages<V> {
    a: [V; 4],
    qs: V,
    v: [V; 3],
}

impl<V: JointVec> Stages<V> {
    /// Scratch shaped like `like`.
    pub fn new(like: &V) -> Self {
        Self {
            a: std::array::from_fn(|_| like.clone()),
            qs: like.clone(),
            v: std::array::from_fn(|_| like.clone()),
        }
    }

    /// One step of `dt` from `(q, qd)` in place; `accel(q, qd, qdd)` writes the acceleration
    /// (the held torque is the caller's).
    #[inline(always)]
    pub fn step<F>(
        &mut self,
        integrator: Integrator,
        q: &mut V,
        qd: &mut V,
        dt: f64,
        mut accel: F,
    ) -> Result<()>
    where
        F: FnMut(&[f64], &[f64], &mut [f64]) -> Result<()>,
    {
        let n = q.as_ref().len();
        let [a1, a2, a3, a4] = &mut self.a;
        let [v2, v3, v4] = &mut self.v;
        let qs = &mut self.qs;
        match integrator {
            Integrator::Rk4 => {
                let h2 = 0.5 * dt;
                accel(q.as_ref(), qd.as_ref(), a1.as_mut())?;
                for i in 0..n {
                    qs[i] = q[i] + h2 * qd[i];
                    v2[i] = qd[i] + h2 * a1[i];
                }
                accel(qs.as_ref(), v2.as_ref(), a2.as_mut())?;
                for i in 0..n {
                    qs[i] = q[i] + h2 * v2[i];
                    v3[i] = qd[i] + h2 * a2[i];
                }
                accel(qs.as_ref(), v3.as_ref(), a3.as_mut())?;
                for i in 0..n {
                    qs[i] = q[i] + dt * v3[i];
                    v4[i] = qd[i] + dt * a3[i];
                }
                accel(qs.as_ref(), v4.as_ref(), a4.as_mut())?;
                for i in 0..n {
                    q[i] += dt / 6.0 * (qd[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
                    qd[i] += dt / 6.0 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i]);
                }
            }
            Integrator::SemiImplicitEuler => {
                accel(q.as_ref(), qd.as_ref(), a1.as_mut())?;
                for i in 0..n {
                    qd[i] += dt * a1[i];
                    q[i] += dt * qd[i];
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The harmonic oscillator `qdd = -q`: one RK4 step multiplies `(q, qd)` by the degree-4
    /// Taylor polynomial of the exact rotation, `1 - h^2/2 + h^4/24` on the diagonal and
    /// `h - h^3/6` off it; fixed-size and `Vec` storage agree bit for bit.
    #[test]
    fn rk4_is_the_degree_four_taylor_step() {
        let h = 0.1_f64;
        let (c4, s4) = (1.0 - h * h / 2.0 + h.powi(4) / 24.0, h - h.powi(3) / 6.0);
        let f = |q: &[f64], _: &[f64], a: &mut [f64]| {
            a[0] = -q[0];
            Ok(())
        };
        let (mut q, mut qd) = ([1.0], [0.5]);
        Stages::new(&q)
            .step(Integrator::Rk4, &mut q, &mut qd, h, f)
            .unwrap();
        assert!((q[0] - (c4 * 1.0 + s4 * 0.5)).abs() < 1e-15);
        assert!((qd[0] - (-s4 * 1.0 + c4 * 0.5)).abs() < 1e-15);
        let (mut qv, mut qdv) = (vec![1.0], vec![0.5]);
        Stages::new(&qv)
            .step(Integrator::Rk4, &mut qv, &mut qdv, h, f)
            .unwrap();
        assert_eq!((qv[0], qdv[0]), (q[0], qd[0]));
    }

    /// A coupled, damped two-joint system `qdd = -K q - C qd` is linear: one RK4 step of
    /// `x = (q, qd)` is `T(hA) x` with `T` the degree-4 Taylor polynomial of `exp` and
    /// `A = [[0, I], [-K, -C]]` (computed here with nalgebra, not by the stepper's formulas).
    /// Every stage's position and velocity and the cross-joint terms enter it.
    #[test]
    fn rk4_step_of_a_coupled_damped_system() {
        use nalgebra::{Matrix4, Vector4};
        let (k, c) = ([[4.0, -1.5], [-1.5, 3.0]], [[0.7, 0.2], [0.3, 0.5]]);
        let f = |q: &[f64], v: &[f64], a: &mut [f64]| {
            for i in 0..2 {
                a[i] = -(k[i][0] * q[0] + k[i][1] * q[1]) - (c[i][0] * v[0] + c[i][1] * v[1]);
            }
            Ok(())
        };
        let h = 0.05;
        let mut a = Matrix4::zeros();
        a[(0, 2)] = 1.0;
        a[(1, 3)] = 1.0;
        for i in 0..2 {
            for j in 0..2 {
                a[(2 + i, j)] = -k[i][j];
                a[(2 + i, 2 + j)] = -c[i][j];
            }
        }
        let ha = a * h;
        let t = Matrix4::identity()
            + ha
            + ha * ha / 2.0
            + ha * ha * ha / 6.0
            + ha * ha * ha * ha / 24.0;
        let x0 = Vector4::new(0.3, -0.8, 1.1, 0.4);
        let x1 = t * x0;
        let (mut q, mut qd) = ([x0[0], x0[1]], [x0[2], x0[3]]);
        Stages::new(&q)
            .step(Integrator::Rk4, &mut q, &mut qd, h, f)
            .unwrap();
        for i in 0..2 {
            assert!(
                (q[i] - x1[i]).abs() < 1e-15,
                "q[{i}]: {} vs {}",
                q[i],
                x1[i]
            );
            assert!(
                (qd[i] - x1[2 + i]).abs() < 1e-15,
                "qd[{i}]: {} vs {}",
                qd[i],
                x1[2 + i]
            );
        }
    }

    #[test]
    fn semi_implicit_euler_updates_velocity_first() {
        let f = |q: &[f64], _: &[f64], a: &mut [f64]| {
            a[0] = -q[0];
            Ok(())
        };
        let (mut q, mut qd) = ([1.0], [0.0]);
        Stages::new(&q)
            .step(Integrator::SemiImplicitEuler, &mut q, &mut qd, 0.1, f)
            .unwrap();
        assert_eq!(qd[0], -0.1);
        assert!((q[0] - (1.0 - 0.01)).abs() < 1e-16);
    }
}
