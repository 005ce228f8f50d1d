//! Desired joint trajectories `q_d(t)` with their first two derivatives, for any number of
//! joints: sinusoids, quintic point-to-point moves, and sampled arrays.

use crate::error::{check_finite, Error, Result};

/// The rest-to-rest quintic's profile `p(s) = 10 s^3 - 15 s^4 + 6 s^5` and its time
/// derivatives at `t`, `s = (t - t0)/(t1 - t0)` clamped to `[0, 1]` (no motion outside).
#[inline(always)]
pub(crate) fn quintic_profile(t0: f64, t1: f64, t: f64) -> (f64, f64, f64) {
    let tt = t1 - t0;
    let s = ((t - t0) / tt).clamp(0.0, 1.0);
    let inside = s > 0.0 && s < 1.0;
    let p = s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
    let dp = if inside {
        30.0 * s * s * (1.0 - s) * (1.0 - s) / tt
    } else {
        0.0
    };
    let ddp = if inside {
        60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / (tt * tt)
    } else {
        0.0
    };
    (p, dp, ddp)
}

/// `(q_d, qd_d, qdd_d)` at one time.
pub type Desired = (Vec<f64>, Vec<f64>, Vec<f64>);

/// A desired trajectory.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Trajectory {
    /// `q_d = c + a sin(w t + phi)` per joint.
    Sinusoid {
        c: Vec<f64>,
        a: Vec<f64>,
        w: Vec<f64>,
        phi: Vec<f64>,
    },
    /// Rest-to-rest quintic from `q0` at `t0` to `q1` at `t1` (zero velocity and acceleration
    /// at both ends): `q0 + (q1 - q0)(10 s^3 - 15 s^4 + 6 s^5)`, `s = (t - t0)/(t1 - t0)`
    /// clamped to `[0, 1]`.
    Quintic {
        q0: Vec<f64>,
        q1: Vec<f64>,
        t0: f64,
        t1: f64,
    },
    /// Samples `q[k]` (and their derivatives) at `t0 + k h`, linearly interpolated, held
    /// beyond the ends.
    Sampled {
        t0: f64,
        h: f64,
        q: Vec<Vec<f64>>,
        qd: Vec<Vec<f64>>,
        qdd: Vec<Vec<f64>>,
    },
}

impl Trajectory {
    /// The same trajectory through its validating constructor: for values that did not come
    /// from one (decoded from a pickle).
    pub fn revalidated(self) -> Result<Self> {
        match self {
            Trajectory::Sinusoid { c, a, w, phi } => Self::sinusoid(c, a, w, phi),
            Trajectory::Quintic { q0, q1, t0, t1 } => Self::quintic(q0, q1, t0, t1),
            Trajectory::Sampled { t0, h, q, qd, qdd } => {
                Self::sampled(t0, h, q, Some(qd), Some(qdd))
            }
        }
    }

    /// Sinusoids, validated: equal lengths, finite.
    pub fn sinusoid(c: Vec<f64>, a: Vec<f64>, w: Vec<f64>, phi: Vec<f64>) -> Result<Self> {
        let n = c.len();
        for (name, v) in [("c", &c), ("a", &a), ("w", &w), ("phi", &phi)] {
            if v.len() != n || n == 0 {
                return Err(Error::Dimension(format!(
                    "sinusoid: {name} has {} entries, c has {n} (one per joint, at least one)",
                    v.len()
                )));
            }
            check_finite(name, v)?;
        }
        // q_d, qd_d = a w, qdd_d = a w^2 must be finite too (w = 1e200 gave qdd = inf).
        if let Some(i) = (0..n).find(|&i| !(a[i] * w[i] * w[i]).is_finite()) {
            return Err(Error::InvalidValue(format!(
                "sinusoid: a w^2 = {:e} * {:e}^2 of joint {i} overflows (qdd_d would be inf)",
                a[i], w[i]
            )));
        }
        Ok(Trajectory::Sinusoid { c, a, w, phi })
    }

    /// A rest-to-rest quintic, validated: `t1 > t0`, equal lengths, finite.
    pub fn quintic(q0: Vec<f64>, q1: Vec<f64>, t0: f64, t1: f64) -> Result<Self> {
        if q0.len() != q1.len() || q0.is_empty() {
            return Err(Error::Dimension(format!(
                "quintic: q0 has {} entries, q1 {}",
                q0.len(),
                q1.len()
            )));
        }
        check_finite("q0", &q0)?;
        check_finite("q1", &q1)?;
        if !(t0.is_finite() && t1.is_finite() && t1 > t0) {
            return Err(Error::InvalidValue(format!(
                "quintic: need finite t0 < t1, got t0 = {t0}, t1 = {t1}"
            )));
        }
        Ok(Trajectory::Quintic { q0, q1, t0, t1 })
    }

    /// Samples `q` (`N x n`) at `t0 + k h`; velocities and accelerations by second-order
    /// central differences (one-sided at the ends) unless given.
    pub fn sampled(
        t0: f64,
        h: f64,
        q: Vec<Vec<f64>>,
        qd: Option<Vec<Vec<f64>>>,
        qdd: Option<Vec<Vec<f64>>>,
    ) -> Result<Self> {
        if !(t0.is_finite() && h.is_finite() && h > 0.0) {
            return Err(Error::InvalidValue(format!(
                "sampled trajectory: need finite t0 and a step h > 0, got t0 = {t0}, h = {h}"
            )));
        }
        if q.len() < 3 {
            return Err(Error::InvalidValue(format!(
                "sampled trajectory: need at least 3 samples, got {}",
                q.len()
            )));
        }
        let n = q[0].len();
        let check = |name: &str, v: &[Vec<f64>]| -> Result<()> {
            if v.len() != q.len() || v.iter().any(|r| r.len() != n) || n == 0 {
                return Err(Error::Dimension(format!(
                    "sampled trajectory: {name} must be {} samples of {n} joints",
                    q.len()
                )));
            }
            v.iter().try_for_each(|r| check_finite(name, r))
        };
        check("q", &q)?;
        let qd = match qd {
            Some(v) => v,
            None => differentiate(&q, h),
        };
        check("qd", &qd)?;
        let qdd = match qdd {
            Some(v) => v,
            None => differentiate(&qd, h),
        };
        check("qdd", &qdd)?;
        Ok(Trajectory::Sampled { t0, h, q, qd, qdd })
    }

    /// Number of joints.
    pub fn n_joints(&self) -> usize {
        match self {
            Trajectory::Sinusoid { c, .. } => c.len(),
            Trajectory::Quintic { q0, .. } => q0.len(),
            Trajectory::Sampled { q, .. } => q[0].len(),
        }
    }

    /// `(q_d, qd_d, qdd_d)` at `t`.
    pub fn eval(&self, t: f64) -> Desired {
        let n = self.n_joints();
        let mut out = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        self.eval_into(t, &mut out.0, &mut out.1, &mut out.2);
        out
    }

    /// [`Trajectory::eval`] into caller-owned slices of `n_joints` (no allocation: the
    /// simulation's inner loop).
    pub fn eval_into(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        match self {
            Trajectory::Sinusoid { c, a, w, phi } => {
                for i in 0..c.len() {
                    let (s, co) = libm::sincos(w[i] * t + phi[i]);
                    q[i] = c[i] + a[i] * s;
                    qd[i] = a[i] * w[i] * co;
                    qdd[i] = -a[i] * w[i] * w[i] * s;
                }
            }
            Trajectory::Quintic { q0, q1, t0, t1 } => {
                let (p, dp, ddp) = quintic_profile(*t0, *t1, t);
                for i in 0..q0.len() {
                    let d = q1[i] - q0[i];
                    q[i] = q0[i] + d * p;
                    qd[i] = d * dp;
                    qdd[i] = d * ddp;
                }
            }
            Trajectory::Sampled {
                t0,
                h,
                q: qs,
                qd: qds,
                qdd: qdds,
            } => {
                let x = ((t - t0) / h).clamp(0.0, (qs.len() - 1) as f64);
                let k = (x.floor() as usize).min(qs.len() - 2);
                let f = x - k as f64;
                for i in 0..qs[0].len() {
                    q[i] = qs[k][i] + (qs[k + 1][i] - qs[k][i]) * f;
                    qd[i] = qds[k][i] + (qds[k + 1][i] - qds[k][i]) * f;
                    qdd[i] = qdds[k][i] + (qdds[k + 1][i] - qdds[k][i]) * f;
                }
            }
        }
    }
}

/// Second-order central differences, second-order one-sided at the ends.
fn differentiate(v: &[Vec<f64>], h: f64) -> Vec<Vec<f64>> {
    let n = v.len();
    (0..n)
        .map(|k| {
            (0..v[0].len())
                .map(|i| {
                    if k == 0 {
                        (-3.0 * v[0][i] + 4.0 * v[1][i] - v[2][i]) / (2.0 * h)
                    } else if k == n - 1 {
                        (3.0 * v[n - 1][i] - 4.0 * v[n - 2][i] + v[n - 3][i]) / (2.0 * h)
                    } else {
                        (v[k + 1][i] - v[k - 1][i]) / (2.0 * h)
                    }
                })
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quintic_boundary_conditions_and_midpoint() {
        let tr = Trajectory::quintic(vec![0.0, 1.0], vec![2.0, -1.0], 1.0, 3.0).unwrap();
        let (q, qd, qdd) = tr.eval(1.0);
        assert_eq!(
            (q, qd, qdd),
            (vec![0.0, 1.0], vec![0.0, 0.0], vec![0.0, 0.0])
        );
        let (q, qd, _) = tr.eval(3.0);
        assert_eq!((q, qd), (vec![2.0, -1.0], vec![0.0, 0.0]));
        // midpoint: half way, peak velocity 15/8 (q1 - q0)/T
        let (q, qd, qdd) = tr.eval(2.0);
        assert!((q[0] - 1.0).abs() < 1e-15 && (qd[0] - 15.0 / 8.0).abs() < 1e-14);
        assert!(qdd[0].abs() < 1e-14);
    }

    #[test]
    fn sampled_sine_derivatives() {
        let h = 1e-3;
        let q: Vec<Vec<f64>> = (0..2001).map(|k| vec![(k as f64 * h).sin()]).collect();
        let tr = Trajectory::sampled(0.0, h, q, None, None).unwrap();
        let (q, qd, qdd) = tr.eval(1.0005);
        let t: f64 = 1.0005;
        assert!((q[0] - t.sin()).abs() < 1e-6);
        assert!((qd[0] - t.cos()).abs() < 1e-6);
        assert!((qdd[0] + t.sin()).abs() < 1e-5);
        assert!(Trajectory::sampled(0.0, 0.0, vec![vec![0.0]; 3], None, None).is_err());
    }
}
