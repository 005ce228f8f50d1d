//! A [`SerialChain`] and its controller model in lanes: the world-frame spatial algebra of
//! [`crate::robot::serial`] (its module docs) written once over [`Lane`], so that a lane group
//! steps eight chains (which may differ in every parameter, not in their number of joints) as
//! one. Per evaluation: the link frames and world inertias, the bias by Newton-Euler, `M` by
//! composite rigid bodies, and its Cholesky factor; the model's `M qdd_r + C qd_r + G` by the
//! three polarised Newton-Euler passes of [`SerialChain::reference_torque`].
//!
//! A spatial inertia at the world origin is kept as `(m, h, Ibar)`: the mass, the first moment
//! `h = m c` and the rotational inertia about the origin `Ibar = I_c + m (|c|^2 1 - c c^T)`,
//! which add for composite bodies; `I v = [Ibar w + h x v_o; m v_o + w x h]` for `v = [w; v_o]`
//! (Featherstone's `[[Ibar, h x], [(h x)^T, m 1]]`). The operations differ in order from the
//! general engine's 6x6 products, so the two agree to rounding (1e-12 rad over a run, tested),
//! and a batch is bit for bit its single runs (tested).

// Index loops over joints and 3-vectors read as the equations they implement.
#![allow(clippy::needless_range_loop)]

use super::{each, sincos, Lane, Plan, Plant, Robots};
use crate::robot::SerialChain;

/// The most joints a chain may have to run in lanes (more run one by one in the general
/// engine): the kernel's joint arrays are this long.
pub(crate) const MAX_JOINTS: usize = 8;

type V3<T> = [T; 3];
/// Row-major.
type M3<T> = [[T; 3]; 3];

#[inline(always)]
fn add<T: Lane>(a: V3<T>, b: V3<T>) -> V3<T> {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

#[inline(always)]
fn sub<T: Lane>(a: V3<T>, b: V3<T>) -> V3<T> {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline(always)]
fn scale<T: Lane>(a: V3<T>, s: T) -> V3<T> {
    [a[0] * s, a[1] * s, a[2] * s]
}

#[inline(always)]
fn dot<T: Lane>(a: V3<T>, b: V3<T>) -> T {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline(always)]
fn cross<T: Lane>(a: V3<T>, b: V3<T>) -> V3<T> {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline(always)]
fn mat_vec<T: Lane>(m: &M3<T>, v: V3<T>) -> V3<T> {
    [dot(m[0], v), dot(m[1], v), dot(m[2], v)]
}

#[inline(always)]
fn mat_mat<T: Lane>(a: &M3<T>, b: &M3<T>) -> M3<T> {
    let col = |j: usize| [b[0][j], b[1][j], b[2][j]];
    let (c0, c1, c2) = (col(0), col(1), col(2));
    [0, 1, 2].map(|i| [dot(a[i], c0), dot(a[i], c1), dot(a[i], c2)])
}

/// `a b^T`.
#[inline(always)]
fn mat_mat_t<T: Lane>(a: &M3<T>, b: &M3<T>) -> M3<T> {
    [0, 1, 2].map(|i| [dot(a[i], b[0]), dot(a[i], b[1]), dot(a[i], b[2])])
}

/// A spatial vector `[angular; linear]` (a motion or a force).
#[derive(Clone, Copy)]
struct Spatial<T> {
    w: V3<T>,
    v: V3<T>,
}

impl<T: Lane> Spatial<T> {
    #[inline(always)]
    fn zero() -> Self {
        let z = T::splat(0.0);
        Self {
            w: [z; 3],
            v: [z; 3],
        }
    }
    #[inline(always)]
    fn plus(self, o: Self) -> Self {
        Self {
            w: add(self.w, o.w),
            v: add(self.v, o.v),
        }
    }
    #[inline(always)]
    fn times(self, s: T) -> Self {
        Self {
            w: scale(self.w, s),
            v: scale(self.v, s),
        }
    }
    /// A motion's pairing with a force (`S^T f`).
    #[inline(always)]
    fn dot(self, f: Self) -> T {
        dot(self.w, f.w) + dot(self.v, f.v)
    }
    /// `(self x) m`: `[w x m_w; w x m_v + v_o x m_w]`.
    #[inline(always)]
    fn cross_motion(self, m: Self) -> Self {
        Self {
            w: cross(self.w, m.w),
            v: add(cross(self.w, m.v), cross(self.v, m.w)),
        }
    }
    /// `(self x*) f`: `[w x f_n + v_o x f_f; w x f_f]`.
    #[inline(always)]
    fn cross_force(self, f: Self) -> Self {
        Self {
            w: add(cross(self.w, f.w), cross(self.v, f.v)),
            v: cross(self.w, f.v),
        }
    }
}

/// A spatial inertia at the world origin (module docs).
#[derive(Clone, Copy)]
struct Inertia<T> {
    m: T,
    h: V3<T>,
    ibar: M3<T>,
}

impl<T: Lane> Inertia<T> {
    #[inline(always)]
    fn zero() -> Self {
        let z = T::splat(0.0);
        Self {
            m: z,
            h: [z; 3],
            ibar: [[z; 3]; 3],
        }
    }
    #[inline(always)]
    fn plus(&self, o: &Self) -> Self {
        Self {
            m: self.m + o.m,
            h: add(self.h, o.h),
            ibar: [0, 1, 2].map(|i| add(self.ibar[i], o.ibar[i])),
        }
    }
    /// `I v`.
    #[inline(always)]
    fn apply(&self, v: Spatial<T>) -> Spatial<T> {
        Spatial {
            w: add(mat_vec(&self.ibar, v.w), cross(self.h, v.v)),
            v: add(scale(v.v, self.m), cross(v.w, self.h)),
        }
    }
}

/// One link's table entry (its frame, joint, body) and joint attributes, in lanes.
#[derive(Clone, Copy)]
struct Link<T> {
    pos: V3<T>,
    rot: M3<T>,
    axis: V3<T>,
    joint_pos: V3<T>,
    /// `(axis x)` and its square: Rodrigues' `R(q) = 1 + sin q K + (1 - cos q) K^2`.
    k: M3<T>,
    k2: M3<T>,
    mass: T,
    com: V3<T>,
    inertia: M3<T>,
    armature: T,
    damping: T,
    stiffness: T,
    spring_ref: T,
}

/// The chains of a lane group (one per lane, equal in their number of joints).
struct Lanes<T> {
    links: Vec<Link<T>>,
    gravity: V3<T>,
}

impl<T: Lane> Lanes<T> {
    fn of(chains: &[&SerialChain]) -> Self {
        let n = chains[0].n_joints();
        let joints: Vec<_> = chains.iter().map(|c| c.joints()).collect();
        let links = (0..n)
            .map(|i| {
                let at = |f: &dyn Fn(&crate::robot::Link) -> f64| {
                    T::gather(|l| f(&chains[l].links()[i]))
                };
                let v3 = |f: &dyn Fn(&crate::robot::Link) -> nalgebra::Vector3<f64>| {
                    [0, 1, 2].map(|a| at(&|l| f(l)[a]))
                };
                let m3 = |f: &dyn Fn(&crate::robot::Link) -> nalgebra::Matrix3<f64>| {
                    [0, 1, 2].map(|a| [0, 1, 2].map(|b| at(&|l| f(l)[(a, b)])))
                };
                let k = |l: &crate::robot::Link| crate::robot::serial::skew(&l.axis);
                let joint =
                    |f: &dyn Fn(&crate::robot::Joint) -> f64| T::gather(|l| f(&joints[l][i]));
                Link {
                    pos: v3(&|l| l.pos),
                    rot: m3(&|l| l.rot),
                    axis: v3(&|l| l.axis),
                    joint_pos: v3(&|l| l.joint_pos),
                    k: m3(&k),
                    k2: m3(&|l| k(l) * k(l)),
                    mass: at(&|l| l.mass),
                    com: v3(&|l| l.com),
                    inertia: m3(&|l| l.inertia),
                    armature: joint(&|j| j.armature),
                    damping: joint(&|j| j.damping),
                    stiffness: joint(&|j| j.stiffness),
                    spring_ref: joint(&|j| j.spring_ref),
                }
            })
            .collect();
        Self {
            links,
            gravity: [0, 1, 2].map(|a| T::gather(|l| chains[l].gravity_vector()[a])),
        }
    }

    /// The joint twists `S_i` and the world spatial inertias at `q`.
    #[inline(always)]
    fn kinematics<const N: usize>(&self, q: &[T; N]) -> ([Spatial<T>; N], [Inertia<T>; N]) {
        let (zero, one) = (T::splat(0.0), T::splat(1.0));
        let mut r = [[one, zero, zero], [zero, one, zero], [zero, zero, one]];
        let mut p = [zero; 3];
        let mut s = [Spatial::zero(); N];
        let mut inertia = [Inertia::zero(); N];
        for (i, l) in self.links.iter().enumerate() {
            // the frame at q_i = 0, then the turn about the axis through joint_pos
            let r0 = mat_mat(&r, &l.rot);
            let p0 = add(p, mat_vec(&r, l.pos));
            let w = mat_vec(&r0, l.axis);
            let o = add(p0, mat_vec(&r0, l.joint_pos));
            let (sn, cs) = sincos(q[i]);
            let vers = one - cs;
            let rq: M3<T> = [0, 1, 2].map(|a| {
                [0, 1, 2].map(|b| {
                    let id = if a == b { one } else { zero };
                    id + l.k[a][b] * sn + l.k2[a][b] * vers
                })
            });
            r = mat_mat(&r0, &rq);
            p = add(
                p0,
                mat_vec(&r0, sub(l.joint_pos, mat_vec(&rq, l.joint_pos))),
            );
            s[i] = Spatial { w, v: cross(o, w) };
            // I_c turned into the world, moved to the origin
            let c = add(p, mat_vec(&r, l.com));
            let ic = mat_mat_t(&mat_mat(&r, &l.inertia), &r);
            let h = scale(c, l.mass);
            let hc = dot(h, c);
            let ibar = [0, 1, 2].map(|a| {
                [0, 1, 2].map(|b| {
                    let diag = if a == b { hc } else { zero };
                    ic[a][b] + (diag - h[a] * c[b])
                })
            });
            inertia[i] = Inertia { m: l.mass, h, ibar };
        }
        (s, inertia)
    }

    /// Newton-Euler: `M qdd + C qd (+ G)` (armature and passive torques not included).
    #[inline(always)]
    fn rnea<const N: usize>(
        &self,
        s: &[Spatial<T>; N],
        inertia: &[Inertia<T>; N],
        qd: &[T; N],
        qdd: &[T; N],
        gravity: bool,
    ) -> [T; N] {
        let n = self.links.len();
        let zero = T::splat(0.0);
        let mut v = Spatial::zero();
        let mut a = Spatial {
            w: [zero; 3],
            v: if gravity {
                scale(self.gravity, T::splat(-1.0))
            } else {
                [zero; 3]
            },
        };
        let mut f = [Spatial::zero(); N];
        for i in 0..n {
            v = v.plus(s[i].times(qd[i]));
            a = a.plus(v.cross_motion(s[i]).times(qd[i]).plus(s[i].times(qdd[i])));
            f[i] = inertia[i].apply(a).plus(v.cross_force(inertia[i].apply(v)));
        }
        let mut tau = [zero; N];
        let mut acc = Spatial::zero();
        for i in (0..n).rev() {
            acc = acc.plus(f[i]);
            tau[i] = s[i].dot(acc);
        }
        tau
    }
}

/// The chains of a lane group and their controller models.
pub(crate) struct Chain<T> {
    robot: Lanes<T>,
    model: Lanes<T>,
}

impl<T: Lane, const N: usize> Plant<T, N> for Chain<T> {
    fn of(plans: &[&Plan<'_>]) -> Self {
        let pick = |model: bool| -> Vec<&SerialChain> {
            plans
                .iter()
                .map(|p| match p.robots {
                    Robots::Chain(c, m) if model => m.unwrap_or(c),
                    Robots::Chain(c, _) => c,
                    Robots::TwoLink(..) => unreachable!("a lane group has one body"),
                })
                .collect()
        };
        Self {
            robot: Lanes::of(&pick(false)),
            model: Lanes::of(&pick(true)),
        }
    }

    #[inline(always)]
    fn n(&self) -> usize {
        self.robot.links.len()
    }

    /// `qdd = M^-1 (tau - C qd - G + tau_passive)` by Cholesky (a mass matrix that is not
    /// positive definite gives NaN, which the kernel reports as a diverged run).
    #[inline(always)]
    fn forward(&self, q: &[T; N], qd: &[T; N], tau: &[T; N]) -> [T; N] {
        let ch = &self.robot;
        let n = ch.links.len();
        let zero = T::splat(0.0);
        let (s, inertia) = ch.kinematics(q);
        let bias = ch.rnea(&s, &inertia, qd, &[zero; N], true);
        let mut x: [T; N] = each(n, |i| {
            let l = &ch.links[i];
            let passive = -l.damping * qd[i] - l.stiffness * (q[i] - l.spring_ref);
            tau[i] - bias[i] + passive
        });
        // M by composite rigid bodies: M_lj = S_l^T Ic_j S_j (l <= j), Ic_j = sum_(i >= j) I_i
        let mut m = [[zero; N]; N];
        let mut ic = Inertia::zero();
        for j in (0..n).rev() {
            ic = ic.plus(&inertia[j]);
            let f = ic.apply(s[j]);
            for l in 0..=j {
                m[j][l] = s[l].dot(f);
            }
            m[j][j] = m[j][j] + ch.links[j].armature;
        }
        // Cholesky M = L L^T in the lower triangle, then L L^T x = rhs
        for j in 0..n {
            let mut d = m[j][j];
            for k in 0..j {
                d = d - m[j][k] * m[j][k];
            }
            let ljj = d.sqrt();
            m[j][j] = ljj;
            for i in j + 1..n {
                let mut v = m[i][j];
                for k in 0..j {
                    v = v - m[i][k] * m[j][k];
                }
                m[i][j] = v / ljj;
            }
        }
        for i in 0..n {
            for k in 0..i {
                x[i] = x[i] - m[i][k] * x[k];
            }
            x[i] = x[i] / m[i][i];
        }
        for i in (0..n).rev() {
            for k in i + 1..n {
                x[i] = x[i] - m[k][i] * x[k];
            }
            x[i] = x[i] / m[i][i];
        }
        x
    }

    /// [`SerialChain::reference_torque`]: `C(q, qd) qd_r = (h(qd + qd_r) - h(qd - qd_r)) / 4`
    /// by two velocity-only passes, the rest by one (always three, so that every lane takes
    /// the same operations).
    #[inline(always)]
    fn reference(&self, q: &[T; N], qd: &[T; N], qd_r: &[T; N], qdd_r: &[T; N]) -> [T; N] {
        let ch = &self.model;
        let n = ch.links.len();
        let zero = [T::splat(0.0); N];
        let (s, inertia) = ch.kinematics(q);
        let plus = each(n, |i| qd[i] + qd_r[i]);
        let minus = each(n, |i| qd[i] - qd_r[i]);
        let hp = ch.rnea(&s, &inertia, &plus, &zero, false);
        let hm = ch.rnea(&s, &inertia, &minus, &zero, false);
        let base = ch.rnea(&s, &inertia, &zero, qdd_r, true);
        each(n, |i| {
            base[i] + T::splat(0.25) * (hp[i] - hm[i]) + ch.links[i].armature * qdd_r[i]
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::exec::{OnError, Stop};
    use crate::ode::Integrator;
    use crate::robot::control::{Controller, DobTracking, Passivity, Tracking};
    use crate::robot::run::{run, run_batch, run_general, Disturbance, RunSpec};
    use crate::robot::serial::tests::seven_dof;
    use crate::robot::trajectory::Trajectory;
    use crate::robot::{Joint, Robot};

    /// The 7-DOF chain of the serial tests with joint attributes, its last link `payload`
    /// heavier.
    fn chain(payload: f64) -> SerialChain {
        let c = seven_dof();
        let mut links = c.links().to_vec();
        links[6].mass += payload;
        let joints = (0..7)
            .map(|i| Joint {
                armature: 0.01 * (i + 1) as f64,
                damping: 0.05,
                stiffness: if i == 2 { 1.5 } else { 0.0 },
                spring_ref: 0.1,
            })
            .collect();
        SerialChain::new(links, c.gravity_vector())
            .unwrap()
            .with_joints(joints)
            .unwrap()
    }

    fn spec(integrator: Integrator, limit: bool) -> RunSpec {
        RunSpec {
            t_final: 0.3,
            start: None,
            disturbance: Disturbance {
                constant: vec![0.3, -0.2, 0.1, 0.0, 0.05, 0.0, -0.02],
                coulomb: vec![0.4, 0.1, 0.0, 0.2, 0.0, 0.05, 0.0],
                viscous: vec![0.1; 7],
            },
            integrator,
            torque_limit: limit.then(|| vec![40.0, 30.0, 20.0, 20.0, 5.0, 5.0, 2.0]),
            record: [true; 5],
            continuous: false,
        }
    }

    /// The DOB and passivity forms, without and with a model (the chain without payload and
    /// joint attributes); fast modes ([`crate::robot::control::fast_mode_gain`]) below 1.
    fn controllers(dt: f64) -> Vec<Controller> {
        let gains = Tracking::new(vec![0.9; 7], vec![20.0; 7]).unwrap();
        let mbar = vec![2.0, 2.0, 1.0, 0.8, 0.3, 0.2, 0.1];
        let model = Some(Robot::Chain(seven_dof()));
        vec![
            Controller::Dob(
                DobTracking::new(mbar.clone(), vec![0.02; 7], gains.clone(), None, dt).unwrap(),
            ),
            Controller::Dob(
                DobTracking::new(
                    mbar.clone(),
                    vec![0.02; 7],
                    gains.clone(),
                    model.clone(),
                    dt,
                )
                .unwrap(),
            ),
            Controller::Passivity(
                Passivity::new(vec![20.0; 7], gains.clone(), None, mbar.clone(), dt).unwrap(),
            ),
            Controller::Passivity(Passivity::new(vec![20.0; 7], gains, model, mbar, dt).unwrap()),
        ]
    }

    fn trajectories() -> Vec<Trajectory> {
        let c: Vec<f64> = (0..7).map(|i| 0.1 * i as f64 - 0.3).collect();
        let a: Vec<f64> = (0..7).map(|i| 0.3 - 0.02 * i as f64).collect();
        let w: Vec<f64> = (0..7).map(|i| 1.0 + 0.4 * i as f64).collect();
        let q1: Vec<f64> = c.iter().map(|x| x + 0.5).collect();
        vec![
            Trajectory::sinusoid(c.clone(), a, w, vec![0.2; 7]).unwrap(),
            Trajectory::quintic(c, q1, 0.02, 0.25).unwrap(),
        ]
    }

    fn dev(x: &[f64], y: &[f64]) -> f64 {
        x.iter()
            .zip(y)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn the_chain_in_lanes_is_the_general_engine_to_rounding() {
        // every form the kernel takes on the 7-DOF chain with armature, damping and a spring,
        // against the general engine (nalgebra's 6x6 algebra, libm's sines)
        let dt = 1e-3;
        let robot = Robot::Chain(chain(0.5));
        for c in controllers(dt) {
            for tr in trajectories() {
                for integrator in [Integrator::RK4, Integrator::SemiImplicitEuler] {
                    for limit in [false, true] {
                        let sp = spec(integrator, limit);
                        assert!(super::super::plan(&robot, &c, &tr, &sp).is_some());
                        let a = run(&robot, &c, &tr, dt, &sp, &Stop::default()).unwrap();
                        let b = run_general(&robot, &c, &tr, dt, &sp).unwrap();
                        let (dq, de) = (dev(&a.q, &b.q), dev(&a.e, &b.e));
                        assert!(dq < 1e-12 && de < 1e-12, "{c:?} {integrator:?}: {dq:e}");
                        let (dt_, dd) = (dev(&a.tau, &b.tau), dev(&a.d_hat, &b.d_hat));
                        assert!(
                            dt_ < 1e-9 && dd < 1e-9,
                            "{c:?} {integrator:?}: {dt_:e} {dd:e}"
                        );
                        // the motion is not trivial: the disturbance and the model error act
                        assert!(a.e.iter().any(|x| x.abs() > 1e-4));
                    }
                }
            }
        }
    }

    #[test]
    fn the_two_link_arm_as_a_chain_is_its_closed_form() {
        // the same arm through the chain's spatial algebra and the closed form, in lanes
        let arm =
            crate::robot::TwoLinkArm::new([1.3, 0.8], [0.6, 0.45], [0.3, 0.2], [0.04, 0.02], 9.81)
                .unwrap();
        let (closed, chained) = (Robot::TwoLink(arm), Robot::Chain(arm.to_chain().unwrap()));
        let dt = 1e-3;
        let gains = Tracking::new(vec![0.9, 0.7], vec![20.0, 25.0]).unwrap();
        let model = |r: &Robot| Some(r.clone());
        let tr = Trajectory::sinusoid(
            vec![0.2, -0.4],
            vec![0.5, 0.3],
            vec![2.0, 3.0],
            vec![0.0; 2],
        )
        .unwrap();
        let sp = RunSpec {
            t_final: 0.5,
            start: None,
            disturbance: Disturbance::default(),
            integrator: Integrator::RK4,
            torque_limit: None,
            record: [true; 5],
            continuous: false,
        };
        let ctl = |r: &Robot| {
            let c = DobTracking::new(vec![0.5, 0.1], vec![0.01; 2], gains.clone(), model(r), dt);
            Controller::Dob(c.unwrap())
        };
        let a = run(&closed, &ctl(&closed), &tr, dt, &sp, &Stop::default()).unwrap();
        let b = run(&chained, &ctl(&chained), &tr, dt, &sp, &Stop::default()).unwrap();
        assert!(dev(&a.q, &b.q) < 1e-12, "{:e}", dev(&a.q, &b.q));
        assert!(dev(&a.tau, &b.tau) < 1e-9, "{:e}", dev(&a.tau, &b.tau));
    }

    #[test]
    fn a_batch_of_chains_in_lanes_is_its_single_runs_bit_for_bit() {
        // 12 runs, payloads differing per lane, in groups of up to eight (a new group where
        // the controller's form changes), on one thread and two
        let dt = 1e-3;
        let (ctls, trs) = (controllers(dt), trajectories());
        let sp = spec(Integrator::RK4, true);
        let robots: Vec<Robot> = (0..12)
            .map(|i| Robot::Chain(chain(0.1 * i as f64)))
            .collect();
        let jobs: Vec<(&Robot, &Controller, &Trajectory, f64, &RunSpec)> = (0..12)
            .map(|i| {
                let c = &ctls[if i < 9 { 1 } else { 2 }];
                (&robots[i], c, &trs[usize::from(i >= 10)], dt, &sp)
            })
            .collect();
        for threads in [1, 2] {
            let (b, _) = run_batch(&jobs, Some(threads), &Stop::default(), OnError::Raise).unwrap();
            let size = 7 * b.t.len();
            for (i, &(r, c, tr, dt, sp)) in jobs.iter().enumerate() {
                let one = run(r, c, tr, dt, sp, &Stop::default()).unwrap();
                let block = |v: &[f64]| v[i * size..(i + 1) * size].to_vec();
                assert_eq!(block(&b.q), one.q, "run {i}");
                assert_eq!(block(&b.tau), one.tau, "run {i}");
                assert_eq!(block(&b.d_hat), one.d_hat, "run {i}");
            }
        }
    }

    #[test]
    fn chains_beyond_max_joints_run_in_the_general_engine() {
        let c = seven_dof();
        let mut links = c.links().to_vec();
        links.extend(c.links()[..2].iter().cloned());
        let long = Robot::Chain(SerialChain::new(links, c.gravity_vector()).unwrap());
        let gains = Tracking::new(vec![0.9; 9], vec![20.0; 9]).unwrap();
        let mbar = vec![2.0, 2.0, 1.0, 0.8, 0.3, 0.2, 0.1, 2.0, 2.0];
        let passivity = Passivity::new(vec![20.0; 9], gains, None, mbar, 1e-3);
        let ctl = Controller::Passivity(passivity.unwrap());
        let tr =
            Trajectory::sinusoid(vec![0.1; 9], vec![0.2; 9], vec![2.0; 9], vec![0.0; 9]).unwrap();
        // a routing test: ten samples (the gains are not tuned for this chain)
        let sp = RunSpec {
            t_final: 0.01,
            disturbance: Disturbance::default(),
            torque_limit: None,
            ..spec(Integrator::RK4, false)
        };
        assert!(super::super::plan(&long, &ctl, &tr, &sp).is_none());
        let a = run(&long, &ctl, &tr, 1e-3, &sp, &Stop::default()).unwrap();
        let b = run_general(&long, &ctl, &tr, 1e-3, &sp).unwrap();
        assert_eq!(a.q, b.q);
    }

    #[test]
    #[ignore = "timing: cargo test --release --no-default-features lanes::chain::tests::timing -- --ignored --nocapture"]
    fn timing() {
        let dt = 1e-3;
        let robot = Robot::Chain(chain(0.5));
        let tr = trajectories().remove(0);
        let sp = RunSpec {
            t_final: 1.0,
            record: [false, false, false, true, false],
            ..spec(Integrator::RK4, false)
        };
        for (label, c) in [("DOB", 0), ("DOB with model", 1)] {
            let c = &controllers(dt)[c];
            let reps = 5;
            let t0 = std::time::Instant::now();
            for _ in 0..reps {
                run_general(&robot, c, &tr, dt, &sp).unwrap();
            }
            let general = t0.elapsed().as_secs_f64() / (reps * 1000) as f64 * 1e9;
            let t0 = std::time::Instant::now();
            for _ in 0..reps {
                run(&robot, c, &tr, dt, &sp, &Stop::default()).unwrap();
            }
            let single = t0.elapsed().as_secs_f64() / (reps * 1000) as f64 * 1e9;
            let jobs: Vec<_> = (0..64).map(|_| (&robot, c, &tr, dt, &sp)).collect();
            let t0 = std::time::Instant::now();
            run_batch(&jobs, Some(1), &Stop::default(), OnError::Raise).unwrap();
            let batch = t0.elapsed().as_secs_f64() / (64 * 1000) as f64 * 1e9;
            eprintln!(
                "{label}: general {general:.0} ns/step, kernel f64 {single:.0}, batch X8 {batch:.0} ns/run-step"
            );
        }
    }
}
