//! The Monte Carlo study's common case in SIMD lanes: the two-link arm under the DOB tracking
//! controller of section 4 (or its passivity form, eq. 70), with the tracking law of eq. (71)
//! and a sinusoidal or quintic trajectory, eight runs per group of lanes.
//!
//! One generic kernel serves every width: a single run steps it with `T = f64`, a batch with
//! `T = X8` (eight `f64` lanes). Every operation is lane-wise IEEE arithmetic in the same
//! order, without fused multiply-adds, and the sine and cosine are [`sincos`], written once
//! over [`Lane`]: a batch is bit for bit its single runs, on every CPU. Against the general
//! engine ([`super::run`]'s fixed-size path, `libm`'s `sincos`) the results differ by the two
//! sine routines' rounding, at most 2 ulp per evaluation (tested): whole runs agree to 1e-12
//! rad (tested).
//!
//! The lane types' loops are vectorised by the compiler; `pulp` compiles the kernel for the
//! CPU's best instruction set at run time (AVX-512, AVX2, else the x86-64 baseline SSE2), so
//! the wheel runs on any CPU of its target and no result depends on which one it is. Why not a
//! SIMD crate's sine: `wide`'s vectorised `sin_cos` is chosen when the crate is compiled, and
//! on the baseline its integer quadrant logic has no SSE2 instructions (7 ns per lane against
//! `libm`'s 6 ns, measured); `simdeez` evaluates `f64` sines lane by lane with the scalar
//! routine. [`sincos`] uses floating-point operations only: about 1.5 ns per lane in groups of
//! eight, with AVX-512 or SSE2 alike (the polynomials are latency-bound; eight independent
//! lanes hide it), against `libm`'s 6 ns per call (`lanes::tests::timing_sincos`).

// Index loops over the two joints and the lanes read as the equations they implement.
#![allow(clippy::needless_range_loop)]

use std::mem::MaybeUninit;
use std::ops::{Add, Div, Mul, Neg, Sub};

use crate::error::{Error, Result};
use crate::exec::Stop;
use crate::ode::Integrator;
use crate::robot::control::{Controller, Tracking};
use crate::robot::model::Robot;
use crate::robot::run::RunSpec;
use crate::robot::trajectory::{quintic_profile, Trajectory};
use crate::robot::{SerialChain, TwoLinkArm};

pub(crate) mod chain;
mod two_link;

/// A number type the kernel steps: one run (`f64`) or a group ([`X8`]; [`X4`] holds a single
/// run's pairs of sines).
pub(crate) trait Lane:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// Runs per value.
    const WIDTH: usize;
    fn splat(x: f64) -> Self;
    fn gather(f: impl FnMut(usize) -> f64) -> Self;
    fn get(self, lane: usize) -> f64;
    /// Per lane: `if self < rhs { a } else { b }` (false for NaN).
    fn pick_lt(self, rhs: Self, a: Self, b: Self) -> Self;
    /// Per lane: `if self == rhs { a } else { b }`.
    fn pick_eq(self, rhs: Self, a: Self, b: Self) -> Self;
    fn abs(self) -> Self;
    /// The correctly rounded square root per lane.
    fn sqrt(self) -> Self;
    /// Some lane's magnitude is above `limit` (or NaN).
    fn any_above(self, limit: f64) -> bool;

    /// Runs `op` compiled for the best instruction set of this CPU that pays for this lane
    /// type: AVX-512, AVX2 or the baseline (`pulp` detects it at run time).
    #[inline(always)]
    fn dispatch<Op: pulp::WithSimd>(op: Op) -> Op::Output {
        pulp::Arch::new().dispatch(op)
    }

    /// [`sincos`] of two values (one call of four lanes for a single run).
    #[inline(always)]
    fn sincos_pair(a: Self, b: Self) -> ((Self, Self), (Self, Self)) {
        (sincos(a), sincos(b))
    }

    /// `f64::clamp(self, -l, l)` per lane.
    #[inline(always)]
    fn clamp_sym(self, l: Self) -> Self {
        let x = self.pick_lt(-l, -l, self);
        l.pick_lt(x, l, x)
    }

    /// `1`, `-1` or `0` (also for NaN), per lane.
    #[inline(always)]
    fn sign(self) -> Self {
        let (zero, one) = (Self::splat(0.0), Self::splat(1.0));
        zero.pick_lt(self, one, self.pick_lt(zero, -one, zero))
    }

    /// Round half to even for `|x| < 2^51`, by adding and removing `1.5 2^52`.
    #[inline(always)]
    fn round_even(self) -> Self {
        let magic = Self::splat(6_755_399_441_055_744.0);
        (self + magic) - magic
    }
}

impl Lane for f64 {
    const WIDTH: usize = 1;
    /// AVX2 or the baseline: a single run gains nothing from AVX-512 (a 7-DOF chain step
    /// 4.73 us with it, 4.76 without, 6.83 on the baseline; BENCHMARKS.md), so that copy of
    /// the kernel is not compiled.
    #[inline(always)]
    fn dispatch<Op: pulp::WithSimd>(op: Op) -> Op::Output {
        #[cfg(target_arch = "x86_64")]
        return match pulp::x86::V3::try_new() {
            Some(simd) => pulp::Simd::vectorize(simd, op),
            None => pulp::Simd::vectorize(pulp::Scalar, op),
        };
        #[cfg(not(target_arch = "x86_64"))]
        pulp::Arch::new().dispatch(op)
    }
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn gather(mut f: impl FnMut(usize) -> f64) -> Self {
        f(0)
    }
    #[inline(always)]
    fn get(self, _lane: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn pick_lt(self, rhs: Self, a: Self, b: Self) -> Self {
        if self < rhs {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn pick_eq(self, rhs: Self, a: Self, b: Self) -> Self {
        if self == rhs {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn any_above(self, limit: f64) -> bool {
        self.abs() > limit || self.is_nan()
    }
    #[inline(always)]
    fn sincos_pair(a: Self, b: Self) -> ((Self, Self), (Self, Self)) {
        // lane by lane the same operations as two scalar calls: the same bits, half the time
        let (s, c) = sincos(X4([a, b, a, b]));
        ((s.0[0], c.0[0]), (s.0[1], c.0[1]))
    }
}

macro_rules! lanes {
    ($name:ident, $n:literal, $doc:literal) => {
        #[doc = $doc]
        #[derive(Clone, Copy, Debug, PartialEq)]
        #[repr(C, align(64))]
        pub(crate) struct $name([f64; $n]);

        impl Add for $name {
            type Output = $name;
            #[inline(always)]
            fn add(self, rhs: $name) -> $name {
                let mut out = self.0;
                for i in 0..$n {
                    out[i] += rhs.0[i];
                }
                $name(out)
            }
        }
        impl Sub for $name {
            type Output = $name;
            #[inline(always)]
            fn sub(self, rhs: $name) -> $name {
                let mut out = self.0;
                for i in 0..$n {
                    out[i] -= rhs.0[i];
                }
                $name(out)
            }
        }
        impl Mul for $name {
            type Output = $name;
            #[inline(always)]
            fn mul(self, rhs: $name) -> $name {
                let mut out = self.0;
                for i in 0..$n {
                    out[i] *= rhs.0[i];
                }
                $name(out)
            }
        }
        impl Div for $name {
            type Output = $name;
            #[inline(always)]
            fn div(self, rhs: $name) -> $name {
                let mut out = self.0;
                for i in 0..$n {
                    out[i] /= rhs.0[i];
                }
                $name(out)
            }
        }
        impl Neg for $name {
            type Output = $name;
            #[inline(always)]
            fn neg(self) -> $name {
                let mut out = self.0;
                for i in 0..$n {
                    out[i] = -out[i];
                }
                $name(out)
            }
        }

        impl Lane for $name {
            const WIDTH: usize = $n;
            #[inline(always)]
            fn splat(x: f64) -> Self {
                $name([x; $n])
            }
            #[inline(always)]
            fn gather(mut f: impl FnMut(usize) -> f64) -> Self {
                let mut out = [0.0; $n];
                for i in 0..$n {
                    out[i] = f(i);
                }
                $name(out)
            }
            #[inline(always)]
            fn get(self, lane: usize) -> f64 {
                self.0[lane]
            }
            #[inline(always)]
            fn pick_lt(self, rhs: Self, a: Self, b: Self) -> Self {
                let mut out = b.0;
                for i in 0..$n {
                    if self.0[i] < rhs.0[i] {
                        out[i] = a.0[i];
                    }
                }
                $name(out)
            }
            #[inline(always)]
            fn pick_eq(self, rhs: Self, a: Self, b: Self) -> Self {
                let mut out = b.0;
                for i in 0..$n {
                    if self.0[i] == rhs.0[i] {
                        out[i] = a.0[i];
                    }
                }
                $name(out)
            }
            #[inline(always)]
            fn abs(self) -> Self {
                let mut out = self.0;
                for i in 0..$n {
                    out[i] = out[i].abs();
                }
                $name(out)
            }
            #[inline(always)]
            fn sqrt(self) -> Self {
                let mut out = self.0;
                for i in 0..$n {
                    out[i] = out[i].sqrt();
                }
                $name(out)
            }
            #[inline(always)]
            fn any_above(self, limit: f64) -> bool {
                let mut any = false;
                for i in 0..$n {
                    any |= self.0[i].abs() > limit || self.0[i].is_nan();
                }
                any
            }
        }
    };
}

lanes!(
    X4,
    4,
    "Four `f64` lanes; each operation a loop over them, which the compiler vectorises."
);
lanes!(X8, 8, "Eight `f64` lanes (a batch's groups).");

/// `pi/2 = P1 + P2 + P3`, `P1` and `P2` with 33 significant bits (so that `k P1`, `k P2` are
/// exact for `|k| < 2^20`), `P3` the rest to double precision (computed with mpmath).
const PIO2: [f64; 3] = [
    1.570_796_326_734_125_6,
    6.077_100_506_303_966e-11,
    2.022_266_248_795_950_6e-21,
];
/// Beyond this `|x|` the reduction is not exact: `libm` per lane.
const REDUCTION_LIMIT: f64 = 1e6;
/// `(-1)^k / (2k + 1)!`, `k = 1..7`: Taylor's sine on `|r| <= pi/4`, the first term left out
/// `(pi/4)^17 / 17! = 5e-17` (below half an ulp).
const SIN: [f64; 7] = [
    -1.0 / 6.0,
    1.0 / 120.0,
    -1.0 / 5040.0,
    1.0 / 362_880.0,
    -1.0 / 39_916_800.0,
    1.0 / 6_227_020_800.0,
    -1.0 / 1_307_674_368_000.0,
];
/// `(-1)^k / (2k)!`, `k = 1..8`: the cosine, the first term left out `(pi/4)^18 / 18! = 2e-18`.
const COS: [f64; 8] = [
    -0.5,
    1.0 / 24.0,
    -1.0 / 720.0,
    1.0 / 40_320.0,
    -1.0 / 3_628_800.0,
    1.0 / 479_001_600.0,
    -1.0 / 87_178_291_200.0,
    1.0 / 20_922_789_888_000.0,
];

/// `(sin x, cos x)` per lane, within 2 ulp, or 1.1e-16 absolute where `|sin|` or `|cos|` is
/// below 1/4 (tested against `libm`): `x = k pi/2 + r` with
/// `k = round(2 x / pi)` (three-part Cody-Waite reduction, exact for `|x| <= 1e6`), Taylor
/// polynomials in `r`, and the quadrant `k mod 4` choosing and signing them; lanes beyond
/// `1e6` (or NaN) take `libm`'s `sincos`.
#[inline(always)]
pub(crate) fn sincos<T: Lane>(x: T) -> (T, T) {
    let k = (x * T::splat(std::f64::consts::FRAC_2_PI)).round_even();
    let r = ((x - k * T::splat(PIO2[0])) - k * T::splat(PIO2[1])) - k * T::splat(PIO2[2]);
    let r2 = r * r;
    let mut ps = T::splat(SIN[6]);
    for c in SIN[..6].iter().rev() {
        ps = ps * r2 + T::splat(*c);
    }
    let s = r + r * (r2 * ps);
    let mut pc = T::splat(COS[7]);
    for c in COS[..7].iter().rev() {
        pc = pc * r2 + T::splat(*c);
    }
    let c = T::splat(1.0) + r2 * pc;
    // n = k mod 4 in {-2, -1, 0, 1, 2}: odd quadrants swap sin and cos
    let n = k - T::splat(4.0) * (k * T::splat(0.25)).round_even();
    let (one, two) = (T::splat(1.0), T::splat(2.0));
    let odd = n.abs().pick_eq(one, one, T::splat(0.0));
    let (sin_r, cos_r) = (odd.pick_eq(one, c, s), odd.pick_eq(one, s, c));
    let half_turn = n.abs().pick_eq(two, -one, one);
    let sin_sign = n.pick_eq(-one, -one, half_turn);
    let cos_sign = n.pick_eq(one, -one, half_turn);
    // sin(+-0) = +-0, which r + r^3 P(r^2) loses for -0
    let (mut sn, mut cs) = (
        x.pick_eq(T::splat(0.0), x, sin_sign * sin_r),
        cos_sign * cos_r,
    );
    if x.any_above(REDUCTION_LIMIT) {
        let big = |v: f64| v.abs() > REDUCTION_LIMIT || v.is_nan();
        sn = T::gather(|l| {
            if big(x.get(l)) {
                libm::sincos(x.get(l)).0
            } else {
                sn.get(l)
            }
        });
        cs = T::gather(|l| {
            if big(x.get(l)) {
                libm::sincos(x.get(l)).1
            } else {
                cs.get(l)
            }
        });
    }
    (sn, cs)
}

/// `[f(0), .., f(n - 1), 0, ..]`, inlined (an array's `map` or `from_fn` may not be, and then
/// runs outside the kernel's instruction set).
#[inline(always)]
pub(crate) fn each<T: Lane, const N: usize>(n: usize, f: impl Fn(usize) -> T) -> [T; N] {
    let mut out = [T::splat(0.0); N];
    for i in 0..n {
        out[i] = f(i);
    }
    out
}

/// The controller forms the kernel runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Dob,
    Passivity,
}

/// The robots the kernel steps: the two-link arm in closed form, or a serial chain of at
/// most [`chain::MAX_JOINTS`] joints (its number of joints).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Body {
    TwoLink,
    Chain(usize),
}

/// What must be equal across the runs of a lane group (the per-run numbers may differ).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Shape {
    kind: Kind,
    body: Body,
    model: bool,
    quintic: bool,
    integrator: Integrator,
    limited: bool,
}

/// A run's robot and controller model, of one [`Body`] (the model `None` without one).
#[derive(Clone, Copy, Debug)]
enum Robots<'a> {
    TwoLink(TwoLinkArm, Option<TwoLinkArm>),
    Chain(&'a SerialChain, Option<&'a SerialChain>),
}

/// One run's numbers for the kernel, from the general types: per joint (`n` entries) unless
/// said otherwise.
#[derive(Clone, Debug)]
pub(crate) struct Plan<'a> {
    pub(crate) shape: Shape,
    robots: Robots<'a>,
    /// `Mbar`, the velocity gain (`c` or `K_v`), the DOB's `1 - e^(-dt/tau)` (passivity: 0),
    /// `zeta`, `lam`.
    mbar: Vec<f64>,
    kv: Vec<f64>,
    gain: Vec<f64>,
    zeta: Vec<f64>,
    lam: Vec<f64>,
    /// Sinusoid `(c, a, w, phi)` or quintic `(q0, q1, _, _)`.
    traj: [Vec<f64>; 4],
    /// The quintic's `(t0, t1)`.
    times: [f64; 2],
    constant: Vec<f64>,
    coulomb: Vec<f64>,
    viscous: Vec<f64>,
    limit: Vec<f64>,
}

/// `v`, or `n` zeros for an empty `v` (a disturbance not given).
fn full(v: &[f64], n: usize) -> Vec<f64> {
    if v.is_empty() {
        vec![0.0; n]
    } else {
        v.to_vec()
    }
}

/// The kernel's plan for a run, or `None` when the run is not of its form (the general
/// engine runs it).
pub(crate) fn plan<'a>(
    robot: &'a Robot,
    controller: &'a Controller,
    traj: &Trajectory,
    spec: &RunSpec,
) -> Option<Plan<'a>> {
    if spec.continuous {
        return None;
    }
    let model = match controller {
        Controller::Dob(c) => c.model.as_ref(),
        Controller::Passivity(c) => c.model.as_ref(),
        _ => return None,
    };
    let n = robot.n_joints();
    let (body, robots) = match (robot, model) {
        (Robot::TwoLink(arm), None) => (Body::TwoLink, Robots::TwoLink(*arm, None)),
        (Robot::TwoLink(arm), Some(Robot::TwoLink(m))) => {
            (Body::TwoLink, Robots::TwoLink(*arm, Some(*m)))
        }
        (Robot::Chain(c), None) if n <= chain::MAX_JOINTS => {
            (Body::Chain(n), Robots::Chain(c, None))
        }
        (Robot::Chain(c), Some(Robot::Chain(m))) if n <= chain::MAX_JOINTS => {
            (Body::Chain(n), Robots::Chain(c, Some(m)))
        }
        _ => return None,
    };
    let (kind, gains, mbar, kv, gain) = match controller {
        Controller::Dob(c) => (
            Kind::Dob,
            &c.gains,
            &c.mbar,
            &c.kv,
            c.filter_gain().to_vec(),
        ),
        Controller::Passivity(c) => (Kind::Passivity, &c.gains, &c.mbar, &c.kv, vec![0.0; n]),
        _ => return None,
    };
    let Tracking::Eq71 { zeta, lam } = gains else {
        return None;
    };
    let (quintic, traj, times) = match traj {
        Trajectory::Sinusoid { c, a, w, phi } => (
            false,
            [c.clone(), a.clone(), w.clone(), phi.clone()],
            [0.0; 2],
        ),
        Trajectory::Quintic { q0, q1, t0, t1 } => (
            true,
            [q0.clone(), q1.clone(), vec![0.0; n], vec![0.0; n]],
            [*t0, *t1],
        ),
        Trajectory::Sampled { .. } => return None,
    };
    let d = &spec.disturbance;
    Some(Plan {
        shape: Shape {
            kind,
            body,
            model: model.is_some(),
            quintic,
            integrator: spec.integrator,
            limited: spec.torque_limit.is_some(),
        },
        robots,
        mbar: mbar.clone(),
        kv: kv.clone(),
        gain,
        zeta: zeta.clone(),
        lam: lam.clone(),
        traj,
        times,
        constant: full(&d.constant, n),
        coulomb: full(&d.coulomb, n),
        viscous: full(&d.viscous, n),
        limit: full(spec.torque_limit.as_deref().unwrap_or(&[]), n),
    })
}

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

/// [`run_group`] for one run (`T = f64`) or up to eight ([`X8`] lanes), compiled for the CPU's
/// instruction set (`pulp` dispatches at run time: AVX-512, AVX2 or the baseline).
pub(crate) fn run_group_dispatched<T: Lane>(
    plans: &[&Plan<'_>],
    starts: &[(&[f64], &[f64])],
    steps: usize,
    dt: f64,
    stop: &Stop,
    outs: &mut [Out<'_>],
) -> Vec<Result<Last>> {
    struct Group<'a, 'b, 'c, 'd, T, const N: usize, P> {
        plans: &'a [&'a Plan<'d>],
        starts: &'a [(&'a [f64], &'a [f64])],
        steps: usize,
        dt: f64,
        stop: &'a Stop,
        outs: &'b mut [Out<'c>],
        kernel: std::marker::PhantomData<(T, P)>,
    }
    impl<T: Lane, const N: usize, P: Plant<T, N>> pulp::WithSimd for Group<'_, '_, '_, '_, T, N, P> {
        type Output = Vec<Result<Last>>;
        #[inline(always)]
        fn with_simd<S: pulp::Simd>(self, _: S) -> Self::Output {
            run_group::<T, N, P>(
                self.plans,
                self.starts,
                self.steps,
                self.dt,
                self.stop,
                self.outs,
            )
        }
    }
    /// The two-link arm's own loop ([`two_link`]'s docs).
    struct TwoLinkGroup<'a, 'b, 'c, 'd, T> {
        plans: &'a [&'a Plan<'d>],
        starts: &'a [(&'a [f64], &'a [f64])],
        steps: usize,
        dt: f64,
        stop: &'a Stop,
        outs: &'b mut [Out<'c>],
        lane: std::marker::PhantomData<T>,
    }
    impl<T: Lane> pulp::WithSimd for TwoLinkGroup<'_, '_, '_, '_, T> {
        type Output = Vec<Result<Last>>;
        #[inline(always)]
        fn with_simd<S: pulp::Simd>(self, _: S) -> Self::Output {
            two_link::run_group::<T>(
                self.plans,
                self.starts,
                self.steps,
                self.dt,
                self.stop,
                self.outs,
            )
        }
    }
    match plans[0].shape.body {
        Body::TwoLink => T::dispatch(TwoLinkGroup::<T> {
            plans,
            starts,
            steps,
            dt,
            stop,
            outs,
            lane: std::marker::PhantomData,
        }),
        Body::Chain(_) => T::dispatch(Group::<T, { chain::MAX_JOINTS }, chain::Chain<T>> {
            plans,
            starts,
            steps,
            dt,
            stop,
            outs,
            kernel: std::marker::PhantomData,
        }),
    }
}

/// Runs `plans` (at most `T::WIDTH`, one shape; lanes beyond them repeat the last) from their
/// starts, `steps` samples of `dt`, into `outs`. Returns each run's result and final state:
/// `Err` for a run that diverged (its block is then partly written), the same for all on a
/// cancellation.
#[inline(always)]
fn run_group<T: Lane, const N: usize, P: Plant<T, N>>(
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::exec::OnError;
    use crate::robot::control::{DobTracking, Passivity};
    use crate::robot::run::{run, run_batch, run_general, Disturbance};

    /// The distance of `a` from `b` in units in the last place of `b`.
    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        let ulp = if b == 0.0 {
            f64::MIN_POSITIVE
        } else {
            (b.abs().next_up() - b.abs()).max(f64::MIN_POSITIVE)
        };
        (a - b).abs() / ulp
    }

    #[test]
    fn sincos_is_within_two_ulp_of_libm_and_the_same_in_every_lane() {
        let mut x = 0.123_f64;
        let mut worst: f64 = 0.0;
        let mut values: Vec<f64> = (0..200_000)
            .map(|k| -20.0 + 40.0 * k as f64 / 200_000.0)
            .collect();
        // large arguments up to the reduction limit, multiples of pi/2 and their neighbours
        for _ in 0..50_000 {
            x = (x * 7919.0 + 0.618).fract();
            values.push((x - 0.5) * 2e6);
        }
        for k in -1000..1000 {
            let m = k as f64 * std::f64::consts::FRAC_PI_2;
            values.extend([m, m.next_up(), m.next_down()]);
        }
        for &v in &values {
            let (s, c) = sincos(v);
            let (ls, lc) = libm::sincos(v);
            // within 2 ulp of the value, or below 1/4 of 2 ulp of 1/4 (1.1e-16): the absolute
            // error is what a zero of sin or cos keeps small
            let err = |a: f64, b: f64| ulps(a, b).min(ulps(a - b + 0.25, 0.25));
            worst = worst.max(err(s, ls)).max(err(c, lc));
            let lane = X4([v, -v, v * 0.5, 1.0]);
            let (s4, c4) = sincos(lane);
            assert_eq!(
                (s4.0[0].to_bits(), c4.0[0].to_bits()),
                (s.to_bits(), c.to_bits()),
                "{v}"
            );
        }
        assert!(worst <= 2.0, "{worst} ulp");
        eprintln!("sincos: within {worst} ulp of libm");
        // beyond the limit, zero's sign, NaN and infinity
        assert_eq!(sincos(3e6), libm::sincos(3e6));
        assert!(sincos(-0.0).0.is_sign_negative() && sincos(-0.0).1 == 1.0);
        assert!(sincos(f64::NAN).0.is_nan() && sincos(f64::INFINITY).1.is_nan());
    }

    fn arm(m2: f64) -> Robot {
        Robot::TwoLink(
            TwoLinkArm::new([1.3, m2], [0.6, 0.45], [0.3, 0.2], [0.04, 0.02], 9.81).unwrap(),
        )
    }

    fn spec(integrator: Integrator, limit: bool, record: [bool; 5]) -> RunSpec {
        RunSpec {
            t_final: 0.5,
            start: None,
            disturbance: Disturbance {
                constant: vec![0.3, -0.2],
                coulomb: vec![0.4, 0.1],
                viscous: vec![0.1, 0.05],
            },
            integrator,
            torque_limit: limit.then(|| vec![6.0, 1.5]),
            record,
            continuous: false,
        }
    }

    /// Every form the kernel takes, one controller each.
    fn controllers(dt: f64) -> Vec<Controller> {
        let gains = Tracking::new(vec![0.9, 0.7], vec![20.0, 25.0]).unwrap();
        let model = Some(arm(0.9));
        vec![
            Controller::Dob(
                DobTracking::new(vec![0.5, 0.1], vec![0.01, 0.02], gains.clone(), None, dt)
                    .unwrap(),
            ),
            Controller::Dob(
                DobTracking::new(
                    vec![0.5, 0.1],
                    vec![0.01, 0.02],
                    gains.clone(),
                    model.clone(),
                    dt,
                )
                .unwrap(),
            ),
            Controller::Passivity(
                Passivity::new(vec![5.0, 1.0], gains.clone(), None, vec![0.5, 0.1], dt).unwrap(),
            ),
            Controller::Passivity(
                Passivity::new(vec![5.0, 1.0], gains, model, vec![0.5, 0.1], dt).unwrap(),
            ),
        ]
    }

    fn trajectories() -> Vec<Trajectory> {
        vec![
            Trajectory::sinusoid(
                vec![0.2, -0.4],
                vec![0.5, 0.3],
                vec![2.0, 3.0],
                vec![0.0, 0.5],
            )
            .unwrap(),
            Trajectory::quintic(vec![0.1, -0.3], vec![0.9, 0.4], 0.05, 0.4).unwrap(),
        ]
    }

    #[test]
    fn the_kernel_is_the_general_engine_to_rounding() {
        // the same closed loop by the general engine (libm's sines): 1e-12 rad over the run
        let dt = 1e-3;
        let robot = arm(0.8);
        for c in controllers(dt) {
            assert!(plan(
                &robot,
                &c,
                &trajectories()[0],
                &spec(Integrator::RK4, false, [true; 5])
            )
            .is_some());
            for tr in trajectories() {
                for integrator in [
                    Integrator::RK4,
                    Integrator::SemiImplicitEuler,
                    Integrator::Rk4 { substeps: 3 },
                ] {
                    for limit in [false, true] {
                        let sp = spec(integrator, limit, [true; 5]);
                        let a = run(&robot, &c, &tr, dt, &sp, &Stop::default()).unwrap();
                        let b = run_general(&robot, &c, &tr, dt, &sp).unwrap();
                        let dev = |x: &[f64], y: &[f64]| {
                            x.iter()
                                .zip(y)
                                .map(|(x, y)| (x - y).abs())
                                .fold(0.0, f64::max)
                        };
                        assert!(
                            dev(&a.q, &b.q) < 1e-12,
                            "{c:?} {integrator:?} {limit}: q {:e}",
                            dev(&a.q, &b.q)
                        );
                        assert!(dev(&a.e, &b.e) < 1e-12);
                        assert!(dev(&a.tau, &b.tau) < 1e-8 && dev(&a.d_hat, &b.d_hat) < 1e-8);
                    }
                }
            }
        }
    }

    #[test]
    fn a_batch_in_lanes_is_its_single_runs_bit_for_bit() {
        // 11 runs: groups of four, three and one after a run the kernel does not take, mixed
        // forms (a new group starts where the shape changes), payloads differing per lane
        let dt = 1e-3;
        let ctls = controllers(dt);
        let trs = trajectories();
        let robots: Vec<Robot> = (0..11).map(|i| arm(0.6 + 0.05 * i as f64)).collect();
        let chain = Robot::Chain(
            TwoLinkArm::new([1.3, 0.8], [0.6, 0.45], [0.3, 0.2], [0.04, 0.02], 9.81)
                .unwrap()
                .to_chain()
                .unwrap(),
        );
        let sp = spec(Integrator::RK4, true, [true; 5]);
        let jobs: Vec<(&Robot, &Controller, &Trajectory, f64, &RunSpec)> = (0..11)
            .map(|i| {
                let robot = if i == 4 { &chain } else { &robots[i] };
                let c = &ctls[if i < 7 { 0 } else { 3 }];
                (robot, c, &trs[usize::from(i >= 9)], dt, &sp)
            })
            .collect();
        for threads in [1, 2] {
            let (b, _) = run_batch(&jobs, Some(threads), &Stop::default(), OnError::Raise).unwrap();
            let size = 2 * b.t.len();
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
    fn a_diverging_lane_fails_alone() {
        // lane 2 of a group of four has a DOB far too fast for its arm (fast mode about 600):
        // it diverges, the others are their single runs; with Raise the error names run 2
        let dt = 1e-3;
        let gains = Tracking::new(vec![0.9, 0.9], vec![20.0, 25.0]).unwrap();
        let ctl = |m1: f64, m2: f64, tau: f64| {
            let c = DobTracking::new(vec![m1, m2], vec![tau; 2], gains.clone(), None, dt);
            Controller::Dob(c.unwrap())
        };
        let ctls = [
            ctl(0.5, 0.1, 0.01),
            ctl(0.45, 0.1, 0.01),
            ctl(50.0, 50.0, 1e-3),
            ctl(0.4, 0.08, 0.02),
        ];
        let robot = arm(0.8);
        let tr = trajectories().remove(0);
        let sp = spec(Integrator::RK4, false, [false, false, false, true, false]);
        let jobs: Vec<_> = ctls.iter().map(|c| (&robot, c, &tr, dt, &sp)).collect();
        assert!(run(&robot, &ctls[2], &tr, dt, &sp, &Stop::default()).is_err());
        let (b, failures) = run_batch(&jobs, Some(1), &Stop::default(), OnError::Nan).unwrap();
        assert_eq!(
            failures.iter().map(|(i, _)| *i).collect::<Vec<_>>(),
            vec![2]
        );
        let size = 2 * b.t.len();
        for i in [0, 1, 3] {
            let one = run(&robot, &ctls[i], &tr, dt, &sp, &Stop::default()).unwrap();
            assert_eq!(b.e[i * size..(i + 1) * size], one.e[..]);
        }
        assert!(b.e[2 * size..3 * size].iter().all(|x| x.is_nan()));
        let err = run_batch(&jobs, Some(1), &Stop::default(), OnError::Raise).unwrap_err();
        assert!(err.to_string().contains("run 2"), "{err}");
    }

    #[test]
    #[ignore = "timing"]
    fn timing_sincos() {
        let n = 5_000_000;
        let t0 = std::time::Instant::now();
        let (mut acc, mut x) = (0.0, 0.1);
        for _ in 0..n {
            let (s, c) = sincos(x);
            acc += s + c;
            x += 1e-7;
        }
        eprintln!(
            "f64 sincos: {:.2} ns {acc}",
            t0.elapsed().as_secs_f64() / n as f64 * 1e9
        );
        fn lanes<T: Lane>(n: usize, label: &str) {
            struct Op<T>(usize, std::marker::PhantomData<T>);
            impl<T: Lane> pulp::WithSimd for Op<T> {
                type Output = f64;
                #[inline(always)]
                fn with_simd<S: pulp::Simd>(self, _: S) -> f64 {
                    let (mut acc, mut x) = (T::splat(0.0), T::gather(|l| 0.1 * (l + 1) as f64));
                    for _ in 0..self.0 {
                        let (s, c) = sincos(x);
                        acc = acc + s + c;
                        x = x + T::splat(1e-7);
                    }
                    acc.get(0)
                }
            }
            for dispatched in [true, false] {
                let t0 = std::time::Instant::now();
                let op = Op::<T>(n, std::marker::PhantomData);
                let a = if dispatched {
                    pulp::Arch::new().dispatch(op)
                } else {
                    pulp::WithSimd::with_simd(op, pulp::Scalar)
                };
                let ns = t0.elapsed().as_secs_f64() / (n * T::WIDTH) as f64 * 1e9;
                eprintln!("{label} sincos (dispatched: {dispatched}): {ns:.2} ns per lane {a}");
            }
        }
        lanes::<X4>(n, "X4");
        lanes::<X8>(n, "X8");
    }

    #[test]
    #[ignore = "timing: cargo test --release --no-default-features lanes::tests::timing -- --ignored --nocapture"]
    fn timing() {
        let arm = TwoLinkArm::new([1.3, 0.8], [0.6, 0.45], [0.3, 0.2], [0.04, 0.02], 9.81).unwrap();
        let traj = Trajectory::sinusoid(
            vec![0.2, -0.4],
            vec![0.5, 0.3],
            vec![2.0, 3.0],
            vec![0.0, 0.5],
        )
        .unwrap();
        let gains = Tracking::new(vec![0.9; 2], vec![20.0, 25.0]).unwrap();
        let c = Controller::Dob(
            DobTracking::new(vec![0.5, 0.1], vec![0.01, 0.02], gains, None, 1e-3).unwrap(),
        );
        let spec = RunSpec {
            t_final: 1.0,
            start: None,
            disturbance: Disturbance::default(),
            integrator: Integrator::RK4,
            torque_limit: None,
            record: [false, false, false, true, false],
            continuous: false,
        };
        let robot = Robot::TwoLink(arm);
        let p = plan(&robot, &c, &traj, &spec).unwrap();
        let (q0, qd0, _) = traj.eval(0.0);
        let steps = 1000;
        let mut bufs: Vec<Vec<MaybeUninit<f64>>> = (0..8)
            .map(|_| vec![MaybeUninit::new(0.0); 2 * steps])
            .collect();
        // (label, lanes, dispatched by pulp)
        for (label, width, dispatched) in [
            ("one run", 1, true),
            ("X8", 8, true),
            ("X8 baseline", 8, false),
        ] {
            let reps = 2000 / width;
            let t0 = std::time::Instant::now();
            for _ in 0..reps {
                let mut outs: Vec<Out<'_>> = bufs[..width]
                    .iter_mut()
                    .map(|b| {
                        [
                            &mut [][..],
                            &mut [][..],
                            &mut [][..],
                            &mut b[..],
                            &mut [][..],
                        ]
                    })
                    .collect();
                let plans: Vec<&Plan> = (0..width).map(|_| &p).collect();
                let starts: Vec<(&[f64], &[f64])> =
                    (0..width).map(|_| (&q0[..], &qd0[..])).collect();
                let stop = Stop::default();
                let r = match (width, dispatched) {
                    (1, _) => {
                        run_group_dispatched::<f64>(&plans, &starts, steps, 1e-3, &stop, &mut outs)
                    }
                    (_, true) => {
                        run_group_dispatched::<X8>(&plans, &starts, steps, 1e-3, &stop, &mut outs)
                    }
                    _ => two_link::run_group::<X8>(&plans, &starts, steps, 1e-3, &stop, &mut outs),
                };
                assert!(r.iter().all(|x| x.is_ok()));
            }
            let ns = t0.elapsed().as_secs_f64() / (reps * width * steps) as f64 * 1e9;
            eprintln!("{label}: {ns:.1} ns per run-step");
        }
    }
}
