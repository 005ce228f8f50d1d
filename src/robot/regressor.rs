//! The joint-torque regressor of a serial chain: the rigid-body dynamics are linear in the
//! links' standard inertial parameters, `M(q) qdd_r + C(q, qd) qd_r + G(q) = Y(q, qd, qd_r,
//! qdd_r) theta` (the linearity property behind the Slotine-Li adaptive controller).
//!
//! Link `i`'s ten parameters are taken in its joint frame: the link frame's orientation, the
//! origin moved to the joint point `joint_pos` (Pinocchio's joint frame; the link frame itself
//! when `joint_pos = 0`, as for URDF arms). In Pinocchio's order, `theta_i = [m, m c_x, m c_y,
//! m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]` with `c` the centre of mass and `I = I_c + m
//! (|c|^2 1 - c c^T)` the inertia about the origin (parallel axes). In that frame the spatial
//! inertia is `[[I, (h x)], [(h x)^T, m 1]]` (`h = m c`), so the link force `f_i = I_i a_i +
//! (v_i x*) I_i v_i` is `A(a_i, v_i) theta_i` with the 6 x 10 matrix below, and `tau_j = S_j^T
//! sum_(i >= j) f_i` gives `Y[j, block i] = (X_i S_j)^T A_i`, `X_i` the motion transform from the
//! world into joint frame `i`.
//!
//! With `qd_r != qd` the regressor must reproduce the chain's own `C` (the Christoffel form,
//! `Mdot - 2 C` skew), not just some `C` with `C(q, qd) qd` right: the Christoffel symbols are
//! symmetric, so `C(q, qd) qd_r` is the symmetric bilinear form of the quadratic velocity term
//! `h(x) = C(q, x) x`, and by polarisation `C(q, qd) qd_r = (h(qd + qd_r) - h(qd - qd_r)) / 4`.
//! Every velocity product in the recursion (the link velocities' `v x* I v` and the
//! accelerations' `(v x) S qd`) is polarised this way; `qd_r = qd` takes the single pass of
//! Newton-Euler.

// Index loops over 6 x 10 blocks read as the equations they implement.
#![allow(clippy::needless_range_loop)]

use nalgebra::{DMatrix, Matrix3, Vector3, Vector6};

use super::serial::{finite_out, skew, Frames, Link, SerialChain};
use crate::error::{check_finite, Error, Result};

/// Inertial parameters per link.
pub const PER_LINK: usize = 10;

type Block = [[f64; PER_LINK]; 6];

/// `L(x)` with `I x = L(x) [I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]` for the symmetric `I`.
fn inertia_map(x: &Vector3<f64>) -> [[f64; 6]; 3] {
    [
        [x.x, x.y, 0.0, x.z, 0.0, 0.0],
        [0.0, x.x, x.y, 0.0, x.z, 0.0],
        [0.0, 0.0, 0.0, x.x, x.y, x.z],
    ]
}

fn halves(v: &Vector6<f64>) -> (Vector3<f64>, Vector3<f64>) {
    (
        Vector3::new(v[0], v[1], v[2]),
        Vector3::new(v[3], v[4], v[5]),
    )
}

/// `b += A_lin(a)`: the part of `A(a, v)` linear in the acceleration `a = [alpha; a_l]`,
/// `[I alpha + h x a_l; alpha x h + m a_l]`.
fn add_linear(b: &mut Block, a: &Vector6<f64>) {
    let (alpha, al) = halves(a);
    let (sa, salpha) = (skew(&al), skew(&alpha));
    let l = inertia_map(&alpha);
    for r in 0..3 {
        b[3 + r][0] += al[r];
        for c in 0..3 {
            b[r][1 + c] -= sa[(r, c)];
            b[3 + r][1 + c] += salpha[(r, c)];
        }
        for c in 0..6 {
            b[r][4 + c] += l[r][c];
        }
    }
}

/// `b += scale A_quad(v)`: the part quadratic in the velocity `v = [w; v_l]`, `(v x*) I v =
/// [w x I w + (v_l x w) x h; w x (w x h) + m w x v_l]` (`v_l x m v_l = 0`).
fn add_quadratic(b: &mut Block, v: &Vector6<f64>, scale: f64) {
    let (w, vl) = halves(v);
    let sw = skew(&w);
    let (torque_h, force_h) = (skew(&vl.cross(&w)), sw * sw);
    let wv = w.cross(&vl);
    let l = inertia_map(&w);
    for r in 0..3 {
        b[3 + r][0] += scale * wv[r];
        for c in 0..3 {
            b[r][1 + c] += scale * torque_h[(r, c)];
            b[3 + r][1 + c] += scale * force_h[(r, c)];
        }
        for c in 0..6 {
            let swl: f64 = (0..3).map(|k| sw[(r, k)] * l[k][c]).sum();
            b[r][4 + c] += scale * swl;
        }
    }
}

/// `(v x) m` for motion vectors.
fn cross_motion(v: &Vector6<f64>, m: &Vector6<f64>) -> Vector6<f64> {
    let ((w, vo), (mw, mv)) = (halves(v), halves(m));
    let a = w.cross(&mw);
    let b = w.cross(&mv) + vo.cross(&mw);
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

/// A world motion vector in the frame at `p` with orientation `r`: `[R^T w; R^T (v_O - p x w)]`.
fn to_link(r: &Matrix3<f64>, p: &Vector3<f64>, m: &Vector6<f64>) -> Vector6<f64> {
    let (w, v) = halves(m);
    let (wb, vb) = (r.tr_mul(&w), r.tr_mul(&(v - p.cross(&w))));
    Vector6::new(wb.x, wb.y, wb.z, vb.x, vb.y, vb.z)
}

/// Link `l`'s `theta_i` (module docs).
fn link_parameters(l: &Link) -> [f64; PER_LINK] {
    let (m, c) = (l.mass, l.com - l.joint_pos);
    let h = c * m;
    let io = l.inertia + (Matrix3::identity() * c.dot(&c) - c * c.transpose()) * m;
    [
        m,
        h.x,
        h.y,
        h.z,
        io[(0, 0)],
        io[(0, 1)],
        io[(1, 1)],
        io[(0, 2)],
        io[(1, 2)],
        io[(2, 2)],
    ]
}

impl SerialChain {
    /// The links' standard inertial parameters `theta` (length `10 n`), each in its joint
    /// frame (module docs).
    pub fn parameters(&self) -> Vec<f64> {
        self.links().iter().flat_map(link_parameters).collect()
    }

    /// The same kinematics, gravity and joint attributes with the inertial parameters
    /// `theta` (length `10 n`): each link's mass must be positive and its inertia physically
    /// consistent (the errors name the link).
    pub fn from_parameters(&self, theta: &[f64]) -> Result<SerialChain> {
        let n = self.n_joints();
        if theta.len() != PER_LINK * n {
            return Err(Error::Dimension(format!(
                "theta has {} entries, a chain of {n} links has {} (10 per link)",
                theta.len(),
                PER_LINK * n
            )));
        }
        check_finite("theta", theta)?;
        let links = self
            .links()
            .iter()
            .zip(theta.chunks_exact(PER_LINK))
            .enumerate()
            .map(|(i, (l, t))| {
                let m = t[0];
                if m <= 0.0 {
                    return Err(Error::InvalidValue(format!(
                        "theta[{}] (the mass of link {i}) must be > 0, got {m}",
                        PER_LINK * i
                    )));
                }
                let c = Vector3::new(t[1], t[2], t[3]) / m;
                let io = Matrix3::new(t[4], t[5], t[7], t[5], t[6], t[8], t[7], t[8], t[9]);
                let inertia = io - (Matrix3::identity() * c.dot(&c) - c * c.transpose()) * m;
                Ok(Link {
                    mass: m,
                    com: c + l.joint_pos,
                    inertia,
                    ..l.clone()
                })
            })
            .collect::<Result<Vec<_>>>()?;
        SerialChain::new(links, self.gravity_vector())
            .and_then(|c| c.with_joints(self.joints()))
            .map_err(|e| match e {
                Error::InvalidValue(m) => Error::InvalidValue(format!("theta: {m}")),
                other => other,
            })
    }

    /// The regressor `Y(q, qd, qd_r, qdd_r)` (`n x 10 n`) with `Y theta = M(q) qdd_r +
    /// C(q, qd) qd_r + G(q)` for the chain's [`parameters`](Self::parameters), `C` the
    /// Christoffel form of [`coriolis_matrix`](Self::coriolis_matrix). The joint attributes
    /// (armature, passive torques) are not inertial parameters of the links and are not in
    /// it: `inverse_dynamics(q, qd, qdd) = Y(q, qd, qd, qdd) theta + armature qdd -
    /// passive(q, qd)`.
    pub fn regressor(
        &self,
        q: &[f64],
        qd: &[f64],
        qd_r: &[f64],
        qdd_r: &[f64],
    ) -> Result<DMatrix<f64>> {
        for (what, v) in [("q", q), ("qd", qd), ("qd_r", qd_r), ("qdd_r", qdd_r)] {
            self.check(what, v)?;
        }
        let n = self.n_joints();
        let mut y = vec![0.0; n * PER_LINK * n];
        self.regressor_into(&self.frames(q), qd, qd_r, qdd_r, &mut y);
        let y = finite_out("regressor", y)?;
        Ok(DMatrix::from_row_slice(n, PER_LINK * n, &y))
    }

    /// [`regressor`](Self::regressor) at the frames of `q` into `y` (row-major `n x 10 n`),
    /// unchecked: the controllers' inner loop.
    pub(crate) fn regressor_into(
        &self,
        f: &Frames,
        qd: &[f64],
        qd_r: &[f64],
        qdd_r: &[f64],
        y: &mut [f64],
    ) {
        let n = self.n_joints();
        let cols = PER_LINK * n;
        y.fill(0.0);
        let same = qd == qd_r;
        let g = -self.gravity_vector();
        let mut acc = Vector6::new(0.0, 0.0, 0.0, g.x, g.y, g.z);
        let (mut vp, mut vm) = (Vector6::zeros(), Vector6::zeros());
        for i in 0..n {
            let s = &f.s[i];
            if same {
                vp += s * qd[i];
                acc += cross_motion(&vp, s) * qd[i];
            } else {
                let (xp, xm) = (qd[i] + qd_r[i], qd[i] - qd_r[i]);
                vp += s * xp;
                vm += s * xm;
                acc += (cross_motion(&vp, s) * xp - cross_motion(&vm, s) * xm) * 0.25;
            }
            acc += s * qdd_r[i];
            let r = &f.r[i];
            let p = &(f.p[i] + r * self.links()[i].joint_pos);
            let mut b: Block = [[0.0; PER_LINK]; 6];
            add_linear(&mut b, &to_link(r, p, &acc));
            if same {
                add_quadratic(&mut b, &to_link(r, p, &vp), 1.0);
            } else {
                add_quadratic(&mut b, &to_link(r, p, &vp), 0.25);
                add_quadratic(&mut b, &to_link(r, p, &vm), -0.25);
            }
            for j in 0..=i {
                let sj = to_link(r, p, &f.s[j]);
                let row = &mut y[j * cols + PER_LINK * i..j * cols + PER_LINK * (i + 1)];
                for (c, out) in row.iter_mut().enumerate() {
                    *out = (0..6).map(|k| sj[k] * b[k][c]).sum();
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::serial::tests::seven_dof;
    use crate::robot::{Joint, TwoLinkArm};
    use nalgebra::DVector;

    fn close(a: &[f64], b: &[f64], tol: f64) {
        let scale = b.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            assert!((x - y).abs() <= tol * scale, "entry {i}: {x} vs {y}");
        }
    }

    #[test]
    fn reproduces_m_c_and_g_of_the_chain() {
        // the regressor is one Newton-Euler pass; M (composite bodies), C (exact derivatives
        // of M, Christoffel) and G are computed by other algorithms
        let chain = seven_dof();
        let theta = DVector::from_vec(chain.parameters());
        let q = [0.1, -0.4, 0.7, 1.2, -0.3, 0.5, 0.9];
        let qd = [0.5, -1.0, 0.3, 0.8, -0.6, 1.5, -0.2];
        let qd_r = [-0.3, 0.7, 1.1, -0.2, 0.4, -0.9, 0.6];
        let qdd_r = [0.2, 0.1, -0.3, 0.4, 0.0, -1.0, 0.5];
        let m = chain.mass_matrix(&q).unwrap();
        let c = chain.coriolis_matrix(&q, &qd).unwrap();
        let g = DVector::from_vec(chain.gravity(&q).unwrap());
        let want =
            &m * DVector::from_column_slice(&qdd_r) + &c * DVector::from_column_slice(&qd_r) + &g;
        let y = chain.regressor(&q, &qd, &qd_r, &qdd_r).unwrap();
        assert_eq!(y.shape(), (7, 70));
        close((&y * &theta).as_slice(), want.as_slice(), 1e-13);
        // qd_r = qd: the inverse dynamics; link i's columns vanish in the rows j > i
        let y = chain.regressor(&q, &qd, &qd, &qdd_r).unwrap();
        let id = chain.inverse_dynamics(&q, &qd, &qdd_r).unwrap();
        close((&y * &theta).as_slice(), &id, 1e-13);
        for j in 1..7 {
            assert!(y.view((j, 0), (1, 10 * j)).iter().all(|v| *v == 0.0));
        }
    }

    #[test]
    fn reference_torque_is_m_c_and_g_by_newton_euler() {
        let chain = seven_dof()
            .with_joints(vec![
                Joint {
                    armature: 0.02,
                    ..Joint::default()
                };
                7
            ])
            .unwrap();
        let q = [0.1, -0.4, 0.7, 1.2, -0.3, 0.5, 0.9];
        let qd = [0.5, -1.0, 0.3, 0.8, -0.6, 1.5, -0.2];
        let qd_r = [-0.3, 0.7, 1.1, -0.2, 0.4, -0.9, 0.6];
        let qdd_r = [0.2, 0.1, -0.3, 0.4, 0.0, -1.0, 0.5];
        let want = chain.mass_matrix(&q).unwrap() * DVector::from_column_slice(&qdd_r)
            + chain.coriolis_matrix(&q, &qd).unwrap() * DVector::from_column_slice(&qd_r)
            + DVector::from_vec(chain.gravity(&q).unwrap());
        close(
            &chain.reference_torque(&q, &qd, &qd_r, &qdd_r).unwrap(),
            want.as_slice(),
            1e-13,
        );
        // qd_r = qd: the inverse dynamics without the passive torques (none here)
        close(
            &chain.reference_torque(&q, &qd, &qd, &qdd_r).unwrap(),
            &chain.inverse_dynamics(&q, &qd, &qdd_r).unwrap(),
            1e-14,
        );
    }

    #[test]
    fn joint_attributes_are_outside_theta() {
        let joints = (0..7)
            .map(|i| Joint {
                armature: 0.01 * (i + 1) as f64,
                damping: 0.2,
                stiffness: 1.5,
                spring_ref: 0.1,
            })
            .collect();
        let chain = seven_dof().with_joints(joints).unwrap();
        let (q, qd, qdd) = ([0.3; 7], [-0.4; 7], [0.9; 7]);
        let y = chain.regressor(&q, &qd, &qd, &qdd).unwrap();
        let ytheta = &y * DVector::from_vec(chain.parameters());
        let passive = chain.passive(&q, &qd).unwrap();
        let rebuilt: Vec<f64> = (0..7)
            .map(|i| ytheta[i] + chain.joints()[i].armature * qdd[i] - passive[i])
            .collect();
        close(
            &rebuilt,
            &chain.inverse_dynamics(&q, &qd, &qdd).unwrap(),
            1e-13,
        );
    }

    #[test]
    fn parameters_round_trip_and_the_two_link_closed_form() {
        let chain = seven_dof();
        let back = chain.from_parameters(&chain.parameters()).unwrap();
        for (a, b) in back.links().iter().zip(chain.links()) {
            assert!((a.mass - b.mass).abs() < 1e-15);
            assert!((a.com - b.com).amax() < 1e-15);
            assert!((a.inertia - b.inertia).amax() < 1e-15);
        }
        // the planar arm: link 1's first moment is m1 lc1 along x, I_zz about the joint is
        // I1 + m1 lc1^2
        let arm = TwoLinkArm::new([1.3, 0.8], [0.6, 0.45], [0.3, 0.2], [0.04, 0.02], 9.81).unwrap();
        let theta = arm.to_chain().unwrap().parameters();
        let (m1, lc1, i1) = (1.3, 0.3, 0.04);
        assert!((theta[0] - m1).abs() < 1e-15);
        assert!((theta[1] - m1 * lc1).abs() < 1e-15);
        assert!(
            (theta[9] - (i1 + m1 * lc1 * lc1)).abs() < 1e-15,
            "{theta:?}"
        );
        // scaling a link's parameters scales its body: still consistent
        let heavier: Vec<f64> = chain.parameters().iter().map(|v| 1.3 * v).collect();
        let h = chain.from_parameters(&heavier).unwrap();
        assert!((h.links()[3].mass - 1.3 * chain.links()[3].mass).abs() < 1e-14);
        assert!((h.links()[3].com - chain.links()[3].com).amax() < 1e-15);
    }

    #[test]
    fn bad_parameters_are_named() {
        let chain = seven_dof();
        let mut theta = chain.parameters();
        assert!(matches!(
            chain.from_parameters(&theta[..69]),
            Err(Error::Dimension(_))
        ));
        theta[30] = -1.0;
        let e = chain.from_parameters(&theta).unwrap_err();
        assert!(
            matches!(&e, Error::InvalidValue(m) if m.contains("theta[30]") && m.contains("link 3")),
            "{e}"
        );
        let mut theta = chain.parameters();
        theta[19] = -5.0; // I_zz of link 1 about its origin
        let e = chain.from_parameters(&theta).unwrap_err();
        assert!(
            matches!(&e, Error::InvalidValue(m) if m.contains("link 1")),
            "{e}"
        );
        theta[19] = f64::NAN;
        assert!(chain.from_parameters(&theta).is_err());
        assert!(matches!(
            chain.regressor(&[0.0; 7], &[0.0; 7], &[0.0; 6], &[0.0; 7]),
            Err(Error::Dimension(m)) if m.contains("qd_r")
        ));
    }
}
