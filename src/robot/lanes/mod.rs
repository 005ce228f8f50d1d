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
//!
//! The parts: `lane` (the lane types), `sincos`, `plan` (which runs the kernel takes, in its
//! form), `kernel` (the generic loop: the control law and the integrator), `two_link` (the
//! arm's own loop), `chain` (a serial chain's dynamics in lanes) and `tests`; this module
//! compiles a group for the CPU's instruction set and dispatches it.

use crate::error::Result;
use crate::exec::Stop;

pub(crate) mod chain;
mod kernel;
mod lane;
mod plan;
mod sincos;
mod two_link;

use kernel::run_group;
pub(crate) use kernel::{Last, Out, Plant};
pub(crate) use lane::{each, Lane, X8};
pub(crate) use plan::{plan, Plan};
use plan::{Body, Kind, Robots};
pub(crate) use sincos::sincos;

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

#[cfg(test)]
mod tests;
