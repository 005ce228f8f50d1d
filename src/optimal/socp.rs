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
    /// Phase I: the largest relative violation `e` of the bounded rows (objective rows unused).
    Feasibility,
    /// Phase II: the objective bound `t`, every bounded row held.
    Objective,
}

/// Lower bound of `lambda` at every grid point: `Re(F / F_k) >= 0.1` keeps the winding of `F`
/// on the grid (so its stability, checked exactly afterwards) and limits a step.
const LAMBDA_MIN: f64 = 0.1;
/// Phase I looks for no more margin than this: it only has to reach the inner approximation
/// of phase II, and moving further would undo phase II's progress after a grid refinement.
const E_FLOOR: f64 = -4.0 * TIGHTEN;
/// The bounded rows are tightened by this relative amount, so that the solver's tolerance
/// cannot leave the next iterate outside its own inner approximation.
pub(crate) const TIGHTEN: f64 = 1e-6;

/// The convex step at `x_k` (`t_k` the current objective on the grid) over the rows marked
/// `active`: the new `x`, or `None` when the solver stopped without a solution.
#[allow(clippy::too_many_arguments)]
pub(crate) fn step(
    fs: &[Affine],
    circle: &[Affine],
    rows: &[Row],
    active: &[bool],
    linear: &[Linear],
    x_k: &[f64],
    t_k: f64,
    lead: usize,
    phase: Phase,
) -> Result<Option<Vec<f64>>> {
    let n = x_k.len();
    let f_k: Vec<Complex64> = fs.iter().map(|f| f.eval(x_k)).collect();
    let objective_rows: Vec<&Row> = match phase {
        Phase::Objective => rows
            .iter()
            .zip(active)
            .filter(|(r, &on)| on && r.bound.is_none())
            .map(|(r, _)| r)
            .collect(),
        Phase::Feasibility => Vec::new(),
    };
    let bounded: Vec<&Row> = rows
        .iter()
        .zip(active)
        .filter(|(r, &on)| on && r.bound.is_some())
        .map(|(r, _)| r)
        .collect();
    let m_obj = objective_rows.len();
    // variables: x (n), then t or e, then u_j (one per objective row)
    let iv = n;
    let nvar = n + 1 + m_obj;
    let mut ti = Vec::new();
    let mut tj = Vec::new();
    let mut tv = Vec::new();
    let mut b = Vec::new();
    let mut row = 0usize;
    // s = b - A x; `put(row, col, coefficient of the variable in s)` stores -coefficient.
    let put = |ti: &mut Vec<usize>, tj: &mut Vec<usize>, tv: &mut Vec<f64>, r, c, v: f64| {
        if v != 0.0 {
            ti.push(r);
            tj.push(c);
            tv.push(-v);
        }
    };
    // lambda(x) at point p, as (constant, coefficients)
    let lambda = |p: usize| -> (f64, Vec<f64>) {
        let fk = f_k[p];
        let w = fk.conj() / fk.norm_sqr();
        let f = &fs[p];
        ((w * f.c).re, f.a.iter().map(|a| (w * a).re).collect())
    };

    // --- nonnegative block
    let mut nonneg = 0usize;
    match phase {
        Phase::Objective => {
            put(&mut ti, &mut tj, &mut tv, row, iv, 1.0); // t >= 0
            b.push(0.0);
        }
        Phase::Feasibility => {
            put(&mut ti, &mut tj, &mut tv, row, iv, 1.0); // e - E_FLOOR >= 0
            b.push(-E_FLOOR);
        }
    }
    row += 1;
    nonneg += 1;
    // Re(F / F_k) >= LAMBDA_MIN on the grid, and on the slowest-pole circle (the winding of F
    // there, so no pole enters the disc)
    let circle_lambda = circle.iter().map(|f| {
        let fk = f.eval(x_k);
        let w = fk.conj() / fk.norm_sqr();
        (
            (w * f.c).re,
            f.a.iter().map(|a| (w * a).re).collect::<Vec<f64>>(),
        )
    });
    for (c, g) in (0..fs.len()).map(&lambda).chain(circle_lambda) {
        for (i, &gi) in g.iter().enumerate() {
            put(&mut ti, &mut tj, &mut tv, row, i, gi);
        }
        b.push(c - LAMBDA_MIN);
        row += 1;
        nonneg += 1;
    }
    // the leading coefficient keeps its sign and at least 1/20 of its size per step
    put(&mut ti, &mut tj, &mut tv, row, lead, 1.0);
    b.push(-0.05 * x_k[lead]);
    row += 1;
    nonneg += 1;
    for l in linear {
        for (i, &gi) in l.g.iter().enumerate() {
            put(&mut ti, &mut tj, &mut tv, row, i, gi);
        }
        b.push(l.h);
        row += 1;
        nonneg += 1;
    }
    let mut cones = vec![SupportedConeT::NonnegativeConeT(nonneg)];

    // --- bounded rows: [lambda (+ e); Re a; Im a] in the 3-cone, a = A / (b' |F_k|)
    for r in &bounded {
        let bound = r.bound.unwrap_or(1.0) * (1.0 - TIGHTEN);
        let scale = 1.0 / (bound * f_k[r.point].norm());
        let (c, g) = lambda(r.point);
        for (i, &gi) in g.iter().enumerate() {
            put(&mut ti, &mut tj, &mut tv, row, i, gi);
        }
        if phase == Phase::Feasibility {
            put(&mut ti, &mut tj, &mut tv, row, iv, 1.0);
        }
        b.push(c);
        for part in [|z: Complex64| z.re, |z: Complex64| z.im] {
            for (i, a) in r.a.a.iter().enumerate() {
                put(&mut ti, &mut tj, &mut tv, row + 1, i, part(*a) * scale);
            }
            b.push(part(r.a.c) * scale);
            row += 1;
        }
        row += 1;
        cones.push(SupportedConeT::SecondOrderConeT(3));
    }

    // --- objective rows: |a| <= u_j and u_j + q^2/4 <= t + t_k (lambda - 1)
    let t_k = t_k.max(1e-12);
    let rt = t_k.sqrt();
    for (j, r) in objective_rows.iter().enumerate() {
        let iu = n + 1 + j;
        let scale = 1.0 / f_k[r.point].norm();
        put(&mut ti, &mut tj, &mut tv, row, iu, 1.0);
        b.push(0.0);
        for part in [|z: Complex64| z.re, |z: Complex64| z.im] {
            for (i, a) in r.a.a.iter().enumerate() {
                put(&mut ti, &mut tj, &mut tv, row + 1, i, part(*a) * scale);
            }
            b.push(part(r.a.c) * scale);
            row += 1;
        }
        row += 1;
        cones.push(SupportedConeT::SecondOrderConeT(3));
        // c - u = t + t_k (lambda - 1) - u, in the cone [c - u + 1; q; c - u - 1]
        let (lc, lg) = lambda(r.point);
        let cmu = t_k * (lc - 1.0);
        for (k, shift) in [(0usize, 1.0), (2usize, -1.0)] {
            put(&mut ti, &mut tj, &mut tv, row + k, iv, 1.0);
            put(&mut ti, &mut tj, &mut tv, row + k, iu, -1.0);
            for (i, &gi) in lg.iter().enumerate() {
                put(&mut ti, &mut tj, &mut tv, row + k, i, t_k * gi);
            }
            if k == 0 {
                b.push(cmu + shift);
                // q = t / sqrt(t_k) - sqrt(t_k) lambda
                put(&mut ti, &mut tj, &mut tv, row + 1, iv, 1.0 / rt);
                for (i, &gi) in lg.iter().enumerate() {
                    put(&mut ti, &mut tj, &mut tv, row + 1, i, -rt * gi);
                }
                b.push(-rt * lc);
            } else {
                b.push(cmu + shift);
            }
        }
        row += 3;
        cones.push(SupportedConeT::SecondOrderConeT(3));
    }

    let m = row;
    debug_assert_eq!(b.len(), m);
    let a_mat = CscMatrix::new_from_triplets(m, nvar, ti, tj, tv);
    // A light proximal term keeps the step unique where the rows leave a direction free.
    let rho = 1e-7 / (1.0 + x_k.iter().map(|v| v * v).sum::<f64>());
    let mut pi = Vec::new();
    let mut pv = Vec::new();
    for i in 0..n {
        pi.push(i);
        pv.push(rho);
    }
    let p_mat = CscMatrix::new_from_triplets(nvar, nvar, pi.clone(), pi, pv);
    let mut q = vec![0.0; nvar];
    for i in 0..n {
        q[i] = -rho * x_k[i];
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
            let x = sol.x[..n].to_vec();
            if x.iter().all(|v| v.is_finite()) {
                Ok(Some(x))
            } else {
                Ok(None)
            }
        }
        _ => Ok(None),
    }
}
