//! The planar two-link arm in closed form (the usual textbook model), gravity in the plane.
//!
//! Joint 1 is the absolute angle of link 1 from the x axis, joint 2 the angle of link 2
//! relative to link 1; gravity `g` acts along `-y`. With `h = m2 l1 lc2`:
//! `M = [[a + 2 h cos q2, b + h cos q2], [b + h cos q2, b]]`, `a = I1 + I2 + m1 lc1^2 +
//! m2 (l1^2 + lc2^2)`, `b = I2 + m2 lc2^2`; the Christoffel-form Coriolis matrix
//! `C = h sin q2 [[-qd2, -(qd1 + qd2)], [qd1, 0]]`, for which `Mdot - 2 C` is skew-symmetric;
//! `G = g [(m1 lc1 + m2 l1) cos q1 + m2 lc2 cos(q1 + q2), m2 lc2 cos(q1 + q2)]`.

use nalgebra::{Matrix3, Vector3};

use crate::error::{check_finite, Error, Result};
use crate::robot::{Link, SerialChain};

/// Parameters of the planar two-link arm.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TwoLinkArm {
    /// Link masses, kg.
    pub m: [f64; 2],
    /// Link lengths (joint to joint), m.
    pub l: [f64; 2],
    /// Centre-of-mass distances from each link's joint, m.
    pub lc: [f64; 2],
    /// Link inertias about the centre of mass, perpendicular to the plane, kg m^2.
    pub inertia: [f64; 2],
    /// Gravity, m/s^2, along -y.
    pub g: f64,
}

type V2 = [f64; 2];
type M2 = [[f64; 2]; 2];

impl TwoLinkArm {
    /// The same arm as a [`SerialChain`]: joints about z, links along x, gravity along -y,
    /// each link's inertia `diag(I, I, I)` about its centre of mass (only the z moment acts in
    /// the plane; equal moments satisfy the triangle inequality). Its RNEA dynamics equal the
    /// closed form (tested), and it is how the arm is written to MJCF.
    pub fn to_chain(&self) -> Result<SerialChain> {
        let link = |pos: f64, m: f64, lc: f64, i: f64| Link {
            pos: Vector3::new(pos, 0.0, 0.0),
            rot: Matrix3::identity(),
            axis: Vector3::z(),
            joint_pos: Vector3::zeros(),
            mass: m,
            com: Vector3::new(lc, 0.0, 0.0),
            inertia: Matrix3::from_diagonal(&Vector3::new(i, i, i)),
        };
        SerialChain::new(
            vec![
                link(0.0, self.m[0], self.lc[0], self.inertia[0]),
                link(self.l[0], self.m[1], self.lc[1], self.inertia[1]),
            ],
            Vector3::new(0.0, -self.g, 0.0),
        )
    }

    /// Validated parameters: masses, lengths and inertias > 0, finite; `0 <= lc <= ...` any
    /// finite value (a centre of mass may lie beyond the link).
    pub fn new(m: V2, l: V2, lc: V2, inertia: V2, g: f64) -> Result<Self> {
        for (name, v) in [("m", m), ("l", l), ("inertia", inertia)] {
            check_finite(name, &v)?;
            if let Some(i) = v.iter().position(|x| *x <= 0.0) {
                return Err(Error::InvalidValue(format!(
                    "{name}[{i}] must be > 0 (a rigid link with positive {}), got {}",
                    if name == "inertia" {
                        "definite inertia"
                    } else {
                        "mass and length"
                    },
                    v[i]
                )));
            }
        }
        check_finite("lc", &lc)?;
        check_finite("g", &[g])?;
        Ok(Self {
            m,
            l,
            lc,
            inertia,
            g,
        })
    }

    fn consts(&self) -> (f64, f64, f64) {
        let [m1, m2] = self.m;
        let [l1, _] = self.l;
        let [lc1, lc2] = self.lc;
        let [i1, i2] = self.inertia;
        let a = i1 + i2 + m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2);
        let b = i2 + m2 * lc2 * lc2;
        let h = m2 * l1 * lc2;
        (a, b, h)
    }

    /// `M(q)`.
    pub fn mass_matrix(&self, q: V2) -> M2 {
        let (a, b, h) = self.consts();
        let c2 = q[1].cos();
        [[a + 2.0 * h * c2, b + h * c2], [b + h * c2, b]]
    }

    /// `C(q, qd)` in the Christoffel form.
    pub fn coriolis_matrix(&self, q: V2, qd: V2) -> M2 {
        let (_, _, h) = self.consts();
        let hs = h * q[1].sin();
        [[-hs * qd[1], -hs * (qd[0] + qd[1])], [hs * qd[0], 0.0]]
    }

    /// `G(q)`.
    pub fn gravity(&self, q: V2) -> V2 {
        let [m1, m2] = self.m;
        let [l1, _] = self.l;
        let [lc1, lc2] = self.lc;
        let c12 = (q[0] + q[1]).cos();
        [
            self.g * ((m1 * lc1 + m2 * l1) * q[0].cos() + m2 * lc2 * c12),
            self.g * m2 * lc2 * c12,
        ]
    }

    /// `M qdd + C qd + G`.
    pub fn inverse_dynamics(&self, q: V2, qd: V2, qdd: V2) -> V2 {
        let m = self.mass_matrix(q);
        let c = self.coriolis_matrix(q, qd);
        let g = self.gravity(q);
        [0, 1]
            .map(|i| m[i][0] * qdd[0] + m[i][1] * qdd[1] + c[i][0] * qd[0] + c[i][1] * qd[1] + g[i])
    }

    /// `qdd = M^-1 (tau - C qd - G)` (2x2 solve; M is positive definite for valid parameters).
    /// The simulation's inner function: two `sincos` instead of four separate trig calls,
    /// `cos(q1 + q2)` by the addition formula.
    #[inline(always)]
    pub fn forward_dynamics(&self, q: V2, qd: V2, tau: V2) -> V2 {
        let (a, b, h) = self.consts();
        let [m1, m2] = self.m;
        let [l1, _] = self.l;
        let [lc1, lc2] = self.lc;
        // libm's sincos computes both in one argument reduction (std's sin_cos calls sin and cos)
        let (s1, c1) = libm::sincos(q[0]);
        let (s2, c2) = libm::sincos(q[1]);
        let c12 = c1 * c2 - s1 * s2;
        let (m11, m12, m22) = (a + 2.0 * h * c2, b + h * c2, b);
        let hs = h * s2;
        // C qd with the Christoffel C of the module docs
        let cqd0 = -hs * qd[1] * qd[0] - hs * (qd[0] + qd[1]) * qd[1];
        let cqd1 = hs * qd[0] * qd[0];
        let g1 = self.g * m2 * lc2 * c12;
        let g0 = self.g * (m1 * lc1 + m2 * l1) * c1 + g1;
        let r = [tau[0] - cqd0 - g0, tau[1] - cqd1 - g1];
        let inv_det = 1.0 / (m11 * m22 - m12 * m12);
        [
            (m22 * r[0] - m12 * r[1]) * inv_det,
            (m11 * r[1] - m12 * r[0]) * inv_det,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arm() -> TwoLinkArm {
        TwoLinkArm::new([1.3, 0.8], [0.6, 0.45], [0.3, 0.2], [0.04, 0.02], 9.81).unwrap()
    }

    #[test]
    fn forward_inverts_inverse_dynamics() {
        let a = arm();
        let (q, qd, qdd) = ([0.3, -1.1], [0.7, 2.0], [-3.0, 1.5]);
        let tau = a.inverse_dynamics(q, qd, qdd);
        let back = a.forward_dynamics(q, qd, tau);
        for i in 0..2 {
            assert!((back[i] - qdd[i]).abs() <= 1e-12 * 3.0);
        }
    }

    #[test]
    fn mdot_minus_2c_is_skew() {
        let a = arm();
        let (q, qd): ([f64; 2], [f64; 2]) = ([0.4, 0.9], [1.3, -0.7]);
        // Mdot = dM/dq2 qd2 = -2 h sin q2 qd2 [[1, 1/2], [1/2, 0]]
        let (_, _, h) = a.consts();
        let s = -h * q[1].sin() * qd[1];
        let mdot = [[2.0 * s, s], [s, 0.0]];
        let c = a.coriolis_matrix(q, qd);
        let n = [0, 1].map(|i| [0, 1].map(|j| mdot[i][j] - 2.0 * c[i][j]));
        assert!((n[0][0]).abs() < 1e-15 && (n[1][1]).abs() < 1e-15);
        assert!((n[0][1] + n[1][0]).abs() < 1e-15);
    }

    #[test]
    fn bad_parameters() {
        assert!(TwoLinkArm::new([0.0, 1.0], [1.0, 1.0], [0.5, 0.5], [0.1, 0.1], 9.81).is_err());
        assert!(TwoLinkArm::new([1.0, 1.0], [1.0, -1.0], [0.5, 0.5], [0.1, 0.1], 9.81).is_err());
        assert!(TwoLinkArm::new([1.0, 1.0], [1.0, 1.0], [0.5, 0.5], [0.1, 0.0], 9.81).is_err());
        assert!(
            TwoLinkArm::new([1.0, 1.0], [1.0, 1.0], [f64::NAN, 0.5], [0.1, 0.1], 9.81).is_err()
        );
    }
}
