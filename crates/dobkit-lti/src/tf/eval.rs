//! Evaluation of `N(s)/D(s)` without spurious overflow: on the imaginary axis by the even/odd
//! split of real polynomials (a frequency response in real arithmetic), the powers of `s`
//! kept apart with exact phase, the reversed polynomials above `|s| = 1`, and complex division
//! that does not square the denominator.

use num_complex::Complex64;

use crate::poly::{frexp, ldexp, Poly};

/// Splits a real polynomial into its even and odd parts in `x = -w^2`:
/// `p(jw) = E(x) + j w O(x)`.
#[derive(Clone, Debug)]
struct EvenOdd {
    even: Vec<f64>,
    odd: Vec<f64>,
}

impl EvenOdd {
    fn new(p: &Poly) -> Self {
        let c = p.coeffs();
        Self {
            even: c.iter().step_by(2).copied().collect(),
            odd: c.iter().skip(1).step_by(2).copied().collect(),
        }
    }

    #[inline(always)]
    fn eval(&self, w: f64) -> Complex64 {
        let x = -w * w;
        let e = self.even.iter().rev().fold(0.0, |a, &v| a * x + v);
        let o = self.odd.iter().rev().fold(0.0, |a, &v| a * x + v);
        Complex64::new(e, w * o)
    }
}

/// Precomputed evaluator of `N(jw)/D(jw)` on the imaginary axis, free of spurious overflow,
/// underflow and NaN: powers of `s` are split off (`N = s^a N1`, `D = s^b D1`), `N1/D1` is
/// evaluated by even/odd Horner for `|w| <= 1` and through the reversed polynomials in `1/(jw)`
/// for `|w| > 1`, divided without squaring (Smith), and the power `(jw)^k` is applied last with
/// exact phase and an exponent that cannot overflow before the product does. At a pole the
/// value is the correctly signed infinity (`1/(2 s^2)` at `w = 0` is `-inf + 0j`).
pub struct ImagAxis {
    n: EvenOdd,
    d: EvenOdd,
    nr: EvenOdd,
    dr: EvenOdd,
    low: i32,  // a - b: the power of s near w = 0
    high: i32, // deg N - deg D: the power of s near w = inf
}

impl ImagAxis {
    pub fn new(num: &Poly, den: &Poly) -> Self {
        let (a, b) = (num.valuation(), den.valuation());
        let n1 = num.shift_down(a).unwrap_or_else(|_| num.clone());
        let d1 = den.shift_down(b).unwrap_or_else(|_| den.clone());
        Self {
            n: EvenOdd::new(&n1),
            d: EvenOdd::new(&d1),
            nr: EvenOdd::new(&n1.reversed()),
            dr: EvenOdd::new(&d1.reversed()),
            low: a as i32 - b as i32,
            high: num.degree() as i32 - den.degree() as i32,
        }
    }

    #[inline(always)]
    pub fn eval(&self, w: f64) -> Complex64 {
        if w.abs() <= 1.0 {
            return times_jw_pow(cdiv(self.n.eval(w), self.d.eval(w)), w, self.low);
        }
        // N1(s)/D1(s) = s^(n1 - d1) N1rev(1/s)/D1rev(1/s), and 1/(jw) = j(-1/w).
        let v = -1.0 / w;
        let ratio = cdiv(self.nr.eval(v), self.dr.eval(v));
        times_jw_pow(ratio, w, self.high)
    }
}

/// `a / b` without forming `|b|^2` (Smith's algorithm), so a denominator near the underflow or
/// overflow threshold does not lose the quotient; `x / 0` is a signed infinity, `0 / 0` NaN.
#[inline(always)]
pub(crate) fn cdiv(a: Complex64, b: Complex64) -> Complex64 {
    if b.im == 0.0 {
        if b.re == 0.0 {
            return div_by_zero(a, b.re);
        }
        return Complex64::new(a.re / b.re, a.im / b.re);
    }
    if b.re == 0.0 {
        return Complex64::new(a.im / b.im, -a.re / b.im);
    }
    if b.re.abs() >= b.im.abs() {
        let r = b.im / b.re;
        let t = b.re + b.im * r;
        Complex64::new((a.re + a.im * r) / t, (a.im - a.re * r) / t)
    } else {
        let r = b.re / b.im;
        let t = b.re * r + b.im;
        Complex64::new((a.re * r + a.im) / t, (a.im * r - a.re) / t)
    }
}

/// `a / 0` at a pole: infinite in the parts of `a` that are nonzero, zero elsewhere (a real
/// function at a real pole is a real infinity, not `inf + NaN j`); `0 / 0` is NaN.
#[cold]
fn div_by_zero(a: Complex64, zero: f64) -> Complex64 {
    if a.re == 0.0 && a.im == 0.0 {
        return Complex64::new(f64::NAN, f64::NAN);
    }
    let part = |x: f64| if x == 0.0 { 0.0 } else { x / zero };
    Complex64::new(part(a.re), part(a.im))
}

/// `z (j w)^k`, with the phase `j^k` applied exactly and `|w|^k` carried as mantissa and
/// exponent when it would leave the normal range on its own (`z` tiny, `w^k` huge).
#[inline(always)]
fn times_jw_pow(z: Complex64, w: f64, k: i32) -> Complex64 {
    if k == 0 {
        return z;
    }
    let mag = w.powi(k);
    let scale = |v: f64| -> f64 {
        if v == 0.0 {
            0.0 // exact zero parts stay zero (no 0 * inf = NaN)
        } else if w == 0.0 || (mag.is_normal() && mag.abs() < 1e290 && mag.abs() > 1e-290) {
            v * mag // at w = 0 the true value is 0 or a signed infinity
        } else {
            let (m, e) = frexp(w);
            ldexp(v * m.powi(k), e * i64::from(k))
        }
    };
    let (re, im) = (scale(z.re), scale(z.im));
    match k.rem_euclid(4) {
        0 => Complex64::new(re, im),
        1 => Complex64::new(-im, re),
        2 => Complex64::new(-re, -im),
        _ => Complex64::new(im, -re),
    }
}

/// `N(s)/D(s)` at a general complex point, overflow-free for large `|s|`.
pub(super) fn eval_ratio(num: &Poly, den: &Poly, s: Complex64) -> Complex64 {
    if s == Complex64::new(0.0, 0.0) && !num.is_zero() {
        // The limit, with common powers of s cancelled (s/(s (s + 3)) at 0 is 1/3, not NaN).
        let (a, b) = (num.valuation(), den.valuation());
        let r = num.coeffs()[a] / den.coeffs()[b];
        let v = match a.cmp(&b) {
            std::cmp::Ordering::Greater => 0.0,
            std::cmp::Ordering::Equal => r,
            std::cmp::Ordering::Less => r.signum() * f64::INFINITY,
        };
        return Complex64::new(v, 0.0);
    }
    if s.norm() <= 1.0 {
        return cdiv(num.eval_complex(s), den.eval_complex(s));
    }
    let inv = s.inv();
    let ratio = cdiv(
        num.reversed().eval_complex(inv),
        den.reversed().eval_complex(inv),
    );
    ratio * s.powi(num.degree() as i32 - den.degree() as i32)
}
