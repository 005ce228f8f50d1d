//! The high-bandwidth condition of Shim & Jo (Automatica 45, 2009): the fast dynamics of the
//! DOB loop as Q's bandwidth grows.
//!
//! In the time scale of Q (`s = sigma / tau`, `tau -> 0`) a plant of relative degree `nu` is
//! `P ~ g / s^nu` and the nominal `P_n ~ g_n / s^nu`, so `P / P_n -> gamma = g / g_n` and a
//! proper controller's `C P` vanishes. The loop's characteristic equation
//! `1 - Q + Q P_n^-1 P = 0` becomes, with `Q = N_q / D_q`,
//! `p_f(sigma) = D_q(sigma) + (gamma - 1) N_q(sigma) = (D_q - N_q) + gamma N_q`:
//! the fast polynomial. For small enough `tau` the loop is stable for every member iff `p_f` is
//! Hurwitz for every `gamma` of the family (with the members' zeros and the nominal
//! outer loop stable: the slow dynamics). `p_f` is affine in `gamma`, so the set of `gamma` for
//! which it is Hurwitz is a union of intervals whose ends are where a root crosses the axis:
//! `gamma = -(D_q - N_q)(j w) / N_q(j w)` at the real roots of the crossing polynomial.
//! Example: binomial Q of order 4 with `n_i = 3` on `1/(J s^2)`:
//! `p_f = s^4 + 4 s^3 + 6 gamma s^2 + 4 gamma s + gamma`, Hurwitz iff `gamma > 1/5` (Routh).

use crate::error::{Error, Result};
use crate::poly::maps::even_odd;
use crate::poly::{freq_scale, Poly};
use crate::tf::TransferFunction;

/// `p_f(sigma; gamma) = base + gamma N_q` in the normalised variable `sigma = s / w0`.
#[derive(Clone, Debug, PartialEq)]
pub struct FastPolynomial {
    /// `D_q - N_q` (the numerator of `1 - Q`).
    pub base: Poly,
    /// `N_q`.
    pub nq: Poly,
    /// The frequency scale `w0` of Q (`sigma = s / w0`).
    pub w0: f64,
}

/// The fast polynomial of a continuous Q.
pub fn fast_polynomial(q: &TransferFunction) -> Result<FastPolynomial> {
    if q.is_discrete() {
        return Err(Error::Timebase(
            "the fast polynomial (Shim & Jo) is the continuous-time high-bandwidth limit; Q is \
             discrete"
                .into(),
        ));
    }
    if !q.is_strictly_proper() {
        return Err(Error::Improper(
            "the fast polynomial needs a strictly proper Q (relative degree >= 1)".into(),
        ));
    }
    let w0 = freq_scale(q.den());
    let (den, nq) = (q.den().scale_var(w0)?, q.num().scale_var(w0)?);
    let lead = den.leading();
    let (den, nq) = (den.scale(1.0 / lead)?, nq.scale(1.0 / lead)?);
    Ok(FastPolynomial {
        base: den.try_sub(&nq)?,
        nq,
        w0,
    })
}

fn hurwitz(p: &Poly) -> Result<bool> {
    Ok(p.valuation() == 0 && p.roots()?.iter().all(|z| z.re < 0.0))
}

impl FastPolynomial {
    /// `p_f` at `gamma` (ascending, in `sigma`).
    pub fn at(&self, gamma: f64) -> Result<Poly> {
        self.base.try_add(&self.nq.scale(gamma)?)
    }

    /// The values of `gamma` where a root of `p_f` is on the imaginary axis, sorted.
    fn boundaries(&self) -> Result<Vec<f64>> {
        let (eb, ob) = even_odd(&self.base)?;
        let (en, on) = even_odd(&self.nq)?;
        let mut out = Vec::new();
        // DC: base(0) + gamma nq(0) = 0
        if self.nq.coeffs()[0] != 0.0 {
            out.push(-self.base.coeffs()[0] / self.nq.coeffs()[0]);
        }
        let cross = eb.try_mul(&on)?.try_sub(&ob.try_mul(&en)?)?;
        if !cross.is_zero() && cross.degree() > 0 {
            let k = cross.valuation();
            for y in crate::norm::candidate_points(&cross.shift_down(k)?)? {
                // the better conditioned of the two real equations
                let (e, o) = (en.eval(y), on.eval(y));
                let g = if e.abs() >= o.abs() {
                    -eb.eval(y) / e
                } else {
                    -ob.eval(y) / o
                };
                if g.is_finite() {
                    out.push(g);
                }
            }
        }
        out.sort_by(f64::total_cmp);
        out.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * a.abs().max(b.abs()));
        Ok(out)
    }

    /// The intervals of `gamma` (possibly unbounded) for which `p_f` is Hurwitz, each checked
    /// by the roots at an interior point.
    pub fn stable_ratios(&self) -> Result<Vec<(f64, f64)>> {
        let b = self.boundaries()?;
        let mut edges = vec![f64::NEG_INFINITY];
        edges.extend(&b);
        edges.push(f64::INFINITY);
        let mut out: Vec<(f64, f64)> = Vec::new();
        for w in edges.windows(2) {
            let (a, c) = (w[0], w[1]);
            let mid = match (a.is_finite(), c.is_finite()) {
                (true, true) => 0.5 * (a + c),
                (true, false) => 2.0 * a.abs() + 1.0 + a,
                (false, true) => c - 2.0 * c.abs() - 1.0,
                (false, false) => 1.0,
            };
            if hurwitz(&self.at(mid)?)? {
                match out.last_mut() {
                    Some(last) if last.1 == a => last.1 = c,
                    _ => out.push((a, c)),
                }
            }
        }
        Ok(out)
    }

    /// The interval of `gamma` around the nominal `gamma = 1` for which `p_f` is Hurwitz
    /// (`None` if `p_f(1) = D_q` is not: Q itself unstable).
    pub fn limits(&self) -> Result<Option<(f64, f64)>> {
        Ok(self
            .stable_ratios()?
            .into_iter()
            .find(|&(a, b)| a < 1.0 && 1.0 < b))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::tf;

    #[test]
    fn binomial_rho2_ni3_needs_gamma_above_one_fifth() {
        // Q = (6 s^2 + 4 s + 1) / (s + 1)^4 (tau = 1e-3 scaled): p_f Hurwitz iff gamma > 1/5
        let tau: f64 = 1e-3;
        let den: Vec<f64> = [1.0, 4.0, 6.0, 4.0, 1.0]
            .iter()
            .enumerate()
            .map(|(k, c)| c * tau.powi(k as i32))
            .collect();
        let num = [1.0, 4.0 * tau, 6.0 * tau * tau];
        let f = fast_polynomial(&tf(&num, &den)).unwrap();
        let (lo, hi) = f.limits().unwrap().unwrap();
        assert!((lo - 0.2).abs() <= 1e-12, "{lo}");
        assert!(hi.is_infinite());
    }

    #[test]
    fn first_order_q_is_stable_for_every_positive_ratio() {
        // Q = 1/(tau s + 1): p_f = sigma + gamma
        let f = fast_polynomial(&tf(&[1.0], &[1.0, 0.01])).unwrap();
        assert_eq!(f.limits().unwrap(), Some((0.0, f64::INFINITY)));
    }
}
