//! Greatest common divisors with a stated tolerance (cancellation in `minreal`).

use super::{freq_scale, Poly};
use crate::error::{Error, Result};

/// Greatest common divisor with a stated tolerance, and the two cofactors: `(g, a/g, b/g)`.
///
/// Common powers of `s` are extracted exactly. The rest is found by the Euclidean algorithm on
/// frequency-normalised, unit-norm polynomials; a remainder whose largest coefficient is at most
/// `tol` times that of the dividend counts as zero. The candidate is then verified by dividing
/// both inputs by it (relative remainder <= `tol`); if the verification fails, no factor other
/// than the power of `s` is cancelled. `g` is monic.
pub fn gcd_cofactors(a: &Poly, b: &Poly, tol: f64) -> Result<(Poly, Poly, Poly)> {
    if a.is_zero() || b.is_zero() {
        return Err(Error::InvalidValue(
            "gcd of the zero polynomial is not defined here".into(),
        ));
    }
    // Powers of s are known factors: split them off exactly, so that cofactors keep exact
    // zeros at s = 0 and only the remainders a1, b1 (nonzero at s = 0) go through Euclid.
    let (ka, kb) = (a.valuation(), b.valuation());
    let k = ka.min(kb);
    let a1 = a.shift_down(ka)?;
    let b1 = b.shift_down(kb)?;
    let big = if a1.degree() >= b1.degree() { &a1 } else { &b1 };
    let w = freq_scale(big);
    let sa = a1.scale_var(w)?;
    let sb = b1.scale_var(w)?;
    if sa.degree() != a1.degree() || sb.degree() != b1.degree() {
        return Err(Error::Numerical(
            "gcd: the coefficients span more than the floating-point range".into(),
        ));
    }
    let g_scaled = euclid(&sa, &sb, tol)?;
    let (g, ca, cb) = match verify_factor(&sa, &sb, &g_scaled, tol)? {
        Some((ca, cb)) => (g_scaled, ca, cb),
        None => (Poly::constant(1.0), sa, sb),
    };
    // Back to s: g(x) with x = s / w; make g monic in s.
    let g_s = g.scale_var(1.0 / w)?;
    let lead = g_s.leading();
    let g_monic = g_s.scale(1.0 / lead)?;
    let ca_s = ca.scale_var(1.0 / w)?.scale(lead)?.shift_up(ka - k);
    let cb_s = cb.scale_var(1.0 / w)?.scale(lead)?.shift_up(kb - k);
    Ok((g_monic.shift_up(k), ca_s, cb_s))
}

fn euclid(a: &Poly, b: &Poly, tol: f64) -> Result<Poly> {
    let (mut x, mut y) = if a.degree() >= b.degree() {
        (a.clone(), b.clone())
    } else {
        (b.clone(), a.clone())
    };
    x = x.scale(1.0 / x.norm_inf())?;
    y = y.scale(1.0 / y.norm_inf())?;
    loop {
        if y.degree() == 0 {
            return Ok(Poly::constant(1.0));
        }
        let (_, r) = x.div_rem(&y)?;
        let rn = r.norm_inf();
        if rn <= tol * x.norm_inf() {
            return Ok(y);
        }
        x = y;
        y = r.scale(1.0 / rn)?;
    }
}

/// Cofactors `(a/g, b/g)` if `g` divides both to the tolerance, else `None`.
fn verify_factor(a: &Poly, b: &Poly, g: &Poly, tol: f64) -> Result<Option<(Poly, Poly)>> {
    if g.degree() == 0 {
        return Ok(Some((a.scale(1.0 / g.c[0])?, b.scale(1.0 / g.c[0])?)));
    }
    let (qa, ra) = a.div_rem(g)?;
    let (qb, rb) = b.div_rem(g)?;
    let ok = ra.norm_inf() <= tol * a.norm_inf() && rb.norm_inf() <= tol * b.norm_inf();
    Ok(ok.then_some((qa, qb)))
}
