//! State space `x' = A x + B u`, `y = C x + D u` (or `x[k+1] = ...` with a sampling time),
//! canonical forms, exact `ss <-> tf` for SISO systems, observability and observer placement.
//!
//! docs/numerics.md: python-control/slycot lose states and invent zeros in `ss -> tf` for badly
//! scaled systems. Here a realisation with `n` states always gives a transfer function of
//! order `n`: the characteristic polynomial comes from an upper Hessenberg form by the exact
//! recurrence for Hessenberg determinants, the numerator from the matrix determinant lemma
//! `C (sI - A)^-1 B = det(sI - A + B C) / det(sI - A) - 1`, both in time-scaled coordinates
//! (`s = w0 s'`). The observer and controller canonical forms that [`tf_to_ss`] produces are
//! read back exactly.

mod balance;
mod place;
mod realise;
mod to_tf;

pub(crate) use balance::{balanced, balanced_with_scaling, char_poly_time_scale, time_scale};
pub use place::char_poly_mismatch;
pub use place::place_observer;
pub use realise::{row_observer_ss, tf_to_ss};
pub(crate) use to_tf::{hessenberg_char_poly, unscale};

use nalgebra::DMatrix;
use num_complex::Complex64;

use crate::error::{check_finite, Error, Result};
use crate::poly::Poly;
use crate::tf::cdiv;

/// A state-space system; `dt == None` is continuous time.
#[derive(Clone, Debug, PartialEq)]
pub struct StateSpace {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
    dt: Option<f64>,
}

/// Canonical forms of [`tf_to_ss`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Form {
    /// Eqs. (34)-(38) of the paper: ones on the subdiagonal, `-a` in the last column,
    /// `B` = numerator coefficients, `C = [0 ... 0 1]`.
    Observer,
    /// The dual: ones on the superdiagonal, `-a` in the last row, `B = [0 ... 0 1]^T`,
    /// `C` = numerator coefficients.
    Controller,
}

/// The size of a square matrix; a `Dimension` error naming it otherwise.
pub(crate) fn square(name: &str, m: &DMatrix<f64>) -> Result<usize> {
    if m.ncols() != m.nrows() {
        return Err(Error::Dimension(format!(
            "{name} must be square, got {}x{}",
            m.nrows(),
            m.ncols()
        )));
    }
    Ok(m.nrows())
}

pub(crate) fn check_matrix(name: &str, m: &DMatrix<f64>) -> Result<()> {
    if let Some(i) = m.iter().position(|v| !v.is_finite()) {
        let (r, c) = (i % m.nrows(), i / m.nrows());
        return Err(Error::InvalidValue(format!(
            "{name} must be finite, got {} at ({r}, {c})",
            m[(r, c)]
        )));
    }
    Ok(())
}

impl StateSpace {
    /// Builds and validates a system: `A` square `n x n`, `B` `n x m`, `C` `p x n`, `D` `p x m`,
    /// finite entries, `dt` finite and positive when given.
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
        dt: Option<f64>,
    ) -> Result<Self> {
        let n = square("A", &a)?;
        if b.nrows() != n {
            return Err(Error::Dimension(format!(
                "B must have {n} rows (the number of states), got {}x{}",
                b.nrows(),
                b.ncols()
            )));
        }
        if c.ncols() != n {
            return Err(Error::Dimension(format!(
                "C must have {n} columns (the number of states), got {}x{}",
                c.nrows(),
                c.ncols()
            )));
        }
        if d.nrows() != c.nrows() || d.ncols() != b.ncols() {
            return Err(Error::Dimension(format!(
                "D must be {}x{} (outputs x inputs), got {}x{}",
                c.nrows(),
                b.ncols(),
                d.nrows(),
                d.ncols()
            )));
        }
        if b.ncols() == 0 || c.nrows() == 0 {
            return Err(Error::Dimension(
                "a system needs at least one input and one output".into(),
            ));
        }
        for (name, m) in [("A", &a), ("B", &b), ("C", &c), ("D", &d)] {
            check_matrix(name, m)?;
        }
        if let Some(t) = dt {
            if !(t.is_finite() && t > 0.0) {
                return Err(Error::InvalidValue(format!(
                    "sampling time dt must be finite and > 0 (or None for continuous time), got {t}"
                )));
            }
        }
        Ok(Self { a, b, c, d, dt })
    }

    /// `A`.
    pub fn a(&self) -> &DMatrix<f64> {
        &self.a
    }
    /// `B`.
    pub fn b(&self) -> &DMatrix<f64> {
        &self.b
    }
    /// `C`.
    pub fn c(&self) -> &DMatrix<f64> {
        &self.c
    }
    /// `D`.
    pub fn d(&self) -> &DMatrix<f64> {
        &self.d
    }
    /// Sampling time, `None` for continuous time.
    pub fn dt(&self) -> Option<f64> {
        self.dt
    }
    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.a.nrows()
    }
    /// True for one input and one output.
    pub fn is_siso(&self) -> bool {
        self.b.ncols() == 1 && self.c.nrows() == 1
    }

    fn require_siso(&self, what: &str) -> Result<()> {
        if self.is_siso() {
            Ok(())
        } else {
            Err(Error::Dimension(format!(
                "{what}: SISO only, got {} outputs and {} inputs",
                self.c.nrows(),
                self.b.ncols()
            )))
        }
    }

    /// Eigenvalues of `A`.
    pub fn poles(&self) -> Result<Vec<Complex64>> {
        eigenvalues(&self.a)
    }

    /// `det(sI - A)`, monic of degree `n`.
    pub fn char_poly(&self) -> Result<Poly> {
        let w0 = time_scale(&self.a)?;
        let p = hessenberg_char_poly(&(&self.a / w0))?;
        unscale(&p, w0, self.n_states())
    }

    /// Zeros of a SISO system: roots of the numerator of [`StateSpace::to_tf`].
    pub fn zeros(&self) -> Result<Vec<Complex64>> {
        self.to_tf()?.zeros()
    }

    /// Relative degree `r` of a SISO system with `D = 0` (`C A^k B = 0` for `k < r - 1`), from
    /// the Markov parameters in balanced, time-scaled coordinates `(A', B, C)`; `None` when all
    /// of the first `n` vanish (the zero transfer function). A Markov parameter counts as zero
    /// when it is below `1e-12` times the sum of the magnitudes of the terms it is made of,
    /// `sum_i |c_i| |(A'^k B)_i|`: the rounding level of that dot product, independent of how
    /// large the other Markov parameters are.
    pub(crate) fn markov_relative_degree(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        c: &DMatrix<f64>,
    ) -> Option<usize> {
        let n = a.nrows();
        let mut akb = b.clone();
        for k in 0..n {
            let (mut dot, mut mag) = (0.0, 0.0);
            for i in 0..n {
                dot += c[(0, i)] * akb[(i, 0)];
                mag += (c[(0, i)] * akb[(i, 0)]).abs();
            }
            if dot.abs() > 1e-12 * mag {
                return Some(k + 1);
            }
            akb = a * akb;
        }
        None
    }

    /// Invariant zeros of a SISO system from its zero dynamics, without any polynomial: the
    /// independent cross-check of [`StateSpace::zeros`].
    ///
    /// With `D != 0` they are the eigenvalues of `A - B D^-1 C`. With `D = 0` and relative
    /// degree `r` (`C A^k B = 0` for `k < r - 1`), the output stays zero on
    /// `ker [C; C A; ...; C A^(r-1)]` under the input that cancels `C A^(r-1)` — the projector
    /// `P = I - B (C A^(r-1) B)^-1 C A^(r-1)` — and the zeros are the eigenvalues of
    /// `V^T P A V` for an orthonormal basis `V` of that kernel (dimension `n - r`). This is the
    /// Rosenbrock pencil's finite spectrum reduced to a standard eigenproblem (nalgebra has no
    /// QZ); it runs in time-scaled coordinates. Uncontrollable or unobservable modes are zeros
    /// of the pencil too and appear here, while the transfer-function numerator may lose them.
    pub fn invariant_zeros(&self) -> Result<Vec<Complex64>> {
        self.require_siso("invariant_zeros")?;
        let n = self.n_states();
        if n == 0 {
            return Ok(Vec::new());
        }
        let w0 = time_scale(&self.a)?;
        let (ab, bb, cb) = self.balanced_matrices();
        let a = &ab / w0;
        let d0 = self.d[(0, 0)];
        if d0 != 0.0 {
            let z = &a - &bb * (&cb / d0) / w0;
            return Ok(eigenvalues(&z)?.into_iter().map(|v| v * w0).collect());
        }
        let Some(r) = Self::markov_relative_degree(&a, &bb, &cb) else {
            return Err(Error::Numerical(
                "invariant_zeros: C A^k B = 0 for all k < n: the transfer function is zero".into(),
            ));
        };
        if r == n {
            return Ok(Vec::new());
        }
        let mut rows = DMatrix::zeros(r, n);
        let mut cak = cb.clone();
        for k in 0..r {
            rows.row_mut(k).copy_from(&cak.row(0));
            if k + 1 < r {
                cak = &cak * &a;
            }
        }
        // cak = C A^(r-1) now; the projector along B onto the kernel.
        let gain = (&cak * &bb)[(0, 0)];
        let p = DMatrix::<f64>::identity(n, n) - &bb * &cak / gain;
        // Orthonormal basis of ker(rows): the last n - r right singular vectors.
        let svd = nalgebra::linalg::SVD::try_new(rows, false, true, f64::EPSILON, 200 * n.max(5))
            .ok_or_else(|| {
            Error::Numerical("invariant_zeros: the SVD did not converge".into())
        })?;
        let vt = svd
            .v_t
            .ok_or_else(|| Error::Numerical("invariant_zeros: no right singular vectors".into()))?;
        // nalgebra's thin SVD of an r x n matrix gives r rows of V^T; complete the basis by
        // projecting the identity onto the orthogonal complement.
        let vr = vt.transpose(); // n x r, orthonormal columns spanning the row space
        let comp = DMatrix::<f64>::identity(n, n) - &vr * vr.transpose();
        let qr = comp.col_piv_qr();
        let q = qr.q();
        let v = q.columns(0, n - r).into_owned();
        let az = v.transpose() * p * &a * &v;
        Ok(eigenvalues(&az)?.into_iter().map(|z| z * w0).collect())
    }

    /// DC gain of a SISO system: `D - C A^-1 B` (continuous), `D + C (I - A)^-1 B` (discrete),
    /// by an LU solve on the realisation (no z-polynomial). A pole at DC gives the limit of
    /// the transfer function (`+-inf` or the cancelled value).
    pub fn dcgain(&self) -> Result<f64> {
        self.require_siso("dcgain")?;
        let n = self.n_states();
        let d0 = self.d[(0, 0)];
        if n == 0 {
            return Ok(d0);
        }
        let (ab, bb, cb) = self.balanced_matrices();
        let (m, sign) = match self.dt {
            None => (ab, -1.0),
            Some(_) => (DMatrix::identity(n, n) - &ab, 1.0),
        };
        match m.lu().solve(&bb) {
            Some(x) if x.iter().all(|v| v.is_finite()) => Ok(d0 + sign * (&cb * x)[(0, 0)]),
            _ => Ok(self.to_tf()?.dcgain()),
        }
    }

    /// Observability matrix `[C; C A; ...; C A^(n-1)]`.
    pub fn obsv(&self) -> DMatrix<f64> {
        obsv(&self.a, &self.c)
    }

    /// Controllability matrix `[B, A B, ..., A^(n-1) B]`.
    pub fn ctrb(&self) -> DMatrix<f64> {
        let n = self.n_states();
        let m = self.b.ncols();
        let mut out = DMatrix::zeros(n, n * m);
        let mut blk = self.b.clone();
        for k in 0..n {
            out.view_mut((0, k * m), (n, m)).copy_from(&blk);
            blk = &self.a * blk;
        }
        out
    }

    /// The same system in coordinates `x = T z`: `(T^-1 A T, T^-1 B, C T, D)`.
    pub fn similarity(&self, t: &DMatrix<f64>) -> Result<Self> {
        let n = self.n_states();
        if t.nrows() != n || t.ncols() != n {
            return Err(Error::Dimension(format!(
                "T must be {n}x{n}, got {}x{}",
                t.nrows(),
                t.ncols()
            )));
        }
        check_matrix("T", t)?;
        let lu = t.clone().lu();
        let a = lu
            .solve(&(&self.a * t))
            .ok_or_else(|| Error::Numerical("T is singular".into()))?;
        let b = lu
            .solve(&self.b)
            .ok_or_else(|| Error::Numerical("T is singular".into()))?;
        Self::new(a, b, &self.c * t, self.d.clone(), self.dt)
    }

    /// Frequency response of a SISO system, `C (jw I - A)^-1 B + D` by a complex LU solve per
    /// frequency (discrete: at `z = e^{jw dt}`).
    pub fn frequency_response(&self, omega: &[f64]) -> Result<Vec<Complex64>> {
        self.require_siso("frequency_response")?;
        check_finite("omega", omega)?;
        let n = self.n_states();
        let (ab, bb, cb) = self.balanced_matrices();
        let ac = ab.map(|v| Complex64::new(v, 0.0));
        let bc = bb.map(|v| Complex64::new(v, 0.0));
        let cc = cb.map(|v| Complex64::new(v, 0.0));
        let d = Complex64::new(self.d[(0, 0)], 0.0);
        omega
            .iter()
            .map(|&w| {
                let s = match self.dt {
                    None => Complex64::new(0.0, w),
                    Some(dt) => Complex64::from_polar(1.0, w * dt),
                };
                if n == 0 {
                    return Ok(d);
                }
                let m = DMatrix::<Complex64>::identity(n, n) * s - &ac;
                let x =
                    solve_complex(m, bc.column(0).iter().copied().collect()).ok_or_else(|| {
                        Error::Numerical(format!("sI - A is singular at omega = {w}: a pole"))
                    })?;
                let y = cc
                    .row(0)
                    .iter()
                    .zip(&x)
                    .map(|(c, v)| c * v)
                    .sum::<Complex64>()
                    + d;
                if !(y.re.is_finite() && y.im.is_finite()) {
                    return Err(Error::Numerical(format!(
                        "frequency response at omega = {w:e}: C (sI - A)^-1 B overflows \
                         (a pole at or near this frequency)"
                    )));
                }
                Ok(y)
            })
            .collect()
    }
}

/// Solves `M x = b` by Gaussian elimination with partial pivoting, dividing with Smith's
/// algorithm: nalgebra's complex LU divides through `|pivot|^2`, which underflows for pivots
/// below 1e-154 (`sI - A` of a double integrator at `w = 1e-100`) and returns NaN. `None`
/// when a pivot is exactly zero.
pub(crate) fn solve_complex(
    mut m: DMatrix<Complex64>,
    mut b: Vec<Complex64>,
) -> Option<Vec<Complex64>> {
    let n = b.len();
    let mag = |z: Complex64| z.re.abs().max(z.im.abs());
    for k in 0..n {
        let p = (k..n).max_by(|&i, &j| mag(m[(i, k)]).total_cmp(&mag(m[(j, k)])))?;
        if mag(m[(p, k)]) == 0.0 {
            return None;
        }
        if p != k {
            m.swap_rows(p, k);
            b.swap(p, k);
        }
        let piv = m[(k, k)];
        for i in k + 1..n {
            let f = cdiv(m[(i, k)], piv);
            if f == Complex64::new(0.0, 0.0) {
                continue;
            }
            for j in k + 1..n {
                let v = m[(k, j)];
                m[(i, j)] -= f * v;
            }
            let bk = b[k];
            b[i] -= f * bk;
        }
    }
    for k in (0..n).rev() {
        let mut acc = b[k];
        for j in k + 1..n {
            acc -= m[(k, j)] * b[j];
        }
        b[k] = cdiv(acc, m[(k, k)]);
    }
    Some(b)
}

/// Observability matrix of `(A, C)`.
pub fn obsv(a: &DMatrix<f64>, c: &DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let p = c.nrows();
    let mut out = DMatrix::zeros(n * p, n);
    let mut blk = c.clone();
    for k in 0..n {
        out.view_mut((k * p, 0), (p, n)).copy_from(&blk);
        blk *= a;
    }
    out
}

/// Eigenvalues by a bounded Schur iteration (an error instead of a hang).
pub fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<Complex64>> {
    let n = a.nrows();
    if n == 0 {
        return Ok(Vec::new());
    }
    if a.iter().any(|v| !v.is_finite()) {
        return Err(Error::Numerical(
            "eigenvalues: the matrix is not finite (an intermediate overflowed)".into(),
        ));
    }
    let (m, sigma) = balanced(a);
    let schur =
        nalgebra::linalg::Schur::try_new(m, f64::EPSILON, 100 * n.max(10)).ok_or_else(|| {
            Error::Numerical(format!(
                "eigenvalues: the Schur iteration did not converge for a {n}x{n} matrix"
            ))
        })?;
    let mut ev: Vec<Complex64> = schur
        .complex_eigenvalues()
        .iter()
        .map(|z| z * sigma)
        .collect();
    ev.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
    Ok(ev)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::{binomial, tf};
    use crate::tf::TransferFunction;
    use nalgebra::DVector;

    #[test]
    fn canonical_forms_round_trip_exactly() {
        let g = tf(&[3.0, -1.0, 2.0], &[4.0, 5.0, 2.0, 1.0]);
        for form in [Form::Observer, Form::Controller] {
            let s = tf_to_ss(&g, form).unwrap();
            let back = s.to_tf().unwrap();
            assert_eq!(back.num().coeffs(), g.num().coeffs(), "{form:?}");
            assert_eq!(back.den().coeffs(), g.den().coeffs(), "{form:?}");
        }
        // eq. (36)-(38) layout
        let s = tf_to_ss(&g, Form::Observer).unwrap();
        assert_eq!(s.a()[(1, 0)], 1.0);
        assert_eq!(s.a()[(0, 2)], -4.0);
        assert_eq!(s.b()[(2, 0)], 2.0);
        assert_eq!(s.c()[(0, 2)], 1.0);
    }

    /// A rotation-like well-conditioned similarity.
    fn scramble(n: usize) -> DMatrix<f64> {
        DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                2.0
            } else {
                0.3 * ((i + 2 * j) as f64).sin()
            }
        })
    }

    #[test]
    fn general_realisation_keeps_its_order_at_small_tau() {
        // S = (tau s / (tau s + 1))^4 at tau = 1e-4 as a series of four first-order blocks
        // (A = -1/tau, B = 1/tau, C = -1, D = 1), scrambled: python-control drops its states.
        let tau: f64 = 1e-4;
        let n = 4;
        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, 1);
        // x_k' = (-x_k + u_k)/tau, y_k = u_k - x_k, u_{k+1} = y_k, u_1 = u
        for k in 0..n {
            a[(k, k)] = -1.0 / tau;
            for j in 0..k {
                // u_k = u - x_1 - ... - x_{k-1} (telescoping of y_j = u_j - x_j)
                a[(k, j)] = -1.0 / tau;
            }
            b[(k, 0)] = 1.0 / tau;
        }
        let c = DMatrix::from_element(1, n, -1.0);
        let d = DMatrix::from_element(1, 1, 1.0);
        let sys = StateSpace::new(a, b, c, d, None).unwrap();
        let st = sys.similarity(&scramble(n)).unwrap();
        let back = st.to_tf().unwrap();
        assert_eq!(back.den().degree(), 4);
        let mut num = vec![0.0; 5];
        num[4] = tau.powi(4);
        let want = TransferFunction::new(Poly::new(num).unwrap(), binomial(tau, 4), None).unwrap();
        assert!(back.coefficient_error(&want).unwrap() <= 1e-9, "{back:?}");
    }

    #[test]
    fn observer_placement_canonical_exact_and_general() {
        let n = 6;
        let plant = tf(&[1.0], &{
            let mut d = vec![0.0; n + 1];
            d[0] = 2.0;
            d[1] = 3.0;
            d[n] = 1.0;
            d
        });
        let s = tf_to_ss(&plant, Form::Observer).unwrap();
        for &w in &[1.0, 1e3, 1e5] {
            let target = binomial(1.0 / w, n).scale(w.powi(n as i32)).unwrap();
            let l = place_observer(s.a(), s.c(), &target).unwrap();
            let got = StateSpace::new(
                s.a() - &l * s.c(),
                s.b().clone(),
                s.c().clone(),
                s.d().clone(),
                None,
            )
            .unwrap()
            .char_poly()
            .unwrap();
            let f = crate::poly::freq_scale(&target);
            let t_s = target.scale_var(f).unwrap();
            let e = got.scale_var(f).unwrap().try_sub(&t_s).unwrap().norm_inf();
            assert!(e <= 1e-12 * t_s.norm_inf(), "w={w}: {e}");
        }
        // General path: a scrambled realisation of a well-conditioned plant.
        let st = s.similarity(&scramble(n)).unwrap();
        for &w in &[1.0, 3.0] {
            let target = binomial(1.0 / w, n).scale(w.powi(n as i32)).unwrap();
            assert!(place_observer(st.a(), st.c(), &target).is_ok(), "w={w}");
        }
    }

    #[test]
    fn invariant_zeros_match_numerator_roots() {
        // (s - 2)(s + 3) / ((s + 1)(s + 4)(s + 5)(s + 6)): zeros 2 and -3, at several scales
        for &w in &[1e-3, 1.0, 1e4] {
            let num =
                Poly::from_roots(&[Complex64::new(2.0 * w, 0.0), Complex64::new(-3.0 * w, 0.0)])
                    .unwrap();
            let den = Poly::from_roots(&[1.0, 4.0, 5.0, 6.0].map(|p| Complex64::new(-p * w, 0.0)))
                .unwrap();
            // Modal realisation (well conditioned at every scale): B = 1, C = residues.
            let poles = [1.0, 4.0, 5.0, 6.0].map(|p| -p * w);
            let dd = den.deriv();
            let a = DMatrix::from_diagonal(&DVector::from_row_slice(&poles));
            let c = DMatrix::from_fn(1, 4, |_, j| num.eval(poles[j]) / dd.eval(poles[j]));
            let s = StateSpace::new(
                a,
                DMatrix::from_element(4, 1, 1.0),
                c,
                DMatrix::zeros(1, 1),
                None,
            )
            .unwrap()
            .similarity(&scramble(4))
            .unwrap();
            let mut z = s.invariant_zeros().unwrap();
            z.sort_by(|a, b| a.re.total_cmp(&b.re));
            assert_eq!(z.len(), 2);
            assert!(
                (z[0] - Complex64::new(-3.0 * w, 0.0)).norm() <= 1e-9 * w,
                "{z:?}"
            );
            assert!(
                (z[1] - Complex64::new(2.0 * w, 0.0)).norm() <= 1e-9 * w,
                "{z:?}"
            );
        }
        // D != 0
        let g = tf(&[3.0, 1.0], &[1.0, 1.0]); // (s + 3)/(s + 1)
        let z = tf_to_ss(&g, Form::Controller)
            .unwrap()
            .invariant_zeros()
            .unwrap();
        assert!((z[0] - Complex64::new(-3.0, 0.0)).norm() <= 1e-14);
    }

    #[test]
    fn unobservable_pair_is_an_error() {
        let a = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, -2.0]);
        let c = DMatrix::from_row_slice(1, 2, &[1.0, 0.0]);
        let target = binomial(1.0, 2);
        assert!(matches!(
            place_observer(&a, &c, &target),
            Err(Error::Observability(_))
        ));
    }

    #[test]
    fn bad_shapes() {
        let z = DMatrix::zeros;
        let ss = |a, b| StateSpace::new(a, b, z(1, 2), z(1, 1), None);
        assert!(matches!(ss(z(2, 3), z(2, 1)), Err(Error::Dimension(_))));
        assert!(matches!(ss(z(2, 2), z(3, 1)), Err(Error::Dimension(_))));
        let mut a = z(2, 2);
        a[(1, 0)] = f64::NAN;
        let e = ss(a, z(2, 1)).unwrap_err();
        assert!(e.to_string().contains("(1, 0)"));
        assert!(matches!(
            tf_to_ss(&tf(&[0.0, 0.0, 1.0], &[1.0, 1.0]), Form::Observer),
            Err(Error::Improper(_))
        ));
    }
}
