//! The general linear tracking law of eq. (73), `u_a = F_1^-1(s) e + F_2^-1(s) q_d`, per joint.
//!
//! What eq. (73) asks of `F_1`, `F_2` (derived here; the paper states "strictly proper and
//! stable", which eq. (71) itself does not meet: its `F_2 = 1/s^2` is not stable). With the
//! DOB doing its job the joint is `qdd = u_a`, so with `F_1^-1 = n_1/d_1`
//!
//! `(s^2 - F_1^-1(s)) e = (F_2^-1(s) - s^2) q_d`,
//!
//! and the tracking loop's poles are the roots of `s^2 d_1 - n_1`: they must be in the open left
//! half plane. The same polynomial decides the passivity argument of section 4.4: the
//! passivity form (eq. 70) holds for any `u_a` (`qd_r' = u_a`, `e_v = qd - qd_r`), and from
//! `e_v = ((s^2 - F_1^-1)/s) e + ((s^2 - F_2^-1)/s) q_d` the error is
//! `e = s d_1 / (s^2 d_1 - n_1) e_v + (F_2^-1 - s^2) / (s^2 - F_1^-1) q_d`: bounded by the
//! passivity bound on `e_v` exactly when `s^2 d_1 - n_1` is Hurwitz (the transfer function is
//! strictly proper whenever `F_1^-1` needs at most `e_dot`). Where it is not (e.g. a pure
//! `F_1^-1 = -k`: poles at `+-j sqrt(k)`) the law has no stability guarantee and is refused.
//! The feedforward `F_2^-1` acts outside the loop: its poles must be stable; `F_2^-1 = s^2`
//! (the default) is what makes the tracking exact, `e -> 0` for any `q_d`.
//!
//! Eq. (71) is `F_1^-1 = -(2 zeta lam s + lam^2)`, `F_2^-1 = s^2`.
//!
//! Sampled: each `F^-1` is split into its polynomial part (on `e`, `e_dot`, measured at the
//! sample, and `q_d`, `qd_d`, `qdd_d`, known) and a strictly proper remainder, a state-space
//! filter stepped by zero-order hold on the sampled input, exactly like the DOB filter.

// Index loops over the filter states read as the equations they implement.
#![allow(clippy::needless_range_loop)]

use crate::discrete::{c2d, Method};
use crate::error::{check_finite, Error, Result};
use crate::poly::Poly;
use crate::ss::{tf_to_ss, Form};
use crate::tf::TransferFunction;

/// A strictly proper SISO filter sampled by zero-order hold: `y = c x`, `x+ = phi x + gamma w`.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
struct Filter {
    phi: Vec<f64>,
    gamma: Vec<f64>,
    c: Vec<f64>,
    x: Vec<f64>,
    #[serde(skip)]
    next: Vec<f64>,
}

impl Filter {
    /// The filter `num/den` (strictly proper) sampled by ZOH at `dt` (`dt = None`: the
    /// continuous realisation itself, `phi = A`, `gamma = B`, for [`JointLaw::derivative`]).
    fn realise(num: &Poly, den: &Poly, dt: Option<f64>) -> Result<Self> {
        if num.is_zero() {
            return Ok(Self::default());
        }
        let g = TransferFunction::new(num.clone(), den.clone(), None)?;
        let mut d = tf_to_ss(&g, Form::Controller)?;
        if let Some(dt) = dt {
            d = c2d(&d, dt, Method::Zoh)?;
        }
        let k = d.n_states();
        Ok(Self {
            phi: (0..k * k).map(|i| d.a()[(i / k, i % k)]).collect(),
            gamma: (0..k).map(|i| d.b()[(i, 0)]).collect(),
            c: (0..k).map(|i| d.c()[(0, i)]).collect(),
            x: vec![0.0; k],
            next: vec![0.0; k],
        })
    }

    /// `c x` and `x' = phi x + gamma w` at the state `x` (a continuous realisation).
    fn rate(&self, x: &[f64], w: f64, xdot: &mut [f64]) -> f64 {
        let k = x.len();
        for i in 0..k {
            xdot[i] = self.gamma[i] * w + (0..k).map(|j| self.phi[i * k + j] * x[j]).sum::<f64>();
        }
        self.c.iter().zip(x).map(|(c, x)| c * x).sum()
    }

    #[inline]
    fn output(&self) -> f64 {
        self.c.iter().zip(&self.x).map(|(c, x)| c * x).sum()
    }

    #[inline]
    fn advance(&mut self, w: f64) {
        let k = self.x.len();
        if k == 0 {
            return;
        }
        self.next.resize(k, 0.0); // a no-op after the first step (skipped by serde)
        for i in 0..k {
            self.next[i] =
                self.gamma[i] * w + (0..k).map(|j| self.phi[i * k + j] * self.x[j]).sum::<f64>();
        }
        std::mem::swap(&mut self.x, &mut self.next);
    }
}

/// Eq. (73) for one joint (module docs).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JointLaw {
    /// `F_1` as given: descending numerator and denominator coefficients.
    pub f1: [Vec<f64>; 2],
    /// `F_2` as given.
    pub f2: [Vec<f64>; 2],
    /// `F_1^-1`'s polynomial part on `(e, e_dot)`.
    e_poly: [f64; 2],
    e_filter: Filter,
    /// `F_2^-1`'s polynomial part on `(q_d, qd_d, qdd_d)`.
    d_poly: [f64; 3],
    d_filter: Filter,
    /// The continuous realisations of the two filters (continuous-time runs).
    #[serde(default)]
    e_rate: Filter,
    #[serde(default)]
    d_rate: Filter,
}

fn tf_from(pair: &[Vec<f64>; 2]) -> Result<TransferFunction> {
    TransferFunction::new(
        Poly::from_descending(&pair[0])?,
        Poly::from_descending(&pair[1])?,
        None,
    )
}

/// The polynomial part (ascending, `len` terms) and the strictly proper remainder of `g`.
fn split(g: &TransferFunction, len: usize) -> Result<(Vec<f64>, Poly)> {
    let (q, r) = g.num().div_rem(g.den())?;
    let mut poly = q.coeffs().to_vec();
    poly.resize(len, 0.0);
    Ok((poly, r))
}

/// The rightmost root of `p` not safely in the open left half plane: a root on the imaginary
/// axis comes out of the root finder with a real part of rounding size and either sign.
fn rightmost(p: &Poly) -> Result<Option<num_complex::Complex64>> {
    let roots = p.roots()?;
    Ok(roots
        .into_iter()
        .filter(|r| r.re >= -1e-9 * r.norm().max(1.0))
        .max_by(|a, b| a.re.total_cmp(&b.re)))
}

impl JointLaw {
    /// The law of joint `joint` from `F_1`, `F_2` (continuous time), sampled every `dt`.
    pub fn new(f1: [Vec<f64>; 2], f2: [Vec<f64>; 2], dt: f64, joint: usize) -> Result<Self> {
        let name = |f: &str| format!("{f} of joint {joint}");
        for (f, pair) in [("F1", &f1), ("F2", &f2)] {
            check_finite(&name(f), &pair[0])?;
            check_finite(&name(f), &pair[1])?;
        }
        let inverse = |f: &str, pair: &[Vec<f64>; 2], most: usize| -> Result<TransferFunction> {
            let g = tf_from(pair)?;
            if g.is_zero() {
                return Err(Error::InvalidValue(format!("{} is zero", name(f))));
            }
            let inv = g.inv()?.minreal(None)?;
            let excess = inv.num().degree() as i64 - inv.den().degree() as i64;
            if excess > most as i64 {
                return Err(Error::InvalidValue(format!(
                    "{} has relative degree {excess}: its inverse would need derivative {excess} of its input, at most {most} is available ({})",
                    name(f),
                    if most == 1 { "e and e_dot are measured" } else { "the trajectory gives q_d, qd_d, qdd_d" }
                )));
            }
            Ok(inv)
        };
        let a = inverse("F1", &f1, 1)?;
        let b = inverse("F2", &f2, 2)?;
        // the tracking loop s^2 d_1 - n_1 must be Hurwitz (module docs)
        let char_poly = a.den().shift_up(2).try_sub(a.num())?;
        if let Some(r) = rightmost(&char_poly)? {
            return Err(Error::InvalidValue(format!(
                "eq. (73), joint {joint}: the tracking loop (s^2 - F1^-1(s)) e = ... has a pole at {:.6} {:+.6}j (s^2 d1 - n1 must be Hurwitz): no stability guarantee",
                r.re, r.im
            )));
        }
        if let Some(r) = rightmost(b.den())? {
            return Err(Error::InvalidValue(format!(
                "eq. (73), joint {joint}: F2^-1 acts on q_d outside the loop and has a pole at {:.6} {:+.6}j (F2 must have its zeros in the left half plane)",
                r.re, r.im
            )));
        }
        let (ep, er) = split(&a, 2)?;
        let (dp, dr) = split(&b, 3)?;
        Ok(Self {
            e_poly: [ep[0], ep[1]],
            e_filter: Filter::realise(&er, a.den(), Some(dt))?,
            d_poly: [dp[0], dp[1], dp[2]],
            d_filter: Filter::realise(&dr, b.den(), Some(dt))?,
            e_rate: Filter::realise(&er, a.den(), None)?,
            d_rate: Filter::realise(&dr, b.den(), None)?,
            f1,
            f2,
        })
    }

    /// The same law rebuilt from `F_1`, `F_2` with the filter states carried over.
    pub fn revalidated(self, dt: f64, joint: usize) -> Result<Self> {
        let mut fresh = Self::new(self.f1, self.f2, dt, joint)?;
        for (new, old, what) in [
            (&mut fresh.e_filter.x, self.e_filter.x, "e filter"),
            (&mut fresh.d_filter.x, self.d_filter.x, "q_d filter"),
        ] {
            if old.len() != new.len() {
                return Err(Error::Dimension(format!(
                    "controller state: the {what} of joint {joint} has {} states, expected {}",
                    old.len(),
                    new.len()
                )));
            }
            check_finite(what, &old)?;
            *new = old;
        }
        Ok(fresh)
    }

    /// The polynomial part of `F_1^-1` on `(e, e_dot)`: `(a0, a1)`.
    pub fn e_poly(&self) -> [f64; 2] {
        self.e_poly
    }

    /// Zero filter states.
    pub fn reset(&mut self) {
        self.e_filter.x.fill(0.0);
        self.d_filter.x.fill(0.0);
    }

    /// The number of filter states of the continuous law (`e` filter first).
    pub fn n_states(&self) -> usize {
        self.e_rate.x.len() + self.d_rate.x.len()
    }

    /// The sampled filters take the continuous state `z` (the same coordinates: ZOH keeps them).
    pub fn load_state(&mut self, z: &[f64]) {
        let k = self.e_filter.x.len();
        self.e_filter.x.copy_from_slice(&z[..k]);
        self.d_filter.x.copy_from_slice(&z[k..]);
    }

    /// Continuous time: `u_a` at the filter state `z` ([`n_states`](Self::n_states)) and
    /// `z'` into `zdot`.
    #[inline]
    pub fn derivative(
        &self,
        e: f64,
        e_dot: f64,
        desired: (f64, f64, f64),
        z: &[f64],
        zdot: &mut [f64],
    ) -> f64 {
        let (q_d, qd_d, qdd_d) = desired;
        let k = self.e_rate.x.len();
        let [a0, a1] = self.e_poly;
        let [b0, b1, b2] = self.d_poly;
        let ye = self.e_rate.rate(&z[..k], e, &mut zdot[..k]);
        let yd = self.d_rate.rate(&z[k..], q_d, &mut zdot[k..]);
        a0 * e + a1 * e_dot + ye + b0 * q_d + b1 * qd_d + b2 * qdd_d + yd
    }

    /// `u_a` at this sample, then the filters' step.
    #[inline]
    pub fn step(&mut self, e: f64, e_dot: f64, desired: (f64, f64, f64)) -> f64 {
        let (q_d, qd_d, qdd_d) = desired;
        let [a0, a1] = self.e_poly;
        let [b0, b1, b2] = self.d_poly;
        let u = a0 * e
            + a1 * e_dot
            + self.e_filter.output()
            + b0 * q_d
            + b1 * qd_d
            + b2 * qdd_d
            + self.d_filter.output();
        self.e_filter.advance(e);
        self.d_filter.advance(q_d);
        u
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::control::{Controller, DobTracking, Tracking};

    fn pair(num: &[f64], den: &[f64]) -> [Vec<f64>; 2] {
        [num.to_vec(), den.to_vec()]
    }

    #[test]
    fn eq_71_is_the_special_case() {
        let (zeta, lam, dt) = ([0.9, 0.7], [20.0, 25.0], 1e-3);
        let f1 = (0..2)
            .map(|i| pair(&[-1.0], &[2.0 * zeta[i] * lam[i], lam[i] * lam[i]]))
            .collect();
        let f2 = vec![pair(&[1.0], &[1.0, 0.0, 0.0]); 2];
        let general = Tracking::linear(f1, f2, dt).unwrap();
        let eq71 = Tracking::new(zeta.to_vec(), lam.to_vec()).unwrap();
        let dob = |law| {
            Controller::Dob(
                DobTracking::new(vec![0.5, 0.1], vec![0.01, 0.02], law, None, dt).unwrap(),
            )
        };
        let (mut a, mut b) = (dob(eq71), dob(general));
        for k in 0..200 {
            let t = k as f64 * 1e-3;
            let (q, qd) = ([t.sin(), 0.3 * t], [t.cos(), 0.3]);
            let des = (vec![0.1, 0.2], vec![-0.4, 0.5], vec![1.5, -2.0]);
            let (ua, ub) = (
                a.step(&q, &qd, &des).unwrap(),
                b.step(&q, &qd, &des).unwrap(),
            );
            for i in 0..2 {
                assert!(
                    (ua[i] - ub[i]).abs() <= 1e-14 * ua[i].abs().max(1.0),
                    "{k}: {ua:?} {ub:?}"
                );
            }
        }
    }

    #[test]
    fn integral_action_is_the_sampled_integrator() {
        // F1^-1 = -(kd s + kp + ki/s): F1 = -s / (kd s^2 + kp s + ki); 1/s by ZOH is
        // x[k+1] = x[k] + dt e[k]
        let (kp, kd, ki, dt) = (100.0, 20.0, 300.0, 1e-3);
        let mut law = JointLaw::new(
            pair(&[-1.0, 0.0], &[kd, kp, ki]),
            pair(&[1.0], &[1.0, 0.0, 0.0]),
            dt,
            0,
        )
        .unwrap();
        let mut integral = 0.0;
        for k in 0..50 {
            let (e, e_dot) = ((0.1 * k as f64).sin(), 0.3 - 0.01 * k as f64);
            let want = -kp * e - kd * e_dot - ki * integral + 2.5;
            let got = law.step(e, e_dot, (0.7, -0.2, 2.5));
            assert!(
                (got - want).abs() < 1e-12 * want.abs().max(1.0),
                "{k}: {got} {want}"
            );
            integral += dt * e;
        }
        law.reset();
        assert_eq!(law.step(0.0, 0.0, (0.0, 0.0, 0.0)), 0.0);
    }

    #[test]
    fn a_filtered_derivative_steps_like_its_continuous_response() {
        // F1^-1 = -(kd s + kp) w/(s + w) = -kd w + (kd w^2 - kp w)/(s + w): with e held at 1
        // the ZOH samples the step response exactly
        let (kp, kd, w, dt) = (100.0, 20.0, 200.0, 1e-3);
        let f1 = pair(&[-1.0, -w], &[kd * w, kp * w]);
        let mut law = JointLaw::new(f1, pair(&[1.0], &[1.0, 0.0, 0.0]), dt, 0).unwrap();
        for k in 0..100 {
            let t = k as f64 * dt;
            let want = -kd * w + (kd * w * w - kp * w) / w * (1.0 - (-w * t).exp());
            let got = law.step(1.0, 0.0, (0.0, 0.0, 0.0));
            assert!((got - want).abs() < 1e-11 * want.abs(), "{k}: {got} {want}");
        }
    }

    #[test]
    fn laws_without_a_stability_guarantee_are_refused() {
        let f2 = pair(&[1.0], &[1.0, 0.0, 0.0]);
        let err = |f1: [Vec<f64>; 2], f2: [Vec<f64>; 2]| {
            JointLaw::new(f1, f2, 1e-3, 3).unwrap_err().to_string()
        };
        // a pure P on e: s^2 + k, poles on the imaginary axis
        let e = err(pair(&[-1.0], &[100.0]), f2.clone());
        assert!(
            e.contains("joint 3") && e.contains("0.000000 +10.000000j"),
            "{e}"
        );
        // positive feedback on e: s^2 - 2 s - 1 has a root at 1 + sqrt(2)
        assert!(err(pair(&[1.0], &[2.0, 1.0]), f2.clone()).contains("pole at 2.414"));
        // F1 of relative degree 2 needs e_ddot
        assert!(err(pair(&[-1.0], &[1.0, 2.0, 1.0]), f2.clone()).contains("relative degree 2"));
        // F2 with a right-half-plane zero: its inverse diverges on q_d
        let e = err(
            pair(&[-1.0], &[2.0, 1.0]),
            pair(&[1.0, -3.0], &[1.0, 0.0, 0.0, 0.0]),
        );
        assert!(e.contains("F2^-1") && e.contains("pole at 3.000000"), "{e}");
        assert!(err(pair(&[0.0], &[1.0]), f2.clone()).contains("F1 of joint 3 is zero"));
        assert!(err(pair(&[f64::NAN], &[1.0]), f2).contains("F1 of joint 3"));
    }
}
