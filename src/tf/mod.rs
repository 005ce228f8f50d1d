//! SISO rational transfer functions `N(s)/D(s)` (continuous) or `N(z)/D(z)` (discrete).
//!
//! The algebra never cancels anything behind the user's back (as python-control); cancellation
//! is explicit in [`TransferFunction::minreal`], exact for powers of `s` and by a gcd with a stated
//! tolerance otherwise. Evaluation is overflow-free for large `|s|` and, on the imaginary axis,
//! uses the even/odd split of real polynomials so a frequency response costs real arithmetic.

use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::poly::{gcd_cofactors, Poly};

mod eval;

use eval::eval_ratio;
pub(crate) use eval::{cdiv, ImagAxis};

/// Default relative tolerance of [`TransferFunction::minreal`]'s gcd.
pub const MINREAL_TOL: f64 = 1e-8;

/// A SISO transfer function. `dt == None` is continuous time; `Some(T)` discrete with sampling
/// time `T > 0`.
#[derive(Clone, Debug, PartialEq)]
pub struct TransferFunction {
    num: Poly,
    den: Poly,
    dt: Option<f64>,
}

fn check_dt(dt: Option<f64>) -> Result<Option<f64>> {
    match dt {
        Some(t) if !(t.is_finite() && t > 0.0) => Err(Error::InvalidValue(format!(
            "sampling time dt must be finite and > 0 (or None for continuous time), got {t}"
        ))),
        _ => Ok(dt),
    }
}

/// `|n_m| w0^m / max_k |n_k| w0^k` for the numerator `n` of degree `m >= 1` in the frequency
/// scale `w0` of `den` (in logs: no overflow); `None` for a constant numerator.
fn leading_relative_size(num: &Poly, den: &Poly) -> Option<f64> {
    let m = num.degree();
    if m == 0 {
        return None;
    }
    let lw = crate::poly::freq_scale(den).ln();
    let logs: Vec<f64> = num
        .coeffs()
        .iter()
        .enumerate()
        .filter(|(_, c)| **c != 0.0)
        .map(|(k, c)| c.abs().ln() + k as f64 * lw)
        .collect();
    let top = logs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Some((logs[logs.len() - 1] - top).exp())
}

impl TransferFunction {
    /// Builds `num/den` with the given timebase. Errors: a zero denominator, a bad `dt`.
    pub fn new(num: Poly, den: Poly, dt: Option<f64>) -> Result<Self> {
        if den.is_zero() {
            return Err(Error::InvalidValue(
                "the denominator must not be the zero polynomial".into(),
            ));
        }
        Ok(Self {
            num,
            den,
            dt: check_dt(dt)?,
        })
    }

    /// The static gain `k` in the given timebase.
    pub fn gain(k: f64, dt: Option<f64>) -> Result<Self> {
        crate::error::check_finite("gain", &[k])?;
        Self::new(Poly::constant(k), Poly::constant(1.0), dt)
    }

    /// Numerator polynomial.
    pub fn num(&self) -> &Poly {
        &self.num
    }

    /// Denominator polynomial.
    pub fn den(&self) -> &Poly {
        &self.den
    }

    /// Sampling time; `None` for continuous time.
    pub fn dt(&self) -> Option<f64> {
        self.dt
    }

    /// True for discrete-time systems.
    pub fn is_discrete(&self) -> bool {
        self.dt.is_some()
    }

    /// True when the numerator is the zero polynomial.
    pub fn is_zero(&self) -> bool {
        self.num.is_zero()
    }

    fn common_dt(&self, other: &Self) -> Result<Option<f64>> {
        match (self.dt, other.dt) {
            (None, None) => Ok(None),
            (Some(a), Some(b)) if a == b => Ok(Some(a)),
            (a, b) => {
                let f = |d: Option<f64>| d.map_or("continuous".to_string(), |t| format!("dt={t}"));
                Err(Error::Timebase(format!(
                    "cannot combine systems with different timebases: {} and {}",
                    f(a),
                    f(b)
                )))
            }
        }
    }

    /// `self + other`. Equal denominators are kept as they are (no spurious common factor).
    pub fn try_add(&self, other: &Self) -> Result<Self> {
        let dt = self.common_dt(other)?;
        if self.den == other.den {
            return Self::new(self.num.try_add(&other.num)?, self.den.clone(), dt);
        }
        let n = self
            .num
            .try_mul(&other.den)?
            .try_add(&other.num.try_mul(&self.den)?)?;
        Self::new(n, self.den.try_mul(&other.den)?, dt)
    }

    /// `self - other`.
    pub fn try_sub(&self, other: &Self) -> Result<Self> {
        self.try_add(&other.neg())
    }

    /// `self * other` (series connection).
    pub fn try_mul(&self, other: &Self) -> Result<Self> {
        let dt = self.common_dt(other)?;
        Self::new(
            self.num.try_mul(&other.num)?,
            self.den.try_mul(&other.den)?,
            dt,
        )
    }

    /// `self / other`. Errors with `ZeroDivision` when `other` is the zero transfer function.
    pub fn try_div(&self, other: &Self) -> Result<Self> {
        let dt = self.common_dt(other)?;
        if other.is_zero() {
            return Err(Error::ZeroDivision(
                "division by the zero transfer function".into(),
            ));
        }
        Self::new(
            self.num.try_mul(&other.den)?,
            self.den.try_mul(&other.num)?,
            dt,
        )
    }

    /// `-self`.
    pub fn neg(&self) -> Self {
        Self {
            num: -&self.num,
            den: self.den.clone(),
            dt: self.dt,
        }
    }

    /// `1 / self`.
    pub fn inv(&self) -> Result<Self> {
        if self.is_zero() {
            return Err(Error::ZeroDivision(
                "the zero transfer function has no inverse".into(),
            ));
        }
        Self::new(self.den.clone(), self.num.clone(), self.dt)
    }

    /// `k * self`.
    pub fn scale(&self, k: f64) -> Result<Self> {
        crate::error::check_finite("scalar", &[k])?;
        Self::new(self.num.scale(k)?, self.den.clone(), self.dt)
    }

    /// Closed loop `G / (1 - sign G H)` of `self = G` with `other = H` in the feedback path;
    /// `sign = -1` is negative feedback. Errors when the loop is algebraically singular
    /// (`1 - sign G H == 0` identically).
    pub fn feedback(&self, other: &Self, sign: f64) -> Result<Self> {
        crate::error::check_finite("feedback sign", &[sign])?;
        let dt = self.common_dt(other)?;
        let num = self.num.try_mul(&other.den)?;
        let den = self
            .den
            .try_mul(&other.den)?
            .try_sub(&self.num.try_mul(&other.num)?.scale(sign)?)?;
        if den.is_zero() {
            return Err(Error::ZeroDivision(
                "the feedback loop is singular: 1 - sign*G*H is identically zero".into(),
            ));
        }
        Self::new(num, den, dt)
    }

    /// Minimal realisation: cancels common powers of `s` exactly and other common factors by a
    /// gcd with relative tolerance `tol` (default [`MINREAL_TOL`]); the result's denominator is
    /// monic. Powers of `z` in discrete time are cancelled exactly in the same way.
    pub fn minreal(&self, tol: Option<f64>) -> Result<Self> {
        let tol = tol.unwrap_or(MINREAL_TOL);
        if !(tol.is_finite() && tol >= 0.0) {
            return Err(Error::InvalidValue(format!(
                "minreal tolerance must be finite and >= 0, got {tol}"
            )));
        }
        if self.is_zero() {
            return Self::new(Poly::zero(), Poly::constant(1.0), self.dt);
        }
        let (_, n, d) = gcd_cofactors(&self.num, &self.den, tol)?;
        let lead = d.leading();
        Self::new(n.scale(1.0 / lead)?, d.scale(1.0 / lead)?, self.dt)
    }

    /// Poles: roots of the denominator.
    pub fn poles(&self) -> Result<Vec<Complex64>> {
        self.den.roots()
    }

    /// Zeros: roots of the numerator (none for the zero transfer function).
    pub fn zeros(&self) -> Result<Vec<Complex64>> {
        if self.is_zero() {
            return Ok(Vec::new());
        }
        self.num.roots()
    }

    /// Exact zeros at the origin net of exact poles there: the power of the factor `s` (`z`)
    /// in the coefficients as stored, negative for integrators; 0 for the zero function.
    pub fn zeros_at_origin(&self) -> i64 {
        if self.is_zero() {
            return 0;
        }
        self.num.valuation() as i64 - self.den.valuation() as i64
    }

    /// `deg D - deg N`; `None` for the zero transfer function.
    pub fn relative_degree(&self) -> Option<i64> {
        (!self.is_zero()).then(|| self.den.degree() as i64 - self.num.degree() as i64)
    }

    /// `deg N <= deg D`.
    pub fn is_proper(&self) -> bool {
        self.is_zero() || self.num.degree() <= self.den.degree()
    }

    /// The numerator's leading coefficient when it is at rounding level: `(power, value,
    /// relative size)` with the relative size measured in the frequency scale of the
    /// denominator (`|n_m| w0^m / max_k |n_k| w0^k`, `w0` the geometric mean of the nonzero pole
    /// magnitudes) and at most `64 eps`. That is what a state-space round trip
    /// (`control.ss2tf`) leaves where an exact zero belongs: `1/(2 s^2)` arrives as
    /// `(5.6e-17 s + 0.5)/s^2`, whose relative degree reads 1 instead of 2.
    pub fn rounding_level_leading(&self) -> Option<(usize, f64, f64)> {
        let rel = leading_relative_size(&self.num, &self.den)?;
        (rel <= 64.0 * f64::EPSILON).then(|| (self.num.degree(), self.num.leading(), rel))
    }

    /// The same function with leading numerator coefficients removed while their relative size
    /// (as in [`Self::rounding_level_leading`]) is at most `tol`; `tol` in `[0, 1e-6]`.
    pub fn strip_leading(&self, tol: f64) -> Result<Self> {
        if !(tol.is_finite() && (0.0..=1e-6).contains(&tol)) {
            return Err(Error::InvalidValue(format!(
                "tol must be in [0, 1e-6] (a relative size at which a leading coefficient is rounding), got {tol}"
            )));
        }
        let mut num = self.num.clone();
        while num.degree() > 0 {
            match leading_relative_size(&num, &self.den) {
                Some(rel) if rel <= tol => {
                    let mut c = num.coeffs().to_vec();
                    c.pop();
                    num = Poly::new(c)?;
                }
                _ => break,
            }
        }
        Self::new(num, self.den.clone(), self.dt)
    }

    /// `deg N < deg D`.
    pub fn is_strictly_proper(&self) -> bool {
        self.is_zero() || self.num.degree() < self.den.degree()
    }

    /// Asymptotic stability: every pole in the open left half plane (continuous) or the open
    /// unit disc (discrete). A pole at `s = 0` is detected exactly from the coefficients.
    pub fn is_stable(&self) -> Result<bool> {
        if self.dt.is_none() && self.den.valuation() > 0 {
            return Ok(false);
        }
        let poles = self.poles()?;
        Ok(match self.dt {
            None => poles.iter().all(|p| p.re < 0.0),
            Some(_) => poles.iter().all(|p| p.norm() < 1.0),
        })
    }

    /// The DC gain as a limit: `lim_{s->0}` (continuous) or `lim_{z->1}` (discrete).
    ///
    /// Common factors `s^k` are cancelled exactly first, so `s/s` has DC gain 1 (python-control
    /// returns nan). Integrators left over give `+-inf`; excess zeros at DC give `0`. In discrete
    /// time the roots at `z = 1` are counted by synthetic division, with a remainder counted as
    /// zero below `16 eps` times the coefficient sum of magnitudes.
    pub fn dcgain(&self) -> f64 {
        if self.is_zero() {
            return 0.0;
        }
        let (n, d) = match self.dt {
            None => (self.num.clone(), self.den.clone()),
            Some(_) => (shift_to_one(&self.num), shift_to_one(&self.den)),
        };
        let (kn, kd) = (n.valuation(), d.valuation());
        let n0 = n.coeffs()[kn];
        let d0 = d.coeffs()[kd];
        match kn.cmp(&kd) {
            std::cmp::Ordering::Equal => n0 / d0,
            std::cmp::Ordering::Greater => 0.0,
            std::cmp::Ordering::Less => (n0 / d0).signum() * f64::INFINITY,
        }
    }

    /// Value at a complex point (`s` or `z`), overflow-free for large `|s|`.
    pub fn eval(&self, s: Complex64) -> Complex64 {
        eval_ratio(&self.num, &self.den, s)
    }

    /// Values at many complex points.
    pub fn eval_many(&self, s: &[Complex64]) -> Vec<Complex64> {
        if s.len() > 1 && s.iter().all(|z| z.norm() > 1.0) {
            // Reverse once, not per point.
            let (nr, dr) = (self.num.reversed(), self.den.reversed());
            let k = self.num.degree() as i32 - self.den.degree() as i32;
            return s
                .iter()
                .map(|&z| {
                    let inv = z.inv();
                    nr.eval_complex(inv) / dr.eval_complex(inv) * z.powi(k)
                })
                .collect();
        }
        s.iter().map(|&z| self.eval(z)).collect()
    }

    /// Frequency response at angular frequencies `omega` (rad/s): `G(j omega)` in continuous
    /// time, `G(exp(j omega dt))` in discrete time.
    pub fn frequency_response(&self, omega: &[f64]) -> Result<Vec<Complex64>> {
        crate::error::check_finite("omega", omega)?;
        Ok(match self.dt {
            None => {
                let ev = ImagAxis::new(&self.num, &self.den);
                omega.iter().map(|&w| ev.eval(w)).collect()
            }
            Some(dt) => omega
                .iter()
                .map(|&w| {
                    let z = Complex64::from_polar(1.0, w * dt);
                    cdiv(self.num.eval_complex(z), self.den.eval_complex(z))
                })
                .collect(),
        })
    }

    /// Both functions written in the frequency scale of `self`'s denominator, with monic
    /// denominators: `(n1, d1, n2, d2)`. `None` when the degrees differ.
    fn normalised_pair(&self, other: &Self) -> Result<Option<[Poly; 4]>> {
        self.common_dt(other)?;
        if self.num.degree() != other.num.degree() || self.den.degree() != other.den.degree() {
            return Ok(None);
        }
        let w = crate::poly::freq_scale(&self.den);
        let norm = |tf: &Self| -> Result<(Poly, Poly)> {
            let n = tf.num.scale_var(w)?;
            let d = tf.den.scale_var(w)?;
            let l = d.leading();
            Ok((n.scale(1.0 / l)?, d.scale(1.0 / l)?))
        };
        let (n1, d1) = norm(self)?;
        let (n2, d2) = norm(other)?;
        Ok(Some([n1, d1, n2, d2]))
    }

    /// Relative coefficient error between `self` and `other` after normalisation (see
    /// [`TransferFunction::allclose`]): the larger, over numerator and denominator, of
    /// `max|a - b| / max(max|a|, max|b|)`. Infinite when the degrees differ; 0 for two zero
    /// transfer functions.
    pub fn coefficient_error(&self, other: &Self) -> Result<f64> {
        if self.is_zero() && other.is_zero() {
            self.common_dt(other)?;
            return Ok(0.0);
        }
        let Some([n1, d1, n2, d2]) = self.normalised_pair(other)? else {
            return Ok(f64::INFINITY);
        };
        let rel = |a: &Poly, b: &Poly| {
            let scale = a.norm_inf().max(b.norm_inf());
            let diff = a.try_sub(b).map(|p| p.norm_inf()).unwrap_or(f64::INFINITY);
            if scale == 0.0 {
                0.0
            } else {
                diff / scale
            }
        };
        Ok(rel(&n1, &n2).max(rel(&d1, &d2)))
    }

    /// Coefficient comparison after normalisation: both functions are written in the frequency
    /// scale of `self`'s denominator and scaled so that the denominators are monic; then
    /// `||a - b||_inf <= atol + rtol * max(||a||_inf, ||b||_inf)` for numerator and denominator
    /// separately. Degrees must agree; no cancellation is attempted.
    pub fn allclose(&self, other: &Self, rtol: f64, atol: f64) -> Result<bool> {
        for (name, v) in [("rtol", rtol), ("atol", atol)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::InvalidValue(format!(
                    "allclose: {name} must be finite and >= 0, got {v}"
                )));
            }
        }
        if self.is_zero() && other.is_zero() {
            self.common_dt(other)?;
            return Ok(true);
        }
        let Some([n1, d1, n2, d2]) = self.normalised_pair(other)? else {
            return Ok(false);
        };
        let close = |a: &Poly, b: &Poly| {
            let diff = a.try_sub(b).map(|p| p.norm_inf()).unwrap_or(f64::INFINITY);
            diff <= atol + rtol * a.norm_inf().max(b.norm_inf())
        };
        Ok(close(&n1, &n2) && close(&d1, &d2))
    }
}

/// `p(1 + w)` as a polynomial in `w` (Taylor shift), for limits at `z = 1`.
fn shift_to_one(p: &Poly) -> Poly {
    // Repeated synthetic division by (z - 1); coefficients at or below 16 eps * sum|c| are the
    // rounding of exact zeros and are set to zero.
    let c = p.coeffs();
    let floor = 16.0 * f64::EPSILON * c.iter().map(|v| v.abs()).sum::<f64>();
    let n = c.len();
    let mut a: Vec<f64> = c.to_vec();
    let mut out = vec![0.0; n];
    for (k, o) in out.iter_mut().enumerate() {
        // Horner at 1 gives the remainder; the quotient replaces `a`.
        let m = n - k;
        for i in (0..m - 1).rev() {
            a[i] += a[i + 1];
        }
        let r = a[0];
        *o = if r.abs() <= floor { 0.0 } else { r };
        a.remove(0);
    }
    Poly::new(out).unwrap_or_else(|_| Poly::zero())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::{binomial, tf};

    #[test]
    fn construction_errors() {
        let e = TransferFunction::new(Poly::constant(1.0), Poly::zero(), None).unwrap_err();
        assert!(matches!(e, Error::InvalidValue(_)));
        for dt in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = TransferFunction::new(Poly::constant(1.0), Poly::constant(1.0), Some(dt));
            assert!(matches!(e, Err(Error::InvalidValue(_))), "dt={dt}");
        }
    }

    #[test]
    fn algebra_by_hand() {
        let g = tf(&[1.0], &[1.0, 1.0]); // 1/(s+1)
        let h = tf(&[2.0], &[3.0, 1.0]); // 2/(s+3)
        let s = g.try_add(&h).unwrap();
        assert_eq!(s.num().coeffs(), &[5.0, 3.0]); // (s+3) + 2(s+1)
        assert_eq!(s.den().coeffs(), &[3.0, 4.0, 1.0]);
        let same = g.try_add(&g).unwrap();
        assert_eq!(same.den().coeffs(), &[1.0, 1.0]); // equal denominators kept
        let p = g.try_mul(&h).unwrap();
        assert_eq!(p.num().coeffs(), &[2.0]);
        let q = g.try_div(&h).unwrap();
        assert_eq!(q.num().coeffs(), &[3.0, 1.0]);
        assert_eq!(q.den().coeffs(), &[2.0, 2.0]);
        let zero = tf(&[0.0], &[1.0]);
        assert!(matches!(g.try_div(&zero), Err(Error::ZeroDivision(_))));
        // G/(1 + G) for G = 1/(s+1): 1/(s+2)
        let cl = g.feedback(&tf(&[1.0], &[1.0]), -1.0).unwrap();
        assert_eq!(cl.num().coeffs(), &[1.0]);
        assert_eq!(cl.den().coeffs(), &[2.0, 1.0]);
        // 1 - G*H == 0: algebraic loop
        let one = tf(&[1.0], &[1.0]);
        assert!(matches!(
            one.feedback(&one, 1.0),
            Err(Error::ZeroDivision(_))
        ));
    }

    #[test]
    fn timebase_mixing_is_an_error() {
        let c = tf(&[1.0], &[1.0, 1.0]);
        let d = TransferFunction::new(
            Poly::constant(1.0),
            Poly::new(vec![-0.5, 1.0]).unwrap(),
            Some(0.1),
        )
        .unwrap();
        let d2 = TransferFunction::new(
            Poly::constant(1.0),
            Poly::new(vec![-0.5, 1.0]).unwrap(),
            Some(0.2),
        )
        .unwrap();
        assert!(matches!(c.try_mul(&d), Err(Error::Timebase(_))));
        assert!(matches!(d.try_add(&d2), Err(Error::Timebase(_))));
        assert!(d.try_add(&d).is_ok());
    }

    #[test]
    fn dcgain_limits() {
        // s/s: python-control gives nan; the limit is 1.
        assert_eq!(tf(&[0.0, 1.0], &[0.0, 1.0]).dcgain(), 1.0);
        assert_eq!(tf(&[0.0, 0.0, 3.0], &[0.0, 2.0, 1.0]).dcgain(), 0.0);
        assert_eq!(tf(&[2.0], &[0.0, -1.0]).dcgain(), f64::NEG_INFINITY);
        assert_eq!(tf(&[2.0, 1.0], &[4.0, 1.0]).dcgain(), 0.5);
        // Discrete: (z - 1)/((z - 1)(z - 0.5)) -> 1/(1 - 0.5) = 2 at z = 1
        let n = Poly::new(vec![-1.0, 1.0]).unwrap();
        let d = &n * &Poly::new(vec![-0.5, 1.0]).unwrap();
        let g = TransferFunction::new(n, d, Some(0.01)).unwrap();
        assert!((g.dcgain() - 2.0).abs() < 1e-14);
    }

    #[test]
    fn minreal_exact_powers_and_repeated_factors() {
        for &tau in &[1e-5, 1e-2, 1.0, 1e2] {
            for k in 1..=8 {
                let g = TransferFunction::new(
                    binomial(tau, k).shift_up(3),
                    binomial(tau, k + 1).shift_up(3),
                    None,
                )
                .unwrap();
                let m = g.minreal(None).unwrap();
                assert_eq!(m.num().degree(), 0, "tau={tau} k={k}");
                assert_eq!(m.den().degree(), 1);
                // 1/(tau s + 1) with monic denominator: (1/tau)/(s + 1/tau)
                let want = tf(&[1.0 / tau], &[1.0 / tau, 1.0]);
                assert!(
                    m.allclose(&want, 1e-10, 0.0).unwrap(),
                    "tau={tau} k={k}: {m:?}"
                );
            }
        }
    }

    #[test]
    fn imaginary_axis_evaluation_matches_complex_horner() {
        let g = tf(&[1.0, -2.0, 0.5, 3.0], &[2.0, 1.0, 3.0, 0.5, 0.25]);
        let om = [0.0, 0.3, 1.0, 1.5, 10.0, 1e3, -2.0];
        let fr = g.frequency_response(&om).unwrap();
        for (w, v) in om.iter().zip(&fr) {
            let s = Complex64::new(0.0, *w);
            let want = g.num().eval_complex(s) / g.den().eval_complex(s);
            assert!((v - want).norm() <= 1e-14 * want.norm(), "w={w}");
        }
    }

    #[test]
    fn no_overflow_at_huge_frequency() {
        // s^20 / (s^21 + 1): Horner overflows at w = 1e20, the limit is 1/(j w).
        let mut n = vec![0.0; 21];
        n[20] = 1.0;
        let mut d = vec![0.0; 22];
        d[0] = 1.0;
        d[21] = 1.0;
        let g = tf(&n, &d);
        let w = 1e20;
        let v = g.frequency_response(&[w]).unwrap()[0];
        let want = Complex64::new(0.0, -1.0 / w);
        assert!((v - want).norm() <= 1e-14 * want.norm(), "{v}");
        let v2 = g.eval(Complex64::new(0.0, w));
        assert!((v2 - want).norm() <= 1e-14 * want.norm(), "{v2}");
    }

    #[test]
    fn frequency_response_at_the_edges_of_the_range() {
        let g = tf(&[1.0], &[0.0, 0.0, 2.0]); // 1/(2 s^2)
        let v = g.frequency_response(&[1e-81, 1e-100, 0.0]).unwrap();
        for (got, want) in v.iter().zip([-0.5e162, -0.5e200]) {
            assert!(
                (got.re - want).abs() <= 2.0 * f64::EPSILON * want.abs(),
                "{got}"
            );
            assert_eq!(got.im, 0.0);
        }
        assert_eq!(v[2], Complex64::new(f64::NEG_INFINITY, 0.0));
        let g = tf(&[1.0], &[1.0, 1e-300]); // 1/(1e-300 s + 1) at 1e300: 1/(1 + j)
        let v = g.frequency_response(&[1e300]).unwrap()[0];
        assert!((v - Complex64::new(0.5, -0.5)).norm() <= 1e-15, "{v}");
        let g = tf(&[0.0, 1.0], &[1.0, 1.0]); // s/(s + 1) at 0: exactly 0
        assert_eq!(
            g.frequency_response(&[0.0]).unwrap()[0],
            Complex64::new(0.0, 0.0)
        );
    }

    #[test]
    fn stability_and_properness() {
        assert!(tf(&[1.0], &[1.0, 1.0]).is_stable().unwrap());
        assert!(!tf(&[1.0], &[0.0, 1.0]).is_stable().unwrap());
        assert!(!tf(&[1.0], &[-1.0, 1.0]).is_stable().unwrap());
        let g = tf(&[0.0, 0.0, 1.0], &[1.0, 1.0]);
        assert!(!g.is_proper());
        assert_eq!(g.relative_degree(), Some(-1));
        assert_eq!(tf(&[0.0], &[1.0]).relative_degree(), None);
    }

    #[test]
    fn allclose_is_scale_aware() {
        let tau = 1e-5;
        let a = TransferFunction::new(Poly::constant(1.0), binomial(tau, 6), None).unwrap();
        let b = a.scale(1.0 + 1e-13).unwrap();
        assert!(a.allclose(&b, 1e-12, 0.0).unwrap());
        // A 1e-6 relative change in the smallest coefficient (tau^6 = 1e-30) must be seen.
        let mut d = binomial(tau, 6).coeffs().to_vec();
        d[6] *= 1.0 + 1e-6;
        let c = TransferFunction::new(Poly::constant(1.0), Poly::new(d).unwrap(), None).unwrap();
        assert!(!a.allclose(&c, 1e-9, 0.0).unwrap());
    }

    /// The net power of `s` at the origin, as written: `s^2 (s + 1) / (s (s + 2))` has one,
    /// `1/s^2` minus two, the zero function none.
    #[test]
    fn zeros_at_origin_counts_exact_factors() {
        assert_eq!(
            tf(&[0.0, 0.0, 1.0, 1.0], &[0.0, 2.0, 1.0]).zeros_at_origin(),
            1
        );
        assert_eq!(tf(&[1.0], &[0.0, 0.0, 1.0]).zeros_at_origin(), -2);
        assert_eq!(tf(&[0.0], &[1.0, 1.0]).zeros_at_origin(), 0);
    }
}
