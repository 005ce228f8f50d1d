//! `ss -> tf` of a SISO realisation of `n` states, of order `n` (module docs of [`super`]):
//! the characteristic polynomial by the Hessenberg recurrence, the numerator by the matrix
//! determinant lemma, both in time-scaled coordinates; canonical forms read back exactly.

use nalgebra::DMatrix;

use crate::error::{Error, Result};
use crate::poly::Poly;
use crate::tf::TransferFunction;

use super::{balanced, time_scale, StateSpace};

impl StateSpace {
    /// The transfer function of a SISO system, of order `n` (no states are lost; call
    /// `minreal` to cancel). Exact for the two canonical forms of [`super::tf_to_ss`].
    pub fn to_tf(&self) -> Result<TransferFunction> {
        self.require_siso("to_tf")?;
        let n = self.n_states();
        let d0 = self.d[(0, 0)];
        if n == 0 {
            return TransferFunction::new(Poly::constant(d0), Poly::constant(1.0), self.dt);
        }
        if let Some((num, den)) = self.read_canonical() {
            let num = num.try_add(&den.scale(d0)?)?;
            return TransferFunction::new(num, den, self.dt);
        }
        let w0 = time_scale(&self.a)?;
        let a = &self.a / w0;
        let b = &self.b / w0;
        let den_s = hessenberg_char_poly(&a)?;
        let bc = &b * &self.c;
        // det(s'I - A' + t B'C) = det(s'I - A') (1 + t C (s'I - A')^-1 B') is affine in t
        // (a rank-one update), so N = (det(.. + t B'C) - det(..)) / t for any t; t of the size
        // |A'| / |B'C| avoids the cancellation a small B (a ZOH Gamma) would cause.
        let t = match bc.amax() {
            x if x > 0.0 => crate::poly::ldexp(1.0, (a.amax().max(1.0) / x).log2().round() as i64),
            _ => 1.0,
        };
        let closed = hessenberg_char_poly(&(&a - &bc * t))?;
        let strict = closed.try_sub(&den_s)?.scale(1.0 / t)?;
        // The top r - 1 numerator coefficients are Markov parameters that vanish: make them
        // exact zeros, so the relative degree (and the zero count) is right, not rounding.
        let (ab, bb, cb) = self.balanced_matrices();
        let r = Self::markov_relative_degree(&(&ab / w0), &bb, &cb).unwrap_or(n + 1);
        let mut c = strict.coeffs().to_vec();
        c.resize(n, 0.0);
        for v in c.iter_mut().skip(n + 1 - r.min(n + 1)) {
            *v = 0.0;
        }
        let num_s = Poly::new(c)?.try_add(&den_s.scale(d0)?)?;
        TransferFunction::new(unscale(&num_s, w0, n)?, unscale(&den_s, w0, n)?, self.dt)
    }

    /// Reads `(num, den)` (strictly proper part) off an exact observer or controller canonical
    /// form, or `None` when the matrices are not in one.
    fn read_canonical(&self) -> Option<(Poly, Poly)> {
        let n = self.n_states();
        let a = &self.a;
        let observer = (0..n)
            .all(|i| (0..n - 1).all(|j| a[(i, j)] == if i == j + 1 { 1.0 } else { 0.0 }))
            && (0..n - 1).all(|j| self.c[(0, j)] == 0.0);
        if observer {
            let mut den: Vec<f64> = (0..n).map(|i| -a[(i, n - 1)]).collect();
            den.push(1.0);
            let cn = self.c[(0, n - 1)];
            let num: Vec<f64> = (0..n).map(|i| cn * self.b[(i, 0)]).collect();
            return Some((Poly::new(num).ok()?, Poly::new(den).ok()?));
        }
        let controller = (0..n - 1)
            .all(|i| (0..n).all(|j| a[(i, j)] == if j == i + 1 { 1.0 } else { 0.0 }))
            && (0..n - 1).all(|i| self.b[(i, 0)] == 0.0);
        if controller {
            let mut den: Vec<f64> = (0..n).map(|j| -a[(n - 1, j)]).collect();
            den.push(1.0);
            let bn = self.b[(n - 1, 0)];
            let num: Vec<f64> = (0..n).map(|j| bn * self.c[(0, j)]).collect();
            return Some((Poly::new(num).ok()?, Poly::new(den).ok()?));
        }
        None
    }
}

/// `w0^n p(s / w0)`: undoes the time scaling `s = w0 s'` of a polynomial of an `n`-state
/// realisation (numerator and denominator share the factor `w0^n`, so their ratio is exact).
pub(crate) fn unscale(p: &Poly, w0: f64, n: usize) -> Result<Poly> {
    // w0^(n-k) as mantissa power times an exact power of two: no intermediate overflow.
    let (m, e) = crate::poly::frexp(w0);
    let c: Vec<f64> = p
        .coeffs()
        .iter()
        .enumerate()
        .map(|(k, v)| {
            let j = n as i32 - k as i32;
            crate::poly::ldexp(v * m.powi(j), e * j as i64)
        })
        .collect();
    Poly::new(c).map_err(|_| {
        Error::Numerical("ss -> tf: a coefficient overflowed while undoing the time scaling".into())
    })
}

/// `det(sI - A)` by the exact recurrence for upper Hessenberg determinants, after exact
/// balancing and scaling; a non-Hessenberg matrix is reduced by orthogonal similarity first.
pub(crate) fn hessenberg_char_poly(a: &DMatrix<f64>) -> Result<Poly> {
    let n = a.nrows();
    if a.iter().any(|v| !v.is_finite()) {
        return Err(Error::Numerical(
            "characteristic polynomial: the (scaled) matrix is not finite; A spans too many decades"
                .into(),
        ));
    }
    let (m, sigma) = balanced(a);
    let is_hess = (0..n).all(|i| (0..i.saturating_sub(1)).all(|j| m[(i, j)] == 0.0));
    let h = if is_hess {
        m
    } else {
        nalgebra::linalg::Hessenberg::new(m).h()
    };
    let mut p: Vec<Poly> = Vec::with_capacity(n + 1);
    p.push(Poly::constant(1.0));
    let s = Poly::monomial(1);
    for k in 1..=n {
        let mut pk = s
            .try_sub(&Poly::constant(h[(k - 1, k - 1)]))?
            .try_mul(&p[k - 1])?;
        let mut prod = 1.0;
        for i in (1..k).rev() {
            prod *= h[(i, i - 1)];
            if prod == 0.0 {
                break;
            }
            let hik = h[(i - 1, k - 1)];
            if hik != 0.0 {
                pk = pk.try_sub(&p[i - 1].scale(prod * hik)?)?;
            }
        }
        p.push(pk);
    }
    let p = p.pop().unwrap_or_else(|| Poly::constant(1.0));
    unscale(&p, sigma, n)
}
