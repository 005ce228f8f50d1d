//! The prototypes' poles and the polynomials built from them: given poles checked, Butterworth
//! poles placed exactly, computed roots paired into exact conjugates.

use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::poly::Poly;

/// `poles` when there are `n` of them, all in the open left half plane: otherwise a
/// `Dimension` error saying `count` (what `n` is), or an `Unstable` one naming the first pole
/// (`what`) outside.
pub(crate) fn stable_poles(
    poles: &[Complex64],
    n: usize,
    count: &str,
    what: &str,
) -> Result<Vec<Complex64>> {
    if poles.len() != n {
        return Err(Error::Dimension(format!("{count}, got {}", poles.len())));
    }
    if let Some(bad) = poles.iter().find(|z| z.re.is_nan() || z.re >= 0.0) {
        return Err(Error::Unstable(format!(
            "{what} must be in the open left half plane, got {bad}"
        )));
    }
    Ok(poles.to_vec())
}

/// Butterworth poles of radius `w`, order `n`, exactly conjugate-paired.
pub(crate) fn butterworth_poles(n: usize, w: f64) -> Vec<Complex64> {
    let mut out = Vec::with_capacity(n);
    for k in 0..n / 2 {
        let theta = std::f64::consts::PI * (2 * k + 1) as f64 / (2 * n) as f64;
        let z = Complex64::new(-w * theta.sin(), w * theta.cos());
        out.push(z);
        out.push(z.conj());
    }
    if n % 2 == 1 {
        out.push(Complex64::new(-w, 0.0));
    }
    out
}

/// `prod (1 - s / p_i)`: the prototype polynomial with constant term 1.
pub(super) fn unit_dc_poly(poles: &[Complex64]) -> Result<Poly> {
    let monic = Poly::from_roots(poles)?;
    let c0 = monic.coeffs()[0];
    monic.scale(1.0 / c0)
}

/// Pairs approximately conjugate roots exactly (averaging), so that a real polynomial can be
/// built from computed roots.
pub(crate) fn conjugate_closed(roots: &[Complex64], tol: f64) -> Result<Vec<Complex64>> {
    let mut out = Vec::with_capacity(roots.len());
    let mut used = vec![false; roots.len()];
    for i in 0..roots.len() {
        if used[i] {
            continue;
        }
        used[i] = true;
        let z = roots[i];
        if z.im.abs() <= tol * z.norm().max(1e-300) {
            out.push(Complex64::new(z.re, 0.0));
            continue;
        }
        let partner = (0..roots.len())
            .filter(|&j| !used[j])
            .min_by(|&a, &b| {
                (roots[a] - z.conj())
                    .norm()
                    .total_cmp(&(roots[b] - z.conj()).norm())
            })
            .ok_or_else(|| {
                Error::InvalidValue(format!("complex zero {z} has no conjugate partner"))
            })?;
        used[partner] = true;
        let m = (z + roots[partner].conj()) / 2.0;
        out.push(m);
        out.push(m.conj());
    }
    Ok(out)
}
