//! Fixed-step integration, written once for both time-domain engines: the DOB loop of Fig. 2
//! ([`crate::sim`], a first-order state `x' = f(x, frac)`) and the robots of section 4
//! ([`crate::robot`], eq. 63's `qdd = f(q, qd)`, stacked as `x = (q, qd)`). Inputs between
//! grid points (a held torque, an interpolated reference) are the caller's: `f` gets the
//! fraction `frac` of the step it is evaluated at.
//!
//! The vectors are generic ([`Vector`]): a fixed-size array for the closed-form two-link arm,
//! so that a step unrolls over its joints and stays in registers, a `Vec` for everything else.

// Index loops read as the RK4 formulas.
#![allow(clippy::needless_range_loop)]

use std::ops::{Index, IndexMut};

use crate::error::{Error, Result};

/// How a time-domain engine steps its state between grid points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integrator {
    /// The exact zero- or first-order-hold discretisation: LTI loops only (the DOB loop's
    /// engine; a robot's dynamics are nonlinear).
    Exact,
    /// Classical RK4 with `substeps` steps per grid step (MuJoCo's `integrator="RK4"` for one
    /// substep), the input held or interpolated by the caller.
    Rk4 {
        /// Steps per grid step, in `1..=1_000_000`.
        substeps: usize,
    },
    /// Semi-implicit (symplectic) Euler of a mechanical state: `qd += dt qdd(q, qd)`, then
    /// `q += dt qd` (MuJoCo's default `Euler` without damping). Second-order states only.
    SemiImplicitEuler,
}

impl Integrator {
    /// RK4 with one step per grid step.
    pub const RK4: Self = Self::Rk4 { substeps: 1 };

    /// Refuses a substep count outside `1..=1_000_000`.
    pub fn validate(&self) -> Result<()> {
        if let Self::Rk4 { substeps } = *self {
            if substeps == 0 || substeps > 1_000_000 {
                return Err(Error::InvalidValue(format!(
                    "substeps must be in 1..=1000000, got {substeps}"
                )));
            }
        }
        Ok(())
    }
}

/// A state vector: `[f64; N]` or `Vec<f64>`.
pub trait Vector:
    Clone + Index<usize, Output = f64> + IndexMut<usize> + AsRef<[f64]> + AsMut<[f64]>
{
    /// `n` zeros (`n` is `N` for an array).
    fn zeros(n: usize) -> Self;
}

impl<const N: usize> Vector for [f64; N] {
    #[inline]
    fn zeros(n: usize) -> Self {
        debug_assert_eq!(n, N);
        [0.0; N]
    }
}

impl Vector for Vec<f64> {
    #[inline]
    fn zeros(n: usize) -> Self {
        vec![0.0; n]
    }
}

/// A vector with one entry per joint, and the vector of the stacked state `(q, qd)`.
pub trait JointVec: Vector {
    /// Twice as long: `(q, qd)`.
    type State: Vector;
}

impl JointVec for [f64; 2] {
    type State = [f64; 4];
}

impl JointVec for Vec<f64> {
    type State = Vec<f64>;
}

/// Scratch of classical RK4 steps of `x' = f(x, frac)`, allocated once per run.
#[derive(Clone, Debug)]
pub struct Rk4<V> {
    k: [V; 4],
    xs: V,
}

impl<V: Vector> Rk4<V> {
    /// Scratch for states of length `n`.
    pub fn new(n: usize) -> Self {
        Self {
            k: std::array::from_fn(|_| V::zeros(n)),
            xs: V::zeros(n),
        }
    }

    /// One step of `h` from `x` in place; `f(x, frac, xdot)` writes the derivative at the
    /// fraction `frac` (0, 1/2 or 1) of the step.
    #[inline(always)]
    pub fn step<F>(&mut self, x: &mut V, h: f64, mut f: F) -> Result<()>
    where
        F: FnMut(&[f64], f64, &mut [f64]) -> Result<()>,
    {
        let n = x.as_ref().len();
        let [k1, k2, k3, k4] = &mut self.k;
        let xs = &mut self.xs;
        f(x.as_ref(), 0.0, k1.as_mut())?;
        for i in 0..n {
            xs[i] = x[i] + 0.5 * h * k1[i];
        }
        f(xs.as_ref(), 0.5, k2.as_mut())?;
        for i in 0..n {
            xs[i] = x[i] + 0.5 * h * k2[i];
        }
        f(xs.as_ref(), 0.5, k3.as_mut())?;
        for i in 0..n {
            xs[i] = x[i] + h * k3[i];
        }
        f(xs.as_ref(), 1.0, k4.as_mut())?;
        for i in 0..n {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        Ok(())
    }
}

/// Scratch of steps of a mechanical state `x = (q, qd)` (stacked: `q = x[..n]`,
/// `qd = x[n..]`) with `qdd = accel(q, qd)`: RK4 on the stacked state or semi-implicit Euler,
/// allocated once per run.
#[derive(Clone, Debug)]
pub struct Mechanical<V: JointVec> {
    rk: Rk4<V::State>,
    a: V,
}

impl<V: JointVec> Mechanical<V> {
    /// Scratch for `n` joints.
    pub fn new(n: usize) -> Self {
        Self {
            rk: Rk4::new(2 * n),
            a: V::zeros(n),
        }
    }

    /// One grid step of `dt` from `x = (q, qd)` in place; `accel(q, qd, qdd)` writes the
    /// acceleration (the held torque is the caller's).
    #[inline(always)]
    pub fn step<F>(
        &mut self,
        integrator: Integrator,
        x: &mut V::State,
        dt: f64,
        mut accel: F,
    ) -> Result<()>
    where
        F: FnMut(&[f64], &[f64], &mut [f64]) -> Result<()>,
    {
        let n = self.a.as_ref().len();
        match integrator {
            Integrator::Rk4 { substeps } => {
                let h = dt / substeps as f64;
                for _ in 0..substeps {
                    // (q, qd)' = (qd, qdd)
                    self.rk.step(x, h, |x, _, dx| {
                        dx[..n].copy_from_slice(&x[n..]);
                        accel(&x[..n], &x[n..], &mut dx[n..])
                    })?;
                }
            }
            Integrator::SemiImplicitEuler => {
                let a = &mut self.a;
                let xs = x.as_ref();
                accel(&xs[..n], &xs[n..], a.as_mut())?;
                for i in 0..n {
                    x[n + i] += dt * a[i];
                    x[i] += dt * x[n + i];
                }
            }
            Integrator::Exact => {
                return Err(Error::InvalidValue(
                    "exact stepping needs an LTI system and a robot's dynamics are nonlinear: use rk4 or semi_implicit_euler".into(),
                ))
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
            a[1] = -q[1];
            Ok(())
        };
        let mut x = [1.0, 0.0, 0.5, 0.0]; // (q, qd)
        Mechanical::<[f64; 2]>::new(2)
            .step(Integrator::RK4, &mut x, h, f)
            .unwrap();
        assert!((x[0] - (c4 * 1.0 + s4 * 0.5)).abs() < 1e-15);
        assert!((x[2] - (-s4 * 1.0 + c4 * 0.5)).abs() < 1e-15);
        let mut xv = vec![1.0, 0.0, 0.5, 0.0];
        Mechanical::<Vec<f64>>::new(2)
            .step(Integrator::RK4, &mut xv, h, f)
            .unwrap();
        assert_eq!(xv[..], x[..]);
    }

    /// A coupled, damped two-joint system `qdd = -K q - C qd` is linear: one RK4 step of
    /// `x = (q, qd)` is `T(hA) x` with `T` the degree-4 Taylor polynomial of `exp` and
    /// `A = [[0, I], [-K, -C]]` (computed here with nalgebra, not by the stepper's formulas).
    /// Every stage's position and velocity and the cross-joint terms enter it; two substeps
    /// are `T(hA/2)^2`.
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
        let taylor = |ha: Matrix4<f64>| {
            Matrix4::identity() + ha + ha * ha / 2.0 + ha * ha * ha / 6.0 + ha * ha * ha * ha / 24.0
        };
        let x0 = Vector4::new(0.3, -0.8, 1.1, 0.4);
        let t2 = taylor(a * (h / 2.0));
        for (substeps, x1) in [(1, taylor(a * h) * x0), (2, t2 * t2 * x0)] {
            let mut x = [x0[0], x0[1], x0[2], x0[3]];
            Mechanical::<[f64; 2]>::new(2)
                .step(Integrator::Rk4 { substeps }, &mut x, h, f)
                .unwrap();
            for i in 0..4 {
                assert!(
                    (x[i] - x1[i]).abs() < 1e-15,
                    "x[{i}]: {} vs {}",
                    x[i],
                    x1[i]
                );
            }
        }
    }

    #[test]
    fn semi_implicit_euler_updates_velocity_first() {
        let f = |q: &[f64], _: &[f64], a: &mut [f64]| {
            a[0] = -q[0];
            Ok(())
        };
        let mut x = vec![1.0, 0.0];
        Mechanical::<Vec<f64>>::new(1)
            .step(Integrator::SemiImplicitEuler, &mut x, 0.1, f)
            .unwrap();
        assert_eq!(x[1], -0.1);
        assert!((x[0] - (1.0 - 0.01)).abs() < 1e-16);
    }

    #[test]
    fn exact_is_refused_for_a_mechanical_state_and_substeps_are_checked() {
        let f = |_: &[f64], _: &[f64], _: &mut [f64]| Ok(());
        let mut x = vec![1.0, 0.0];
        let r = Mechanical::<Vec<f64>>::new(1).step(Integrator::Exact, &mut x, 0.1, f);
        assert!(matches!(r, Err(Error::InvalidValue(_))));
        for substeps in [0, 1_000_001] {
            assert!(Integrator::Rk4 { substeps }.validate().is_err());
        }
        assert!(Integrator::RK4.validate().is_ok());
    }
}
