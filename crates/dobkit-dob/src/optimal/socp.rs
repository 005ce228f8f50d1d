//! One convex step of the optimal-Q iteration: the second-order cone program that the
//! frequency-domain requirements become when `|F|` is replaced by its tangent minorant at the
//! current denominator `F_k`, solved by clarabel.
//!
//! Every requirement at a frequency is `|A(x)| <= b |F(x)|` with `A` and `F` affine in the
//! denominator coefficients `x` (eq. 21 makes the numerator linear in them). `|F|` is convex,
//! so the set is not; but `|F| >= Re(conj(F_k) F)/|F_k| =: |F_k| lambda(x)` (equality at `x_k`),
//! so `|A| <= b |F_k| lambda` is a convex *inner* approximation: every point it admits meets
//! the requirement on the grid, and `x_k` is admitted. The objective bound `|A| <= t |F|` has
//! the product `t lambda`; with `t lambda = (p^2 - q^2)/4`, `p = t/sqrt(t_k) + sqrt(t_k) lambda`,
//! `q = t/sqrt(t_k) - sqrt(t_k) lambda`, and `p^2 >= 2 p_k p - p_k^2`, it is at least
//! `t + t_k (lambda - 1) - q^2/4`, concave and tight at `(x_k, t_k)`. So
//! `|A| / |F_k| + q^2/4 <= t + t_k (lambda - 1)` is the inner approximation of the objective
//! rows: two 3-cones and one auxiliary variable each. This is the convex-concave procedure;
//! each step's solution is feasible for the true gridded problem and no worse than `x_k`.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use num_complex::Complex64;

use crate::error::{Error, Result};

/// A complex affine function of the design vector: `c + sum_i a_i x_i`.
#[derive(Clone, Debug)]
pub(crate) struct Affine {
    pub c: Complex64,
    pub a: Vec<Complex64>,
}

impl Affine {
    pub fn eval(&self, x: &[f64]) -> Complex64 {
        self.a
            .iter()
            .zip(x)
            .fold(self.c, |acc, (a, &xi)| acc + a * xi)
    }

    pub fn scaled(&self, k: Complex64) -> Affine {
        Affine {
            c: self.c * k,
            a: self.a.iter().map(|a| a * k).collect(),
        }
    }

    pub fn plus(&self, other: &Affine) -> Affine {
        Affine {
            c: self.c + other.c,
            a: self.a.iter().zip(&other.a).map(|(a, b)| a + b).collect(),
        }
    }
}

/// A requirement `|A(x)| <= bound |F(x)|` at one grid point (`point` indexes the `F`s).
#[derive(Clone, Debug)]
pub(crate) struct Row {
    pub point: usize,
    pub a: Affine,
    /// The bound; `None` for an objective row (`<= t`).
    pub bound: Option<f64>,
    /// Which user requirement the row belongs to (for messages and the report).
    pub group: usize,
    /// Rows of one group with the same `series` are one function of frequency (the objective
    /// has two: `Q` and `1 - Q`).
    pub series: u8,
}

/// A linear requirement `g . x + h >= 0` (the noise bound at `w -> inf`).
#[derive(Clone, Debug)]
pub(crate) struct Linear {
    pub g: Vec<f64>,
    pub h: f64,
}

/// What one step minimises.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Phase {
    /// Phase I: the largest ratio `|A| / (b |F|)` of the bounded rows (objective rows unused).
    Feasibility,
    /// Phase II: the objective bound `t`, every bounded row held.
    Objective,
}

/// Lower bound of `lambda` at every grid point: `Re(F / F_k) >= 0.1` keeps the winding of `F`
/// on the grid (so its stability, checked exactly afterwards) and limits a step.
const LAMBDA_MIN: f64 = 0.1;
/// The bounded rows are tightened by this relative amount (never beyond the current point),
/// so that the solver's tolerance cannot decide whether a bound holds.
pub(crate) const TIGHTEN: f64 = 1e-6;

/// The convex step at `x_k` over the rows marked `active`: the new `x`, or `None` when the
/// solver stopped without a solution.
///
/// `t_k` is the phase's current value on the grid: the objective (phase II) or the largest
/// ratio `|A| / (b |F|)` of the bounded rows (phase I, where those rows play the objective's
/// part with their `1 / b` as scale: the same minorant of `t lambda` holds for both). The
/// variables are scaled by `|x_k|` (column scaling), so that coefficients spanning many
/// decades do not reach the solver.
#[allow(clippy::too_many_arguments)]
pub(crate) fn step(
    fs: &[Affine],
    circle: &[Affine],
    rows: &[Row],
    active: &[bool],
    per_row: &[f64],
    linear: &[Linear],
    x_k: &[f64],
    t_k: f64,
    lead: usize,
    phase: Phase,
) -> Result<Option<Vec<f64>>> {
    let n = x_k.len();
    let f_k: Vec<Complex64> = fs.iter().map(|f| f.eval(x_k)).collect();
    // (row, b) for the minorant rows (b = 1 for the objective); (row, bound) for the held
    let mut objective_rows: Vec<(&Row, f64)> = Vec::new();
    let mut bounded: Vec<(&Row, f64)> = Vec::new();
    for (i, r) in rows.iter().enumerate().filter(|(i, _)| active[*i]) {
        match (phase, r.bound) {
            (Phase::Objective, None) => objective_rows.push((r, 1.0)),
            // tightened, but never below the current point's value
            (Phase::Objective, Some(b)) => bounded.push((r, (b * (1.0 - TIGHTEN)).max(per_row[i]))),
            (Phase::Feasibility, Some(b)) => objective_rows.push((r, b)),
            (Phase::Feasibility, None) => {}
        }
    }
    let m_obj = objective_rows.len();
    // variables: z (n, x = c z), then t, then u_j (one per objective row)
    let c: Vec<f64> = x_k
        .iter()
        .map(|v| if v.abs() > 0.0 { v.abs() } else { 1.0 })
        .collect();
    let iv = n;
    let nvar = n + 1 + m_obj;
    let mut rb = Rows::new(&c);
    // lambda(x) of an affine F at the value F_k, as (constant, coefficients)
    let lambda_of = |f: &Affine, fk: Complex64| -> (f64, Vec<f64>) {
        let w = fk.conj() / fk.norm_sqr();
        ((w * f.c).re, f.a.iter().map(|a| (w * a).re).collect())
    };
    let terms = |g: &[f64], k: f64| {
        g.iter()
            .map(move |&gi| k * gi)
            .enumerate()
            .collect::<Vec<_>>()
    };

    // --- nonnegative block: t >= 0; lambda >= LAMBDA_MIN on the grid and on the
    // slowest-pole circle (F's winding there, so no pole enters the disc); the leading
    // coefficient keeps its sign and 1/20 of its size; the linear rows
    rb.row(0.0, [(iv, 1.0)]);
    let circle_lambda = circle.iter().map(|f| lambda_of(f, f.eval(x_k)));
    for (cst, g) in fs
        .iter()
        .zip(&f_k)
        .map(|(f, &fk)| lambda_of(f, fk))
        .chain(circle_lambda)
    {
        rb.row(cst - LAMBDA_MIN, terms(&g, 1.0));
    }
    rb.row(-0.05 * x_k[lead], [(lead, 1.0)]);
    for l in linear {
        rb.row(l.h, terms(&l.g, 1.0));
    }
    let mut cones = vec![SupportedConeT::NonnegativeConeT(rb.len())];

    // --- held rows: [lambda; Re a; Im a] in the 3-cone, a = A / (b' |F_k|)
    for (r, bound) in &bounded {
        let (cst, g) = lambda_of(&fs[r.point], f_k[r.point]);
        rb.row(cst, terms(&g, 1.0));
        rb.ratio(&r.a, 1.0 / (bound * f_k[r.point].norm()));
        cones.push(SupportedConeT::SecondOrderConeT(3));
    }

    // --- minorant rows: |a| <= u_j and u_j + q^2/4 <= t + t_k (lambda - 1), a = A / (b |F_k|)
    let t_k = t_k.max(1e-12);
    let rt = t_k.sqrt();
    for (j, (r, bscale)) in objective_rows.iter().enumerate() {
        let iu = n + 1 + j;
        rb.row(0.0, [(iu, 1.0)]);
        rb.ratio(&r.a, 1.0 / (bscale * f_k[r.point].norm()));
        cones.push(SupportedConeT::SecondOrderConeT(3));
        // c - u = t + t_k (lambda - 1) - u in the cone [c - u + 1; q; c - u - 1], with
        // q = t / sqrt(t_k) - sqrt(t_k) lambda
        let (lc, lg) = lambda_of(&fs[r.point], f_k[r.point]);
        let cmu = t_k * (lc - 1.0);
        let mut c_minus_u = terms(&lg, t_k);
        c_minus_u.extend([(iv, 1.0), (iu, -1.0)]);
        let mut q = terms(&lg, -rt);
        q.push((iv, 1.0 / rt));
        rb.row(cmu + 1.0, c_minus_u.clone());
        rb.row(-rt * lc, q);
        rb.row(cmu - 1.0, c_minus_u);
        cones.push(SupportedConeT::SecondOrderConeT(3));
    }

    let (m, ti, tj, tv, b) = rb.finish();
    let a_mat = CscMatrix::new_from_triplets(m, nvar, ti, tj, tv);
    // A light proximal term (in z, where x_k is +-1) keeps the step unique where the rows
    // leave a direction free.
    let rho = 1e-7 / n as f64;
    let idx: Vec<usize> = (0..n).collect();
    let p_mat = CscMatrix::new_from_triplets(nvar, nvar, idx.clone(), idx, vec![rho; n]);
    let mut q = vec![0.0; nvar];
    for i in 0..n {
        q[i] = -rho * x_k[i] / c[i];
    }
    q[iv] = 1.0;
    let settings: DefaultSettings<f64> = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(100)
        .build()
        .map_err(|e| Error::Numerical(format!("optimal Q: solver settings: {e}")))?;
    let mut solver = DefaultSolver::new(&p_mat, &q, &a_mat, &b, &cones, settings)
        .map_err(|e| Error::Numerical(format!("optimal Q: the convex step is malformed: {e}")))?;
    solver.solve();
    let sol = &solver.solution;
    match sol.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let x: Vec<f64> = sol.x[..n].iter().zip(&c).map(|(z, c)| z * c).collect();
            Ok(x.iter().all(|v| v.is_finite()).then_some(x))
        }
        _ => Ok(None),
    }
}

/// The rows `s = b - A v` of one cone program, one at a time: `row(constant, terms)` is
/// `s_row = constant + sum coef v_col`, with the columns of `x` (the first `c.len()`) scaled
/// by `c` (`x = c z`).
struct Rows<'a> {
    c: &'a [f64],
    ti: Vec<usize>,
    tj: Vec<usize>,
    tv: Vec<f64>,
    b: Vec<f64>,
}

impl<'a> Rows<'a> {
    fn new(c: &'a [f64]) -> Self {
        Self {
            c,
            ti: Vec::new(),
            tj: Vec::new(),
            tv: Vec::new(),
            b: Vec::new(),
        }
    }

    fn len(&self) -> usize {
        self.b.len()
    }

    fn row(&mut self, constant: f64, terms: impl IntoIterator<Item = (usize, f64)>) {
        let r = self.b.len();
        for (col, v) in terms {
            let v = self.c.get(col).map_or(v, |c| v * c);
            if v != 0.0 {
                self.ti.push(r);
                self.tj.push(col);
                self.tv.push(-v);
            }
        }
        self.b.push(constant);
    }

    /// The two rows `Re(scale A)`, `Im(scale A)` of an affine `A`.
    fn ratio(&mut self, a: &Affine, scale: f64) {
        for part in [|z: Complex64| z.re, |z: Complex64| z.im] {
            let terms: Vec<(usize, f64)> =
                a.a.iter().map(|v| part(*v) * scale).enumerate().collect();
            self.row(part(a.c) * scale, terms);
        }
    }

    fn finish(self) -> (usize, Vec<usize>, Vec<usize>, Vec<f64>, Vec<f64>) {
        (self.b.len(), self.ti, self.tj, self.tv, self.b)
    }
}
