//! Plant families whose coefficients are affine in interval parameters.

use crate::error::{Error, Result};
use crate::poly::Poly;
use crate::tf::TransferFunction;

/// The most uncertain parameters a family may have: the edge theorem checks `m 2^(m-1)` edges
/// of the parameter box (24 576 for 12).
pub const MAX_PARAMETERS: usize = 12;

/// A plant family `P(theta) = N(theta) / D(theta)` with
/// `N = N_0 + sum_i theta_i N_i`, `D = D_0 + sum_i theta_i D_i` and each parameter in an
/// interval `lo_i <= theta_i <= hi_i`. Independent interval coefficients are the case
/// `theta_i` = one coefficient ([`PlantFamily::interval`]).
///
/// The leading coefficients of `N` and `D` may not vanish anywhere in the box (the relative
/// degree is the same for every member), which is checked on construction.
#[derive(Clone, Debug, PartialEq)]
pub struct PlantFamily {
    num: Vec<Poly>,
    den: Vec<Poly>,
    bounds: Vec<(f64, f64)>,
    names: Vec<String>,
    dt: Option<f64>,
}

/// `[min, max]` over the box of the affine form `c_0 + sum_i theta_i c_i`.
fn affine_range(c0: f64, c: &[f64], bounds: &[(f64, f64)]) -> (f64, f64) {
    c.iter()
        .zip(bounds)
        .fold((c0, c0), |(lo, hi), (&ci, &(a, b))| {
            let (x, y) = (ci * a, ci * b);
            (lo + x.min(y), hi + x.max(y))
        })
}

/// A parameter's interval: finite, `lo <= hi`.
fn check_interval(name: &str, lo: f64, hi: f64) -> Result<()> {
    if !(lo.is_finite() && hi.is_finite()) {
        return Err(Error::InvalidValue(format!(
            "the interval of {name} must be finite, got ({lo}, {hi})"
        )));
    }
    if lo > hi {
        return Err(Error::InvalidValue(format!(
            "the interval of {name} is inverted: low {lo} > high {hi}"
        )));
    }
    Ok(())
}

impl PlantFamily {
    /// The family `N_0 + sum theta_i N_i` over `D_0 + sum theta_i D_i` (ascending
    /// polynomials in `s`, or in `z` for `dt = Some(..)`), `theta_i` in `bounds[i]`.
    pub fn new(
        num: Vec<Poly>,
        den: Vec<Poly>,
        bounds: Vec<(f64, f64)>,
        names: Vec<String>,
        dt: Option<f64>,
    ) -> Result<Self> {
        let m = bounds.len();
        if num.len() != m + 1 || den.len() != m + 1 || names.len() != m {
            return Err(Error::Dimension(format!(
                "a family with {m} parameters needs {} numerator and denominator terms and {m} \
                 names, got {}, {} and {}",
                m + 1,
                num.len(),
                den.len(),
                names.len()
            )));
        }
        if m > MAX_PARAMETERS {
            return Err(Error::InvalidValue(format!(
                "a family has at most {MAX_PARAMETERS} uncertain parameters (the edge theorem \
                 checks m 2^(m-1) edges), got {m}"
            )));
        }
        for (name, &(lo, hi)) in names.iter().zip(&bounds) {
            check_interval(name, lo, hi)?;
        }
        if let Some(dt) = dt {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(Error::InvalidValue(format!(
                    "the sampling time must be finite and > 0, got {dt}"
                )));
            }
        }
        let fam = Self {
            num,
            den,
            bounds,
            names,
            dt,
        };
        // the denominator cannot vanish identically; a box where a leading coefficient
        // changes sign is a family (robust stability answers "not stable" for it: a root
        // passes through infinity), only the relative degree is then not one number
        if fam.den.iter().all(Poly::is_zero) {
            return Err(Error::InvalidValue(
                "the family's denominator is identically zero".into(),
            ));
        }
        Ok(fam)
    }

    /// Independent interval coefficients, descending: each entry `(lo, hi)` (`lo == hi` for a
    /// fixed coefficient). The uncertain ones become the parameters `num[k]` / `den[k]`
    /// (`k` counted from the highest power, as given).
    pub fn interval(num: &[(f64, f64)], den: &[(f64, f64)], dt: Option<f64>) -> Result<Self> {
        if num.is_empty() || den.is_empty() {
            return Err(Error::InvalidValue(
                "an interval family needs at least one numerator and one denominator coefficient"
                    .into(),
            ));
        }
        let mut bounds = Vec::new();
        let mut names = Vec::new();
        let mut slots = Vec::new(); // (is_den, ascending power)
        let mut fixed = |coeffs: &[(f64, f64)], what: &str, is_den: bool| -> Result<Vec<f64>> {
            let n = coeffs.len();
            let mut c = vec![0.0; n];
            for (k, &(lo, hi)) in coeffs.iter().enumerate() {
                let name = format!("{what}[{k}]");
                check_interval(&name, lo, hi)?;
                if lo == hi {
                    c[n - 1 - k] = lo;
                } else {
                    bounds.push((lo, hi));
                    names.push(name);
                    slots.push((is_den, n - 1 - k));
                }
            }
            Ok(c)
        };
        let n0 = fixed(num, "num", false)?;
        let d0 = fixed(den, "den", true)?;
        let mono = |k: usize, len: usize| -> Result<Poly> {
            let mut c = vec![0.0; len];
            c[k] = 1.0;
            Poly::new(c)
        };
        let mut nums = vec![Poly::new(n0)?];
        let mut dens = vec![Poly::new(d0)?];
        for &(is_den, k) in &slots {
            if is_den {
                nums.push(Poly::zero());
                dens.push(mono(k, den.len())?);
            } else {
                nums.push(mono(k, num.len())?);
                dens.push(Poly::zero());
            }
        }
        Self::new(nums, dens, bounds, names, dt)
    }

    /// The numerator's and the denominator's degrees are the same on the whole box (what a
    /// relative degree and a high-frequency gain need).
    fn check_degrees(&self) -> Result<()> {
        self.check_degree(&self.num, "numerator")?;
        self.check_degree(&self.den, "denominator")
    }

    /// The relative degree is the same on the whole box: the coefficient of the highest power
    /// any term has must keep its sign.
    fn check_degree(&self, terms: &[Poly], what: &str) -> Result<()> {
        let deg = terms
            .iter()
            .filter(|p| !p.is_zero())
            .map(Poly::degree)
            .max();
        let Some(deg) = deg else {
            return if what == "denominator" {
                Err(Error::InvalidValue(
                    "the family's denominator is identically zero".into(),
                ))
            } else {
                Ok(())
            };
        };
        let coeff = |p: &Poly| p.coeffs().get(deg).copied().unwrap_or(0.0);
        let c: Vec<f64> = terms[1..].iter().map(coeff).collect();
        let (lo, hi) = affine_range(coeff(&terms[0]), &c, &self.bounds);
        if lo <= 0.0 && hi >= 0.0 {
            // a vertex on each side, named
            let vertex = |low_side: bool| -> Vec<String> {
                c.iter()
                    .zip(&self.bounds)
                    .zip(&self.names)
                    .filter(|((&ci, _), _)| ci != 0.0)
                    .map(|((&ci, &(a, b)), name)| {
                        let v = if (ci > 0.0) == low_side { a } else { b };
                        format!("{name} = {v}")
                    })
                    .collect()
            };
            let power = if self.dt.is_some() { "z" } else { "s" };
            return Err(Error::InvalidValue(format!(
                "the relative degree changes inside the box: the {what}'s {power}^{deg} \
                 coefficient ranges over [{lo}, {hi}] (lowest at {}, highest at {}), so it is \
                 zero for some member",
                vertex(true).join(", "),
                vertex(false).join(", ")
            )));
        }
        Ok(())
    }

    /// Number of uncertain parameters.
    pub fn n_params(&self) -> usize {
        self.bounds.len()
    }
    /// The parameters' intervals.
    pub fn bounds(&self) -> &[(f64, f64)] {
        &self.bounds
    }
    /// The parameters' names.
    pub fn names(&self) -> &[String] {
        &self.names
    }
    /// Sampling time of a discrete family (coefficients in `z`); `None` in continuous time.
    pub fn dt(&self) -> Option<f64> {
        self.dt
    }
    /// The centre of the box.
    pub fn centre(&self) -> Vec<f64> {
        self.bounds.iter().map(|&(a, b)| 0.5 * (a + b)).collect()
    }
    /// The half-widths of the box.
    pub fn half_widths(&self) -> Vec<f64> {
        self.bounds.iter().map(|&(a, b)| 0.5 * (b - a)).collect()
    }
    /// The affine terms `(N_0, N_1, ...)` and `(D_0, D_1, ...)`.
    pub fn terms(&self) -> (&[Poly], &[Poly]) {
        (&self.num, &self.den)
    }

    fn combine(terms: &[Poly], theta: &[f64]) -> Result<Poly> {
        let mut p = terms[0].clone();
        for (t, &th) in terms[1..].iter().zip(theta) {
            if !t.is_zero() && th != 0.0 {
                p = p.try_add(&t.scale(th)?)?;
            }
        }
        Ok(p)
    }

    /// `(N(theta), D(theta))`.
    pub fn member_polys(&self, theta: &[f64]) -> Result<(Poly, Poly)> {
        if theta.len() != self.n_params() {
            return Err(Error::Dimension(format!(
                "the family has {} parameters, got {} values",
                self.n_params(),
                theta.len()
            )));
        }
        if let Some(v) = theta.iter().find(|v| !v.is_finite()) {
            return Err(Error::InvalidValue(format!(
                "parameter values must be finite, got {v}"
            )));
        }
        Ok((
            Self::combine(&self.num, theta)?,
            Self::combine(&self.den, theta)?,
        ))
    }

    /// The member plant at `theta`.
    pub fn member(&self, theta: &[f64]) -> Result<TransferFunction> {
        let (n, d) = self.member_polys(theta)?;
        TransferFunction::new(n, d, self.dt)
    }

    /// Relative degree, the same for every member (checked on construction).
    pub fn relative_degree(&self) -> Result<i64> {
        self.check_degrees()?;
        let g = self.member(&self.centre())?;
        Ok(g.den().degree() as i64 - g.num().degree() as i64)
    }

    /// `[min, max]` over the box of the high-frequency gain `lead N / lead D` (the leading
    /// coefficients of the highest powers the family has). A ratio of two affine forms is
    /// monotone in each parameter where the denominator keeps its sign, so both extremes are
    /// at vertices.
    pub fn high_frequency_gain(&self) -> Result<(f64, f64)> {
        self.check_degrees()?;
        let lead = |terms: &[Poly]| -> Vec<f64> {
            let deg = terms.iter().map(Poly::degree).max().unwrap_or(0);
            terms
                .iter()
                .map(|p| p.coeffs().get(deg).copied().unwrap_or(0.0))
                .collect()
        };
        let (ln, ld) = (lead(&self.num), lead(&self.den));
        let m = self.n_params();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for mask in 0u32..(1u32 << m) {
            let theta: Vec<f64> = (0..m)
                .map(|i| {
                    let (a, b) = self.bounds[i];
                    if mask >> i & 1 == 1 {
                        b
                    } else {
                        a
                    }
                })
                .collect();
            let f = |c: &[f64]| c[0] + c[1..].iter().zip(&theta).map(|(a, t)| a * t).sum::<f64>();
            let g = f(&ln) / f(&ld);
            lo = lo.min(g);
            hi = hi.max(g);
        }
        Ok((lo, hi))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interval_members_and_names() {
        // P = (s^2 + beta s + 5) / (s + 1)^3, beta in [-0.2, 2]
        let f = PlantFamily::interval(
            &[(1.0, 1.0), (-0.2, 2.0), (5.0, 5.0)],
            &[(1.0, 1.0), (3.0, 3.0), (3.0, 3.0), (1.0, 1.0)],
            None,
        )
        .unwrap();
        assert_eq!(f.names(), ["num[1]"]);
        let g = f.member(&[0.7]).unwrap();
        assert_eq!(g.num().coeffs(), [5.0, 0.7, 1.0]);
        assert_eq!(g.den().coeffs(), [1.0, 3.0, 3.0, 1.0]);
        assert_eq!(f.relative_degree().unwrap(), 1);
    }

    #[test]
    fn bad_boxes_are_named() {
        let one = [(1.0, 1.0)];
        let e = PlantFamily::interval(&one, &[(2.0, 1.0), (1.0, 1.0)], None).unwrap_err();
        assert!(e.to_string().contains("den[0] is inverted"), "{e}");
        let f = PlantFamily::interval(&one, &[(-1.0, 1.0), (1.0, 1.0)], None).unwrap();
        let e = f.relative_degree().unwrap_err();
        assert!(
            e.to_string().contains("relative degree changes")
                && e.to_string().contains("den[0] = -1"),
            "{e}"
        );
        let e = PlantFamily::interval(&[(f64::NAN, 1.0)], &one, None).unwrap_err();
        assert!(e.to_string().contains("num[0]"), "{e}");
    }

    #[test]
    fn high_frequency_gain_range_is_at_vertices() {
        // (a s + 1) / (b s^2 + s): lead ratio a / b, a in [1, 2], b in [0.5, 4]
        let f = PlantFamily::interval(
            &[(1.0, 2.0), (1.0, 1.0)],
            &[(0.5, 4.0), (1.0, 1.0), (0.0, 0.0)],
            None,
        )
        .unwrap();
        let (lo, hi) = f.high_frequency_gain().unwrap();
        assert_eq!((lo, hi), (0.25, 4.0));
    }
}
