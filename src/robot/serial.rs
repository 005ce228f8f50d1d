//! A serial chain of `n` revolute joints from a parameter table, with the dynamics of eq. (63)
//! `M(q) qdd + C(q, qd) qd + G(q) = tau` computed in world-frame spatial vectors (Plücker
//! coordinates `[angular; linear]`, Featherstone's conventions).
//!
//! Link `i`'s frame sits at `pos_i`, rotated by `rot_i`, in link `i - 1`'s frame (the world for
//! `i = 0`) at `q = 0`; joint `i` turns link `i` about `axis_i` through the point `joint_pos_i`,
//! both given in link `i`'s frame (MuJoCo's `jnt_axis`, `jnt_pos`). Link `i` has mass `m_i`,
//! centre of mass `com_i` and inertia tensor `I_i` about it, in its frame.
//!
//! With the joint twists `S_i = [w_i; o_i x w_i]` (world axis `w_i` through the world point
//! `o_i`) and the world spatial inertias `I_i`:
//! - inverse dynamics by recursive Newton-Euler: `v_i = v_(i-1) + S_i qd_i`,
//!   `a_i = a_(i-1) + (v_i x) S_i qd_i + S_i qdd_i` from `a_0 = -[0; g]`,
//!   `f_i = I_i a_i + (v_i x*) I_i v_i`, `tau_i = S_i^T sum_(j >= i) f_j`;
//! - the mass matrix by composite rigid bodies: `M_jl = S_j^T Ic_max(j,l) S_l`,
//!   `Ic_m = sum_(i >= m) I_i`;
//! - `C` in the Christoffel form `C_ij = sum_k (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) qd_k / 2`
//!   from the exact derivatives `dS_j/dq_k = (S_k x) S_j` (`k < j`) and
//!   `dI_i/dq_k = (S_k x*) I_i - I_i (S_k x)` (`k <= i`), so that `Mdot = C + C^T`
//!   (`Mdot - 2 C` skew-symmetric) holds to rounding, and `C qd + G` is the RNEA bias.

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector3, Vector6};

use crate::error::{check_finite, Error, Result};
use crate::ode::{Integrator, Mechanical};

/// One link of the table.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Link {
    /// Origin of the link frame in the parent frame, m.
    pub pos: Vector3<f64>,
    /// Orientation of the link frame in the parent frame at `q = 0` (orthonormal, det +1).
    pub rot: Matrix3<f64>,
    /// Joint axis in the link frame (normalised on construction).
    pub axis: Vector3<f64>,
    /// A point of the joint axis in the link frame, m.
    pub joint_pos: Vector3<f64>,
    /// Mass, kg, > 0.
    pub mass: f64,
    /// Centre of mass in the link frame, m.
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass in the link frame, kg m^2: symmetric positive
    /// definite with principal moments satisfying the triangle inequality.
    pub inertia: Matrix3<f64>,
}

/// Joint vectors at successive time points.
pub type Trajectory = Vec<Vec<f64>>;

/// What acts at a joint besides the links' rigid-body dynamics: MuJoCo's joint attributes
/// `armature`, `damping`, `stiffness` and `springref`. All zero by default.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Joint {
    /// Rotor inertia reflected to the joint, kg m^2, >= 0: it adds to `M`'s diagonal (exact
    /// for a rotor on the joint's axis; MuJoCo's `armature`).
    pub armature: f64,
    /// Viscous damping, N m s/rad, >= 0: the passive torque `-damping qd`.
    pub damping: f64,
    /// Spring stiffness, N m/rad, >= 0: the passive torque `-stiffness (q - spring_ref)`.
    pub stiffness: f64,
    /// The spring's rest angle, rad (MuJoCo's `springref`).
    pub spring_ref: f64,
}

/// A serial chain of revolute joints.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SerialChain {
    links: Vec<Link>,
    gravity: Vector3<f64>,
    /// One per link (empty: all zero, as a chain serialised before joints had them).
    #[serde(default)]
    joints: Vec<Joint>,
}

pub(crate) fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Motion cross product matrix `(v x)`.
fn crm(v: &Vector6<f64>) -> Matrix6<f64> {
    let w = skew(&Vector3::new(v[0], v[1], v[2]));
    let l = skew(&Vector3::new(v[3], v[4], v[5]));
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&w);
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&l);
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&w);
    m
}

/// Force cross product matrix `(v x*) = -(v x)^T`.
fn crf(v: &Vector6<f64>) -> Matrix6<f64> {
    -crm(v).transpose()
}

/// `(v x) m` without forming the 6x6 matrix: `[w x m_w; w x m_v + v_o x m_w]`.
fn cross_motion(v: &Vector6<f64>, m: &Vector6<f64>) -> Vector6<f64> {
    let (w, vo) = (v.fixed_rows::<3>(0), v.fixed_rows::<3>(3));
    let (mw, mv) = (m.fixed_rows::<3>(0), m.fixed_rows::<3>(3));
    let a = w.cross(&mw);
    let b = w.cross(&mv) + vo.cross(&mw);
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

/// `(v x*) f`: `[w x f_n + v_o x f_f; w x f_f]`.
fn cross_force(v: &Vector6<f64>, f: &Vector6<f64>) -> Vector6<f64> {
    let (w, vo) = (v.fixed_rows::<3>(0), v.fixed_rows::<3>(3));
    let (fnn, ff) = (f.fixed_rows::<3>(0), f.fixed_rows::<3>(3));
    let a = w.cross(&fnn) + vo.cross(&ff);
    let b = w.cross(&ff);
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

/// Rotation by `angle` about the unit vector `k` (Rodrigues).
fn rodrigues(k: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let kx = skew(k);
    let (s, c) = angle.sin_cos();
    Matrix3::identity() + kx * s + kx * kx * (1.0 - c)
}

/// Two rigid bodies welded together, each as `(mass, centre of mass, inertia about it)` in one
/// frame: the masses add, the centre is their weighted mean, the inertias move to it by the
/// parallel-axis theorem `I + m (|d|^2 1 - d d^T)`.
pub fn merge_bodies(
    a: (f64, Vector3<f64>, Matrix3<f64>),
    b: (f64, Vector3<f64>, Matrix3<f64>),
) -> Result<(f64, Vector3<f64>, Matrix3<f64>)> {
    let m = a.0 + b.0;
    if !(a.0 >= 0.0 && b.0 >= 0.0 && m > 0.0 && m.is_finite()) {
        return Err(Error::InvalidValue(format!(
            "merge_bodies: masses must be >= 0 with a positive finite sum, got {} and {}",
            a.0, b.0
        )));
    }
    let c = (a.1 * a.0 + b.1 * b.0) / m;
    let shift =
        |mass: f64, d: Vector3<f64>| (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * mass;
    Ok((m, c, a.2 + shift(a.0, a.1 - c) + b.2 + shift(b.0, b.1 - c)))
}

/// The joint twists and link frames at one configuration, in the world.
pub(crate) struct Frames {
    /// `S_i = [w_i; o_i x w_i]`.
    pub s: Vec<Vector6<f64>>,
    /// Orientation of link `i`'s frame.
    pub r: Vec<Matrix3<f64>>,
    /// Origin of link `i`'s frame.
    pub p: Vec<Vector3<f64>>,
}

/// The world-frame quantities at one configuration.
struct Kinematics {
    s: Vec<Vector6<f64>>,
    inertia: Vec<Matrix6<f64>>,
    composite: Vec<Matrix6<f64>>,
}

impl SerialChain {
    /// Validates the table: finite values, positive masses, orthonormal rotations, nonzero
    /// axes, physically consistent inertia tensors; `gravity` is the world acceleration of
    /// gravity (MuJoCo's default `(0, 0, -9.81)`).
    pub fn new(mut links: Vec<Link>, gravity: Vector3<f64>) -> Result<Self> {
        if links.is_empty() {
            return Err(Error::InvalidValue(
                "a serial chain needs at least one link".into(),
            ));
        }
        check_finite("gravity", gravity.as_slice())?;
        for (i, l) in links.iter_mut().enumerate() {
            let what = |f: &str| format!("link {i}: {f}");
            check_finite(&what("pos"), l.pos.as_slice())?;
            check_finite(&what("rot"), l.rot.as_slice())?;
            check_finite(&what("axis"), l.axis.as_slice())?;
            check_finite(&what("joint_pos"), l.joint_pos.as_slice())?;
            check_finite(&what("com"), l.com.as_slice())?;
            check_finite(&what("inertia"), l.inertia.as_slice())?;
            if !(l.mass.is_finite() && l.mass > 0.0) {
                return Err(Error::InvalidValue(format!(
                    "link {i}: mass must be finite and > 0, got {}",
                    l.mass
                )));
            }
            let orth = (l.rot.transpose() * l.rot - Matrix3::identity()).amax();
            if orth > 1e-9 || l.rot.determinant() < 0.0 {
                return Err(Error::InvalidValue(format!(
                    "link {i}: rot must be a rotation matrix (orthonormal, det +1); |R^T R - I| = {orth:.1e}, det = {:.6}",
                    l.rot.determinant()
                )));
            }
            // scale first: the norm of a huge (finite) axis would overflow to inf
            let amax = l.axis.amax();
            if amax > 0.0 {
                l.axis /= amax;
            }
            let norm = l.axis.norm();
            if norm == 0.0 {
                return Err(Error::InvalidValue(format!(
                    "link {i}: the joint axis is the zero vector"
                )));
            }
            l.axis /= norm;
            let asym = (l.inertia - l.inertia.transpose()).amax();
            if asym > 1e-12 * l.inertia.amax() {
                return Err(Error::InvalidValue(format!(
                    "link {i}: the inertia tensor is not symmetric (|I - I^T| = {asym:.1e})"
                )));
            }
            let sym = (l.inertia + l.inertia.transpose()) * 0.5;
            let mut ev: Vec<f64> = sym.symmetric_eigenvalues().iter().copied().collect();
            ev.sort_by(f64::total_cmp);
            if ev[0] <= 0.0 {
                return Err(Error::InvalidValue(format!(
                    "link {i}: the inertia tensor must be positive definite, its smallest principal moment is {:e}",
                    ev[0]
                )));
            }
            if ev[0] + ev[1] < ev[2] * (1.0 - 1e-12) {
                return Err(Error::InvalidValue(format!(
                    "link {i}: principal moments {:e}, {:e}, {:e} violate the triangle inequality (no rigid body has them)",
                    ev[0], ev[1], ev[2]
                )));
            }
            l.inertia = sym;
        }
        Ok(Self {
            links,
            gravity,
            joints: Vec::new(),
        })
    }

    /// The same chain through its validating constructors (for decoded values).
    pub fn revalidated(self) -> Result<Self> {
        let joints = self.joints();
        SerialChain::new(self.links, self.gravity)?.with_joints(joints)
    }

    /// The chain with these joint attributes (one per link): armature, damping, stiffness
    /// and spring rest angle, finite, the first three >= 0.
    pub fn with_joints(mut self, joints: Vec<Joint>) -> Result<Self> {
        if joints.len() != self.n_joints() {
            return Err(Error::Dimension(format!(
                "{} joint attribute sets for {} joints",
                joints.len(),
                self.n_joints()
            )));
        }
        for (i, j) in joints.iter().enumerate() {
            let fields = [
                ("armature", j.armature),
                ("damping", j.damping),
                ("stiffness", j.stiffness),
            ];
            for (name, v) in fields {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(Error::InvalidValue(format!(
                        "joint {i}: {name} must be finite and >= 0, got {v}"
                    )));
                }
            }
            if !j.spring_ref.is_finite() {
                return Err(Error::InvalidValue(format!(
                    "joint {i}: spring_ref must be finite, got {}",
                    j.spring_ref
                )));
            }
        }
        self.joints = if joints.iter().all(|j| *j == Joint::default()) {
            Vec::new()
        } else {
            joints
        };
        Ok(self)
    }

    /// The joint attributes, one per link.
    pub fn joints(&self) -> Vec<Joint> {
        (0..self.n_joints()).map(|i| self.joint(i)).collect()
    }

    fn joint(&self, i: usize) -> Joint {
        self.joints.get(i).copied().unwrap_or_default()
    }

    /// The passive joint torques `-damping qd - stiffness (q - spring_ref)`: MuJoCo's
    /// `qfrc_passive` of the joints. Not part of `M`, `C` or `G`: the robot feels them, a
    /// controller's model does not (a DOB estimates them with the other disturbances).
    pub fn passive(&self, q: &[f64], qd: &[f64]) -> Result<Vec<f64>> {
        self.check("q", q)?;
        self.check("qd", qd)?;
        Ok(self.passive_unchecked(q, qd))
    }

    fn passive_unchecked(&self, q: &[f64], qd: &[f64]) -> Vec<f64> {
        if self.joints.is_empty() {
            return vec![0.0; self.n_joints()];
        }
        (0..self.n_joints())
            .map(|i| {
                let j = self.joint(i);
                -j.damping * qd[i] - j.stiffness * (q[i] - j.spring_ref)
            })
            .collect()
    }

    /// The links (axes normalised).
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// World gravity vector.
    pub fn gravity_vector(&self) -> Vector3<f64> {
        self.gravity
    }

    /// Number of joints.
    pub fn n_joints(&self) -> usize {
        self.links.len()
    }

    /// Checks that `v` has one finite entry per joint; the error names `what`.
    pub fn check(&self, what: &str, v: &[f64]) -> Result<()> {
        crate::robot::check_joints(what, v, self.n_joints())
    }

    /// The joint twists `S_i` and the link frames `(R_i, p_i)` in the world at `q`.
    pub(crate) fn frames(&self, q: &[f64]) -> Frames {
        let n = self.n_joints();
        let (mut r, mut p) = (Matrix3::identity(), Vector3::zeros());
        let mut out = Frames {
            s: Vec::with_capacity(n),
            r: Vec::with_capacity(n),
            p: Vec::with_capacity(n),
        };
        for (l, &qi) in self.links.iter().zip(q) {
            // frame of link i at q_i = 0, then the turn about the axis through joint_pos
            let r0 = r * l.rot;
            let p0 = p + r * l.pos;
            let w = r0 * l.axis;
            let o = p0 + r0 * l.joint_pos;
            let rq = rodrigues(&l.axis, qi);
            r = r0 * rq;
            p = p0 + r0 * (l.joint_pos - rq * l.joint_pos);
            let ow = o.cross(&w);
            out.s.push(Vector6::new(w.x, w.y, w.z, ow.x, ow.y, ow.z));
            out.r.push(r);
            out.p.push(p);
        }
        out
    }

    fn kinematics(&self, q: &[f64]) -> Kinematics {
        let n = self.n_joints();
        let Frames { s, r: rs, p: ps } = self.frames(q);
        let mut inertia = Vec::with_capacity(n);
        for ((l, r), p) in self.links.iter().zip(&rs).zip(&ps) {
            let (r, p) = (*r, *p);
            let c = p + r * l.com;
            let cx = skew(&c);
            let ic = r * l.inertia * r.transpose();
            let mut i6 = Matrix6::zeros();
            i6.fixed_view_mut::<3, 3>(0, 0)
                .copy_from(&(ic + cx * cx.transpose() * l.mass));
            i6.fixed_view_mut::<3, 3>(0, 3).copy_from(&(cx * l.mass));
            i6.fixed_view_mut::<3, 3>(3, 0)
                .copy_from(&(cx.transpose() * l.mass));
            i6.fixed_view_mut::<3, 3>(3, 3)
                .copy_from(&(Matrix3::identity() * l.mass));
            inertia.push(i6);
        }
        let mut composite = inertia.clone();
        for i in (0..n.saturating_sub(1)).rev() {
            composite[i] = composite[i] + composite[i + 1];
        }
        Kinematics {
            s,
            inertia,
            composite,
        }
    }

    /// Inverse dynamics `M qdd + C qd + G - tau_passive` by recursive Newton-Euler, with the
    /// armature's `a qdd` and the joints' passive torques ([`SerialChain::passive`]): the
    /// joint torque that produces `qdd` (MuJoCo's `mj_inverse`).
    pub fn inverse_dynamics(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<Vec<f64>> {
        self.check("q", q)?;
        self.check("qd", qd)?;
        self.check("qdd", qdd)?;
        let mut tau = self.rnea(&self.kinematics(q), qd, qdd, true);
        let passive = self.passive_unchecked(q, qd);
        for (i, t) in tau.iter_mut().enumerate() {
            *t += self.joint(i).armature * qdd[i] - passive[i];
        }
        finite_out("inverse dynamics", tau)
    }

    fn rnea(&self, k: &Kinematics, qd: &[f64], qdd: &[f64], gravity: bool) -> Vec<f64> {
        let n = self.n_joints();
        let g = if gravity {
            -self.gravity
        } else {
            Vector3::zeros()
        };
        let (mut v, mut a) = (Vector6::zeros(), Vector6::new(0.0, 0.0, 0.0, g.x, g.y, g.z));
        let mut f = Vec::with_capacity(n);
        for i in 0..n {
            v += k.s[i] * qd[i];
            a += cross_motion(&v, &k.s[i]) * qd[i] + k.s[i] * qdd[i];
            f.push(k.inertia[i] * a + cross_force(&v, &(k.inertia[i] * v)));
        }
        let mut tau = vec![0.0; n];
        let mut acc = Vector6::zeros();
        for i in (0..n).rev() {
            acc += f[i];
            tau[i] = k.s[i].dot(&acc);
        }
        tau
    }

    /// `M(q) qdd_r + C(q, qd) qd_r + G(q)` with the Christoffel `C` by Newton-Euler passes
    /// (armature included, passive torques not): the model terms of the controllers'
    /// feedforward (eqs. 66, 70) without forming `M` or `C`. The velocity products are
    /// polarised as in [`SerialChain::regressor`], `C(q, qd) qd_r = (h(qd + qd_r) - h(qd -
    /// qd_r)) / 4` (three passes); with `qd_r = qd` it is one pass, the plain inverse dynamics.
    pub fn reference_torque(
        &self,
        q: &[f64],
        qd: &[f64],
        qd_r: &[f64],
        qdd_r: &[f64],
    ) -> Result<Vec<f64>> {
        for (what, v) in [("q", q), ("qd", qd), ("qd_r", qd_r), ("qdd_r", qdd_r)] {
            self.check(what, v)?;
        }
        let k = self.kinematics(q);
        let mut tau = if qd == qd_r {
            self.rnea(&k, qd, qdd_r, true)
        } else {
            // h(x) = C(q, x) x by two velocity-only passes; the acceleration part once
            let n = self.n_joints();
            let plus: Vec<f64> = (0..n).map(|i| qd[i] + qd_r[i]).collect();
            let minus: Vec<f64> = (0..n).map(|i| qd[i] - qd_r[i]).collect();
            let z = vec![0.0; n];
            let (hp, hm) = (
                self.rnea(&k, &plus, &z, false),
                self.rnea(&k, &minus, &z, false),
            );
            let base = self.rnea(&k, &z, qdd_r, true);
            (0..n).map(|i| base[i] + 0.25 * (hp[i] - hm[i])).collect()
        };
        for (i, t) in tau.iter_mut().enumerate() {
            *t += self.joint(i).armature * qdd_r[i];
        }
        finite_out("reference torque", tau)
    }

    /// The joint-space mass matrix `M(q)` (composite rigid bodies), the armature on its
    /// diagonal.
    pub fn mass_matrix(&self, q: &[f64]) -> Result<DMatrix<f64>> {
        self.check("q", q)?;
        Ok(self.crba(&self.kinematics(q)))
    }

    fn crba(&self, k: &Kinematics) -> DMatrix<f64> {
        let n = k.s.len();
        let mut m = DMatrix::from_fn(n, n, |j, l| k.s[j].dot(&(k.composite[j.max(l)] * k.s[l])));
        for i in 0..self.joints.len() {
            m[(i, i)] += self.joints[i].armature;
        }
        m
    }

    /// `G(q)`: the joint torques that hold the chain still against gravity.
    pub fn gravity(&self, q: &[f64]) -> Result<Vec<f64>> {
        self.check("q", q)?;
        let z = vec![0.0; self.n_joints()];
        Ok(self.rnea(&self.kinematics(q), &z, &z, true))
    }

    /// `dM/dq_k` for every `k`, exactly.
    fn mass_matrix_derivatives(k: &Kinematics) -> Vec<DMatrix<f64>> {
        let n = k.s.len();
        let crm_s: Vec<Matrix6<f64>> = k.s.iter().map(crm).collect();
        let crf_s: Vec<Matrix6<f64>> = k.s.iter().map(crf).collect();
        // dIc_m/dq_k: the bodies of Ic_m that joint k moves are those of Ic_max(k, m)
        let d_ic = |kk: usize, m: usize| {
            let ic = &k.composite[kk.max(m)];
            crf_s[kk] * ic - ic * crm_s[kk]
        };
        let d_s = |kk: usize, j: usize| {
            if kk < j {
                crm_s[kk] * k.s[j]
            } else {
                Vector6::zeros()
            }
        };
        (0..n)
            .map(|kk| {
                DMatrix::from_fn(n, n, |j, l| {
                    let m = j.max(l);
                    let ic = &k.composite[m];
                    d_s(kk, j).dot(&(ic * k.s[l]))
                        + k.s[j].dot(&(d_ic(kk, m) * k.s[l]))
                        + k.s[j].dot(&(ic * d_s(kk, l)))
                })
            })
            .collect()
    }

    /// `Mdot = sum_k dM/dq_k qd_k`, exactly.
    pub fn mass_matrix_dot(&self, q: &[f64], qd: &[f64]) -> Result<DMatrix<f64>> {
        self.check("q", q)?;
        self.check("qd", qd)?;
        let dm = Self::mass_matrix_derivatives(&self.kinematics(q));
        let n = self.n_joints();
        Ok(dm
            .iter()
            .zip(qd)
            .fold(DMatrix::zeros(n, n), |acc, (d, v)| acc + d * *v))
    }

    /// The Coriolis matrix in the Christoffel form (module docs): `Mdot - 2 C` is
    /// skew-symmetric and `C qd + G` equals the RNEA bias.
    pub fn coriolis_matrix(&self, q: &[f64], qd: &[f64]) -> Result<DMatrix<f64>> {
        self.check("q", q)?;
        self.check("qd", qd)?;
        let dm = Self::mass_matrix_derivatives(&self.kinematics(q));
        let n = self.n_joints();
        Ok(DMatrix::from_fn(n, n, |i, j| {
            (0..n)
                .map(|k| 0.5 * (dm[k][(i, j)] + dm[j][(i, k)] - dm[i][(j, k)]) * qd[k])
                .sum()
        }))
    }

    /// `C(q, qd) qd + G(q)` (RNEA with `qdd = 0`).
    pub fn bias(&self, q: &[f64], qd: &[f64]) -> Result<Vec<f64>> {
        self.check("q", q)?;
        self.check("qd", qd)?;
        let z = vec![0.0; self.n_joints()];
        finite_out("bias", self.rnea(&self.kinematics(q), qd, &z, true))
    }

    /// Forward dynamics `qdd = M^-1 (tau - C qd - G + tau_passive)` (Cholesky of `M`).
    pub fn forward_dynamics(&self, q: &[f64], qd: &[f64], tau: &[f64]) -> Result<Vec<f64>> {
        self.check("q", q)?;
        self.check("qd", qd)?;
        self.check("tau", tau)?;
        let k = self.kinematics(q);
        let z = vec![0.0; self.n_joints()];
        let bias = self.rnea(&k, qd, &z, true);
        let passive = self.passive_unchecked(q, qd);
        let rhs = DVector::from_iterator(
            tau.len(),
            (0..tau.len()).map(|i| tau[i] - bias[i] + passive[i]),
        );
        let chol = self.crba(&k).cholesky().ok_or_else(|| {
            Error::Numerical("the mass matrix is not positive definite at this q".into())
        })?;
        finite_out(
            "forward dynamics",
            chol.solve(&rhs).iter().copied().collect(),
        )
    }
}

/// `v`, or a `Numerical` error when an entry overflowed (e.g. `qd = 1e300`): never a silent
/// inf or NaN.
pub(crate) fn finite_out(what: &str, v: Vec<f64>) -> Result<Vec<f64>> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(v),
        Some(i) => Err(Error::Numerical(format!(
            "{what}: entry {i} is {} (the inputs overflow the dynamics)",
            v[i]
        ))),
    }
}

impl SerialChain {
    /// Open-loop RK4 rollout with the torque `tau[k]` held over step `k` (zero-order hold, as
    /// MuJoCo's `ctrl`): returns `(q, qd)` at the `tau.len() + 1` time points. A state that
    /// stops being finite is an error naming the step.
    pub fn rollout(
        &self,
        q0: &[f64],
        qd0: &[f64],
        tau: &[Vec<f64>],
        dt: f64,
    ) -> Result<(Trajectory, Trajectory)> {
        self.check("q0", q0)?;
        self.check("qd0", qd0)?;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::InvalidValue(format!(
                "dt must be finite and > 0, got {dt}"
            )));
        }
        for (k, t) in tau.iter().enumerate() {
            self.check(&format!("tau[{k}]"), t)?;
        }
        let n = q0.len();
        let mut x = [q0, qd0].concat();
        let (mut qs, mut qds) = (vec![q0.to_vec()], vec![qd0.to_vec()]);
        let mut stages = Mechanical::<Vec<f64>>::new(n);
        for (k, t) in tau.iter().enumerate() {
            stages.step(Integrator::RK4, &mut x, dt, |q, qd, a| {
                a.copy_from_slice(&self.forward_dynamics(q, qd, t)?);
                Ok(())
            })?;
            if x.iter().any(|v| !v.is_finite()) {
                return Err(Error::Numerical(format!(
                    "the rollout diverged at step {} (t = {}): the state is no longer finite",
                    k + 1,
                    (k + 1) as f64 * dt
                )));
            }
            qs.push(x[..n].to_vec());
            qds.push(x[n..].to_vec());
        }
        Ok((qs, qds))
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::robot::TwoLinkArm;

    #[test]
    fn reproduces_the_two_link_closed_form() {
        let arm = TwoLinkArm::new([1.3, 0.8], [0.6, 0.45], [0.3, 0.2], [0.04, 0.02], 9.81).unwrap();
        let chain = arm.to_chain().unwrap();
        let (q, qd) = ([0.3, -0.7], [1.1, -0.4]);
        let m = chain.mass_matrix(&q).unwrap();
        let mm = arm.mass_matrix(q);
        let c = chain.coriolis_matrix(&q, &qd).unwrap();
        let cc = arm.coriolis_matrix(q, qd);
        let g = chain.gravity(&q).unwrap();
        let gg = arm.gravity(q);
        for i in 0..2 {
            assert!((g[i] - gg[i]).abs() < 1e-13, "{g:?} {gg:?}");
            for j in 0..2 {
                assert!((m[(i, j)] - mm[i][j]).abs() < 1e-14, "{m} {mm:?}");
                assert!((c[(i, j)] - cc[i][j]).abs() < 1e-14, "{c} {cc:?}");
            }
        }
    }

    pub(crate) fn seven_dof() -> SerialChain {
        let axes = [
            Vector3::z(),
            Vector3::y(),
            Vector3::z(),
            Vector3::y(),
            Vector3::z(),
            Vector3::y(),
            Vector3::z(),
        ];
        let links = axes
            .iter()
            .enumerate()
            .map(|(i, a)| Link {
                pos: Vector3::new(0.02 * i as f64, 0.01, 0.3 - 0.02 * i as f64),
                rot: rodrigues(&Vector3::new(1.0, 0.5, 0.2).normalize(), 0.3 * i as f64),
                axis: *a,
                joint_pos: Vector3::new(0.0, 0.0, 0.01 * i as f64),
                mass: 3.0 - 0.3 * i as f64,
                com: Vector3::new(0.01, -0.02, 0.1),
                inertia: Matrix3::new(0.05, 0.001, 0.0, 0.001, 0.04, 0.002, 0.0, 0.002, 0.03),
            })
            .collect();
        SerialChain::new(links, Vector3::new(0.0, 0.0, -9.81)).unwrap()
    }

    #[test]
    fn joint_attributes_enter_m_and_the_passive_torque() {
        // a pendulum on a y-axis hinge, centre of mass 0.5 m below it: closed forms
        let link = Link {
            pos: Vector3::zeros(),
            rot: Matrix3::identity(),
            axis: Vector3::y(),
            joint_pos: Vector3::zeros(),
            mass: 1.0,
            com: Vector3::new(0.0, 0.0, -0.5),
            inertia: Matrix3::identity() * 0.01,
        };
        let joint = Joint {
            armature: 0.04,
            damping: 0.3,
            stiffness: 2.0,
            spring_ref: 0.1,
        };
        let chain = SerialChain::new(vec![link], Vector3::new(0.0, 0.0, -9.81))
            .unwrap()
            .with_joints(vec![joint])
            .unwrap();
        let (q, qd, qdd) = ([0.3], [0.7], [-1.2]);
        let m = 0.01 + 0.25 + 0.04; // I + m l^2 + armature
        assert!((chain.mass_matrix(&q).unwrap()[(0, 0)] - m).abs() < 1e-15);
        let g = 9.81 * 0.5 * 0.3f64.sin();
        let passive = -0.3 * 0.7 - 2.0 * (0.3 - 0.1);
        assert!((chain.passive(&q, &qd).unwrap()[0] - passive).abs() < 1e-15);
        let tau = chain.inverse_dynamics(&q, &qd, &qdd).unwrap()[0];
        assert!((tau - (m * qdd[0] + g - passive)).abs() < 1e-14, "{tau}");
        let back = chain.forward_dynamics(&q, &qd, &[tau]).unwrap()[0];
        assert!((back - qdd[0]).abs() < 1e-13);
        // C qd + G does not hold the passive part (MuJoCo's qfrc_bias neither)
        assert!((chain.bias(&q, &qd).unwrap()[0] - g).abs() < 1e-15);
        let bad = Joint {
            damping: -1.0,
            ..Joint::default()
        };
        let err = chain.clone().with_joints(vec![bad]).unwrap_err();
        assert!(matches!(err, Error::InvalidValue(m) if m.contains("joint 0: damping")));
        assert!(matches!(
            chain.with_joints(vec![]),
            Err(Error::Dimension(_))
        ));
    }

    #[test]
    fn christoffel_form_and_consistency() {
        let chain = seven_dof();
        let q = [0.1, -0.4, 0.7, 1.2, -0.3, 0.5, 0.9];
        let qd = [0.5, -1.0, 0.3, 0.8, -0.6, 1.5, -0.2];
        let qdd = [0.2, 0.1, -0.3, 0.4, 0.0, -1.0, 0.5];
        let m = chain.mass_matrix(&q).unwrap();
        let c = chain.coriolis_matrix(&q, &qd).unwrap();
        let md = chain.mass_matrix_dot(&q, &qd).unwrap();
        let g = chain.gravity(&q).unwrap();
        // Mdot = C + C^T, i.e. Mdot - 2C skew
        let skew_err = (&md - &c - c.transpose()).amax();
        assert!(skew_err < 1e-13 * md.amax().max(1.0), "{skew_err}");
        // M qdd + C qd + G = RNEA
        let id = chain.inverse_dynamics(&q, &qd, &qdd).unwrap();
        let lhs = &m * DVector::from_column_slice(&qdd)
            + &c * DVector::from_column_slice(&qd)
            + DVector::from_column_slice(&g);
        for i in 0..7 {
            assert!((lhs[i] - id[i]).abs() < 1e-12 * id[i].abs().max(1.0), "{i}");
        }
        // Mdot against central differences of M along qd (h^2 accurate)
        let h = 1e-6;
        let shift =
            |s: f64| -> Vec<f64> { q.iter().zip(&qd).map(|(a, b)| a + s * h * b).collect() };
        let fd = (chain.mass_matrix(&shift(1.0)).unwrap()
            - chain.mass_matrix(&shift(-1.0)).unwrap())
            / (2.0 * h);
        assert!(
            (&fd - &md).amax() < 1e-7 * md.amax(),
            "{}",
            (&fd - &md).amax()
        );
        // forward dynamics inverts inverse dynamics
        let back = chain.forward_dynamics(&q, &qd, &id).unwrap();
        for i in 0..7 {
            assert!((back[i] - qdd[i]).abs() < 1e-10, "{back:?}");
        }
    }

    #[test]
    fn merged_point_masses_have_the_closed_form_inertia() {
        // two point masses 1 and 3 at x = 0 and x = 2: centre at 1.5, I_yy = I_zz = 1*1.5^2 + 3*0.5^2
        let z = Matrix3::zeros();
        let (m, c, i) = merge_bodies(
            (1.0, Vector3::zeros(), z),
            (3.0, Vector3::new(2.0, 0.0, 0.0), z),
        )
        .unwrap();
        assert_eq!((m, c), (4.0, Vector3::new(1.5, 0.0, 0.0)));
        assert!((i[(1, 1)] - 3.0).abs() < 1e-15 && (i[(2, 2)] - 3.0).abs() < 1e-15);
        assert_eq!(i[(0, 0)], 0.0);
        assert!(merge_bodies((0.0, Vector3::zeros(), z), (0.0, Vector3::zeros(), z)).is_err());
    }

    #[test]
    fn bad_tables() {
        let mut links = seven_dof().links().to_vec();
        links[2].mass = 0.0;
        assert!(
            matches!(SerialChain::new(links, Vector3::zeros()), Err(Error::InvalidValue(m)) if m.contains("link 2: mass"))
        );
        let mut links = seven_dof().links().to_vec();
        links[1].inertia = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -0.1));
        assert!(
            matches!(SerialChain::new(links, Vector3::zeros()), Err(Error::InvalidValue(m)) if m.contains("positive definite"))
        );
        let mut links = seven_dof().links().to_vec();
        links[1].inertia = Matrix3::from_diagonal(&Vector3::new(0.1, 0.1, 1.0));
        assert!(
            matches!(SerialChain::new(links, Vector3::zeros()), Err(Error::InvalidValue(m)) if m.contains("triangle"))
        );
        let mut links = seven_dof().links().to_vec();
        links[0].rot[(0, 0)] = 2.0;
        assert!(
            matches!(SerialChain::new(links, Vector3::zeros()), Err(Error::InvalidValue(m)) if m.contains("rotation"))
        );
        let chain = seven_dof();
        assert!(matches!(
            chain.mass_matrix(&[0.0; 6]),
            Err(Error::Dimension(_))
        ));
        assert!(matches!(
            chain.gravity(&[f64::NAN; 7]),
            Err(Error::InvalidValue(_))
        ));
    }
}
