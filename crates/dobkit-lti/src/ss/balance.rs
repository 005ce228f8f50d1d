//! Exact (power-of-two) balancing and the time scale of a state matrix: what keeps badly
//! scaled DOB realisations accurate (docs/numerics.md).

use nalgebra::{DMatrix, DVector};

use crate::error::Result;

use super::{eigenvalues, hessenberg_char_poly, StateSpace};

/// Time scale `w0` of `A`: the geometric mean of its nonzero eigenvalue magnitudes (1 if none).
/// Where the eigenvalue iteration fails (shifted QR on a nilpotent or defective `A`, such as
/// the UIDO's integrator chains), the same quantity is read off the characteristic polynomial.
pub(crate) fn time_scale(a: &DMatrix<f64>) -> Result<f64> {
    let Ok(ev) = eigenvalues(a) else {
        return char_poly_time_scale(a);
    };
    let logs: Vec<f64> = ev
        .iter()
        .map(|z| z.norm())
        .filter(|&m| m > 0.0)
        .map(f64::ln)
        .collect();
    if logs.is_empty() {
        // Nilpotent A: scale by its norm instead, if any.
        let nrm = a.amax();
        return Ok(if nrm > 0.0 { nrm } else { 1.0 });
    }
    let w = (logs.iter().sum::<f64>() / logs.len() as f64).exp();
    Ok(if w.is_finite() && w > 0.0 { w } else { 1.0 })
}

/// [`time_scale`] without an eigenvalue iteration: the geometric mean of the nonzero root
/// magnitudes of the characteristic polynomial of the exactly balanced and scaled matrix (a
/// nilpotent `A` is scaled by its largest entry, 1 if zero).
pub(crate) fn char_poly_time_scale(a: &DMatrix<f64>) -> Result<f64> {
    let (m, sigma) = balanced(a);
    let p = hessenberg_char_poly(&m)?;
    if p.valuation() == p.degree() {
        let nrm = a.amax();
        return Ok(if nrm > 0.0 && nrm.is_finite() {
            nrm
        } else {
            1.0
        });
    }
    let w = crate::poly::freq_scale(&p) * sigma;
    Ok(if w.is_finite() && w > 0.0 { w } else { 1.0 })
}

/// `A / sigma` balanced by an exact diagonal similarity (powers of two, Parlett-Reinsch), with
/// `sigma` a power of two, 1 unless the entries are so large (small) that the balancing's
/// squared norms would overflow (underflow). Eigenvalues of `A` are `sigma` times those of the
/// result.
pub(crate) fn balanced(a: &DMatrix<f64>) -> (DMatrix<f64>, f64) {
    let (m, sigma, _) = balanced_with_scaling(a);
    (m, sigma)
}

/// As [`balanced`], also returning `d` with `result = D^-1 (A / sigma) D`, `D = diag(d)`.
pub(crate) fn balanced_with_scaling(a: &DMatrix<f64>) -> (DMatrix<f64>, f64, DVector<f64>) {
    // Scale only when the balancing's squared norms could overflow or underflow: an
    // unnecessary scaling would push the low-order coefficients of the characteristic
    // polynomial (sigma^-n times their size) out of range.
    let amax = a.amax();
    let sigma = if amax > 1e100 || (amax > 0.0 && amax < 1e-100) {
        crate::poly::ldexp(1.0, amax.log2().ceil() as i64)
    } else {
        1.0
    };
    let mut m = a / sigma;
    if m.iter().any(|v| !v.is_finite()) {
        // Balancing loops forever on inf/NaN; callers check finiteness and report it.
        return (m, sigma, DVector::from_element(a.nrows(), 1.0));
    }
    let d = nalgebra::linalg::balancing::balance_parlett_reinsch(&mut m);
    (m, sigma, d)
}

impl StateSpace {
    /// `(D^-1 A D, D^-1 B, C D)` for the power-of-two balancing `D` of `A`: the same system,
    /// exactly (no rounding), in better-scaled coordinates for LU solves.
    pub fn balanced_matrices(&self) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let (m, sigma, d) = balanced_with_scaling(&self.a);
        let a = m * sigma;
        let b = DMatrix::from_fn(self.b.nrows(), self.b.ncols(), |i, j| self.b[(i, j)] / d[i]);
        let c = DMatrix::from_fn(self.c.nrows(), self.c.ncols(), |i, j| self.c[(i, j)] * d[j]);
        (a, b, c)
    }
}
