//! Observer gain placement `det(sI - A + L C) = target` (eqs. 50-51), verified.

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::poly::Poly;

use super::{
    balanced_with_scaling, char_poly_time_scale, check_matrix, hessenberg_char_poly, obsv, square,
};

/// How far `det(sI - M)` is from `target` (monic, degree n): the largest mismatch of the two
/// at `2 n + 2` points on the circle `|s| = w` (`w` the target's frequency scale), relative to
/// the largest `|target|` there. Determinants by complex LU of the exactly balanced matrix, so
/// the check does not depend on a polynomial computed from `M` (the quantity being verified).
pub fn char_poly_mismatch(m: &DMatrix<f64>, target: &Poly) -> Result<f64> {
    let n = m.nrows();
    let (mb, sigma, _) = balanced_with_scaling(m);
    let mb = mb * sigma;
    let w = crate::poly::freq_scale(target);
    let mc = mb.map(|v| Complex64::new(v, 0.0));
    let pts = 2 * n + 2;
    let (mut worst, mut scale) = (0.0f64, 0.0f64);
    for k in 0..pts {
        let theta = std::f64::consts::PI * (k as f64 + 0.5) / pts as f64; // upper half circle
        let s = Complex64::from_polar(w, theta);
        let det = (DMatrix::<Complex64>::identity(n, n) * s - &mc)
            .lu()
            .determinant();
        let t = target.eval_complex(s);
        worst = worst.max((det - t).norm());
        scale = scale.max(t.norm());
    }
    let e = worst / scale;
    if e.is_finite() {
        Ok(e)
    } else {
        Err(Error::Numerical(
            "verification: a determinant overflowed".into(),
        ))
    }
}

/// Observer gain `L` (n x 1) such that `det(sI - A + L C)` equals `target` (degree `n`, made
/// monic), for one output.
///
/// In observer canonical form (eqs. 36, 38) `det(sI - A + L C) = det(sI - A) + sum_i l_i s^(i-1)`
/// is linear in `L`, so `L` is the coefficient difference, exactly (this is eq. 51's structure).
/// Any other observable pair is brought to that form by the similarity built from the
/// observability matrices, in time-scaled coordinates (`s = w0 s'`). The result is verified by
/// recomputing `det(sI - A + L C)`; a relative coefficient mismatch above `1e-8` is an error.
pub fn place_observer(a: &DMatrix<f64>, c: &DMatrix<f64>, target: &Poly) -> Result<DVector<f64>> {
    let n = square("A", a)?;
    if c.nrows() != 1 || c.ncols() != n {
        return Err(Error::Dimension(format!(
            "C must be 1x{n} (one output), got {}x{}",
            c.nrows(),
            c.ncols()
        )));
    }
    check_matrix("A", a)?;
    check_matrix("C", c)?;
    if target.degree() != n {
        return Err(Error::Dimension(format!(
            "the target characteristic polynomial must have degree {n} (the number of states), got degree {}",
            target.degree()
        )));
    }
    let target = &target.scale(1.0 / target.leading())?;
    if n == 0 {
        return Ok(DVector::zeros(0));
    }
    let observer_form = (0..n)
        .all(|i| (0..n - 1).all(|j| a[(i, j)] == if i == j + 1 { 1.0 } else { 0.0 }))
        && (0..n - 1).all(|j| c[(0, j)] == 0.0)
        && c[(0, n - 1)] != 0.0;
    let l = if observer_form {
        // det(sI - A + L C) = s^n + sum_k (a_k + c_n l_{k+1}) s^k
        let cn = c[(0, n - 1)];
        DVector::from_iterator(n, (0..n).map(|k| (target.coeffs()[k] + a[(k, n - 1)]) / cn))
    } else {
        general_observer_gain(a, c, target)?
    };
    // Verification by recomputation, not by eigenvalues.
    let err = char_poly_mismatch(&(a - &l * c), target)?;
    if err.is_nan() || err > 1e-8 {
        return Err(Error::Numerical(format!(
            "observer placement failed verification: det(sI - A + L C) differs from the target by {err:.2e} (relative, normalised); the pair is badly conditioned"
        )));
    }
    Ok(l)
}

fn general_observer_gain(
    a: &DMatrix<f64>,
    c: &DMatrix<f64>,
    target: &Poly,
) -> Result<DVector<f64>> {
    let n = a.nrows();
    // No eigenvalues here: the placement is linear algebra on polynomial coefficients.
    let w0 = char_poly_time_scale(a)?;
    let a_s = a / w0;
    let o = obsv(&a_s, c);
    if o.iter().any(|v| !v.is_finite()) {
        return Err(Error::Numerical(
            "observer placement: the observability matrix overflowed (A spans too many decades)"
                .into(),
        ));
    }
    // Rows C A'^k scaled to unit norm (a left diagonal scaling: same rank), so the rank test
    // does not mistake the spread of |A'^k| for rank loss. Bounded iteration: a failed SVD is
    // an error, never a hang.
    let mut o_rows = o.clone();
    for mut row in o_rows.row_iter_mut() {
        let nrm = row.norm();
        if nrm > 0.0 {
            row /= nrm;
        }
    }
    let sv = nalgebra::linalg::SVD::try_new(o_rows, false, false, f64::EPSILON, 200 * n.max(5))
        .ok_or_else(|| {
            Error::Numerical(
                "observer placement: the SVD of the observability matrix did not converge".into(),
            )
        })?
        .singular_values;
    let (smax, smin) = (sv.max(), sv.min());
    if smin.is_nan() || smin <= 1e-12 * smax {
        return Err(Error::Observability(format!(
            "the pair (A, C) is not observable: the observability matrix has rank < {n} \
             (smallest singular value {smin:.2e} of {smax:.2e}, time-scaled)"
        )));
    }
    // Observer canonical form (A_o, C_o) with the same characteristic polynomial; O_o its
    // observability matrix. T = O^-1 O_o maps observer-form coordinates to ours: x = T z.
    let p = hessenberg_char_poly(&a_s)?;
    let mut ao = DMatrix::zeros(n, n);
    for i in 1..n {
        ao[(i, i - 1)] = 1.0;
    }
    for i in 0..n {
        ao[(i, n - 1)] = -p.coeffs()[i];
    }
    let mut co = DMatrix::zeros(1, n);
    co[(0, n - 1)] = 1.0;
    let oo = obsv(&ao, &co);
    let t = o
        .lu()
        .solve(&oo)
        .ok_or_else(|| Error::Observability("the observability matrix is singular".into()))?;
    // Target in s' = s / w0.
    let tgt = target.scale_var(w0)?;
    let lead = tgt.leading();
    let tgt = tgt.scale(1.0 / lead)?;
    let lo = DVector::from_iterator(n, (0..n).map(|k| tgt.coeffs()[k] - p.coeffs()[k]));
    // A' - T L_o C_o T^-1 = T (A_o - L_o C_o) T^-1 and C_o T^-1 = C, so L' = T L_o.
    Ok((&t * lo) * w0)
}
