//! The generic kernel: the sampled DOB or passivity law of section 4 and the robot's RK4 (or
//! semi-implicit Euler) step, over any [`Lane`] type and [`Plant`].

// Index loops over the joints and the lanes read as the equations they implement.
#![allow(clippy::needless_range_loop)]

use std::mem::MaybeUninit;

use crate::error::{Error, Result};
use crate::exec::Stop;
use crate::ode::Integrator;
use crate::robot::control::Controller;
use crate::robot::trajectory::quintic_profile;

use super::{each, Kind, Lane, Plan};

/// A lane group's robots and their controller models, `N` joints at most.
pub(crate) trait Plant<T: Lane, const N: usize> {
    /// The robots and models of the runs in `plans` (one [`Body`]), a run per lane.
    fn of(plans: &[&Plan<'_>]) -> Self;
    /// Number of joints (`<= N`).
    fn n(&self) -> usize;
    /// The robot's `qdd = M^-1 (tau - C qd - G)` (with its joints' passive torques).
    fn forward(&self, q: &[T; N], qd: &[T; N], tau: &[T; N]) -> [T; N];
    /// The model's `M qdd_r + C(q, qd) qd_r + G` (eq. 66's terms, with `C` Christoffel's).
    fn reference(&self, q: &[T; N], qd: &[T; N], qd_r: &[T; N], qdd_r: &[T; N]) -> [T; N];
}

/// A group's per-joint numbers in lanes.
struct Params<T, const N: usize, P> {
    plant: P,
    mbar: [T; N],
    kv: [T; N],
    gain: [T; N],
    zeta2lam: [T; N],
    lam2: [T; N],
    traj: [[T; N]; 4],
    times: [T; 2],
    constant: [T; N],
    coulomb: [T; N],
    viscous: [T; N],
    limit: [T; N],
}

impl<T: Lane, const N: usize, P: Plant<T, N>> Params<T, N, P> {
    fn of(plans: &[&Plan<'_>]) -> Self {
        let plant = P::of(plans);
        let n = plant.n();
        let j = |f: &dyn Fn(&Plan<'_>, usize) -> f64| -> [T; N] {
            each(n, |i| T::gather(|l| f(plans[l], i)))
        };
        Self {
            mbar: j(&|p, i| p.mbar[i]),
            kv: j(&|p, i| p.kv[i]),
            gain: j(&|p, i| p.gain[i]),
            zeta2lam: j(&|p, i| 2.0 * p.zeta[i] * p.lam[i]),
            lam2: j(&|p, i| p.lam[i] * p.lam[i]),
            traj: [0, 1, 2, 3].map(|r| j(&|p, i| p.traj[r][i])),
            times: [0, 1].map(|k| T::gather(|l| plans[l].times[k])),
            constant: j(&|p, i| p.constant[i]),
            coulomb: j(&|p, i| p.coulomb[i]),
            viscous: j(&|p, i| p.viscous[i]),
            limit: j(&|p, i| p.limit[i]),
            plant,
        }
    }
}

impl<T: Lane, const N: usize, P: Plant<T, N>> Params<T, N, P> {
    /// The robot's `qdd` under the held torque `u` less the disturbance at velocity `v`: a
    /// method, inlined (a closure may be left out of line, and then runs outside the kernel's
    /// instruction set).
    #[inline(always)]
    fn accel(&self, u: &[T; N], q: &[T; N], v: &[T; N]) -> [T; N] {
        let tau = each(self.plant.n(), |i: usize| {
            let friction = self.coulomb[i] * v[i].sign() + self.viscous[i] * v[i];
            u[i] - self.constant[i] - friction
        });
        self.plant.forward(q, v, &tau)
    }
}

impl<T: Lane, const N: usize, P: Plant<T, N>> Params<T, N, P> {
    /// One sample of `dt` of `(q, qd)` under the held torque `u`: classical RK4 (`substeps`
    /// steps) or semi-implicit Euler (its one-stage case). The stages run in a loop around a
    /// single [`Self::accel`], so the dynamics are inlined once, not once per stage: the
    /// kernel is compiled for each lane type and instruction set, and four copies of a chain's
    /// CRBA, Cholesky and RNEA in each were 40 % of the crate's build time (BENCHMARKS.md).
    /// The sums keep the order of `q + h/6 (k1 + 2 k2 + 2 k3 + k4)` written out.
    #[inline(always)]
    fn integrate(
        &self,
        integrator: Integrator,
        dt: f64,
        u: &[T; N],
        q: &mut [T; N],
        qd: &mut [T; N],
    ) {
        let n = self.plant.n();
        let (substeps, stages) = match integrator {
            Integrator::Rk4 { substeps } => (substeps, 4),
            Integrator::SemiImplicitEuler => (1, 1),
            Integrator::Exact => unreachable!("prepare refuses exact stepping for robots"),
        };
        let h = T::splat(dt / substeps as f64);
        let sixth = h / T::splat(6.0);
        // RK4's stage points x + c_s h k_(s-1) and its weights 6 b_s
        let half = T::splat(0.5) * h;
        let c = [half, half, h];
        let two = T::splat(2.0);
        let b = [two, two, T::splat(1.0)];
        let zero = T::splat(0.0);
        for _ in 0..substeps {
            let (mut q_s, mut v_s) = (*q, *qd);
            let (mut dq, mut dv) = ([zero; N], [zero; N]);
            for s in 0..stages {
                let a = self.accel(u, &q_s, &v_s);
                if stages == 1 {
                    // semi-implicit Euler: qd += dt qdd, then q += dt qd
                    for i in 0..n {
                        qd[i] = qd[i] + h * a[i];
                        q[i] = q[i] + h * qd[i];
                    }
                    return;
                }
                for i in 0..n {
                    // 6 b_1 = 1: the sums start at k1 itself
                    (dq[i], dv[i]) = match s {
                        0 => (v_s[i], a[i]),
                        _ => (dq[i] + b[s - 1] * v_s[i], dv[i] + b[s - 1] * a[i]),
                    };
                }
                if s + 1 < stages {
                    for i in 0..n {
                        q_s[i] = q[i] + c[s] * v_s[i];
                        v_s[i] = qd[i] + c[s] * a[i];
                    }
                }
            }
            for i in 0..n {
                q[i] = q[i] + sixth * dq[i];
                qd[i] = qd[i] + sixth * dv[i];
            }
        }
    }
}

/// One run's output: its five signal blocks (empty when not recorded).
pub(crate) type Out<'a> = [&'a mut [MaybeUninit<f64>]; 5];

/// A run's controller state at its end: the DOB's `x_f`, `qd_r` and last `d_hat`.
#[derive(Clone, Debug, Default)]
pub(crate) struct Last {
    pub(crate) x_f: Vec<f64>,
    pub(crate) qd_r: Vec<f64>,
    pub(crate) d_hat: Vec<f64>,
}

impl Last {
    /// The controller `c` (the run's copy) takes this state.
    pub(crate) fn apply(self, c: &mut Controller) {
        match c {
            Controller::Dob(d) => {
                d.x_f = self.x_f;
                d.qd_r = self.qd_r;
                d.d_hat = self.d_hat;
            }
            Controller::Passivity(p) => p.qd_r = self.qd_r,
            _ => unreachable!("the lanes run only the DOB and passivity controllers"),
        }
    }
}

/// Runs `plans` (at most `T::WIDTH`, one shape; lanes beyond them repeat the last) from their
/// starts, `steps` samples of `dt`, into `outs`. Returns each run's result and final state:
/// `Err` for a run that diverged (its block is then partly written), the same for all on a
/// cancellation.
#[inline(always)]
pub(super) fn run_group<T: Lane, const N: usize, P: Plant<T, N>>(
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
    let p = Params::<T, N, P>::of(&lanes);
    let n = p.plant.n();
    let lane_start = |l: usize| starts[l.min(runs - 1)];
    let mut q: [T; N] = each(n, |i| T::gather(|l| lane_start(l).0[i]));
    let mut qd: [T; N] = each(n, |i| T::gather(|l| lane_start(l).1[i]));
    // reset: qd_r = qd0, and the DOB's x_f = c qd0 (d_hat(0) = 0)
    let mut qd_r = qd;
    let mut x_f: [T; N] = each(n, |i| p.kv[i] * qd[i]);
    let mut failed: Vec<Option<Error>> = (0..runs).map(|_| None).collect();
    let zero = T::splat(0.0);
    // the DOB's last d_hat
    let mut last = [zero; N];
    let rec: [bool; 5] = std::array::from_fn(|s| !outs[0][s].is_empty());
    let dt_t = T::splat(dt);
    for k in 0..steps {
        if let Err(e) = stop.check(k) {
            return (0..runs).map(|_| Err(e.clone())).collect();
        }
        let t = T::splat(k as f64 * dt);
        let (q_d, qd_d, qdd_d) = desired::<T, N>(n, &p.traj, &p.times, shape.quintic, t);
        // eq. (71)
        let u_a: [T; N] = each(n, |i| {
            qdd_d[i] - p.zeta2lam[i] * (qd[i] - qd_d[i]) - p.lam2[i] * (q[i] - q_d[i])
        });
        // eq. (66): (M_hat - Mbar) qdd_r + C_hat qd_r + G_hat
        let mut u = [zero; N];
        if shape.model {
            let r = p.plant.reference(&q, &qd, &qd_r, &u_a);
            for i in 0..n {
                u[i] = r[i] - p.mbar[i] * u_a[i];
            }
        }
        let mut d_hat = [zero; N];
        for i in 0..n {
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
        last = d_hat;
        if shape.limited {
            for i in 0..n {
                let clipped = u[i].clamp_sym(p.limit[i]);
                if shape.kind == Kind::Dob {
                    x_f[i] = x_f[i] + p.gain[i] * (clipped - u[i]);
                }
                u[i] = clipped;
            }
        }
        let e: [T; N] = each(n, |i| q[i] - q_d[i]);
        for (s, v) in [&q, &qd, &u, &e, &d_hat].iter().enumerate() {
            if rec[s] {
                for (r, out) in outs.iter_mut().enumerate() {
                    let block = &mut out[s];
                    for i in 0..n {
                        block[i * steps + k].write(v[i].get(r));
                    }
                }
            }
        }
        p.integrate(shape.integrator, dt, &u, &mut q, &mut qd);
        let mut above = false;
        for i in 0..n {
            above |= q[i].any_above(1e12) | qd[i].any_above(1e12);
        }
        if !above {
            continue;
        }
        for (r, f) in failed.iter_mut().enumerate() {
            let bad = (0..n).any(|i| {
                let (x, v) = (q[i].get(r), qd[i].get(r));
                !(x.is_finite() && v.is_finite()) || x.abs() > 1e12 || v.abs() > 1e12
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
    let lane = |v: &[T; N], r: usize| -> Vec<f64> { (0..n).map(|i| v[i].get(r)).collect() };
    failed
        .into_iter()
        .enumerate()
        .map(|(r, f)| match f {
            Some(e) => Err(e),
            None => Ok(Last {
                x_f: lane(&x_f, r),
                qd_r: lane(&qd_r, r),
                d_hat: lane(&last, r),
            }),
        })
        .collect()
}

/// `(q_d, qd_d, qdd_d)` of a sinusoid `c + a sin(w t + phi)` or a rest-to-rest quintic.
#[inline(always)]
fn desired<T: Lane, const N: usize>(
    n: usize,
    traj: &[[T; N]; 4],
    times: &[T; 2],
    quintic: bool,
    t: T,
) -> ([T; N], [T; N], [T; N]) {
    let [c, a, w, phi] = traj;
    if quintic {
        return quintic_lanes(n, c, a, times, t);
    }
    let zero = [T::splat(0.0); N];
    let mut out = (zero, zero, zero);
    // the sines in pairs (one call of four lanes for a single run)
    for i in (0..n).step_by(2) {
        let j = (i + 1).min(n - 1);
        let (first, second) = T::sincos_pair(w[i] * t + phi[i], w[j] * t + phi[j]);
        for (i, (s, co)) in [(i, first), (j, second)] {
            out.0[i] = c[i] + a[i] * s;
            out.1[i] = a[i] * w[i] * co;
            out.2[i] = -a[i] * w[i] * w[i] * s;
        }
    }
    out
}

/// The quintic of [`Trajectory::Quintic`] lane by lane (its clamp and branches are per run).
#[inline]
fn quintic_lanes<T: Lane, const N: usize>(
    n: usize,
    q0: &[T; N],
    q1: &[T; N],
    times: &[T; 2],
    t: T,
) -> ([T; N], [T; N], [T; N]) {
    let mut out = [[[0.0f64; 8]; N]; 3];
    for l in 0..T::WIDTH {
        let (p, dp, ddp) = quintic_profile(times[0].get(l), times[1].get(l), t.get(l));
        for i in 0..n {
            let (a, d) = (q0[i].get(l), q1[i].get(l) - q0[i].get(l));
            out[0][i][l] = a + d * p;
            out[1][i][l] = d * dp;
            out[2][i][l] = d * ddp;
        }
    }
    let lane = |v: &[[f64; 8]; N]| each(n, |i| T::gather(|l| v[i][l]));
    (lane(&out[0]), lane(&out[1]), lane(&out[2]))
}
