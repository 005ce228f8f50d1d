//! Real polynomials in ascending storage: `c[k]` is the coefficient of `s^k`.
//!
//! Disturbance-observer filters are low order but badly scaled (tau^n spans 1e-60 .. 1e20), so
//! this module follows three rules (see docs/numerics.md):
//! - only *exact* zeros are stripped, never "small" coefficients;
//! - where a factor is known (a power of `s`, a plant numerator), it is divided out exactly
//!   instead of being rediscovered through roots;
//! - where roots or a gcd must be computed, the frequency axis is normalised first
//!   (`s = w x` with `w` the geometric mean of the root magnitudes), so the work is done on
//!   coefficients of order one.
//!
//! Conversion from and to the descending order used at the Python surface happens in
//! [`Poly::from_descending`] and [`Poly::to_descending`] and nowhere else.

use std::ops::{Add, Mul, Neg, Sub};

use num_complex::Complex64;

use crate::error::{check_finite, Error, Result};

mod gcd;
pub mod maps;
mod roots;

pub use gcd::gcd_cofactors;

/// A real polynomial `c[0] + c[1] s + ... + c[n] s^n` with `c[n] != 0`, or the zero polynomial.
#[derive(Clone, Debug, PartialEq)]
pub struct Poly {
    // Never empty; no trailing exact zero unless the polynomial is the zero polynomial `[0.0]`.
    c: Vec<f64>,
}

impl Poly {
    /// Builds a polynomial from ascending coefficients; trailing exact zeros are removed.
    ///
    /// Errors: empty input, or a NaN/inf coefficient.
    pub fn new(ascending: Vec<f64>) -> Result<Self> {
        if ascending.is_empty() {
            return Err(Error::InvalidValue(
                "polynomial coefficients must not be empty".into(),
            ));
        }
        check_finite("polynomial coefficients", &ascending)?;
        Ok(Self::from_vec_unchecked(ascending))
    }

    /// Builds a polynomial from descending coefficients (numpy / python-control order).
    pub fn from_descending(descending: &[f64]) -> Result<Self> {
        let mut c = descending.to_vec();
        c.reverse();
        Self::new(c)
    }

    /// Descending coefficients (numpy / python-control order); the zero polynomial gives `[0.0]`.
    pub fn to_descending(&self) -> Vec<f64> {
        let mut c = self.c.clone();
        c.reverse();
        c
    }

    /// Internal constructor for coefficient vectors that are finite by construction.
    fn from_vec_unchecked(mut c: Vec<f64>) -> Self {
        while c.len() > 1 && c[c.len() - 1] == 0.0 {
            c.pop();
        }
        if c.is_empty() {
            c.push(0.0);
        }
        Self { c }
    }

    /// Checks finiteness of a computed result (overflow in products of large coefficients).
    fn checked(c: Vec<f64>, what: &str) -> Result<Self> {
        if c.iter().any(|v| !v.is_finite()) {
            return Err(Error::Numerical(format!(
                "{what} overflowed: a coefficient is not finite"
            )));
        }
        Ok(Self::from_vec_unchecked(c))
    }

    /// The zero polynomial.
    pub fn zero() -> Self {
        Self { c: vec![0.0] }
    }

    /// The constant polynomial `a`.
    pub fn constant(a: f64) -> Self {
        Self::from_vec_unchecked(vec![a])
    }

    /// `s^k`.
    pub fn monomial(k: usize) -> Self {
        let mut c = vec![0.0; k + 1];
        c[k] = 1.0;
        Self { c }
    }

    /// The real polynomial `prod (s - r_i)` for a conjugate-closed list of roots.
    ///
    /// Complex roots are paired with their conjugates and multiplied as real quadratics, so the
    /// result is real by construction. Errors if a complex root has no conjugate partner.
    pub fn from_roots(roots: &[Complex64]) -> Result<Self> {
        for r in roots {
            if !r.re.is_finite() || !r.im.is_finite() {
                return Err(Error::InvalidValue(format!("root must be finite, got {r}")));
            }
        }
        let mut pending: Vec<Complex64> = roots.to_vec();
        let mut p = Poly::constant(1.0);
        while let Some(r) = pending.pop() {
            if r.im == 0.0 {
                p = p.try_mul(&Poly::from_vec_unchecked(vec![-r.re, 1.0]))?;
                continue;
            }
            let partner = pending
                .iter()
                .position(|q| q.re == r.re && q.im == -r.im)
                .ok_or_else(|| {
                    Error::InvalidValue(format!(
                        "complex root {r} has no conjugate partner; roots must come in conjugate pairs"
                    ))
                })?;
            pending.swap_remove(partner);
            p = p.try_mul(&Poly::from_vec_unchecked(vec![
                r.norm_sqr(),
                -2.0 * r.re,
                1.0,
            ]))?;
        }
        Ok(p)
    }

    /// Ascending coefficients.
    pub fn coeffs(&self) -> &[f64] {
        &self.c
    }

    /// Degree; the zero polynomial has degree 0 (use [`Poly::is_zero`] to tell it apart).
    pub fn degree(&self) -> usize {
        self.c.len() - 1
    }

    /// True for the zero polynomial.
    pub fn is_zero(&self) -> bool {
        self.c.len() == 1 && self.c[0] == 0.0
    }

    /// Leading (highest-power) coefficient.
    pub fn leading(&self) -> f64 {
        self.c[self.c.len() - 1]
    }

    /// Multiplicity of the root at `s = 0`: the number of exactly-zero low-order coefficients.
    pub fn valuation(&self) -> usize {
        if self.is_zero() {
            return 0;
        }
        self.c.iter().take_while(|&&v| v == 0.0).count()
    }

    /// Divides by `s^k` exactly (drops the `k` lowest coefficients, which must be exact zeros).
    pub fn shift_down(&self, k: usize) -> Result<Self> {
        if k > self.valuation() {
            return Err(Error::Numerical(format!(
                "s^{k} is not a factor: the polynomial has only {} roots at s = 0",
                self.valuation()
            )));
        }
        Ok(Self::from_vec_unchecked(self.c[k..].to_vec()))
    }

    /// Multiplies by `s^k`.
    pub fn shift_up(&self, k: usize) -> Self {
        if self.is_zero() {
            return self.clone();
        }
        let mut c = vec![0.0; k];
        c.extend_from_slice(&self.c);
        Self { c }
    }

    /// `a * p(s)`.
    pub fn scale(&self, a: f64) -> Result<Self> {
        Self::checked(self.c.iter().map(|v| v * a).collect(), "scaling")
    }

    /// `p(a s)`: the coefficient of `s^k` is multiplied by `a^k` (frequency scaling).
    ///
    /// `a^k` is carried as mantissa power times an exact power of two, so an intermediate
    /// `a^k` below the floating-point range (tau^12 with tau = 1e-30) does not underflow when
    /// the scaled coefficient itself is representable.
    pub fn scale_var(&self, a: f64) -> Result<Self> {
        if a == 0.0 || !a.is_finite() {
            return Err(Error::InvalidValue(format!(
                "frequency scale must be finite and nonzero, got {a}"
            )));
        }
        let (m, e) = frexp(a);
        let mut mk = 1.0;
        let c = self
            .c
            .iter()
            .enumerate()
            .map(|(k, v)| {
                let r = ldexp(v * mk, e * k as i64);
                mk *= m;
                r
            })
            .collect();
        Self::checked(c, "frequency scaling")
    }
    /// `p(t + x0)` as a polynomial in `t` (Taylor shift), by repeated synthetic division.
    pub fn taylor_shift(&self, x0: f64) -> Self {
        let mut a = self.c.clone();
        let n = a.len();
        let mut out = vec![0.0; n];
        for (k, o) in out.iter_mut().enumerate() {
            // Horner at x0 gives the remainder; the quotient replaces the leading part.
            for i in (k..n - 1).rev() {
                a[i] += x0 * a[i + 1];
            }
            *o = a[k];
        }
        Self::from_vec_unchecked(out)
    }

    /// Derivative `dp/ds`.
    pub fn deriv(&self) -> Self {
        if self.c.len() == 1 {
            return Self::zero();
        }
        Self::from_vec_unchecked(
            self.c
                .iter()
                .enumerate()
                .skip(1)
                .map(|(k, v)| v * k as f64)
                .collect(),
        )
    }

    /// Reversed polynomial `s^n p(1/s)`, with `n = degree()`.
    pub fn reversed(&self) -> Self {
        let mut c = self.c.clone();
        c.reverse();
        Self::from_vec_unchecked(c)
    }

    /// Largest coefficient magnitude.
    pub fn norm_inf(&self) -> f64 {
        self.c.iter().fold(0.0, |m, v| m.max(v.abs()))
    }

    /// Evaluation at a real point (Horner).
    pub fn eval(&self, x: f64) -> f64 {
        self.c.iter().rev().fold(0.0, |acc, &v| acc * x + v)
    }

    /// Evaluation at a complex point (Horner). For `|s| >> 1` prefer [`crate::tf`]'s ratio
    /// evaluation, which works on the reversed polynomials and cannot overflow.
    pub fn eval_complex(&self, s: Complex64) -> Complex64 {
        self.c
            .iter()
            .rev()
            .fold(Complex64::new(0.0, 0.0), |acc, &v| acc * s + v)
    }

    /// Vectorised evaluation at complex points.
    pub fn eval_many(&self, s: &[Complex64]) -> Vec<Complex64> {
        s.iter().map(|&z| self.eval_complex(z)).collect()
    }

    /// Value and derivative at a complex point in one Horner sweep.
    fn eval_with_deriv(&self, s: Complex64) -> (Complex64, Complex64) {
        let zero = Complex64::new(0.0, 0.0);
        let (mut p, mut dp) = (zero, zero);
        for &v in self.c.iter().rev() {
            dp = dp * s + p;
            p = p * s + v;
        }
        (p, dp)
    }

    /// Quotient and remainder of division by `d` (`self = q d + r`, `deg r < deg d`).
    pub fn div_rem(&self, d: &Poly) -> Result<(Poly, Poly)> {
        if d.is_zero() {
            return Err(Error::ZeroDivision(
                "division by the zero polynomial".into(),
            ));
        }
        let n = self.degree();
        let m = d.degree();
        if self.is_zero() || n < m {
            return Ok((Poly::zero(), self.clone()));
        }
        let mut r = self.c.clone();
        let mut q = vec![0.0; n - m + 1];
        let lead = d.leading();
        for k in (0..=n - m).rev() {
            let f = r[k + m] / lead;
            q[k] = f;
            for (j, dj) in d.c.iter().enumerate() {
                r[k + j] -= f * dj;
            }
            r[k + m] = 0.0;
        }
        r.truncate(m.max(1));
        Ok((
            Self::checked(q, "polynomial division")?,
            Self::checked(r, "polynomial division")?,
        ))
    }

    /// Exact division by a known factor `d`: the quotient, after checking that the remainder is
    /// at most `tol` relative to the dividend (in frequency-normalised coordinates).
    pub fn div_exact(&self, d: &Poly, tol: f64) -> Result<Poly> {
        if d.is_zero() {
            return Err(Error::ZeroDivision(
                "division by the zero polynomial".into(),
            ));
        }
        let w = freq_scale(d);
        let a = self.scale_var(w)?;
        let b = d.scale_var(w)?;
        let (q, r) = a.div_rem(&b)?;
        let rel = r.norm_inf() / a.norm_inf().max(f64::MIN_POSITIVE);
        if rel > tol {
            return Err(Error::Numerical(format!(
                "the divisor is not a factor: relative remainder {rel:.3e} exceeds tolerance {tol:.1e}"
            )));
        }
        q.scale_var(1.0 / w)
    }
}

/// `C(k, j)` as an exact `f64` (every order a filter has stays far below 2^53); 0 for `j > k`.
pub(crate) fn choose(k: usize, j: usize) -> f64 {
    if j > k {
        return 0.0;
    }
    let j = j.min(k - j);
    (0..j)
        .fold(1.0, |acc, i| acc * (k - i) as f64 / (i + 1) as f64)
        .round()
}

/// The sign of `v` as -1, 0 or 1 (`f64::signum` gives 1 for 0).
pub fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// `x = m 2^e` with `0.5 <= |m| < 1` (finite, nonzero `x`).
pub(crate) fn frexp(x: f64) -> (f64, i64) {
    let e = x.abs().log2().floor() as i64 + 1;
    let m = ldexp(x, -e);
    // log2 rounding at exact powers of two: renormalise into [0.5, 1).
    if m.abs() >= 1.0 {
        (m / 2.0, e + 1)
    } else if m.abs() < 0.5 {
        (m * 2.0, e - 1)
    } else {
        (m, e)
    }
}

/// `x 2^e`, exact unless the result leaves the normal range.
pub(crate) fn ldexp(mut x: f64, e: i64) -> f64 {
    // Beyond +-2200 every finite nonzero x over- or underflows anyway; clamping keeps the loop
    // below bounded for any exponent (one computed from log2(inf) was ~1e19 iterations).
    let mut e = e.clamp(-2200, 2200);
    while e > 1000 {
        x *= 2f64.powi(1000);
        e -= 1000;
    }
    while e < -1000 {
        x *= 2f64.powi(-1000);
        e += 1000;
    }
    x * 2f64.powi(e as i32)
}

/// Frequency scale `w` such that `p(w x)` has coefficients of comparable size: the geometric
/// mean of the magnitudes of the nonzero roots, `|c_lo / c_hi|^(1 / (hi - lo))`.
pub fn freq_scale(p: &Poly) -> f64 {
    let lo = p.valuation();
    let hi = p.degree();
    if hi <= lo {
        return 1.0;
    }
    // In logs, so that tau^12 = 1e-60 coefficients do not underflow the ratio.
    let lw = (p.c[lo].abs().ln() - p.c[hi].abs().ln()) / (hi - lo) as f64;
    let w = lw.exp();
    if w.is_finite() && w > 0.0 {
        w
    } else {
        1.0
    }
}

fn add_vecs(a: &[f64], b: &[f64], sign: f64) -> Vec<f64> {
    let n = a.len().max(b.len());
    (0..n)
        .map(|k| a.get(k).copied().unwrap_or(0.0) + sign * b.get(k).copied().unwrap_or(0.0))
        .collect()
}

impl Add for &Poly {
    type Output = Poly;
    fn add(self, rhs: &Poly) -> Poly {
        Poly::from_vec_unchecked(add_vecs(&self.c, &rhs.c, 1.0))
    }
}

impl Sub for &Poly {
    type Output = Poly;
    fn sub(self, rhs: &Poly) -> Poly {
        Poly::from_vec_unchecked(add_vecs(&self.c, &rhs.c, -1.0))
    }
}

impl Mul for &Poly {
    type Output = Poly;
    fn mul(self, rhs: &Poly) -> Poly {
        if self.is_zero() || rhs.is_zero() {
            return Poly::zero();
        }
        let mut c = vec![0.0; self.c.len() + rhs.c.len() - 1];
        for (i, a) in self.c.iter().enumerate() {
            for (j, b) in rhs.c.iter().enumerate() {
                c[i + j] += a * b;
            }
        }
        Poly::from_vec_unchecked(c)
    }
}

impl Neg for &Poly {
    type Output = Poly;
    fn neg(self) -> Poly {
        Poly::from_vec_unchecked(self.c.iter().map(|v| -v).collect())
    }
}

impl Poly {
    /// `self + rhs`, with an overflow check.
    pub fn try_add(&self, rhs: &Poly) -> Result<Poly> {
        Self::checked(add_vecs(&self.c, &rhs.c, 1.0), "polynomial sum")
    }

    /// `self - rhs`, with an overflow check.
    pub fn try_sub(&self, rhs: &Poly) -> Result<Poly> {
        Self::checked(add_vecs(&self.c, &rhs.c, -1.0), "polynomial difference")
    }

    /// `self * rhs`, with an overflow check.
    pub fn try_mul(&self, rhs: &Poly) -> Result<Poly> {
        let p = self * rhs;
        Self::checked(p.c, "polynomial product")
    }
}

#[cfg(test)]
mod tests {
    use super::roots::scale_groups;
    use super::*;
    use crate::test_util::binomial;

    fn p(c: &[f64]) -> Poly {
        Poly::new(c.to_vec()).unwrap()
    }

    #[test]
    fn strips_exact_trailing_zeros_only() {
        let q = p(&[1.0, 1e-300, 0.0, 0.0]);
        assert_eq!(q.coeffs(), &[1.0, 1e-300]);
        assert_eq!(p(&[0.0, 0.0]).coeffs(), &[0.0]);
        assert!(p(&[0.0]).is_zero());
    }

    #[test]
    fn rejects_bad_input() {
        assert!(matches!(Poly::new(vec![]), Err(Error::InvalidValue(_))));
        let e = Poly::new(vec![1.0, f64::NAN]).unwrap_err();
        assert!(e.to_string().contains("NaN") && e.to_string().contains("index 1"));
        assert!(Poly::new(vec![f64::INFINITY]).is_err());
    }

    #[test]
    fn descending_round_trip() {
        let q = Poly::from_descending(&[3.0, 2.0, 1.0]).unwrap();
        assert_eq!(q.coeffs(), &[1.0, 2.0, 3.0]);
        assert_eq!(q.to_descending(), vec![3.0, 2.0, 1.0]);
        // Leading zeros in descending order are exact zeros of the highest power.
        assert_eq!(Poly::from_descending(&[0.0, 1.0, 2.0]).unwrap().degree(), 1);
    }

    #[test]
    fn arithmetic_matches_hand_expansion() {
        let a = p(&[1.0, 2.0]); // 1 + 2s
        let b = p(&[-1.0, 0.0, 3.0]); // -1 + 3s^2
        assert_eq!((&a * &b).coeffs(), &[-1.0, -2.0, 3.0, 6.0]);
        assert_eq!((&a + &b).coeffs(), &[0.0, 2.0, 3.0]);
        assert_eq!((&a - &a).coeffs(), &[0.0]);
        assert_eq!((-&a).coeffs(), &[-1.0, -2.0]);
        assert_eq!(b.deriv().coeffs(), &[0.0, 6.0]);
        assert_eq!(b.scale_var(2.0).unwrap().coeffs(), &[-1.0, 0.0, 12.0]);
        assert_eq!(p(&[5.0]).deriv().coeffs(), &[0.0]);
    }

    #[test]
    fn overflow_is_an_error_not_inf() {
        let big = p(&[1e300]);
        assert!(matches!(big.try_mul(&big), Err(Error::Numerical(_))));
        assert!(big.scale(1e10).is_err());
    }

    #[test]
    fn div_rem_reconstructs() {
        let a = p(&[1.0, -3.0, 0.0, 2.0, 5.0]);
        let d = p(&[2.0, 1.0, 1.0]);
        let (q, r) = a.div_rem(&d).unwrap();
        assert!(r.degree() < d.degree());
        let back = &(&q * &d) + &r;
        for (x, y) in back.coeffs().iter().zip(a.coeffs()) {
            assert!((x - y).abs() <= 1e-14 * 5.0);
        }
        assert!(matches!(
            a.div_rem(&Poly::zero()),
            Err(Error::ZeroDivision(_))
        ));
    }

    #[test]
    fn div_exact_of_badly_scaled_known_factor() {
        for &tau in &[1e-5, 1e-2, 1.0, 1e2] {
            let f = binomial(tau, 5);
            let g = p(&[3.0, tau]);
            let prod = &f * &g;
            let q = prod.div_exact(&g, 1e-12).unwrap();
            for (x, y) in q.coeffs().iter().zip(f.coeffs()) {
                assert!((x - y).abs() <= 1e-12 * y.abs(), "tau={tau}: {x} vs {y}");
            }
            assert!(prod.div_exact(&p(&[1.0, 2.0 * tau]), 1e-12).is_err());
        }
    }

    #[test]
    fn evaluation() {
        let q = p(&[1.0, -2.0, 3.0]);
        assert_eq!(q.eval(2.0), 9.0);
        let z = q.eval_complex(Complex64::new(0.0, 1.0));
        assert_eq!(z, Complex64::new(-2.0, -2.0));
    }

    #[test]
    fn exact_roots_at_zero_and_quadratics() {
        let q = p(&[0.0, 0.0, 2.0, 1.0]); // s^2 (s + 2)
        let r = q.roots().unwrap();
        assert_eq!(
            r.iter().filter(|z| **z == Complex64::new(0.0, 0.0)).count(),
            2
        );
        assert!((r[0] - Complex64::new(-2.0, 0.0)).norm() < 1e-15);
        // s^2 + 1e8 s + 1: no cancellation in the small root.
        let r = p(&[1.0, 1e8, 1.0]).roots().unwrap();
        let small = r.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
        assert!((small - (-1e-8)).abs() < 1e-22);
    }

    #[test]
    fn roots_of_scaled_distinct_poles() {
        // (s + 1)(s + 2)(s^2 + 2 s + 5) at frequency scales 1e-5 .. 1e5
        for &w in &[1e-5, 1.0, 1e5] {
            let roots: Vec<Complex64> = [
                Complex64::new(-1.0, 0.0),
                Complex64::new(-2.0, 0.0),
                Complex64::new(-1.0, 2.0),
                Complex64::new(-1.0, -2.0),
            ]
            .iter()
            .map(|z| z * w)
            .collect();
            let q = Poly::from_roots(&roots).unwrap();
            let got = q.roots().unwrap();
            for r in &roots {
                let best = got
                    .iter()
                    .map(|g| (g - r).norm())
                    .fold(f64::INFINITY, f64::min);
                assert!(best <= 1e-13 * w, "w={w} root {r}: {best}");
            }
        }
    }

    #[test]
    fn roots_on_a_circle_converge() {
        // x^n + 1 (companion = scaled permutation) and the noisy stationary polynomial of
        // 1 - Q over a 5th-order Butterworth filter, which stalled unshifted QR.
        for n in 3..=10 {
            let mut c = vec![0.0; n + 1];
            c[0] = 1.0;
            c[n] = 1.0;
            let r = p(&c).roots().unwrap();
            assert_eq!(r.len(), n);
            for z in r {
                assert!((z.norm() - 1.0).abs() <= 1e-13, "n={n}: {z}");
            }
        }
        let q = p(&[5.0, 3e-16, -2e-16, 4e-16, 1e-16]);
        assert_eq!(q.roots().unwrap().len(), 4);
    }

    #[test]
    fn from_roots_requires_conjugates() {
        let e = Poly::from_roots(&[Complex64::new(-1.0, 1.0)]).unwrap_err();
        assert!(e.to_string().contains("conjugate"));
        let q = Poly::from_roots(&[Complex64::new(-1.0, 1.0), Complex64::new(-1.0, -1.0)]).unwrap();
        assert_eq!(q.coeffs(), &[2.0, 2.0, 1.0]);
    }

    #[test]
    fn gcd_cancels_repeated_factors_and_powers_of_s() {
        for k in 1..=8 {
            for &tau in &[1e-5, 1e-3, 1.0, 1e2] {
                let a = binomial(tau, k).shift_up(2);
                let b = binomial(tau, k + 1).shift_up(3);
                let (g, ca, cb) = gcd_cofactors(&a, &b, 1e-8).unwrap();
                assert_eq!(g.degree(), k + 2, "k={k} tau={tau}");
                assert_eq!(g.valuation(), 2);
                assert_eq!(ca.degree(), 0);
                // cb = s (tau s + 1) times the constant that makes g monic
                assert_eq!(cb.degree(), 2);
                assert_eq!(cb.coeffs()[0], 0.0);
                let ratio = cb.coeffs()[2] / cb.coeffs()[1];
                assert!(
                    (ratio - tau).abs() <= 1e-10 * tau,
                    "k={k} tau={tau}: {ratio}"
                );
            }
        }
    }

    #[test]
    fn gcd_of_coprime_is_one() {
        let (g, ca, cb) = gcd_cofactors(&p(&[1.0, 1.0]), &p(&[2.0, 1.0]), 1e-8).unwrap();
        assert_eq!(g.degree(), 0);
        assert_eq!(ca.degree(), 1);
        assert_eq!(cb.degree(), 1);
    }

    #[test]
    fn scale_var_does_not_underflow_in_between() {
        // 1e178 s^3 scaled by 1e-108: a^3 = 1e-324 underflows, the result 1e-146 does not.
        let q = p(&[1.0, 0.0, 0.0, 1e178]).scale_var(1e-108).unwrap();
        assert_eq!(q.degree(), 3);
        assert!((q.coeffs()[3] - 1e-146).abs() <= 1e-14 * 1e-146);
        for &a in &[0.5, 1.0, 2.0, 3.0, 1e-5, 7.3e12] {
            let (m, e) = frexp(a);
            assert!((0.5..1.0).contains(&m) && ldexp(m, e) == a, "{a}");
        }
    }

    #[test]
    fn roots_of_extreme_coefficients_do_not_panic() {
        let q = p(&[4.5e-146, 0.0, 0.0, 1.8e178]);
        let r = q.roots().unwrap();
        assert_eq!(r.len(), 3);
        // |r|^3 = 4.5e-146 / 1.8e178
        let mag = 4.5e-146f64.cbrt() / 1.8e178f64.cbrt();
        for z in r {
            assert!((z.norm() - mag).abs() <= 1e-12 * mag);
        }
    }

    #[test]
    fn roots_at_scales_far_apart() {
        // roots -1, -2, -3 and -1e12, -1e13: one companion matrix in the geometric-mean scale
        // cannot resolve both groups; the Newton-polygon split does.
        let want = [-1.0, -2.0, -3.0, -1e12, -1e13];
        let zs: Vec<Complex64> = want.iter().map(|&r| Complex64::new(r, 0.0)).collect();
        let q = Poly::from_roots(&zs).unwrap();
        let mut got: Vec<f64> = q.roots().unwrap().iter().map(|z| z.re).collect();
        got.sort_by(|a, b| b.total_cmp(a));
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() <= 1e-12 * w.abs(), "{g} vs {w}");
        }
        assert_eq!(scale_groups(&q).len(), 2);
    }

    #[test]
    fn repeated_roots_next_to_a_far_root_keep_their_accuracy() {
        // the review's case: a double root at -1 beside -1e5 (and beside -1e8, split)
        for far in [1e5, 1e8, 1e12] {
            let zs = [-1.0, -1.0, -far].map(|r| Complex64::new(r, 0.0));
            let q = Poly::from_roots(&zs).unwrap();
            let r = q.roots().unwrap();
            let mut near: Vec<Complex64> = r.iter().copied().filter(|z| z.norm() < 10.0).collect();
            near.sort_by(|a, b| a.re.total_cmp(&b.re));
            assert_eq!(near.len(), 2, "{far}: {r:?}");
            for z in near {
                // a double root is accurate to about sqrt(eps) intrinsically
                assert!((z - Complex64::new(-1.0, 0.0)).norm() <= 1e-6, "{far}: {z}");
            }
        }
    }

    #[test]
    fn freq_scale_survives_tiny_coefficients() {
        let q = binomial(1e-5, 12); // constant 1, leading 1e-60
        let w = freq_scale(&q);
        assert!((w - 1e5).abs() <= 1e-9 * 1e5);
    }
}
