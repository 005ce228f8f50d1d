//! Roots by scale: the Newton polygon splits the roots into groups decades apart, each found
//! from one companion matrix in its own frequency scale and polished on the whole polynomial.

use nalgebra::DMatrix;
use num_complex::Complex64;

use super::{freq_scale, ldexp, Poly};
use crate::error::{Error, Result};

impl Poly {
    /// Roots, by companion-matrix eigenvalues in frequency-normalised coordinates followed by
    /// Newton polishing on the original polynomial. Roots at `s = 0` are exact (they come from
    /// exactly-zero coefficients).
    ///
    /// Use only where roots are not known: the roots of a polynomial with repeated roots are
    /// intrinsically accurate to about `eps^(1/multiplicity)` only (docs/numerics.md).
    pub fn roots(&self) -> Result<Vec<Complex64>> {
        if self.is_zero() {
            return Err(Error::InvalidValue(
                "the zero polynomial has no isolated roots".into(),
            ));
        }
        let k0 = self.valuation();
        let mut roots = vec![Complex64::new(0.0, 0.0); k0];
        let p = self.shift_down(k0)?;
        let groups = scale_groups(&p);
        if groups.len() == 1 {
            roots.extend(one_scale_roots(&p)?);
        } else {
            // Roots at scales decades apart: each group from its own sub-polynomial (the
            // coefficients on its edge of the Newton polygon, which dominate at that scale),
            // polished on the whole polynomial. One companion matrix cannot resolve both
            // (a 1e-16 s^3 term makes the small roots' companion entries 1e16).
            for &(a, b) in &groups {
                let sub = Poly::from_vec_unchecked(p.c[a..=b].to_vec());
                for z in one_scale_roots(&sub)? {
                    roots.push(polish_long(&p, z));
                }
            }
        }
        if let Some(z) = roots
            .iter()
            .find(|z| !(z.re.is_finite() && z.im.is_finite()))
        {
            return Err(Error::Numerical(format!(
                "roots: a root is outside the floating-point range ({z}); the coefficients span \
                 {:e} to {:e}",
                self.c[k0],
                self.leading()
            )));
        }
        roots.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
        Ok(roots)
    }
}

/// Roots of `p` (`p(0) != 0`) from one companion matrix in the frequency scale of `p`:
/// accurate when the roots lie within a few decades of each other (one Newton-polygon group).
fn one_scale_roots(p: &Poly) -> Result<Vec<Complex64>> {
    let mut roots = Vec::with_capacity(p.degree());
    let n = p.degree();
    match n {
        0 => {}
        1 => roots.push(Complex64::new(-p.c[0] / p.c[1], 0.0)),
        2 => roots.extend(quadratic_roots(p.c[2], p.c[1], p.c[0])),
        _ => {
            let w = freq_scale(p);
            let q = p.scale_var(w)?;
            if q.degree() != n || q.c[0] == 0.0 {
                return Err(Error::Numerical(format!(
                    "roots: the coefficients span more than the floating-point range \
                     (lowest {:e}, highest {:e})",
                    p.c[0],
                    p.leading()
                )));
            }
            let lead = q.leading();
            // Companion matrix of the monic x^n + sum a_k x^k, eigenvalues = roots in x.
            let mut comp = DMatrix::<f64>::zeros(n, n);
            for i in 1..n {
                comp[(i, i - 1)] = 1.0;
            }
            for k in 0..n {
                comp[(k, n - 1)] = -q.c[k] / lead;
            }
            if comp.iter().any(|v| !v.is_finite()) {
                return Err(Error::Numerical(
                    "roots: the normalised companion matrix is not finite".into(),
                ));
            }
            // Balanced (exact power-of-two similarity, as LAPACK's eigenvalue drivers do)
            // and bounded: a failed Schur decomposition is an error, never a hang. The
            // balancing's squared norms overflow (and it then loops forever) for entries
            // near 1e154: scale by an exact power of two around it.
            let amax = comp.amax();
            let sigma = if amax > 1e100 {
                ldexp(1.0, amax.log2().ceil() as i64)
            } else {
                1.0
            };
            comp /= sigma;
            nalgebra::linalg::balancing::balance_parlett_reinsch(&mut comp);
            comp *= sigma;
            // Roots evenly spread on a circle about 0 (x^n + c: the stationary polynomial of
            // a Butterworth filter) make the companion matrix a scaled permutation, on which
            // shifted QR can stall; a diagonal shift sigma breaks the symmetry and the
            // eigenvalues are moved back (Newton polish below removes the rounding).
            let eig = [0.0, 0.375, -0.625, 1.25].iter().find_map(|&sigma| {
                let shifted = &comp + DMatrix::<f64>::identity(n, n) * sigma;
                // 30 sweeps per eigenvalue, as LAPACK allows, before trying the next shift.
                nalgebra::linalg::Schur::try_new(shifted, f64::EPSILON, 30 * n).map(|sch| {
                    sch.complex_eigenvalues()
                        .iter()
                        .map(|z| z - sigma)
                        .collect::<Vec<_>>()
                })
            });
            let eig = eig.ok_or_else(|| {
                Error::Numerical(format!(
                    "roots: the eigenvalue iteration did not converge for degree {n}"
                ))
            })?;
            for x in eig {
                roots.push(polish(p, x * w));
            }
        }
    }
    Ok(roots)
}

/// Groups of roots by scale, from the upper convex hull (Newton polygon) of `(k, ln|c_k|)`:
/// the edge from vertex `i` to `j` carries `j - i` roots of magnitude about
/// `(|c_i| / |c_j|)^(1/(j - i))`. Consecutive edges whose magnitudes lie within
/// [`SCALE_GAP`] of each other form one group. Returns each group's degree range `(a, b)`;
/// one group `(0, n)` when the roots share a scale. `p(0) != 0`.
pub(super) fn scale_groups(p: &Poly) -> Vec<(usize, usize)> {
    let pts: Vec<(usize, f64)> =
        p.c.iter()
            .enumerate()
            .filter(|(_, v)| **v != 0.0)
            .map(|(k, v)| (k, v.abs().ln()))
            .collect();
    let mut hull: Vec<(usize, f64)> = Vec::with_capacity(pts.len());
    for &pt in &pts {
        while hull.len() >= 2 {
            let (o, a) = (hull[hull.len() - 2], hull[hull.len() - 1]);
            // Drop `a` unless it lies strictly above the chord from `o` to `pt`.
            let cross = (a.0 - o.0) as f64 * (pt.1 - o.1) - (a.1 - o.1) * (pt.0 - o.0) as f64;
            if cross >= 0.0 {
                hull.pop();
            } else {
                break;
            }
        }
        hull.push(pt);
    }
    let mut groups: Vec<(usize, usize)> = Vec::new();
    let mut group_mag = f64::NEG_INFINITY; // ln of the smallest root magnitude of the group
    let mut prev_mag = f64::NEG_INFINITY; // ln of the previous edge's root magnitude
    for e in hull.windows(2) {
        let ((i, li), (j, lj)) = (e[0], e[1]);
        let mag = (li - lj) / (j - i) as f64; // ln of the roots' magnitude on this edge
                                              // A group ends where the next edge's roots are SCALE_GAP above the group's first, so
                                              // a chain of steps does not make one group span many decades; but never between two
                                              // edges closer than SPLIT_STEP: the truncation would start the roots on both sides of
                                              // such a split far off (a factor 8 apart gives starts 1/8 off), and two of them can
                                              // polish into the same root.
        let split = mag - prev_mag >= SCALE_GAP.ln()
            || (mag - group_mag > SCALE_GAP.ln() && mag - prev_mag >= SPLIT_STEP.ln());
        match groups.last_mut() {
            Some(g) if !split => g.1 = j,
            _ => {
                groups.push((i, j));
                group_mag = mag;
            }
        }
        prev_mag = mag;
    }
    if groups.is_empty() {
        groups.push((0, p.degree()));
    }
    groups
}

/// Root groups closer than this ratio in magnitude share one companion matrix. Splitting
/// truncates each group's polynomial to its Newton-polygon edge, which perturbs its roots by
/// about `1/SCALE_GAP` relatively before polishing; a large gap keeps that small for repeated
/// roots (whose Newton polishing converges only linearly).
const SCALE_GAP: f64 = 1e6;

/// The smallest ratio between neighbouring edges' root magnitudes at which a group may end.
const SPLIT_STEP: f64 = 1e3;

/// Newton-polishes an approximate root of `p`, keeping a step only while it lowers `|p|`.
fn polish(p: &Poly, z: Complex64) -> Complex64 {
    polish_steps(p, z, 4)
}

/// [`polish`] with room for Newton's linear convergence on a multiple root (each step only
/// halves the error of a double root): for roots that start from a truncated polynomial.
fn polish_long(p: &Poly, z: Complex64) -> Complex64 {
    polish_steps(p, z, 64)
}

fn polish_steps(p: &Poly, mut z: Complex64, steps: usize) -> Complex64 {
    let (mut val, _) = p.eval_with_deriv(z);
    for _ in 0..steps {
        let (v, dv) = p.eval_with_deriv(z);
        if dv.norm() == 0.0 || v.norm() == 0.0 {
            break;
        }
        let cand = z - v / dv;
        let (vc, _) = p.eval_with_deriv(cand);
        if vc.norm().partial_cmp(&val.norm()) != Some(std::cmp::Ordering::Less) {
            break;
        }
        z = cand;
        val = vc;
    }
    z
}

/// Roots of `a x^2 + b x + c` without cancellation.
fn quadratic_roots(a: f64, b: f64, c: f64) -> [Complex64; 2] {
    let disc = b * b - 4.0 * a * c;
    if disc >= 0.0 {
        let q = -0.5 * (b + b.signum() * disc.sqrt());
        if q == 0.0 {
            return [Complex64::new(0.0, 0.0); 2];
        }
        [Complex64::new(q / a, 0.0), Complex64::new(c / q, 0.0)]
    } else {
        let re = -b / (2.0 * a);
        let im = (-disc).sqrt() / (2.0 * a).abs();
        [Complex64::new(re, -im), Complex64::new(re, im)]
    }
}
