//! SISO rational transfer functions `N(s)/D(s)` (continuous) or, in discrete time, `N(z)/D(z)`
//! or `N(delta)/D(delta)` in the delta operator `delta = (z - 1)/dt`.
//!
//! Why two discrete forms: a filter sampled fast (`dt * cutoff = 1e-4`) has its poles within
//! `1e-4` of `z = 1`, and its z coefficients then hold the low-frequency behaviour only in
//! differences of nearly equal numbers: `1 - Q` loses its `(z - 1)^n_i` factor and `Q(1)`
//! misses 1 (docs/numerics.md). In `delta` the same filter has coefficients of the continuous
//! prototype's scale, `(z - 1)^k` is the exact factor `delta^k`, and the DC value is
//! `N(0)/D(0)`. Designed discrete filters are kept in `delta`; a user's z coefficients stay in
//! z, and combining the two converts the z operand to `delta` (the accurate direction).
//!
//! The algebra never cancels anything behind the user's back (as python-control); cancellation
//! is explicit in [`TransferFunction::minreal`], exact for powers of `s` and by a gcd with a stated
//! tolerance otherwise. Evaluation is overflow-free for large `|s|` and, on the imaginary axis,
//! uses the even/odd split of real polynomials so a frequency response costs real arithmetic.

use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::poly::maps::{delta_to_z, z_to_delta};
use crate::poly::{gcd_cofactors, Poly};

mod eval;

pub(crate) use eval::cdiv;
use eval::eval_ratio;
pub use eval::ImagAxis;

/// Default relative tolerance of [`TransferFunction::minreal`]'s gcd.
pub const MINREAL_TOL: f64 = 1e-8;

/// The variable a transfer function's coefficients are polynomials in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Var {
    /// Continuous time, `s`.
    S,
    /// Discrete time, the shift `z`.
    Z,
    /// Discrete time, the delta operator `delta = (z - 1)/dt`.
    Delta,
}

/// A SISO transfer function. `dt == None` is continuous time; `Some(T)` discrete with sampling
/// time `T > 0`, with coefficients in `z` or in `delta = (z - 1)/T` ([`Var`]).
#[derive(Clone, Debug, PartialEq)]
pub struct TransferFunction {
    num: Poly,
    den: Poly,
    dt: Option<f64>,
    var: Var,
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
        let dt = check_dt(dt)?;
        Ok(Self {
            num,
            den,
            dt,
            var: if dt.is_some() { Var::Z } else { Var::S },
        })
    }

    /// Builds `num(delta)/den(delta)` with `delta = (z - 1)/dt`: a discrete transfer function
    /// kept in the delta operator.
    pub fn new_delta(num: Poly, den: Poly, dt: f64) -> Result<Self> {
        let mut g = Self::new(num, den, Some(dt))?;
        g.var = Var::Delta;
        Ok(g)
    }

    /// The same kind of function (timebase and variable) with other coefficients.
    fn like(&self, num: Poly, den: Poly) -> Result<Self> {
        let mut g = Self::new(num, den, self.dt)?;
        g.var = self.var;
        Ok(g)
    }

    /// The variable of the coefficients.
    pub fn var(&self) -> Var {
        self.var
    }

    /// The same function with coefficients in `delta = (z - 1)/dt`: `z = 1 + dt delta`
    /// substituted, each coefficient an exact sum rounded once. Errors for continuous time.
    pub fn to_delta(&self) -> Result<Self> {
        match (self.var, self.dt) {
            (Var::Delta, _) => Ok(self.clone()),
            (Var::Z, Some(dt)) => {
                Self::new_delta(z_to_delta(&self.num, dt)?, z_to_delta(&self.den, dt)?, dt)
            }
            _ => Err(Error::Timebase(
                "the delta operator is for discrete-time systems; this one is continuous".into(),
            )),
        }
    }

    /// The same function with coefficients in `z`. From `delta` this is where accuracy can go:
    /// a fast-sampled filter's z coefficients cannot hold its low-frequency behaviour.
    pub fn to_z(&self) -> Result<Self> {
        match (self.var, self.dt) {
            (Var::Delta, Some(dt)) => Self::new(
                delta_to_z(&self.num, dt)?,
                delta_to_z(&self.den, dt)?,
                Some(dt),
            ),
            _ => Ok(self.clone()),
        }
    }

    /// Both operands in one variable: `delta` when either is (the accurate direction).
    fn aligned(&self, other: &Self) -> Result<(Self, Self)> {
        self.common_dt(other)?;
        if self.var == other.var {
            return Ok((self.clone(), other.clone()));
        }
        Ok((self.to_delta()?, other.to_delta()?))
    }

    /// A point `z` of the discrete plane in this function's variable.
    fn point(&self, z: Complex64) -> Complex64 {
        match (self.var, self.dt) {
            (Var::Delta, Some(dt)) => (z - 1.0) / dt,
            _ => z,
        }
    }

    /// A pole or zero in this function's variable as a point of the `s` or `z` plane.
    fn plane(&self, v: Complex64) -> Complex64 {
        match (self.var, self.dt) {
            (Var::Delta, Some(dt)) => v * dt + 1.0,
            _ => v,
        }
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
        let (a, b) = self.aligned(other)?;
        if a.den == b.den {
            return a.like(a.num.try_add(&b.num)?, a.den.clone());
        }
        let n = a.num.try_mul(&b.den)?.try_add(&b.num.try_mul(&a.den)?)?;
        a.like(n, a.den.try_mul(&b.den)?)
    }

    /// `self - other`.
    pub fn try_sub(&self, other: &Self) -> Result<Self> {
        self.try_add(&other.neg())
    }

    /// `self * other` (series connection).
    pub fn try_mul(&self, other: &Self) -> Result<Self> {
        let (a, b) = self.aligned(other)?;
        a.like(a.num.try_mul(&b.num)?, a.den.try_mul(&b.den)?)
    }

    /// `self / other`. Errors with `ZeroDivision` when `other` is the zero transfer function.
    pub fn try_div(&self, other: &Self) -> Result<Self> {
        let (a, b) = self.aligned(other)?;
        if b.is_zero() {
            return Err(Error::ZeroDivision(
                "division by the zero transfer function".into(),
            ));
        }
        a.like(a.num.try_mul(&b.den)?, a.den.try_mul(&b.num)?)
    }

    /// `-self`.
    pub fn neg(&self) -> Self {
        Self {
            num: -&self.num,
            ..self.clone()
        }
    }

    /// `1 / self`.
    pub fn inv(&self) -> Result<Self> {
        if self.is_zero() {
            return Err(Error::ZeroDivision(
                "the zero transfer function has no inverse".into(),
            ));
        }
        self.like(self.den.clone(), self.num.clone())
    }

    /// `k * self`.
    pub fn scale(&self, k: f64) -> Result<Self> {
        crate::error::check_finite("scalar", &[k])?;
        self.like(self.num.scale(k)?, self.den.clone())
    }

    /// Closed loop `G / (1 - sign G H)` of `self = G` with `other = H` in the feedback path;
    /// `sign = -1` is negative feedback. Errors when the loop is algebraically singular
    /// (`1 - sign G H == 0` identically).
    pub fn feedback(&self, other: &Self, sign: f64) -> Result<Self> {
        crate::error::check_finite("feedback sign", &[sign])?;
        let (g, h) = self.aligned(other)?;
        let num = g.num.try_mul(&h.den)?;
        let den = g
            .den
            .try_mul(&h.den)?
            .try_sub(&g.num.try_mul(&h.num)?.scale(sign)?)?;
        if den.is_zero() {
            return Err(Error::ZeroDivision(
                "the feedback loop is singular: 1 - sign*G*H is identically zero".into(),
            ));
        }
        g.like(num, den)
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
            return self.like(Poly::zero(), Poly::constant(1.0));
        }
        let (_, n, d) = gcd_cofactors(&self.num, &self.den, tol)?;
        let lead = d.leading();
        self.like(n.scale(1.0 / lead)?, d.scale(1.0 / lead)?)
    }

    /// Poles: roots of the denominator, in the `s` or `z` plane.
    pub fn poles(&self) -> Result<Vec<Complex64>> {
        Ok(self
            .den
            .roots()?
            .into_iter()
            .map(|v| self.plane(v))
            .collect())
    }

    /// Zeros: roots of the numerator (none for the zero transfer function), in the `s` or `z`
    /// plane.
    pub fn zeros(&self) -> Result<Vec<Complex64>> {
        if self.is_zero() {
            return Ok(Vec::new());
        }
        Ok(self
            .num
            .roots()?
            .into_iter()
            .map(|v| self.plane(v))
            .collect())
    }

    /// Exact zeros at the origin net of exact poles there: the power of the factor `s` (`z`)
    /// in the coefficients as stored, negative for integrators; 0 for the zero function. A
    /// delta-form function counts them on its z form, converted (rounded) for the purpose.
    pub fn zeros_at_origin(&self) -> i64 {
        if self.is_zero() {
            return 0;
        }
        if self.var == Var::Delta {
            return self.to_z().map_or(0, |g| g.zeros_at_origin());
        }
        self.num.valuation() as i64 - self.den.valuation() as i64
    }

    /// Exact zeros at DC net of exact poles there: the power of `s` (continuous) or of
    /// `delta = (z - 1)/dt` (delta form) in the coefficients as stored, negative for
    /// integrators. For z coefficients the roots at `z = 1` are counted by synthetic division
    /// as in [`Self::dcgain`]. These are the `n_i` of eq. (19) in `1 - Q`.
    pub fn zeros_at_dc(&self) -> i64 {
        if self.is_zero() {
            return 0;
        }
        match self.var {
            Var::Z => {
                shift_to_one(&self.num).valuation() as i64
                    - shift_to_one(&self.den).valuation() as i64
            }
            _ => self.num.valuation() as i64 - self.den.valuation() as i64,
        }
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
        if self.var == Var::Delta {
            // in delta a ZOH sampling zero near z = -1 sits at |delta| ~ 2/dt and has a
            // legitimately small leading coefficient: the test reads the z coefficients
            return self.to_z().ok()?.rounding_level_leading();
        }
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
        if self.var == Var::Delta {
            // judged and stripped in z (see rounding_level_leading), returned in delta
            return self.to_z()?.strip_leading(tol)?.to_delta();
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
        self.like(num, self.den.clone())
    }

    /// `deg N < deg D`.
    pub fn is_strictly_proper(&self) -> bool {
        self.is_zero() || self.num.degree() < self.den.degree()
    }

    /// Asymptotic stability: every pole in the open left half plane (continuous) or the open
    /// unit disc (discrete). A pole at `s = 0` is detected exactly from the coefficients.
    pub fn is_stable(&self) -> Result<bool> {
        if self.var != Var::Z && self.den.valuation() > 0 {
            return Ok(false);
        }
        let roots = self.den.roots()?;
        Ok(match (self.var, self.dt) {
            (Var::S, _) => roots.iter().all(|p| p.re < 0.0),
            // |1 + dt v| < 1 written without forming 1 + dt v, which rounds away a pole near z = 1
            (Var::Delta, Some(dt)) => roots.iter().all(|v| 2.0 * v.re + dt * v.norm_sqr() < 0.0),
            _ => roots.iter().all(|p| p.norm() < 1.0),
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
        let (n, d) = match self.var {
            Var::Z => (shift_to_one(&self.num), shift_to_one(&self.den)),
            _ => (self.num.clone(), self.den.clone()),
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
        eval_ratio(&self.num, &self.den, self.point(s))
    }

    /// Values at many complex points (`s` or `z`).
    pub fn eval_many(&self, s: &[Complex64]) -> Vec<Complex64> {
        if self.var == Var::Delta {
            return s.iter().map(|&z| self.eval(z)).collect();
        }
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
            Some(dt) if self.var == Var::Delta => omega
                .iter()
                .map(|&w| eval_ratio(&self.num, &self.den, delta_on_circle(w * dt, dt)))
                .collect(),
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
        let (me, other) = self.aligned(other)?;
        if me.num.degree() != other.num.degree() || me.den.degree() != other.den.degree() {
            return Ok(None);
        }
        let w = crate::poly::freq_scale(&me.den);
        let norm = |tf: &Self| -> Result<(Poly, Poly)> {
            let n = tf.num.scale_var(w)?;
            let d = tf.den.scale_var(w)?;
            let l = d.leading();
            Ok((n.scale(1.0 / l)?, d.scale(1.0 / l)?))
        };
        let (n1, d1) = norm(&me)?;
        let (n2, d2) = norm(&other)?;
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

/// `delta = (e^{j theta} - 1)/dt` on the unit circle, without the cancellation of `z - 1`:
/// `e^{j theta} - 1 = -2 sin^2(theta/2) + j sin(theta)`.
pub fn delta_on_circle(theta: f64, dt: f64) -> Complex64 {
    let h = (0.5 * theta).sin();
    Complex64::new(-2.0 * h * h, theta.sin()) / dt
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

    #[test]
    fn delta_form_is_the_same_function() {
        // (z - 0.5) / (z^2 - 1.5 z + 0.56) at dt = 0.1
        let dt = 0.1;
        let z = TransferFunction::new(
            Poly::new(vec![-0.5, 1.0]).unwrap(),
            Poly::new(vec![0.56, -1.5, 1.0]).unwrap(),
            Some(dt),
        )
        .unwrap();
        let d = z.to_delta().unwrap();
        assert_eq!(d.var(), Var::Delta);
        // delta form by hand: z = 1 + dt v -> num 0.5 + dt v, den 0.06 + 0.5 dt v + dt^2 v^2
        let want = TransferFunction::new_delta(
            Poly::new(vec![0.5, dt]).unwrap(),
            Poly::new(vec![0.06, 0.5 * dt, dt * dt]).unwrap(),
            dt,
        )
        .unwrap();
        assert!(d.coefficient_error(&want).unwrap() <= 1e-15);
        let back = d.to_z().unwrap();
        assert!(back.coefficient_error(&z).unwrap() <= 1e-15);
        let w = [0.0, 0.3, 5.0, 31.0];
        for (a, b) in d
            .frequency_response(&w)
            .unwrap()
            .iter()
            .zip(z.frequency_response(&w).unwrap())
        {
            assert!((a - b).norm() <= 1e-14 * b.norm(), "{a} {b}");
        }
        assert!((d.dcgain() - z.dcgain()).abs() <= 1e-15);
        let (pd, pz) = (d.poles().unwrap(), z.poles().unwrap());
        for p in &pz {
            assert!(
                pd.iter().any(|q| (q - p).norm() <= 1e-14),
                "{p} not in {pd:?}"
            );
        }
        assert_eq!(d.is_stable().unwrap(), z.is_stable().unwrap());
        // mixing the forms converts to delta; the timebase must still agree
        let sum = d.try_add(&z).unwrap();
        assert_eq!(sum.var(), Var::Delta);
        assert!((sum.dcgain() - 2.0 * z.dcgain()).abs() <= 1e-14);
        let other =
            TransferFunction::new_delta(Poly::constant(1.0), Poly::constant(1.0), 0.2).unwrap();
        assert!(matches!(d.try_add(&other), Err(Error::Timebase(_))));
        let cont = tf(&[1.0], &[1.0, 1.0]);
        assert!(matches!(cont.to_delta(), Err(Error::Timebase(_))));
        // the peak of the delta form equals the z form's
        let (a, b) = (crate::peak_gain(&d).unwrap(), crate::peak_gain(&z).unwrap());
        assert!((a.gain - b.gain).abs() <= 1e-13 * b.gain && (a.omega - b.omega).abs() <= 1e-9);
        // a pole at z = 1 exactly: delta = 0
        let integ =
            TransferFunction::new_delta(Poly::constant(1.0), Poly::monomial(1), dt).unwrap();
        assert!(!integ.is_stable().unwrap());
        assert!(integ.dcgain().is_infinite());
        assert_eq!(integ.zeros_at_dc(), -1);
    }
}
