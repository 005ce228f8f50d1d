//! The lane types: one run (`f64`) or a group of runs ([`X8`]) in one number, with the
//! lane-wise operations the kernel is written in.

// Index loops over the lanes read as the operations they implement.
#![allow(clippy::needless_range_loop)]

use std::ops::{Add, Div, Mul, Neg, Sub};

use super::sincos;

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
        pub(crate) struct $name(pub(super) [f64; $n]);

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
