//! Q-filter design for the Disturbance Estimating Filter: eqs. (18), (21) and (22).
//!
//! The denominator `F(s) = 1 + f_1 s + ... + f_nq s^nq` comes from a prototype whose poles are
//! known (binomial, Butterworth, or given), so they are never recomputed from coefficients.
//! The numerator has the eq. (21) structure: its lowest `n_i` coefficients *are* those of `F`
//! (so `1 - Q` has the factor `s^n_i` exactly, eq. 19), and its remaining `n_u` coefficients
//! `g_1 .. g_nu` make it divisible by `N_u`, the plant's unstable zeros (so `Q P_n^-1` is
//! stable for non-minimum-phase plants). Writing the numerator as `N_u(s) R(s)` with
//! `deg R = n_i - 1`, the divisibility conditions are the triangular system
//! `N_u R = F (mod s^n_i)`: `R` is the power-series quotient `F / N_u` truncated after `n_i`
//! terms (this needs `N_u(0) != 0`), and the `g_m` are the coefficients of `s^(n_i + m - 1)`
//! in `N_u R`. With `n_u = 0` this is eq. (18).

use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::poly::Poly;
use crate::tf::TransferFunction;

/// How the poles of Q are chosen (section 2.4, step 5).
#[derive(Clone, Debug, PartialEq)]
pub enum Prototype {
    /// All poles at `-cutoff`: `F = (s / cutoff + 1)^n_q`.
    Binomial,
    /// Butterworth poles on the circle of radius `cutoff`.
    Butterworth,
    /// Explicit stable poles, conjugate-closed, `n_q` of them.
    Poles(Vec<Complex64>),
    /// An explicit denominator of degree `n_q` (any scaling; normalised to `F(0) = 1`). Its
    /// poles are not known, so they are computed once, for the stability check.
    Denominator(Poly),
}

/// Which plant zeros form `N_u` (eq. 20).
#[derive(Clone, Debug, PartialEq)]
pub enum UnstableZeros {
    /// Every plant zero with `Re >= 0` (right half plane and imaginary axis).
    Auto,
    /// An explicit conjugate-closed list; each must be a zero of the plant.
    Given(Vec<Complex64>),
}

/// Design choices of [`design_q`].
#[derive(Clone, Debug, PartialEq)]
pub struct QSpec {
    /// Cutoff frequency of the prototype, rad/s (unused with explicit poles).
    pub cutoff: Option<f64>,
    /// Number of integrators `n_i` of `1/(1 - Q)` (eq. 19), >= 1.
    pub integrators: usize,
    /// Relative degree `rho_q`; `None` means `rho_p`.
    pub rel_degree: Option<usize>,
    /// Pole prototype.
    pub prototype: Prototype,
    /// The `N_u` selection.
    pub unstable_zeros: UnstableZeros,
}

/// A designed Q filter with the quantities of eqs. (18)-(22).
#[derive(Clone, Debug, PartialEq)]
pub struct QFilter {
    tf: TransferFunction,
    order: usize,
    rel_degree: usize,
    integrators: usize,
    poles: Vec<Complex64>,
    n_u: Poly,
    r: Poly,
    // The design plant P_n = gain * N_u N_s / D, for the exact Q P_n^-1.
    plant_den: Poly,
    plant_ns: Poly,
}

/// `poles` when there are `n` of them, all in the open left half plane: otherwise a
/// `Dimension` error saying `count` (what `n` is), or an `Unstable` one naming the first pole
/// (`what`) outside.
pub(crate) fn stable_poles(
    poles: &[Complex64],
    n: usize,
    count: &str,
    what: &str,
) -> Result<Vec<Complex64>> {
    if poles.len() != n {
        return Err(Error::Dimension(format!("{count}, got {}", poles.len())));
    }
    if let Some(bad) = poles.iter().find(|z| z.re.is_nan() || z.re >= 0.0) {
        return Err(Error::Unstable(format!(
            "{what} must be in the open left half plane, got {bad}"
        )));
    }
    Ok(poles.to_vec())
}

/// Butterworth poles of radius `w`, order `n`, exactly conjugate-paired.
pub(crate) fn butterworth_poles(n: usize, w: f64) -> Vec<Complex64> {
    let mut out = Vec::with_capacity(n);
    for k in 0..n / 2 {
        let theta = std::f64::consts::PI * (2 * k + 1) as f64 / (2 * n) as f64;
        let z = Complex64::new(-w * theta.sin(), w * theta.cos());
        out.push(z);
        out.push(z.conj());
    }
    if n % 2 == 1 {
        out.push(Complex64::new(-w, 0.0));
    }
    out
}

/// `prod (1 - s / p_i)`: the prototype polynomial with constant term 1.
fn unit_dc_poly(poles: &[Complex64]) -> Result<Poly> {
    let monic = Poly::from_roots(poles)?;
    let c0 = monic.coeffs()[0];
    monic.scale(1.0 / c0)
}

/// Pairs approximately conjugate roots exactly (averaging), so that a real polynomial can be
/// built from computed roots.
pub(crate) fn conjugate_closed(roots: &[Complex64], tol: f64) -> Result<Vec<Complex64>> {
    let mut out = Vec::with_capacity(roots.len());
    let mut used = vec![false; roots.len()];
    for i in 0..roots.len() {
        if used[i] {
            continue;
        }
        used[i] = true;
        let z = roots[i];
        if z.im.abs() <= tol * z.norm().max(1e-300) {
            out.push(Complex64::new(z.re, 0.0));
            continue;
        }
        let partner = (0..roots.len())
            .filter(|&j| !used[j])
            .min_by(|&a, &b| {
                (roots[a] - z.conj())
                    .norm()
                    .total_cmp(&(roots[b] - z.conj()).norm())
            })
            .ok_or_else(|| {
                Error::InvalidValue(format!("complex zero {z} has no conjugate partner"))
            })?;
        used[partner] = true;
        let m = (z + roots[partner].conj()) / 2.0;
        out.push(m);
        out.push(m.conj());
    }
    Ok(out)
}

/// The refusal for a plant whose numerator's leading coefficient is at rounding level: its
/// relative degree, and so the structure of everything designed for it, is ambiguous.
pub(crate) fn rounding_leading_error(
    what: &str,
    k: usize,
    c: f64,
    rel: f64,
    plant: &TransferFunction,
) -> Error {
    let rho = plant.den().degree() - plant.num().degree();
    Error::InvalidValue(format!(
        "the {what}'s numerator coefficient {c:e} of s^{k} is at rounding level ({rel:.1e} of \
         the numerator's size in the plant's frequency scale), so its relative degree is \
         ambiguous: {rho} with it, at least {} without. A state-space round trip \
         (control.ss2tf) leaves such coefficients where exact zeros belong; strip them with \
         dobkit.tf(plant, tol=1e-12), or pass exact coefficients",
        rho + 1
    ))
}

/// Designs Q for the nominal plant `plant` (eqs. 18, 21, 22).
pub fn design_q(plant: &TransferFunction, spec: &QSpec) -> Result<QFilter> {
    if plant.is_discrete() {
        return Err(Error::Timebase(
            "design_q works on continuous-time nominal plants".into(),
        ));
    }
    if plant.is_zero() {
        return Err(Error::InvalidValue(
            "the nominal plant is the zero transfer function".into(),
        ));
    }
    if !plant.is_proper() {
        return Err(Error::Improper(format!(
            "the nominal plant must be proper (eq. 20), numerator degree {} > denominator degree {}",
            plant.num().degree(),
            plant.den().degree()
        )));
    }
    if let Some((k, c, rel)) = plant.rounding_level_leading() {
        return Err(rounding_leading_error("nominal plant", k, c, rel, plant));
    }
    let rho_p = plant.den().degree() - plant.num().degree();
    let rho_q = spec.rel_degree.unwrap_or(rho_p);
    crate::error::check_order("rel_degree", rho_q as i64)?;
    crate::error::check_order("integrators", spec.integrators as i64)?;
    if rho_q < rho_p {
        return Err(Error::InvalidValue(format!(
            "rho_q = {rho_q} < rho_p = {rho_p}: Q P_n^-1 would be improper (section 2.1, requirement 1)"
        )));
    }
    let n_i = spec.integrators;
    if n_i == 0 {
        return Err(Error::InvalidValue(
            "integrators must be >= 1: the structure of eqs. (18)/(21) gives 1/(1 - Q) at least one integrator (n_i = n_q - rho_q - n_u + 1)".into(),
        ));
    }

    // N_u and N_s (eq. 20).
    let num = plant.num();
    let zeros = if num.degree() == 0 {
        Vec::new()
    } else {
        conjugate_closed(&num.roots()?, 1e-9)?
    };
    let nu_roots: Vec<Complex64> = match &spec.unstable_zeros {
        UnstableZeros::Auto => zeros.iter().copied().filter(|z| z.re >= 0.0).collect(),
        UnstableZeros::Given(list) => list.clone(),
    };
    if let Some(z0) = nu_roots
        .iter()
        .find(|z| z.norm() == 0.0 || z.norm() < 1e-12 * num.norm_inf())
    {
        return Err(Error::Observability(format!(
            "the plant zero at s = {z0} would go into N_u, but with n_i = {n_i} >= 1 it cancels an integrator of 1/(1 - Q): the augmented plant is unobservable (section 3.4.4); such a plant cannot reject constant disturbances with a DOB"
        )));
    }
    let n_u_poly = Poly::from_roots(&nu_roots)?;
    let n_u_poly = n_u_poly.scale(1.0 / n_u_poly.coeffs()[0])?; // N_u(0) = 1
    let ns = num.div_exact(&n_u_poly, 1e-8).map_err(|_| {
        Error::InvalidValue(format!(
            "the requested unstable zeros {nu_roots:?} are not zeros of the plant numerator"
        ))
    })?;
    if ns.degree() > 0 {
        let ns_roots = ns.roots()?;
        if let Some(bad) = ns_roots.iter().find(|z| z.re >= 0.0) {
            return Err(Error::Unstable(format!(
                "N_s must be stable (eq. 20), but it keeps the plant zero {bad}: add it to unstable_zeros"
            )));
        }
    }
    let n_u = n_u_poly.degree();
    let n_q = n_i + rho_q + n_u - 1; // eq. (22)
    crate::error::check_order(
        "the Q filter's order n_q = n_i + rho_q + n_u - 1",
        n_q as i64,
    )?;

    // Poles of Q.
    let explicit_den = match &spec.prototype {
        Prototype::Denominator(d) => {
            if d.degree() != n_q {
                return Err(Error::Dimension(format!(
                    "the prototype denominator must have degree n_q = n_i + rho_q + n_u - 1 = {n_i} + {rho_q} + {n_u} - 1 = {n_q} (eq. 22), got {}",
                    d.degree()
                )));
            }
            if d.coeffs()[0] == 0.0 {
                return Err(Error::Unstable(
                    "the prototype denominator has a root at s = 0".into(),
                ));
            }
            Some(d.scale(1.0 / d.coeffs()[0])?)
        }
        _ => None,
    };
    let poles = match &spec.prototype {
        Prototype::Denominator(d) => {
            let r = d.roots()?;
            if let Some(bad) = r.iter().find(|z| z.re.is_nan() || z.re >= 0.0) {
                return Err(Error::Unstable(format!(
                    "prototype poles must be in the open left half plane, got {bad}"
                )));
            }
            r
        }
        Prototype::Poles(p) => stable_poles(
            p,
            n_q,
            &format!("the prototype needs n_q = n_i + rho_q + n_u - 1 = {n_i} + {rho_q} + {n_u} - 1 = {n_q} poles (eq. 22)"),
            "prototype poles",
        )?,
        other => {
            let w = spec.cutoff.ok_or_else(|| {
                Error::InvalidValue(
                    "cutoff is required for the binomial and Butterworth prototypes".into(),
                )
            })?;
            if !(w.is_finite() && w > 0.0) {
                return Err(Error::InvalidValue(format!(
                    "cutoff must be finite and > 0 rad/s, got {w}"
                )));
            }
            match other {
                Prototype::Binomial => vec![Complex64::new(-w, 0.0); n_q],
                _ => butterworth_poles(n_q, w),
            }
        }
    };
    let f = match explicit_den {
        Some(f) => f,
        None => unit_dc_poly(&poles)?,
    };

    // R = F / N_u mod s^n_i (power series; N_u(0) = 1), then numerator = N_u R with its lowest
    // n_i coefficients set to those of F exactly (eq. 21).
    let fc = f.coeffs();
    let nuc = n_u_poly.coeffs();
    let mut r = vec![0.0; n_i];
    for k in 0..n_i {
        let mut acc = fc[k];
        for j in 1..=k.min(n_u) {
            acc -= nuc[j] * r[k - j];
        }
        r[k] = acc; // / nuc[0] == 1
    }
    let r = Poly::new(r)?;
    let prod = n_u_poly.try_mul(&r)?;
    let mut numc: Vec<f64> = prod.coeffs().to_vec();
    numc.resize(n_i + n_u, 0.0);
    numc[..n_i].copy_from_slice(&fc[..n_i]);
    let qnum = Poly::new(numc)?;
    let tf = TransferFunction::new(qnum, f, None)?;
    Ok(QFilter {
        tf,
        order: n_q,
        rel_degree: rho_q,
        integrators: n_i,
        poles,
        n_u: n_u_poly,
        r,
        plant_den: plant.den().clone(),
        plant_ns: ns,
    })
}

impl QFilter {
    /// Q as a transfer function.
    pub fn tf(&self) -> &TransferFunction {
        &self.tf
    }
    /// `n_q`.
    pub fn order(&self) -> usize {
        self.order
    }
    /// `rho_q`.
    pub fn rel_degree(&self) -> usize {
        self.rel_degree
    }
    /// `n_i`.
    pub fn integrators(&self) -> usize {
        self.integrators
    }
    /// `n_u = deg N_u`.
    pub fn n_u(&self) -> usize {
        self.n_u.degree()
    }
    /// The poles of Q, as designed (never recomputed).
    pub fn poles(&self) -> &[Complex64] {
        &self.poles
    }
    /// `N_u` with `N_u(0) = 1`.
    pub fn nu_poly(&self) -> &Poly {
        &self.n_u
    }
    /// `R` with numerator `= N_u R`.
    pub fn r_poly(&self) -> &Poly {
        &self.r
    }
    /// `f_1 .. f_nq` (ascending, `f[0]` multiplies `s^1`).
    pub fn f(&self) -> Vec<f64> {
        self.tf.den().coeffs()[1..].to_vec()
    }
    /// `g_1 .. g_nu`: the numerator coefficients of `s^n_i .. s^(n_i + n_u - 1)` (eq. 21).
    pub fn g(&self) -> Vec<f64> {
        let c = self.tf.num().coeffs();
        (self.integrators..self.integrators + self.n_u())
            .map(|k| c.get(k).copied().unwrap_or(0.0))
            .collect()
    }

    /// The design plant's `(N_s, D)`: `P_n = N_u N_s / D` with `N_u(0) = 1`.
    pub fn design_plant(&self) -> (&Poly, &Poly) {
        (&self.plant_ns, &self.plant_den)
    }

    /// The design plant `P_n = N_u N_s / D`.
    pub fn nominal(&self) -> Result<TransferFunction> {
        TransferFunction::new(
            self.n_u.try_mul(&self.plant_ns)?,
            self.plant_den.clone(),
            None,
        )
    }

    /// `1 - Q`, whose numerator has exactly `n_i` zeros at `s = 0` (eq. 19).
    pub fn one_minus(&self) -> Result<TransferFunction> {
        TransferFunction::gain(1.0, None)?.try_sub(&self.tf)
    }

    /// `Q P_n^-1` for the design plant with `N_u` cancelled by construction:
    /// `R D / (F N_s)` (proper because `rho_q >= rho_p`, stable because `F` and `N_s` are).
    pub fn q_pn_inv(&self, plant: &TransferFunction) -> Result<TransferFunction> {
        // The gain of P_n sits in N_s (N_u(0) = 1), so Q / P_n = N_u R / F * D / (N_u N_s).
        let same = plant.den().coeffs() == self.plant_den.coeffs()
            && plant
                .num()
                .div_exact(&self.n_u, 1e-8)
                .map(|ns| {
                    TransferFunction::new(ns, Poly::constant(1.0), None)
                        .and_then(|a| {
                            a.allclose(
                                &TransferFunction::new(
                                    self.plant_ns.clone(),
                                    Poly::constant(1.0),
                                    None,
                                )?,
                                1e-12,
                                0.0,
                            )
                        })
                        .unwrap_or(false)
                })
                .unwrap_or(false);
        if !same {
            return Err(Error::InvalidValue(
                "q_pn_inv needs the nominal plant Q was designed for".into(),
            ));
        }
        TransferFunction::new(
            self.r.try_mul(&self.plant_den)?,
            self.tf.den().try_mul(&self.plant_ns)?,
            None,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::tf;

    fn spec(cutoff: f64, n_i: usize) -> QSpec {
        QSpec {
            cutoff: Some(cutoff),
            integrators: n_i,
            rel_degree: None,
            prototype: Prototype::Binomial,
            unstable_zeros: UnstableZeros::Auto,
        }
    }

    #[test]
    fn eq24_and_eq29_are_reproduced() {
        // P_n = 1/(m s), n_i = 1: Q = 1/(tau s + 1) (eq. 24)
        let tau = 1e-3;
        let q = design_q(&tf(&[1.0], &[0.0, 2.0]), &spec(1.0 / tau, 1)).unwrap();
        assert_eq!(q.order(), 1);
        assert!(q
            .tf()
            .allclose(&tf(&[1.0], &[1.0, tau]), 1e-14, 0.0)
            .unwrap());
        // P_n = 1/(m s^2), n_i = 2, Butterworth: Q of eq. (29)
        let mut s = spec(1.0 / tau, 2);
        s.prototype = Prototype::Butterworth;
        let q = design_q(&tf(&[1.0], &[0.0, 0.0, 2.0]), &s).unwrap();
        assert_eq!(q.order(), 3);
        let want = tf(
            &[1.0, 2.0 * tau],
            &[1.0, 2.0 * tau, 2.0 * tau * tau, tau.powi(3)],
        );
        assert!(q.tf().coefficient_error(&want).unwrap() <= 1e-15);
    }

    #[test]
    fn non_minimum_phase_structure() {
        // P_n = (1 - s)(s + 2) / ((s + 1)^2 (s + 3)), rho_p = 1, zero at +1 in N_u
        let num = Poly::new(vec![2.0, -1.0, -1.0]).unwrap(); // (1 - s)(s + 2) = 2 - s - s^2
        let den = Poly::from_roots(&[-1.0, -1.0, -3.0].map(|r| Complex64::new(r, 0.0))).unwrap();
        let p = TransferFunction::new(num, den, None).unwrap();
        for n_i in 1..=3 {
            let q = design_q(&p, &spec(10.0, n_i)).unwrap();
            assert_eq!(q.n_u(), 1);
            assert_eq!(q.order(), n_i + 1 + 1 - 1);
            // numerator divisible by (1 - s): Q(1) = 0
            assert!(q.tf().num().eval(1.0).abs() <= 1e-12 * q.tf().num().norm_inf());
            // 1 - Q: exactly n_i zeros at s = 0
            assert_eq!(q.one_minus().unwrap().num().valuation(), n_i);
            assert_eq!(q.tf().dcgain(), 1.0);
            let qp = q.q_pn_inv(&p).unwrap();
            assert!(qp.is_proper() && qp.is_stable().unwrap());
        }
    }

    #[test]
    fn bad_designs() {
        let p = tf(&[1.0], &[0.0, 0.0, 1.0]);
        let mut s = spec(10.0, 1);
        s.rel_degree = Some(1);
        assert!(matches!(design_q(&p, &s), Err(Error::InvalidValue(_))));
        for w in [0.0, -1.0, f64::NAN] {
            assert!(design_q(&p, &spec(w, 1)).is_err());
        }
        assert!(matches!(
            design_q(&p, &spec(1.0, 0)),
            Err(Error::InvalidValue(_))
        ));
        // zero at s = 0 forced into N_u
        let p0 = tf(&[0.0, -1.0], &[1.0, 2.0, 1.0]);
        assert!(matches!(
            design_q(&p0, &spec(1.0, 1)),
            Err(Error::Observability(_))
        ));
        // unstable zero left out of N_u
        let pn = tf(&[1.0, -1.0], &[1.0, 2.0, 1.0]);
        let mut s = spec(1.0, 1);
        s.unstable_zeros = UnstableZeros::Given(vec![]);
        assert!(matches!(design_q(&pn, &s), Err(Error::Unstable(_))));
        // improper plant
        assert!(matches!(
            design_q(&tf(&[0.0, 0.0, 1.0], &[1.0, 1.0]), &spec(1.0, 1)),
            Err(Error::Improper(_))
        ));
    }
}
