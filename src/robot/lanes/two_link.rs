//! The two-link arm's lane kernel: the loop of [`super`]'s generic kernel written for the arm's
//! closed form with fixed two-joint arrays.
//!
//! Why a second loop: the generic kernel with the two-link arm as its [`super::Plant`] gives the
//! same numbers but, with eight `X8` lanes, runs at 55-65 ns per run-step against this loop's
//! 32-45 (`lanes::tests::timing`, measured side by side; the f64 single run is as fast in
//! both). The cause was not found: not the `d_hat` bookkeeping, the divergence check, the
//! records, the trajectory, by-value or by-reference arrays, nor a constant joint count.
//! Until it is, the two-link arm keeps this loop, which meets the batch target, and chains take
//! the generic one. A change to the control law goes into both (the tests compare each with
//! the general engine). Re-measured on 2026-12-22 after the generic kernel's RK4 became a loop
//! of stages (`bench_robots.py lanes`, the arm as a two-joint `Plant` of the generic kernel,
//! one build, chosen at run time): 40.5 ns per run-step (out=) against this loop's 36.2, and
//! 136.6 ns against 125 for a single run, 12 % and 9 % slower. Unrolling the four stages for
//! `N <= 2` through a closure made both kernels 2x slower (the closure left out of line).

// Index loops over the two joints and the lanes read as the equations they implement.
#![allow(clippy::needless_range_loop)]

use super::{Kind, Lane, Last, Out, Plan, Robots};
use crate::error::{Error, Result};
use crate::exec::Stop;
use crate::ode::Integrator;
use crate::robot::trajectory::quintic_profile;
use crate::robot::TwoLinkArm;

fn pair(v: &[f64]) -> [f64; 2] {
    [v[0], v[1]]
}

/// `[f(0), f(1)]`, inlined (an array's `map` may not be, and then runs outside the kernel's
/// instruction set).
#[inline(always)]
fn both<T>(f: impl Fn(usize) -> T) -> [T; 2] {
    [f(0), f(1)]
}

/// The two-link arm's constants in lanes.
#[derive(Clone, Copy)]
struct Arm<T> {
    a: T,
    b: T,
    h: T,
    /// `g (m1 lc1 + m2 l1)` and `g m2 lc2`.
    g1: T,
    g2: T,
}

impl<T: Lane> Arm<T> {
    fn of(arms: &[TwoLinkArm]) -> Self {
        let at = |f: &dyn Fn(&TwoLinkArm) -> f64| T::gather(|l| f(&arms[l]));
        Self {
            a: at(&|r| {
                let ([m1, m2], [l1, _], [lc1, lc2], [i1, i2]) = (r.m, r.l, r.lc, r.inertia);
                i1 + i2 + m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2)
            }),
            b: at(&|r| r.inertia[1] + r.m[1] * r.lc[1] * r.lc[1]),
            h: at(&|r| r.m[1] * r.l[0] * r.lc[1]),
            g1: at(&|r| r.g * (r.m[0] * r.lc[0] + r.m[1] * r.l[0])),
            g2: at(&|r| r.g * r.m[1] * r.lc[1]),
        }
    }

    /// `M`, `C qd_c` and `G` at `q` (the Christoffel `C(q, qd)` of [`TwoLinkArm`]).
    #[inline(always)]
    fn terms(&self, q: [T; 2], qd: [T; 2], qd_c: [T; 2]) -> ([T; 3], [T; 2], [T; 2]) {
        let ((s1, c1), (s2, c2)) = T::sincos_pair(q[0], q[1]);
        let c12 = c1 * c2 - s1 * s2;
        let two = T::splat(2.0);
        let m = [self.a + two * self.h * c2, self.b + self.h * c2, self.b];
        let hs = self.h * s2;
        let cq = [
            -hs * qd[1] * qd_c[0] - hs * (qd[0] + qd[1]) * qd_c[1],
            hs * qd[0] * qd_c[0],
        ];
        let g2 = self.g2 * c12;
        (m, cq, [self.g1 * c1 + g2, g2])
    }

    /// `qdd = M^-1 (tau - C qd - G)`.
    #[inline(always)]
    fn forward(&self, q: [T; 2], qd: [T; 2], tau: [T; 2]) -> [T; 2] {
        let (m, cq, g) = self.terms(q, qd, qd);
        let r = [tau[0] - cq[0] - g[0], tau[1] - cq[1] - g[1]];
        let inv_det = T::splat(1.0) / (m[0] * m[2] - m[1] * m[1]);
        [
            (m[2] * r[0] - m[1] * r[1]) * inv_det,
            (m[0] * r[1] - m[1] * r[0]) * inv_det,
        ]
    }
}

/// A group's per-joint numbers in lanes.
struct Params<T> {
    arm: Arm<T>,
    model: Arm<T>,
    mbar: [T; 2],
    kv: [T; 2],
    gain: [T; 2],
    zeta2lam: [T; 2],
    lam2: [T; 2],
    traj: [[T; 2]; 4],
    constant: [T; 2],
    coulomb: [T; 2],
    viscous: [T; 2],
    limit: [T; 2],
}

impl<T: Lane> Params<T> {
    fn of(plans: &[&Plan<'_>]) -> Self {
        let j = |f: &dyn Fn(&Plan<'_>) -> [f64; 2]| -> [T; 2] {
            [T::gather(|l| f(plans[l])[0]), T::gather(|l| f(plans[l])[1])]
        };
        let pick = |model: bool| -> Vec<TwoLinkArm> {
            plans
                .iter()
                .map(|p| match p.robots {
                    Robots::TwoLink(arm, m) if model => m.unwrap_or(arm),
                    Robots::TwoLink(arm, _) => arm,
                    Robots::Chain(..) => unreachable!("a lane group has one body"),
                })
                .collect()
        };
        let (arms, models) = (pick(false), pick(true));
        Self {
            arm: Arm::of(&arms),
            model: Arm::of(&models),
            mbar: j(&|p| pair(&p.mbar)),
            kv: j(&|p| pair(&p.kv)),
            gain: j(&|p| pair(&p.gain)),
            zeta2lam: j(&|p| [2.0 * p.zeta[0] * p.lam[0], 2.0 * p.zeta[1] * p.lam[1]]),
            lam2: j(&|p| [p.lam[0] * p.lam[0], p.lam[1] * p.lam[1]]),
            // the quintic's times in the third row
            traj: [0, 1, 2, 3].map(|r| {
                j(&|p| match (p.shape.quintic, r) {
                    (true, 2) => p.times,
                    _ => pair(&p.traj[r]),
                })
            }),
            constant: j(&|p| pair(&p.constant)),
            coulomb: j(&|p| pair(&p.coulomb)),
            viscous: j(&|p| pair(&p.viscous)),
            limit: j(&|p| pair(&p.limit)),
        }
    }
}

/// Runs `plans` (at most `T::WIDTH`, one shape; lanes beyond them repeat the last) from their
/// starts, `steps` samples of `dt`, into `outs`. Returns each run's result and final state:
/// `Err` for a run that diverged (its block is then partly written), the same for all on a
/// cancellation.
#[inline(always)]
pub(crate) fn run_group<T: Lane>(
    plans: &[&Plan<'_>],
    starts: &[(&[f64], &[f64])],
    steps: usize,
    dt: f64,
    stop: &Stop,
    outs: &mut [Out<'_>],
) -> Vec<Result<Last>> {
    let runs = plans.len();
    // the quintic's lane arrays hold eight
    assert!(T::WIDTH <= 8 && runs >= 1 && runs <= T::WIDTH);
    debug_assert!(starts.len() == runs && outs.len() == runs);
    let lanes: Vec<&Plan<'_>> = (0..T::WIDTH).map(|l| plans[l.min(runs - 1)]).collect();
    let shape = lanes[0].shape;
    let p = Params::<T>::of(&lanes);
    let lane_start = |l: usize| starts[l.min(runs - 1)];
    let mut q = both(|i: usize| T::gather(|l| lane_start(l).0[i]));
    let mut qd = both(|i: usize| T::gather(|l| lane_start(l).1[i]));
    // reset: qd_r = qd0, and the DOB's x_f = c qd0 (d_hat(0) = 0)
    let mut qd_r = qd;
    let mut x_f = [p.kv[0] * qd[0], p.kv[1] * qd[1]];
    let mut failed: Vec<Option<Error>> = (0..runs).map(|_| None).collect();
    let mut last = vec![[0.0f64; 2]; runs];
    let rec: [bool; 5] = std::array::from_fn(|s| !outs[0][s].is_empty());
    let zero = T::splat(0.0);
    let dt_t = T::splat(dt);
    for k in 0..steps {
        if let Err(e) = stop.check(k) {
            return (0..runs).map(|_| Err(e.clone())).collect();
        }
        let t = T::splat(k as f64 * dt);
        let (q_d, qd_d, qdd_d) = desired(&p.traj, shape.quintic, t);
        // eq. (71)
        let u_a =
            both(|i| qdd_d[i] - p.zeta2lam[i] * (qd[i] - qd_d[i]) - p.lam2[i] * (q[i] - q_d[i]));
        // eq. (66): (M_hat - Mbar) qdd_r + C_hat qd_r + G_hat
        let mut u = [zero; 2];
        if shape.model {
            let (m, cq, g) = p.model.terms(q, qd, qd_r);
            u[0] = g[0] - p.mbar[0] * u_a[0] + m[0] * u_a[0] + m[1] * u_a[1] + cq[0];
            u[1] = g[1] - p.mbar[1] * u_a[1] + m[1] * u_a[0] + m[2] * u_a[1] + cq[1];
        }
        let mut d_hat = [zero; 2];
        for i in 0..2 {
            match shape.kind {
                Kind::Dob => {
                    d_hat[i] = p.kv[i] * qd[i] - x_f[i];
                    u[i] = u[i] + (p.mbar[i] * u_a[i] - d_hat[i]);
                    x_f[i] = x_f[i] + p.gain[i] * p.mbar[i] * u_a[i];
                }
                Kind::Passivity => {
                    u[i] = u[i] + (p.mbar[i] * u_a[i] - p.kv[i] * (qd[i] - qd_r[i]));
                }
            }
            qd_r[i] = qd_r[i] + dt_t * u_a[i];
        }
        for r in 0..runs {
            last[r] = [d_hat[0].get(r), d_hat[1].get(r)];
        }
        if shape.limited {
            for i in 0..2 {
                let clipped = u[i].clamp_sym(p.limit[i]);
                if shape.kind == Kind::Dob {
                    x_f[i] = x_f[i] + p.gain[i] * (clipped - u[i]);
                }
                u[i] = clipped;
            }
        }
        let e = [q[0] - q_d[0], q[1] - q_d[1]];
        for (s, v) in [q, qd, u, e, d_hat].iter().enumerate() {
            if rec[s] {
                for (r, out) in outs.iter_mut().enumerate() {
                    let block = &mut out[s];
                    block[k].write(v[0].get(r));
                    block[steps + k].write(v[1].get(r));
                }
            }
        }
        let accel = |q: [T; 2], v: [T; 2]| {
            let tau = both(|i: usize| {
                let friction = p.coulomb[i] * v[i].sign() + p.viscous[i] * v[i];
                u[i] - p.constant[i] - friction
            });
            p.arm.forward(q, v, tau)
        };
        match shape.integrator {
            Integrator::Rk4 { substeps } => {
                let h = T::splat(dt / substeps as f64);
                let half = T::splat(0.5) * h;
                let sixth = h / T::splat(6.0);
                let two = T::splat(2.0);
                for _ in 0..substeps {
                    let a1 = accel(q, qd);
                    let (q2, v2) = (
                        both(|i: usize| q[i] + half * qd[i]),
                        both(|i: usize| qd[i] + half * a1[i]),
                    );
                    let a2 = accel(q2, v2);
                    let (q3, v3) = (
                        both(|i: usize| q[i] + half * v2[i]),
                        both(|i: usize| qd[i] + half * a2[i]),
                    );
                    let a3 = accel(q3, v3);
                    let (q4, v4) = (
                        both(|i: usize| q[i] + h * v3[i]),
                        both(|i: usize| qd[i] + h * a3[i]),
                    );
                    let a4 = accel(q4, v4);
                    for i in 0..2 {
                        q[i] = q[i] + sixth * (qd[i] + two * v2[i] + two * v3[i] + v4[i]);
                        qd[i] = qd[i] + sixth * (a1[i] + two * a2[i] + two * a3[i] + a4[i]);
                    }
                }
            }
            Integrator::SemiImplicitEuler => {
                let a = accel(q, qd);
                for i in 0..2 {
                    qd[i] = qd[i] + dt_t * a[i];
                    q[i] = q[i] + dt_t * qd[i];
                }
            }
            Integrator::Exact => unreachable!("prepare refuses exact stepping for robots"),
        }
        let state = [q[0], q[1], qd[0], qd[1]];
        if !state.iter().any(|x| x.any_above(1e12)) {
            continue;
        }
        for (r, f) in failed.iter_mut().enumerate() {
            let bad = state.iter().any(|x| {
                let x = x.get(r);
                !x.is_finite() || x.abs() > 1e12
            });
            if bad && f.is_none() {
                *f = Some(Error::Numerical(format!(
                    "the simulation diverged at step {} (t = {:e} s): |q| or |qd| left 1e12 or is not finite",
                    k + 1,
                    (k + 1) as f64 * dt
                )));
            }
        }
        if failed.iter().all(Option::is_some) {
            break;
        }
    }
    failed
        .into_iter()
        .enumerate()
        .map(|(r, f)| match f {
            Some(e) => Err(e),
            None => Ok(Last {
                x_f: vec![x_f[0].get(r), x_f[1].get(r)],
                qd_r: vec![qd_r[0].get(r), qd_r[1].get(r)],
                d_hat: last[r].to_vec(),
            }),
        })
        .collect()
}

/// `(q_d, qd_d, qdd_d)` of a sinusoid `c + a sin(w t + phi)` or a rest-to-rest quintic.
#[inline(always)]
fn desired<T: Lane>(traj: &[[T; 2]; 4], quintic: bool, t: T) -> ([T; 2], [T; 2], [T; 2]) {
    let [c, a, w, phi] = traj;
    if !quintic {
        let (first, second) = T::sincos_pair(w[0] * t + phi[0], w[1] * t + phi[1]);
        let mut out = ([t; 2], [t; 2], [t; 2]);
        for (i, (s, co)) in [first, second].into_iter().enumerate() {
            out.0[i] = c[i] + a[i] * s;
            out.1[i] = a[i] * w[i] * co;
            out.2[i] = -a[i] * w[i] * w[i] * s;
        }
        return out;
    }
    quintic_lanes(c, a, w, t)
}

/// The quintic of [`Trajectory::Quintic`] lane by lane (its clamp and branches are per run).
#[inline]
fn quintic_lanes<T: Lane>(
    q0: &[T; 2],
    q1: &[T; 2],
    times: &[T; 2],
    t: T,
) -> ([T; 2], [T; 2], [T; 2]) {
    let mut out = [[[0.0f64; 8]; 2]; 3];
    for l in 0..T::WIDTH {
        let (p, dp, ddp) = quintic_profile(times[0].get(l), times[1].get(l), t.get(l));
        for i in 0..2 {
            let (a, d) = (q0[i].get(l), q1[i].get(l) - q0[i].get(l));
            out[0][i][l] = a + d * p;
            out[1][i][l] = d * dp;
            out[2][i][l] = d * ddp;
        }
    }
    let lane = |v: [[f64; 8]; 2]| [T::gather(|l| v[0][l]), T::gather(|l| v[1][l])];
    (lane(out[0]), lane(out[1]), lane(out[2]))
}
