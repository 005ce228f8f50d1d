//! Robust stability of the DOB loop over a plant family (section 2.4, step 6), as a proof.
//!
//! The loop's characteristic polynomial is linear in the plant's coefficients,
//! `Delta = F_1 D_p + F_2 N_p` ([`crate::def::loop_char_factors`]), so for a family whose
//! coefficients are affine in box parameters, `Delta(theta) = P_0 + sum t_i g_i` with
//! `P_0 = Delta(centre)`, `g_i = h_i Delta_i` (half-width `h_i`) and `t` in `[-1, 1]^m`. At each
//! frequency the value set `{Delta(j w, theta)}` is a zonotope (a convex polygon), and the family
//! is stable iff the centre is, the degree does not drop and the polygon never contains 0
//! (zero exclusion); its boundary is the image of box edges, so this is the edge theorem
//! (Bartlett, Hollot & Lin 1988), and for independent interval coefficients the polytope is
//! the one Kharitonov's theorem is about.
//!
//! Everything is exact frequency-free algebra: with `p(jw) = E(y) + j w O(y)` (`y = w^2`), the
//! member `P_0 + u A + v B` of an edge (`A = sum_{j != i} s_j g_j`, `B = g_i`) vanishes at `jw`
//! for the `(u, v)` of Cramer's rule, a point of the box scaled by `max(|u|, |v|)` (where `A` and
//! `B` are parallel, e.g. generators of one parity, the 1-D gauge of a segment). Each such zero
//! is verified (its residual at rounding level), so it is genuine whatever `y` it was evaluated
//! at, and candidate frequencies may be generous. The candidates: the real positive roots of the edges' crossing polynomials
//! `X_i + r Y_s` (where an edge of the box scaled by `r` passes through 0), the stationary
//! points of `u(y) = -X_i / Y_s` along each edge, the vertex rays `sum s_j X_j = 0`, DC (a real
//! interval) and `w -> inf` (the leading coefficient). The stability margin (the smallest
//! scaling of the box about its centre that destabilises) is then bracketed: the smallest
//! zero found is an upper bound, and the edge test at `r (1 - rtol)` (no crossing on any edge)
//! is the proof of the lower bound. A sampled loop is the same on the bilinear image of
//! `Delta` in delta (the unit circle onto the imaginary axis).

mod family;
pub mod fast;

pub use family::{PlantFamily, MAX_PARAMETERS};

use crate::def::{loop_char_factors, Dob};
use crate::error::{Error, Result};
use crate::norm::candidate_points;
use crate::poly::maps::{bilinear_delta, even_odd, z_to_delta};
use crate::poly::{freq_scale, Poly};
use crate::tf::TransferFunction;

/// The verdict on a plant family's loop.
#[derive(Clone, Debug, PartialEq)]
pub struct Verdict {
    /// Every member's loop is internally stable (a proof: edge theorem / zero exclusion).
    pub stable: bool,
    /// The loop of the box centre is stable.
    pub centre_stable: bool,
    /// The stability margin: the smallest `r` such that the box scaled by `r` about its
    /// centre contains a member whose loop has a root on the stability boundary (`> 1` iff
    /// `stable`; 0 when the centre is unstable; `inf` when no scaling destabilises up to
    /// [`MAX_SCALING`]). Located to the relative tolerance given.
    pub margin: f64,
    /// Where that root is: `j omega` (rad/s; 0 at DC, `inf` when a root goes through
    /// infinity, for a sampled loop `z = -1`); NaN with no margin.
    pub omega: f64,
    /// The member at the margin (parameter values), on the stability boundary.
    pub critical: Vec<f64>,
    /// The member of the box itself in the direction of `critical` (the box boundary point on
    /// the ray from the centre through it): the worst member found.
    pub worst: Vec<f64>,
    /// Number of box edges checked.
    pub edges: usize,
}

/// Relative slack of the edge test: a zero on an edge of the box scaled by `r` is computed at
/// scaling `r (1 +- rounding)`, and counts as on that box. The margin's `rtol` must exceed it.
const EDGE_TOL: f64 = 1e-10;

/// The largest box scaling the margin search looks at.
pub const MAX_SCALING: f64 = 1e6;

/// One zero of a member at `j omega`: its box scaling and parameters.
#[derive(Clone, Debug)]
struct Zero {
    r: f64,
    /// `y = w^2` in the scaled image (0: DC, inf: at infinity).
    y: f64,
    /// `t` in the scaled box: `theta = centre + t h`.
    t: Vec<f64>,
}

/// The value set of `Delta(theta)` in even/odd form, frequency-scaled.
struct ValueSet {
    m: usize,
    /// `X_i = E_0 O_i - O_0 E_i`.
    x: Vec<Poly>,
    /// `C[j][i] = E_j O_i - O_j E_i`.
    c: Vec<Vec<Poly>>,
    e0: Poly,
    o0: Poly,
    eg: Vec<Poly>,
    og: Vec<Poly>,
    /// `P_0` and `g_i` of the scaled image (for DC and the leading coefficient).
    p0: Poly,
    g: Vec<Poly>,
}

impl ValueSet {
    fn new(p0: Poly, g: Vec<Poly>) -> Result<Self> {
        let (e0, o0) = even_odd(&p0)?;
        let mut eg = Vec::new();
        let mut og = Vec::new();
        for gi in &g {
            let (e, o) = even_odd(gi)?;
            eg.push(e);
            og.push(o);
        }
        let m = g.len();
        let cross = |ea: &Poly, oa: &Poly, eb: &Poly, ob: &Poly| -> Result<Poly> {
            ea.try_mul(ob)?.try_sub(&oa.try_mul(eb)?)
        };
        let mut x = Vec::with_capacity(m);
        let mut c = vec![vec![Poly::zero(); m]; m];
        for i in 0..m {
            x.push(cross(&e0, &o0, &eg[i], &og[i])?);
            for j in 0..m {
                if j != i {
                    c[j][i] = cross(&eg[j], &og[j], &eg[i], &og[i])?;
                }
            }
        }
        Ok(Self {
            m,
            x,
            c,
            e0,
            o0,
            eg,
            og,
            p0,
            g,
        })
    }

    /// Signs `s_j` (j != i) of edge `(i, mask)`: bit `k` of `mask` for the `k`-th other index.
    fn signs(&self, i: usize, mask: u32) -> Vec<f64> {
        let mut k = 0;
        (0..self.m)
            .map(|j| {
                if j == i {
                    0.0
                } else {
                    let s = if mask >> k & 1 == 1 { 1.0 } else { -1.0 };
                    k += 1;
                    s
                }
            })
            .collect()
    }

    /// `Y_s = sum_{j != i} s_j C[j][i]`.
    fn y_poly(&self, i: usize, s: &[f64]) -> Result<Poly> {
        let mut y = Poly::zero();
        for (j, &sj) in s.iter().enumerate() {
            if j != i && !self.c[j][i].is_zero() {
                y = y.try_add(&self.c[j][i].scale(sj)?)?;
            }
        }
        Ok(y)
    }

    /// The zero of edge `(i, s)` at `y > 0` by Cramer's rule.
    fn zero_on_edge(&self, y: f64, i: usize, s: &[f64]) -> Option<Zero> {
        if !(y.is_finite() && y > 0.0) {
            return None;
        }
        let (e0, o0) = (self.e0.eval(y), self.o0.eval(y));
        let (mut ea, mut oa) = (0.0, 0.0);
        for (j, &sj) in s.iter().enumerate() {
            if j != i {
                ea += sj * self.eg[j].eval(y);
                oa += sj * self.og[j].eval(y);
            }
        }
        let (eb, ob) = (self.eg[i].eval(y), self.og[i].eval(y));
        let (na, nb, n0) = (ea.hypot(oa), eb.hypot(ob), e0.hypot(o0));
        let det = ea * ob - oa * eb;
        let (u, v) = if det.abs() > 1e-9 * na * nb && det.is_finite() {
            (-(e0 * ob - o0 * eb) / det, -(ea * o0 - oa * e0) / det)
        } else {
            // A and B parallel (one parameter, or generators of one parity: all real multiples
            // of one direction at every frequency): the value set is a segment, and 0 is on
            // it only where P_0 is parallel too; then the smallest scaling is the 1-D gauge
            let (de, dq) = if nb >= na { (eb, ob) } else { (ea, oa) };
            let nd = de.hypot(dq);
            if nd == 0.0 || !nd.is_finite() {
                return None;
            }
            let (de, dq) = (de / nd, dq / nd);
            if (e0 * dq - o0 * de).abs() > 1e-9 * n0 {
                return None;
            }
            let (p, alpha, beta) = (e0 * de + o0 * dq, ea * de + oa * dq, eb * de + ob * dq);
            let spread = alpha.abs() + beta.abs();
            if spread == 0.0 {
                return None;
            }
            let r = p.abs() / spread;
            let toward = |c: f64| -> f64 {
                if c == 0.0 {
                    0.0
                } else {
                    -p.signum() * c.signum() * r
                }
            };
            (toward(alpha), toward(beta))
        };
        if !(u.is_finite() && v.is_finite()) {
            return None;
        }
        // a zero only if it is one: the residual at rounding level of the terms
        let residual = (e0 + u * ea + v * eb).abs() + (o0 + u * oa + v * ob).abs();
        let scale =
            e0.abs() + o0.abs() + u.abs() * (ea.abs() + oa.abs()) + v.abs() * (eb.abs() + ob.abs());
        if residual > 1e-8 * scale {
            return None;
        }
        let t = (0..self.m)
            .map(|j| if j == i { v } else { u * s[j] })
            .collect();
        Some(Zero {
            r: u.abs().max(v.abs()),
            y,
            t,
        })
    }

    /// The zero at DC of the smallest scaling: `P_0(0) + r sum t_i g_i(0) = 0`.
    fn dc(&self) -> Option<Zero> {
        self.extreme_coefficient(0, 0.0)
    }

    /// The smallest scaling at which the leading coefficient vanishes (a root at infinity).
    fn at_infinity(&self) -> Option<Zero> {
        let n = self
            .g
            .iter()
            .chain(std::iter::once(&self.p0))
            .map(Poly::degree)
            .max()
            .unwrap_or(0);
        self.extreme_coefficient(n, f64::INFINITY)
    }

    fn extreme_coefficient(&self, k: usize, y: f64) -> Option<Zero> {
        let at = |p: &Poly| p.coeffs().get(k).copied().unwrap_or(0.0);
        let c0 = at(&self.p0);
        let spread: f64 = self.g.iter().map(|g| at(g).abs()).sum();
        if spread == 0.0 {
            return None;
        }
        let r = c0.abs() / spread;
        let sign = crate::poly::sign;
        let t = self.g.iter().map(|g| -sign(c0) * sign(at(g)) * r).collect();
        Some(Zero { r, y, t })
    }

    /// The smallest zero on the edges of the box scaled by `r` (edge theorem at scaling `r`):
    /// roots of `X_i + r Y_s`. `None` when no edge crosses (DC and infinity aside).
    fn edge_test(&self, r: f64) -> Result<Option<Zero>> {
        let mut best: Option<Zero> = None;
        for i in 0..self.m {
            if self.g[i].is_zero() {
                continue;
            }
            for mask in 0..(1u32 << (self.m - 1)) {
                let s = self.signs(i, mask);
                let y = self.y_poly(i, &s)?;
                let poly = self.x[i].try_add(&y.scale(r)?)?;
                for z in positive_roots(&poly)? {
                    if let Some(zero) = self.zero_on_edge(z, i, &s) {
                        if zero.r <= r * (1.0 + EDGE_TOL)
                            && best.as_ref().map_or(true, |b| zero.r < b.r)
                        {
                            best = Some(zero);
                        }
                    }
                }
            }
        }
        Ok(best)
    }

    /// The smallest zero among the stationary points of every edge and the vertex rays: an
    /// upper bound on the margin (every candidate is a genuine zero).
    fn candidates(&self) -> Result<Option<Zero>> {
        let mut best: Option<Zero> = None;
        let mut keep = |z: Option<Zero>| {
            if let Some(z) = z {
                if best.as_ref().map_or(true, |b| z.r < b.r) {
                    best = Some(z);
                }
            }
        };
        keep(self.dc());
        keep(self.at_infinity());
        let m = self.m;
        for i in 0..m {
            if self.g[i].is_zero() {
                continue;
            }
            let dx = self.x[i].deriv();
            // (i, s) and (i, -s) have the same stationary points: half the masks
            let half = if m >= 2 { 1u32 << (m - 2) } else { 1 };
            for mask in 0..half {
                let s = self.signs(i, mask);
                let y = self.y_poly(i, &s)?;
                let stat = dx.try_mul(&y)?.try_sub(&self.x[i].try_mul(&y.deriv())?)?;
                for z in positive_roots(&stat)? {
                    keep(self.zero_on_edge(z, i, &s));
                    let neg: Vec<f64> = s.iter().map(|v| -v).collect();
                    keep(self.zero_on_edge(z, i, &neg));
                }
            }
        }
        // vertex rays: sum_j s_j X_j = 0, each zero read on the vertex's adjacent edges
        for mask in 0..(1u32 << m.saturating_sub(1)) {
            let s: Vec<f64> = (0..m)
                .map(|j| {
                    if j == 0 || mask >> (j - 1) & 1 == 1 {
                        1.0
                    } else {
                        -1.0
                    }
                })
                .collect();
            let mut xv = Poly::zero();
            for (xj, &sj) in self.x.iter().zip(&s) {
                xv = xv.try_add(&xj.scale(sj)?)?;
            }
            for z in positive_roots(&xv)? {
                for i in 0..m {
                    for sign in [1.0, -1.0] {
                        let e: Vec<f64> = s.iter().map(|v| sign * v).collect();
                        keep(self.zero_on_edge(z, i, &e));
                    }
                }
            }
        }
        Ok(best)
    }
}

/// Real positive roots, generously (harmless here: every candidate is evaluated exactly).
fn positive_roots(p: &Poly) -> Result<Vec<f64>> {
    if p.is_zero() || p.degree() == 0 {
        return Ok(Vec::new());
    }
    let k = p.valuation();
    candidate_points(&p.shift_down(k)?)
}

/// Robust stability of the DOB loop (`dob`, controller `c`) over every plant of `family`.
///
/// `rtol` is the relative tolerance to which the margin is located. Errors: `Timebase` when
/// the family's timebase is not the loop's.
pub fn robust_stability(
    family: &PlantFamily,
    dob: Dob<'_>,
    c: Option<&TransferFunction>,
    rtol: f64,
) -> Result<Verdict> {
    if !(rtol.is_finite() && (1e-8..0.5).contains(&rtol)) {
        return Err(Error::InvalidValue(format!(
            "rtol must be in [1e-8, 0.5), got {rtol}"
        )));
    }
    let (f1, f2, dt) = loop_char_factors(family.dt(), dob, c)?;
    let to_var = |p: &Poly| -> Result<Poly> {
        match dt {
            None => Ok(p.clone()),
            Some(t) => z_to_delta(p, t),
        }
    };
    let delta = |n: &Poly, d: &Poly| -> Result<Poly> {
        f1.try_mul(&to_var(d)?)?.try_add(&f2.try_mul(&to_var(n)?)?)
    };
    let centre = family.centre();
    let h = family.half_widths();
    let (nc, dc) = family.member_polys(&centre)?;
    let p0 = delta(&nc, &dc)?;
    if p0.is_zero() {
        return Err(Error::Numerical(
            "the loop's characteristic polynomial is identically zero at the box centre".into(),
        ));
    }
    let (nt, dt_terms) = family.terms();
    let mut g = Vec::with_capacity(family.n_params());
    for i in 0..family.n_params() {
        g.push(delta(&nt[i + 1], &dt_terms[i + 1])?.scale(h[i])?);
    }
    // the continuous image: s itself, or the bilinear image of delta
    let (p0, g) = match dt {
        None => (p0, g),
        Some(t) => {
            let n = g
                .iter()
                .map(Poly::degree)
                .max()
                .unwrap_or(0)
                .max(p0.degree());
            let img: Result<Vec<Poly>> = g.iter().map(|p| bilinear_delta(p, n, t)).collect();
            (bilinear_delta(&p0, n, t)?, img?)
        }
    };
    let w0 = freq_scale(&p0);
    let norm = |p: &Poly| -> Result<Poly> { p.scale_var(w0) };
    let p0 = norm(&p0)?;
    let top = p0.norm_inf();
    let p0 = p0.scale(1.0 / top)?;
    let g: Vec<Poly> = g
        .iter()
        .map(|p| norm(p)?.scale(1.0 / top))
        .collect::<Result<_>>()?;
    let m = g.len();
    let edges = if m == 0 { 0 } else { m << (m - 1) };
    let physical = |y: f64| -> f64 {
        let w = if y.is_infinite() { y } else { y.sqrt() * w0 };
        match dt {
            None => w,
            Some(t) if w.is_infinite() => std::f64::consts::PI / t,
            Some(t) => 2.0 * w.atan() / t,
        }
    };
    let theta = |t: &[f64]| -> Vec<f64> {
        centre
            .iter()
            .zip(&h)
            .zip(t)
            .map(|((c, h), t)| c + h * t)
            .collect()
    };
    let centre_stable = p0.valuation() == 0 && p0.roots()?.iter().all(|z| z.re < 0.0);
    if !centre_stable {
        return Ok(Verdict {
            stable: false,
            centre_stable,
            margin: 0.0,
            omega: f64::NAN,
            critical: centre.clone(),
            worst: centre.clone(),
            edges,
        });
    }
    if m == 0 {
        return Ok(Verdict {
            stable: true,
            centre_stable,
            margin: f64::INFINITY,
            omega: f64::NAN,
            critical: Vec::new(),
            worst: Vec::new(),
            edges,
        });
    }
    let vs = ValueSet::new(p0, g)?;
    // the verdict: the edge theorem on the box itself
    let at_one = vs.edge_test(1.0)?;
    let mut hi: Option<Zero> = vs.candidates()?;
    let better = |hi: &Option<Zero>, z: Zero| -> Option<Zero> {
        match hi {
            Some(b) if b.r <= z.r => Some(b.clone()),
            _ => Some(z),
        }
    };
    let edges_clear = at_one.is_none();
    if let Some(z) = at_one {
        hi = better(&hi, z);
    }
    // the bracket [lo, hi.r]: lo proven (no edge crosses at that scaling, and DC and infinity
    // only above it), hi a genuine zero
    let mut lo = 0.0_f64;
    if edges_clear && hi.as_ref().map_or(true, |z| z.r > 1.0) {
        lo = 1.0;
    }
    if hi.is_none() {
        if let Some(z) = vs.edge_test(MAX_SCALING)? {
            hi = Some(z);
        } else {
            lo = MAX_SCALING;
        }
    }
    let mut steps = 0;
    while let Some(z) = hi.clone() {
        let target = z.r * (1.0 - rtol);
        if lo >= target {
            break;
        }
        // first the cheap proof right below the candidate; if that fails, bisect
        let test = if steps < 4 { target } else { 0.5 * (lo + z.r) };
        match vs.edge_test(test)? {
            Some(found) => hi = better(&hi, found),
            None => lo = test,
        }
        steps += 1;
        if steps > 200 {
            return Err(Error::Numerical(format!(
                "robust stability: the margin could not be bracketed to rtol = {rtol} \
                 (bracket [{lo}, {}])",
                z.r
            )));
        }
    }
    let (margin, omega, critical) = match &hi {
        Some(z) => (z.r, physical(z.y), theta(&z.t)),
        None => (f64::INFINITY, f64::NAN, Vec::new()),
    };
    let worst = match &hi {
        Some(z) if z.r > 0.0 => {
            // on the box's boundary: |t| <= 1, rounding-level values snapped to the centre or
            // a face
            let t: Vec<f64> =
                z.t.iter()
                    .map(|t| {
                        let t = (t / z.r).clamp(-1.0, 1.0);
                        if t.abs() <= 1e-9 {
                            0.0
                        } else if (1.0 - t.abs()) <= 1e-9 {
                            t.signum()
                        } else {
                            t
                        }
                    })
                    .collect();
            theta(&t)
        }
        _ => centre.clone(),
    };
    Ok(Verdict {
        stable: lo >= 1.0 && margin > 1.0,
        centre_stable,
        margin,
        omega,
        critical,
        worst,
        edges,
    })
}

/// A set of plants a loop must keep stable: a parametric family (a proof) or a list of
/// members (each checked by its characteristic roots).
pub enum Plants<'a> {
    /// A family with affine coefficients.
    Family(&'a PlantFamily),
    /// Explicit members.
    Members(&'a [TransferFunction]),
}

impl Plants<'_> {
    /// Every plant's loop internally stable.
    pub fn all_stable(&self, dob: Dob<'_>, c: Option<&TransferFunction>) -> Result<bool> {
        match self {
            Plants::Family(f) => Ok(robust_stability(f, dob, c, 1e-3)?.stable),
            Plants::Members(list) => {
                for p in list.iter() {
                    let l = crate::def::loop_tfs(p, dob, c)?;
                    if !crate::def::is_internally_stable(&l)? {
                        return Ok(false);
                    }
                }
                Ok(true)
            }
        }
    }
}

/// The intervals of Q cutoff (rad/s) for which the DOB loop, Q designed on the nominal `plant`
/// by `spec`, is stable for every plant of `plants`. The sorted `grid` seeds the search: each
/// change of verdict between neighbours is bisected (geometrically) until the stable and
/// unstable cutoffs are within `rtol` relative; the interval ends returned are the stable side
/// (a grid end where the run reaches it).
pub fn stable_cutoffs(
    plant: &TransferFunction,
    spec: &crate::qfilter::QSpec,
    plants: &Plants<'_>,
    c: Option<&TransferFunction>,
    grid: &[f64],
    rtol: f64,
) -> Result<Vec<(f64, f64)>> {
    if grid.is_empty() {
        return Err(Error::InvalidValue("the cutoff grid is empty".into()));
    }
    if let Some(w) = grid.iter().find(|w| !(w.is_finite() && **w > 0.0)) {
        return Err(Error::InvalidValue(format!(
            "cutoffs must be finite and > 0, got {w}"
        )));
    }
    if grid.windows(2).any(|p| p[1] <= p[0]) {
        return Err(Error::InvalidValue(
            "the cutoff grid must be strictly increasing".into(),
        ));
    }
    if !(rtol.is_finite() && rtol > 0.0 && rtol < 1.0) {
        return Err(Error::InvalidValue(format!(
            "rtol must be in (0, 1), got {rtol}"
        )));
    }
    let ok = |w: f64| -> Result<bool> {
        let mut spec = spec.clone();
        spec.cutoff = Some(w);
        let q = crate::qfilter::design_q(plant, &spec)?;
        plants.all_stable(Dob::Def(&q), c)
    };
    let verdicts: Vec<bool> = grid.iter().map(|&w| ok(w)).collect::<Result<_>>()?;
    // the stable end of the boundary between a (verdict va) and b
    let boundary = |a: f64, b: f64, va: bool| -> Result<f64> {
        let (mut s, mut u) = if va { (a, b) } else { (b, a) };
        while (s / u).max(u / s) > 1.0 + rtol {
            let mid = (s * u).sqrt();
            if ok(mid)? {
                s = mid;
            } else {
                u = mid;
            }
        }
        Ok(s)
    };
    let mut out = Vec::new();
    let mut start: Option<f64> = None;
    for k in 0..grid.len() {
        if verdicts[k] && start.is_none() {
            start = Some(if k == 0 {
                grid[0]
            } else {
                boundary(grid[k - 1], grid[k], false)?
            });
        }
        if verdicts[k] && (k + 1 == grid.len() || !verdicts[k + 1]) {
            let end = if k + 1 == grid.len() {
                grid[k]
            } else {
                boundary(grid[k], grid[k + 1], true)?
            };
            out.push((start.take().unwrap_or(grid[k]), end));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::tf;

    fn fixed(c: &[f64]) -> Vec<(f64, f64)> {
        c.iter().map(|&v| (v, v)).collect()
    }

    /// The largest real part of the roots of `Delta` of the plain loop `C = 1` around `p`.
    fn max_re(p: &TransferFunction) -> f64 {
        let l = crate::def::loop_tfs(p, Dob::None, Some(&tf(&[1.0], &[1.0]))).unwrap();
        l.char_poly
            .roots()
            .unwrap()
            .iter()
            .map(|z| z.re)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    #[test]
    fn gain_interval_margin_is_the_closed_form() {
        // P = k / (s + 1)^3 with C = 1: Delta = (s + 1)^3 + k, stable iff -1 < k < 8, the upper
        // crossing at w = sqrt 3 and the lower at DC
        let c = tf(&[1.0], &[1.0]);
        for (lo, hi) in [(0.5, 4.0), (0.5, 9.0), (-0.9, -0.2), (-0.95, -0.01)] {
            let f =
                PlantFamily::interval(&[(lo, hi)], &fixed(&[1.0, 3.0, 3.0, 1.0]), None).unwrap();
            let v = robust_stability(&f, Dob::None, Some(&c), 1e-8).unwrap();
            let (ctr, h) = (0.5 * (lo + hi), 0.5 * (hi - lo));
            let (up, down) = ((8.0 - ctr) / h, (ctr + 1.0) / h);
            let want = up.min(down);
            assert!((v.margin - want).abs() <= 1e-8 * want, "{v:?} vs {want}");
            assert_eq!(v.stable, want > 1.0);
            if up < down {
                assert!((v.omega - 3f64.sqrt()).abs() <= 1e-6, "{v:?}");
                assert!((v.critical[0] - 8.0).abs() <= 1e-7, "{v:?}");
            } else {
                assert_eq!(v.omega, 0.0);
                assert!((v.critical[0] + 1.0).abs() <= 1e-7, "{v:?}");
            }
        }
    }

    #[test]
    fn two_parameter_corner_of_the_routh_hyperbola() {
        // P = 1 / (s^3 + a s^2 + b s), C = 1: Delta = s^3 + a s^2 + b s + 1, stable iff a b > 1.
        // Box a in [2, 4], b in [0.4, 1.6]: the scaled box first meets a b = 1 at its lower
        // corner (3 - r)(1 - 0.6 r) = 1, r = (14 - sqrt 76) / 6, where w = 1 / sqrt(a)
        let c = tf(&[1.0], &[1.0]);
        let f = PlantFamily::interval(
            &fixed(&[1.0]),
            &[(1.0, 1.0), (2.0, 4.0), (0.4, 1.6), (0.0, 0.0)],
            None,
        )
        .unwrap();
        let v = robust_stability(&f, Dob::None, Some(&c), 1e-8).unwrap();
        let want = (14.0 - 76f64.sqrt()) / 6.0;
        assert!(!v.stable);
        assert!((v.margin - want).abs() <= 1e-9, "{v:?} vs {want}");
        let (a, b) = (v.critical[0], v.critical[1]);
        assert!((a * b - 1.0).abs() <= 1e-8, "{v:?}");
        assert!((v.omega - 1.0 / a.sqrt()).abs() <= 1e-7, "{v:?}");
        // the square box [2, 4]^2 is stable with margin 2 (corner a = b = 1)
        let f = PlantFamily::interval(
            &fixed(&[1.0]),
            &[(1.0, 1.0), (2.0, 4.0), (2.0, 4.0), (0.0, 0.0)],
            None,
        )
        .unwrap();
        let v = robust_stability(&f, Dob::None, Some(&c), 1e-8).unwrap();
        assert!(v.stable && (v.margin - 2.0).abs() <= 1e-9, "{v:?}");
        assert_eq!(v.edges, 4);
    }

    #[test]
    fn generators_of_one_parity_are_parallel_and_still_found() {
        // P = 1/(s^3 + a s^2 + b s + c), C = 1: Delta = s^3 + a s^2 + b s + c + 1, Hurwitz iff
        // a b > c + 1. a and c multiply even powers, so their generators are real multiples of
        // one direction at every frequency (a degenerate, segment value set). With b = 1.5,
        // a in [1, 3], c in [0, 2]: (2 - r) 1.5 = 2 + r at r = 0.4, where w^2 = b
        let c = tf(&[1.0], &[1.0]);
        let f = PlantFamily::interval(
            &fixed(&[1.0]),
            &[(1.0, 1.0), (1.0, 3.0), (1.5, 1.5), (0.0, 2.0)],
            None,
        )
        .unwrap();
        let v = robust_stability(&f, Dob::None, Some(&c), 1e-8).unwrap();
        assert!(!v.stable, "{v:?}");
        assert!((v.margin - 0.4).abs() <= 1e-7, "{v:?}");
        assert!((v.omega - 1.5f64.sqrt()).abs() <= 1e-6, "{v:?}");
        assert!((v.critical[0] - 1.6).abs() <= 1e-6 && (v.critical[1] - 1.4).abs() <= 1e-6);
        // the same box shrunk below the margin is proven stable
        let f = PlantFamily::interval(
            &fixed(&[1.0]),
            &[(1.0, 1.0), (1.7, 2.3), (1.5, 1.5), (0.7, 1.3)],
            None,
        )
        .unwrap();
        let v = robust_stability(&f, Dob::None, Some(&c), 1e-8).unwrap();
        assert!(v.stable && (v.margin - 0.4 / 0.3).abs() <= 1e-6, "{v:?}");
    }

    /// The margin against a brute-force search: the box scaled by `r` is sampled densely
    /// (surface grid) and the smallest unstable `r` bisected with the characteristic roots.
    fn brute_margin(f: &PlantFamily) -> f64 {
        let (ctr, h) = (f.centre(), f.half_widths());
        let m = ctr.len();
        let n: usize = 11;
        let unstable_at = |r: f64| -> bool {
            // every point of the grid on the box surface (some coordinate at +-1)
            let total = n.pow(m as u32);
            (0..total).any(|mut k| {
                let t: Vec<f64> = (0..m)
                    .map(|_| {
                        let i = k % n;
                        k /= n;
                        -1.0 + 2.0 * i as f64 / (n - 1) as f64
                    })
                    .collect();
                if !t.iter().any(|v| v.abs() == 1.0) {
                    return false;
                }
                let theta: Vec<f64> = (0..m).map(|i| ctr[i] + r * h[i] * t[i]).collect();
                max_re(&f.member(&theta).unwrap()) >= 0.0
            })
        };
        let (mut lo, mut hi) = (0.0, 64.0);
        if !unstable_at(hi) {
            return f64::INFINITY;
        }
        for _ in 0..30 {
            let mid = 0.5 * (lo + hi);
            if unstable_at(mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        hi
    }

    #[test]
    fn margins_of_random_families_agree_with_brute_force() {
        // fourth-order plants 1 / (s^4 + a3 s^3 + a2 s^2 + a1 s + a0) with C = k: three of the
        // coefficients uncertain around a stable centre; the surface grid can only find a
        // margin at or above the true one, within its grid spacing
        let mut seed = 7u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..6 {
            // a stable centre: (s + p1)(s + p2)(s^2 + 2 z w s + w^2)
            let (p1, p2, z, w) = (
                0.5 + rnd(),
                1.0 + 2.0 * rnd(),
                0.1 + 0.5 * rnd(),
                0.5 + rnd(),
            );
            let d = Poly::new(vec![p1, 1.0])
                .unwrap()
                .try_mul(&Poly::new(vec![p2, 1.0]).unwrap())
                .unwrap()
                .try_mul(&Poly::new(vec![w * w, 2.0 * z * w, 1.0]).unwrap())
                .unwrap();
            let c = d.coeffs();
            let mut wid = |v: f64| 0.3 * v.abs() * (0.2 + rnd());
            let (w3, w1, w0) = (wid(c[3]), wid(c[1]), wid(c[0]));
            let den = [
                (1.0, 1.0),
                (c[3] - w3, c[3] + w3),
                (c[2], c[2]),
                (c[1] - w1, c[1] + w1),
                (c[0] - w0, c[0] + w0),
            ];
            // subtract the controller's k = 1 from the constant so that the loop is d(s)
            let den: Vec<(f64, f64)> = den
                .iter()
                .enumerate()
                .map(|(i, &(a, b))| if i == 4 { (a - 1.0, b - 1.0) } else { (a, b) })
                .collect();
            let f = PlantFamily::interval(&fixed(&[1.0]), &den, None).unwrap();
            let v = robust_stability(&f, Dob::None, Some(&tf(&[1.0], &[1.0])), 1e-8).unwrap();
            let brute = brute_margin(&f);
            assert!(v.margin <= brute * (1.0 + 1e-6), "{v:?} vs brute {brute}");
            // the critical member is on the boundary
            let re = max_re(&f.member(&v.critical).unwrap());
            assert!(re.abs() <= 1e-6, "critical member max Re {re}, {v:?}");
            // and the scaled box just below the margin is stable at every corner
            assert!(brute <= v.margin * 1.03 + 1e-9, "{v:?} vs brute {brute}");
        }
    }

    #[test]
    fn do_dat_interval_example() {
        // C = 1/(s + 1), P_n = (s^2 + s + 5)/(s + 1)^3, P = (s^2 + beta s + 5)/(s + 1)^3 with
        // beta in [-0.2, 2], Q = 1/(tau s + 1) (a Filter DOB): verdict against a dense beta grid
        let c = tf(&[1.0], &[1.0, 1.0]);
        let pn = tf(&[5.0, 1.0, 1.0], &[1.0, 3.0, 3.0, 1.0]);
        let f = PlantFamily::interval(
            &[(1.0, 1.0), (-0.2, 2.0), (5.0, 5.0)],
            &fixed(&[1.0, 3.0, 3.0, 1.0]),
            None,
        )
        .unwrap();
        for tau in [0.01, 0.1, 0.5, 2.0] {
            let q = tf(&[1.0], &[1.0, tau]);
            let dob = Dob::Filter {
                q: &q,
                nominal: &pn,
            };
            let v = robust_stability(&f, dob, Some(&c), 1e-8).unwrap();
            let grid_stable = (0..=400).all(|k| {
                let beta = -0.2 + 2.2 * k as f64 / 400.0;
                let l = crate::def::loop_tfs(&f.member(&[beta]).unwrap(), dob, Some(&c)).unwrap();
                crate::def::is_internally_stable(&l).unwrap()
            });
            assert_eq!(v.stable, grid_stable, "tau = {tau}: {v:?}");
            if !v.stable {
                // the boundary member: a root on the axis
                let l =
                    crate::def::loop_tfs(&f.member(&v.critical).unwrap(), dob, Some(&c)).unwrap();
                let re = l
                    .char_poly
                    .roots()
                    .unwrap()
                    .iter()
                    .map(|z| z.re)
                    .fold(-1e300, f64::max);
                assert!(re.abs() <= 1e-6, "tau = {tau}: {re}");
            }
        }
    }
}
