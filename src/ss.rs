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

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

use crate::error::{check_finite, Error, Result};
use crate::poly::Poly;
use crate::tf::{cdiv, TransferFunction};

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

fn check_matrix(name: &str, m: &DMatrix<f64>) -> Result<()> {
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
        let n = a.nrows();
        if a.ncols() != n {
            return Err(Error::Dimension(format!(
                "A must be square, got {}x{}",
                a.nrows(),
                a.ncols()
            )));
        }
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

    /// The transfer function of a SISO system, of order `n` (no states are lost; call
    /// `minreal` to cancel). Exact for the two canonical forms of [`tf_to_ss`].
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
fn solve_complex(mut m: DMatrix<Complex64>, mut b: Vec<Complex64>) -> Option<Vec<Complex64>> {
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

/// How far `det(sI - M)` is from `target` (monic, degree n): the largest mismatch of the two
/// at `2 n + 2` points on the circle `|s| = w` (`w` the target's frequency scale), relative to
/// the largest `|target|` there. Determinants by complex LU of the exactly balanced matrix, so
/// the check does not depend on a polynomial computed from `M` (the quantity being verified).
pub(crate) fn char_poly_mismatch(m: &DMatrix<f64>, target: &Poly) -> Result<f64> {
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
pub(crate) fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<Complex64>> {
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

/// Time scale `w0` of `A`: the geometric mean of its nonzero eigenvalue magnitudes (1 if none).
/// Where the eigenvalue iteration fails (shifted QR on a nilpotent or defective `A`, such as
/// the UIDO's integrator chains), the same quantity is read off the characteristic polynomial.
fn time_scale(a: &DMatrix<f64>) -> Result<f64> {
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
fn char_poly_time_scale(a: &DMatrix<f64>) -> Result<f64> {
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

/// `w0^n p(s / w0)`: undoes the time scaling `s = w0 s'` of a polynomial of an `n`-state
/// realisation (numerator and denominator share the factor `w0^n`, so their ratio is exact).
fn unscale(p: &Poly, w0: f64, n: usize) -> Result<Poly> {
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

/// `A / sigma` balanced by an exact diagonal similarity (powers of two, Parlett-Reinsch), with
/// `sigma` a power of two, 1 unless the entries are so large (small) that the balancing's
/// squared norms would overflow (underflow). Eigenvalues of `A` are `sigma` times those of the
/// result.
fn balanced(a: &DMatrix<f64>) -> (DMatrix<f64>, f64) {
    let (m, sigma, _) = balanced_with_scaling(a);
    (m, sigma)
}

/// As [`balanced`], also returning `d` with `result = D^-1 (A / sigma) D`, `D = diag(d)`.
fn balanced_with_scaling(a: &DMatrix<f64>) -> (DMatrix<f64>, f64, DVector<f64>) {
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
    pub(crate) fn balanced_matrices(&self) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let (m, sigma, d) = balanced_with_scaling(&self.a);
        let a = m * sigma;
        let b = DMatrix::from_fn(self.b.nrows(), self.b.ncols(), |i, j| self.b[(i, j)] / d[i]);
        let c = DMatrix::from_fn(self.c.nrows(), self.c.ncols(), |i, j| self.c[(i, j)] * d[j]);
        (a, b, c)
    }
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

/// The one-output, many-input row `[num_1, ..., num_m] / den` in observer canonical form
/// (eqs. 34-38 with one `B` column per numerator), `n = deg den` states: minimal when the
/// numerators and `den` have no common factor. Each numerator must have degree `<= deg den`.
pub fn row_observer_ss(nums: &[Poly], den: &Poly) -> Result<StateSpace> {
    let n = den.degree();
    let lead = den.leading();
    let den = den.scale(1.0 / lead)?;
    let mut a = DMatrix::zeros(n, n);
    for i in 1..n {
        a[(i, i - 1)] = 1.0;
    }
    for i in 0..n {
        a[(i, n - 1)] = -den.coeffs()[i];
    }
    let mut b = DMatrix::zeros(n, nums.len());
    let mut d = DMatrix::zeros(1, nums.len());
    for (j, num) in nums.iter().enumerate() {
        if num.degree() > n && !num.is_zero() {
            return Err(Error::Improper(format!(
                "an improper transfer function has no state-space realisation (numerator degree {} > denominator degree {n})",
                num.degree()
            )));
        }
        // num / den = d + r / den, deg r < n
        let (q, r) = num.scale(1.0 / lead)?.div_rem(&den)?;
        d[(0, j)] = q.coeffs()[0];
        for i in 0..n {
            b[(i, j)] = r.coeffs().get(i).copied().unwrap_or(0.0);
        }
    }
    let mut c = DMatrix::zeros(1, n);
    if n > 0 {
        c[(0, n - 1)] = 1.0;
    }
    StateSpace::new(a, b, c, d, None)
}

/// A proper SISO transfer function in the requested canonical form, with `n = deg den` states.
pub fn tf_to_ss(g: &TransferFunction, form: Form) -> Result<StateSpace> {
    if !g.is_proper() {
        return Err(Error::Improper(format!(
            "an improper transfer function has no state-space realisation (numerator degree {} > denominator degree {})",
            g.num().degree(),
            g.den().degree()
        )));
    }
    let obs = row_observer_ss(std::slice::from_ref(g.num()), g.den())?;
    match form {
        Form::Observer => StateSpace::new(
            obs.a().clone(),
            obs.b().clone(),
            obs.c().clone(),
            obs.d().clone(),
            g.dt(),
        ),
        // the dual of the observer form: A^T, C^T, B^T
        Form::Controller => StateSpace::new(
            obs.a().transpose(),
            obs.c().transpose(),
            obs.b().transpose(),
            obs.d().clone(),
            g.dt(),
        ),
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
    let n = a.nrows();
    if a.ncols() != n {
        return Err(Error::Dimension(format!(
            "A must be square, got {}x{}",
            a.nrows(),
            a.ncols()
        )));
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::{binomial, tf};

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
        let e = StateSpace::new(
            DMatrix::zeros(2, 3),
            DMatrix::zeros(2, 1),
            DMatrix::zeros(1, 2),
            DMatrix::zeros(1, 1),
            None,
        );
        assert!(matches!(e, Err(Error::Dimension(_))));
        let e = StateSpace::new(
            DMatrix::zeros(2, 2),
            DMatrix::zeros(3, 1),
            DMatrix::zeros(1, 2),
            DMatrix::zeros(1, 1),
            None,
        );
        assert!(matches!(e, Err(Error::Dimension(_))));
        let mut a = DMatrix::zeros(2, 2);
        a[(1, 0)] = f64::NAN;
        let e = StateSpace::new(
            a,
            DMatrix::zeros(2, 1),
            DMatrix::zeros(1, 2),
            DMatrix::zeros(1, 1),
            None,
        )
        .unwrap_err();
        assert!(e.to_string().contains("(1, 0)"));
        assert!(matches!(
            tf_to_ss(&tf(&[0.0, 0.0, 1.0], &[1.0, 1.0]), Form::Observer),
            Err(Error::Improper(_))
        ));
    }
}
