//! The gridded problem's data: the structure's affine rows in the scaled design variable, the
//! frequency grid and the rows a step includes.

use num_complex::Complex64;

use crate::error::Result;
use crate::poly::Poly;
use crate::qfilter::QFilter;
use crate::tf::TransferFunction;

use super::checks::Kind;
use super::socp::{Affine, Row};
use super::{replace_denominator, OBJECTIVE};

/// The plant's numerator data the rows need, in the scaled design variable `sigma = v / w0`.
pub(super) struct Structure {
    pub(super) base: QFilter,
    pub(super) dt: Option<f64>,
    pub(super) w0: f64,
    pub(super) n: usize,
    pub(super) n_i: usize,
    pub(super) nu: Poly,
    /// `R_k` for `k < n_i` as affine functions of `x` (`R_0 = 1`).
    pub(super) r: Vec<(f64, Vec<f64>)>,
    pub(super) d: Poly,
    pub(super) ns: Poly,
    /// Q P_n^-1 tends to a nonzero constant at `w -> inf` (continuous, `rho_q = rho_p`).
    pub(super) noise_at_inf: Option<f64>,
}

impl Structure {
    pub(super) fn new(base: QFilter, w0: f64) -> Result<Self> {
        let n = base.order();
        let n_i = base.integrators();
        let nu = base.nu_poly().scale_var(w0)?;
        let (ns_v, d_v) = base.design_plant();
        let (ns, d) = (ns_v.scale_var(w0)?, d_v.scale_var(w0)?);
        let nuc = nu.coeffs();
        let mut r: Vec<(f64, Vec<f64>)> = Vec::with_capacity(n_i);
        for k in 0..n_i {
            // R_k = phi_k - sum_{j=1..k} nu_j R_{k-j}, phi_0 = 1, phi_k = x_{k-1}
            let (mut c, mut g) = if k == 0 {
                (1.0, vec![0.0; n])
            } else {
                let mut g = vec![0.0; n];
                g[k - 1] = 1.0;
                (0.0, g)
            };
            for j in 1..=k.min(nu.degree()) {
                let (rc, rg) = &r[k - j];
                c -= nuc[j] * rc;
                for (gi, ri) in g.iter_mut().zip(rg) {
                    *gi -= nuc[j] * ri;
                }
            }
            r.push((c, g));
        }
        let rho_p = d.degree() - nu.degree() - ns.degree();
        let noise_at_inf = (base.dt().is_none() && base.relative_degree() == rho_p)
            .then(|| d.leading() / ns.leading());
        Ok(Self {
            dt: base.dt(),
            base,
            w0,
            n,
            n_i,
            nu,
            r,
            d,
            ns,
            noise_at_inf,
        })
    }

    /// `sigma` at `omega` rad/s.
    pub(super) fn sigma(&self, omega: f64) -> Complex64 {
        match self.dt {
            None => Complex64::new(0.0, omega / self.w0),
            Some(dt) => crate::tf::delta_on_circle(omega * dt, dt) / self.w0,
        }
    }

    /// `(F, R, N_u)` at `omega`: `F` and `R` affine in `x`, `N_u` a number.
    pub(super) fn at(&self, omega: f64) -> (Affine, Affine, Complex64) {
        self.at_sigma(self.sigma(omega))
    }

    /// `(F, R, N_u)` at a point `s` of the scaled design variable.
    pub(super) fn at_sigma(&self, s: Complex64) -> (Affine, Affine, Complex64) {
        let mut pw = Vec::with_capacity(self.n + 1);
        let mut acc = Complex64::new(1.0, 0.0);
        for _ in 0..=self.n {
            pw.push(acc);
            acc *= s;
        }
        let f = Affine {
            c: Complex64::new(1.0, 0.0),
            a: pw[1..].to_vec(),
        };
        let mut r = Affine {
            c: Complex64::new(0.0, 0.0),
            a: vec![Complex64::new(0.0, 0.0); self.n],
        };
        for (k, (c, g)) in self.r.iter().enumerate() {
            r.c += pw[k] * c;
            for (ai, gi) in r.a.iter_mut().zip(g) {
                *ai += pw[k] * gi;
            }
        }
        (f, r, self.nu.eval_complex(s))
    }

    /// `F(sigma)` from `x`.
    pub(super) fn f_poly(&self, x: &[f64]) -> Result<Poly> {
        let mut c = vec![1.0];
        c.extend_from_slice(x);
        Poly::new(c)
    }

    /// The roots of `F` in the design variable `v = w0 sigma`, or `None` when one is not
    /// strictly stable or slower than `slowest` (rad/s).
    pub(super) fn stable_poles(&self, x: &[f64], slowest: f64) -> Result<Option<Vec<Complex64>>> {
        let roots = self.f_poly(x)?.roots()?;
        let poles: Vec<Complex64> = roots.iter().map(|&r| r * self.w0).collect();
        Ok(poles
            .iter()
            .all(|&p| p.is_finite() && self.base.is_stable_pole(p) && p.norm() >= slowest)
            .then_some(poles))
    }

    /// The Q filter of `x`.
    pub(super) fn filter(&self, x: &[f64]) -> Result<QFilter> {
        let f: Vec<f64> = std::iter::once(1.0)
            .chain(
                x.iter()
                    .enumerate()
                    .map(|(k, v)| v / self.w0.powi(k as i32 + 1)),
            )
            .collect();
        replace_denominator(&self.base, Poly::new(f)?)
    }

    /// `x` of a designed Q (its denominator in sigma).
    pub(super) fn x_of(&self, q: &QFilter) -> Vec<f64> {
        q.tf().den().coeffs()[1..]
            .iter()
            .enumerate()
            .map(|(k, v)| v * self.w0.powi(k as i32 + 1))
            .collect()
    }
}

/// What a row measures.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(u8)]
pub(super) enum Measure {
    Q,
    OneMinusQ,
    WeightedQ,
    Noise,
}

/// A requirement as the iteration sees it.
#[derive(Clone, Debug)]
pub(super) struct Group {
    pub(super) kind: Kind,
    pub(super) omega: f64,
    pub(super) bound: f64,
}

/// Grid data: the frequencies, and for each the affine `F`, `R` and the numbers the rows need.
#[derive(Default)]
pub(super) struct Grid {
    pub(super) omega: Vec<f64>,
    pub(super) fs: Vec<Affine>,
    pub(super) rs: Vec<Affine>,
    pub(super) nus: Vec<Complex64>,
}

impl Grid {
    pub(super) fn push(&mut self, st: &Structure, omega: f64) {
        let (f, r, nu) = st.at(omega);
        self.omega.push(omega);
        self.fs.push(f);
        self.rs.push(r);
        self.nus.push(nu);
    }

    /// The affine `A` of `measure` at point `p`.
    pub(super) fn a(
        &self,
        st: &Structure,
        w: Option<&TransferFunction>,
        p: usize,
        m: Measure,
    ) -> Affine {
        let r = &self.rs[p];
        let nu = self.nus[p];
        match m {
            Measure::Q => r.scaled(nu),
            Measure::OneMinusQ => r.scaled(-nu).plus(&self.fs[p]),
            Measure::WeightedQ => {
                let wv = w
                    .map(|w| w.frequency_response(&[self.omega[p]]).map(|v| v[0]))
                    .and_then(|r| r.ok())
                    .unwrap_or(Complex64::new(0.0, 0.0));
                r.scaled(nu * wv)
            }
            Measure::Noise => {
                let s = st.sigma(self.omega[p]);
                r.scaled(st.d.eval_complex(s) / st.ns.eval_complex(s))
            }
        }
    }
}

/// Largest `|A| / |F|` per row at `x`, and the objective / violation they give.
pub(super) fn evaluate(grid: &Grid, rows: &[Row], x: &[f64]) -> (f64, f64, Vec<f64>) {
    let mut t: f64 = 0.0;
    let mut e = f64::NEG_INFINITY;
    let mut per_row = Vec::with_capacity(rows.len());
    for r in rows {
        let v = r.a.eval(x).norm() / grid.fs[r.point].eval(x).norm();
        per_row.push(v);
        match r.bound {
            None => t = t.max(v),
            Some(b) => e = e.max(v / b - 1.0),
        }
    }
    (t, e, per_row)
}

/// The rows a step includes: every point requirement, and of each function of frequency the
/// grid's local maxima within 80 % of their bound (or of the objective) with two neighbours
/// on each side. The rest cannot become the largest without the full evaluation after the
/// step noticing; then the step is redone with every row (`all`).
pub(super) fn active_rows(
    rows: &[Row],
    per_row: &[f64],
    t: f64,
    groups: &[Group],
    omega: &[f64],
    all: bool,
) -> Vec<bool> {
    if all {
        return vec![true; rows.len()];
    }
    let mut active = vec![false; rows.len()];
    let mut series: std::collections::BTreeMap<(usize, u8), Vec<usize>> = Default::default();
    for (i, r) in rows.iter().enumerate() {
        let point =
            r.group != OBJECTIVE && matches!(groups[r.group].kind, Kind::Rejection | Kind::RollOff);
        if point {
            active[i] = true;
        } else {
            series.entry((r.group, r.series)).or_default().push(i);
        }
    }
    for idx in series.values_mut() {
        idx.sort_by(|&a, &b| omega[rows[a].point].total_cmp(&omega[rows[b].point]));
        let v = |k: usize| per_row[idx[k]];
        for k in 0..idx.len() {
            let level = rows[idx[k]].bound.unwrap_or(t);
            let left = if k > 0 { v(k - 1) } else { f64::NEG_INFINITY };
            let right = if k + 1 < idx.len() {
                v(k + 1)
            } else {
                f64::NEG_INFINITY
            };
            if v(k) >= 0.8 * level && v(k) >= left && v(k) >= right {
                for j in k.saturating_sub(2)..(k + 3).min(idx.len()) {
                    active[idx[j]] = true;
                }
            }
        }
    }
    active
}
