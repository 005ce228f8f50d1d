//! Johnson's Unknown Input Disturbance Observer in the paper's form (section 3): the augmented
//! plant of eqs. (31)-(43), the gain `L` of eq. (47) from the structure of eq. (51), the
//! transfer functions of eqs. (44)-(45) in the closed forms of eqs. (54)-(57), and `Q_UIDO`
//! of eq. (59).
//!
//! Eq. (51), derived: with `X = sI - A + L_p C` and `Y = sI - A_d` (both observer canonical),
//! `det [[X, -B C_d], [L_k C, Y]] = det X det Y (1 + (C X^-1 B)(C_d Y^-1 L_k))`, and in observer
//! form `det X = D(s) + sum_i l_i s^(i-1)`, `C X^-1 B = N / det X`, `C_d Y^-1 L_k = Xi / det Y`
//! with `Xi(s) = sum_j l_(n_p + j) s^(j-1)`. So the characteristic polynomial is
//! `(D + L_p(s)) G + N Xi` with `G = det(sI - A_d)`: placing the poles at a target polynomial is
//! the Bezout equation `L_p G + N Xi = target - D G` (`deg L_p < n_p`, `deg Xi < k`), uniquely
//! solvable exactly when `N` and `G` are coprime, i.e. when the augmented plant is observable
//! (section 3.1.1). It is solved as a Sylvester system in time-scaled coordinates and verified
//! by evaluating `det(sI - A_uido + L C_uido)` against the target on a circle of the
//! bandwidth's radius.

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::poly::{gcd_cofactors, Poly};
use crate::qfilter::{design_q, Prototype, QFilter, QSpec, UnstableZeros};
use crate::ss::{tf_to_ss, Form, StateSpace};
use crate::tf::TransferFunction;

/// A UIDO design.
#[derive(Clone, Debug, PartialEq)]
pub struct Uido {
    /// Observer canonical plant (eqs. 34-38).
    pub plant: StateSpace,
    n: Poly,
    d: Poly,
    g: Poly,
    target: Poly,
    lp: Poly,
    xi: Poly,
    /// Augmented `A_uido` (eq. 41).
    pub a: DMatrix<f64>,
    /// `B_uido` (eq. 42).
    pub b: DMatrix<f64>,
    /// `C_uido` (eq. 43).
    pub c: DMatrix<f64>,
    /// `K_uido` (eq. 46).
    pub k: DMatrix<f64>,
    /// `L` (eq. 47), `(n_p + k) x 1`.
    pub l: DVector<f64>,
    /// The observer poles as designed (exact), when they were given or come from a prototype.
    poles: Option<Vec<Complex64>>,
}

/// The observer poles of [`uido_with_poles`].
#[derive(Clone, Debug, PartialEq)]
pub enum UidoPoles {
    /// All `n_p + k` poles at `-bandwidth`, or Butterworth of that radius.
    Prototype {
        /// rad/s, > 0.
        bandwidth: f64,
        /// Butterworth instead of binomial.
        butterworth: bool,
    },
    /// Explicit stable poles, conjugate-closed, `n_p + k` of them.
    Given(Vec<Complex64>),
}

/// What a UIDO is as a DEF (section 3.3).
#[derive(Clone, Debug, PartialEq)]
pub enum Def {
    /// For the generator `1/s^k`: the eq. (21) filter designed on `plant` by `spec`
    /// (`N_u = N`, `n_i = k`, `rho_q = rho_p + 1`, the UIDO's poles, eqs. 60-61).
    Q {
        /// The nominal plant `N / D`.
        plant: TransferFunction,
        /// The design that gives `q`.
        spec: QSpec,
        /// The filter, equal to `Q_UIDO`.
        q: Box<QFilter>,
    },
    /// For any other generator: `Q_UIDO` of eq. (62) (`1 - Q` contains the generator, the
    /// numerator `N`), which no eq. (21) filter has.
    Filter(TransferFunction),
}

/// Builds the UIDO for the strictly proper plant `plant`, the monic generator polynomial
/// `generator = det(sI - A_d)` (ascending; `s^k` for `1/s^k` disturbances) and the target
/// characteristic polynomial (degree `n_p + k`).
pub fn uido(plant: &TransferFunction, generator: &Poly, target: &Poly) -> Result<Uido> {
    if plant.is_discrete() {
        return Err(Error::Timebase(
            "the UIDO is designed in continuous time".into(),
        ));
    }
    if !plant.is_strictly_proper() || plant.is_zero() {
        return Err(Error::Improper(format!(
            "the UIDO needs a strictly proper nominal plant (eq. 33), numerator degree {} >= denominator degree {}",
            plant.num().degree(),
            plant.den().degree()
        )));
    }
    if let Some((k, c, rel)) = plant.rounding_level_leading() {
        return Err(crate::qfilter::rounding_leading_error(
            "nominal plant",
            k,
            c,
            rel,
            plant,
        ));
    }
    let k = generator.degree();
    crate::error::check_order("the disturbance generator's order", k as i64)?;
    crate::error::check_order(
        "the UIDO's order (plant states + generator order)",
        (plant.den().degree() + k) as i64,
    )?;
    if k == 0 || generator.leading() != 1.0 {
        return Err(Error::InvalidValue(format!(
            "the disturbance generator must be a monic polynomial of degree >= 1 (eqs. 31-32, 39), got degree {k} with leading coefficient {}",
            generator.leading()
        )));
    }
    let sys = tf_to_ss(plant, Form::Observer)?;
    let n_p = sys.n_states();
    // Monic D and the matching N, read off the observer form (exact).
    let mut dc: Vec<f64> = (0..n_p).map(|i| -sys.a()[(i, n_p - 1)]).collect();
    dc.push(1.0);
    let d = Poly::new(dc)?;
    let n = Poly::new((0..n_p).map(|i| sys.b()[(i, 0)]).collect())?;
    if target.degree() != n_p + k {
        return Err(Error::Dimension(format!(
            "the UIDO has n_p + k = {n_p} + {k} = {} poles, got a target of degree {}",
            n_p + k,
            target.degree()
        )));
    }
    let target = target.scale(1.0 / target.leading())?;
    // Observability (section 3.1.1): no generator eigenvalue may be a plant zero.
    let (common, _, _) = gcd_cofactors(&n, generator, 1e-9)?;
    if common.degree() > 0 {
        let z = common.roots()?;
        return Err(Error::Observability(format!(
            "the augmented plant is unobservable: the generator eigenvalue(s) {z:?} coincide with plant zero(s) (section 3.1.1, 3.4.4)"
        )));
    }
    let (lp, xi) = solve_bezout(&d, &n, generator, &target)?;
    // Assemble eqs. (41)-(43), (46), (47).
    let dim = n_p + k;
    let mut a = DMatrix::zeros(dim, dim);
    a.view_mut((0, 0), (n_p, n_p)).copy_from(sys.a());
    for i in 0..n_p {
        a[(i, n_p + k - 1)] = sys.b()[(i, 0)]; // B C_d with C_d = [0 ... 0 1]
    }
    for i in 1..k {
        a[(n_p + i, n_p + i - 1)] = 1.0;
    }
    for i in 0..k {
        a[(n_p + i, n_p + k - 1)] = -generator.coeffs()[i];
    }
    let mut b = DMatrix::zeros(dim, 1);
    b.view_mut((0, 0), (n_p, 1)).copy_from(sys.b());
    let mut c = DMatrix::zeros(1, dim);
    c[(0, n_p - 1)] = 1.0;
    let mut kk = DMatrix::zeros(1, dim);
    kk[(0, dim - 1)] = 1.0;
    let coef = |p: &Poly, i: usize| p.coeffs().get(i).copied().unwrap_or(0.0);
    let l = DVector::from_iterator(
        dim,
        (0..n_p)
            .map(|i| coef(&lp, i))
            .chain((0..k).map(|j| coef(&xi, j))),
    );
    // Verification by recomputation (not eigenvalues).
    let err = crate::ss::char_poly_mismatch(&(&a - &l * &c), &target)?;
    // 1e-6: the Bezout problem's conditioning is ~1/resultant(N, G) in time-scaled units, so
    // a plant zero far below the bandwidth next to a generator eigenvalue costs digits
    // legitimately; only a clearly wrong placement is an error.
    if err.is_nan() || err > 1e-6 {
        return Err(Error::Numerical(format!(
            "UIDO gain verification failed: det(sI - A_uido + L C_uido) differs from the target by {err:.2e} (relative, on |s| = bandwidth)"
        )));
    }
    Ok(Uido {
        plant: sys,
        n,
        d,
        g: generator.clone(),
        target,
        lp,
        xi,
        a,
        b,
        c,
        k: kk,
        l,
        poles: None,
    })
}

/// [`uido`] with the target polynomial built from observer poles that are kept exactly (the
/// equivalent DEF's poles, [`Uido::to_def`]).
pub fn uido_with_poles(
    plant: &TransferFunction,
    generator: &Poly,
    poles: &UidoPoles,
) -> Result<Uido> {
    let n = plant.den().degree() + generator.degree();
    let roots = match poles {
        UidoPoles::Prototype {
            bandwidth,
            butterworth,
        } => prototype_poles(n, *bandwidth, *butterworth)?,
        UidoPoles::Given(roots) => crate::qfilter::stable_poles(
            roots,
            n,
            &format!("poles: the UIDO has n_p + k = {n} poles"),
            "observer poles",
        )?,
    };
    let mut u = uido(plant, generator, &Poly::from_roots(&roots)?)?;
    u.poles = Some(roots);
    Ok(u)
}

/// Solves `L_p G + N Xi = target - D G` for `deg L_p < n_p`, `deg Xi < k` in time-scaled
/// coordinates `s = w s'` (`w` from the target), by an LU solve of the Sylvester matrix.
fn solve_bezout(d: &Poly, n: &Poly, g: &Poly, target: &Poly) -> Result<(Poly, Poly)> {
    let (n_p, k) = (d.degree(), g.degree());
    let dim = n_p + k;
    let w = crate::poly::freq_scale(target);
    // Scaled monic pieces: p'(s') = p(w s') / w^deg (N with D's scaling, n_p).
    let sc =
        |p: &Poly, deg: usize| -> Result<Poly> { p.scale_var(w)?.scale(w.powi(-(deg as i32))) };
    let (d1, g1, t1, n1) = (sc(d, n_p)?, sc(g, k)?, sc(target, dim)?, sc(n, n_p)?);
    let rhs_poly = t1.try_sub(&d1.try_mul(&g1)?)?;
    let mut m = DMatrix::zeros(dim, dim);
    for i in 0..n_p {
        for (j, &gj) in g1.coeffs().iter().enumerate() {
            m[(i + j, i)] += gj; // column i: s^i G
        }
    }
    for j in 0..k {
        for (i, &ni) in n1.coeffs().iter().enumerate() {
            m[(i + j, n_p + j)] += ni; // column n_p + j: s^j N
        }
    }
    let rhs = DVector::from_iterator(
        dim,
        (0..dim).map(|i| rhs_poly.coeffs().get(i).copied().unwrap_or(0.0)),
    );
    let x = m.full_piv_lu().solve(&rhs).ok_or_else(|| {
        Error::Observability(
            "the Bezout (Sylvester) system is singular: N and the generator share a root".into(),
        )
    })?;
    // Unscale: L_p(s) = w^n_p L_p'(s / w), Xi(s) = w^k Xi'(s / w) (coefficient i gets w^(deg - i)).
    let lp = Poly::new((0..n_p).map(|i| x[i] * w.powi((n_p - i) as i32)).collect())?;
    let xi = Poly::new(
        (0..k)
            .map(|j| x[n_p + j] * w.powi((k - j) as i32))
            .collect(),
    )?;
    Ok((lp, xi))
}

impl Uido {
    /// `Xi(s) = sum_j l_(n_p + j) s^(j-1)` (eqs. 51-52).
    pub fn xi(&self) -> &Poly {
        &self.xi
    }
    /// `det(sI - A + L_p C) = D + L_p(s)`.
    pub fn det_x(&self) -> Result<Poly> {
        self.d.try_add(&self.lp)
    }
    /// The characteristic polynomial `det(sI - A_uido + L C_uido)` (eq. 50), as placed.
    pub fn char_poly(&self) -> &Poly {
        &self.target
    }
    /// `H_yd = det(sI - A) Xi / det(sI - A_uido + L C_uido)` (eqs. 44, 55, 56).
    pub fn h_yd(&self) -> Result<TransferFunction> {
        TransferFunction::new(self.d.try_mul(&self.xi)?, self.target.clone(), None)
    }
    /// `H_ud = -N Xi / det(sI - A_uido + L C_uido)` (eqs. 45, 54, 57).
    pub fn h_ud(&self) -> Result<TransferFunction> {
        TransferFunction::new(-&self.n.try_mul(&self.xi)?, self.target.clone(), None)
    }
    /// `Q_UIDO = -H_ud = N Xi / (det X G + N Xi)` (eq. 59); relative degree `rho_p + 1`.
    pub fn q(&self) -> Result<TransferFunction> {
        TransferFunction::new(self.n.try_mul(&self.xi)?, self.target.clone(), None)
    }
    /// `1 - Q_UIDO = det X G / Delta`: contains the generator polynomial (eq. 62, requirement 2).
    pub fn one_minus_q(&self) -> Result<TransferFunction> {
        TransferFunction::new(self.det_x()?.try_mul(&self.g)?, self.target.clone(), None)
    }
    /// The nominal plant `N / D` the observer was designed for.
    pub fn nominal(&self) -> Result<TransferFunction> {
        TransferFunction::new(self.n.clone(), self.d.clone(), None)
    }
    /// The plant numerator `N` and monic denominator `D` (eq. 33), the generator `G`.
    pub fn polys(&self) -> (&Poly, &Poly, &Poly) {
        (&self.n, &self.d, &self.g)
    }
    /// The observer poles: as designed when they were given (or from a prototype), else the
    /// roots of the target polynomial.
    pub fn poles(&self) -> Result<Vec<Complex64>> {
        match &self.poles {
            Some(p) => Ok(p.clone()),
            None => self.target.roots(),
        }
    }

    /// The equivalent DEF (section 3.3, eqs. 60-62): for the generator `1/s^k` the eq. (21)
    /// filter with `N_u = N` (every plant zero), `n_i = k`, `rho_q = rho_p + 1` and the UIDO's
    /// poles, the same filter as [`Uido::q`]; for any other generator `Q_UIDO` itself.
    pub fn to_def(&self) -> Result<Def> {
        let k = self.g.degree();
        if self.g.coeffs()[..k].iter().any(|&c| c != 0.0) {
            return Ok(Def::Filter(self.q()?));
        }
        let plant = self.nominal()?;
        let zeros = if self.n.degree() > 0 {
            crate::qfilter::conjugate_closed(&self.n.roots()?, 1e-9)?
        } else {
            Vec::new()
        };
        let spec = QSpec {
            cutoff: None,
            integrators: k,
            relative_degree: Some(self.d.degree() - self.n.degree() + 1),
            prototype: Prototype::Poles(self.poles()?),
            unstable_zeros: UnstableZeros::Given(zeros),
            delay: 0,
        };
        let q = design_q(&plant, &spec)?;
        Ok(Def::Q {
            plant,
            spec,
            q: Box::new(q),
        })
    }

    /// The UIDO that implements the DEF filter `q` on the nominal `plant`, if one exists
    /// (sections 3.4.1-3.4.2): exactly when `q` has the UIDO's structure, `rho_q = rho_p + 1`
    /// and `N_u = N` (so `n_q = n_p + n_i`). It has the generator `1/s^n_i` and `q`'s poles.
    /// Any other `q`, or a `q` designed for another plant, is an `InvalidValue` naming why.
    pub fn from_def(q: &QFilter, plant: &TransferFunction) -> Result<Uido> {
        if q.dt().is_some() || plant.is_discrete() {
            return Err(Error::Timebase(
                "no equivalent UIDO: Johnson's UIDO (section 3) is continuous-time; this Q or plant is discrete".into(),
            ));
        }
        let (n_n, n_p) = (plant.num().degree(), plant.den().degree());
        let rho_p = n_p.saturating_sub(n_n);
        if q.relative_degree() != rho_p + 1 {
            return Err(Error::InvalidValue(format!(
                "no equivalent UIDO: rho_q = {}, but a UIDO always has rho_q = rho_p + 1 = {} (section 3.4.1)",
                q.relative_degree(),
                rho_p + 1
            )));
        }
        if q.n_u() != n_n {
            return Err(Error::InvalidValue(format!(
                "no equivalent UIDO: N_u has degree {}, but a UIDO always has N_u = N of degree {n_n} (section 3.4.2)",
                q.n_u()
            )));
        }
        let generator = Poly::monomial(q.integrators());
        let u = uido_with_poles(plant, &generator, &UidoPoles::Given(q.poles().to_vec()))?;
        let err = u.q()?.coefficient_error(q.tf())?;
        if err.is_nan() || err > 1e-9 {
            return Err(Error::InvalidValue(format!(
                "no equivalent UIDO: q was designed for another plant (Q_UIDO differs from q by {err:.2e})"
            )));
        }
        Ok(u)
    }

    /// The observer as a state space with inputs `(u, y)` and outputs `(d_hat, x_hat)`:
    /// `x' = (A - L C) x + B u + L y`.
    pub fn observer_ss(&self) -> Result<StateSpace> {
        let dim = self.a.nrows();
        let n_p = self.plant.n_states();
        let mut bo = DMatrix::zeros(dim, 2);
        bo.view_mut((0, 0), (dim, 1)).copy_from(&self.b);
        bo.view_mut((0, 1), (dim, 1)).copy_from(&self.l);
        let mut co = DMatrix::zeros(1 + n_p, dim);
        co.view_mut((0, 0), (1, dim)).copy_from(&self.k);
        for i in 0..n_p {
            co[(1 + i, i)] = 1.0;
        }
        StateSpace::new(
            &self.a - &self.l * &self.c,
            bo,
            co,
            DMatrix::zeros(1 + n_p, 2),
            None,
        )
    }
}

/// The target polynomial for `n` poles all at `-w` (binomial) or Butterworth of radius `w`.
pub fn prototype_poly(n: usize, w: f64, butterworth: bool) -> Result<Poly> {
    Poly::from_roots(&prototype_poles(n, w, butterworth)?)
}

/// The poles of [`prototype_poly`], exactly as designed (kept so that the equivalent DEF is
/// built from them, not from roots recomputed off the polynomial).
pub fn prototype_poles(n: usize, w: f64, butterworth: bool) -> Result<Vec<Complex64>> {
    if !(w.is_finite() && w > 0.0) {
        return Err(Error::InvalidValue(format!(
            "cutoff (the observer bandwidth) must be finite and > 0 rad/s, got {w}"
        )));
    }
    Ok(if butterworth {
        crate::qfilter::butterworth_poles(n, w)
    } else {
        vec![Complex64::new(-w, 0.0); n]
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::tf;

    #[test]
    fn double_integrator_constant_disturbance_closed_form() {
        // P = 1/(m s^2), G = s, all poles at -w: target (s + w)^3. Eq. (51):
        // (s^2 + l2 s + l1) s + l3 / m = s^3 + 3 w s^2 + 3 w^2 s + w^3
        // -> l2 = 3 w, l1 = 3 w^2, l3 = m w^3 (derived by hand).
        for &m in &[0.5, 2.0] {
            for &w in &[1.0, 1e2, 1e4] {
                let p = tf(&[1.0], &[0.0, 0.0, m]);
                let g = Poly::monomial(1);
                let target = prototype_poly(3, w, false).unwrap();
                let u = uido(&p, &g, &target).unwrap();
                let want = [3.0 * w * w, 3.0 * w, m * w * w * w];
                for (i, &v) in want.iter().enumerate() {
                    assert!(
                        (u.l[i] - v).abs() <= 1e-12 * v,
                        "m={m} w={w} l{}: {}",
                        i + 1,
                        u.l[i]
                    );
                }
            }
        }
    }

    #[test]
    fn unobservable_and_bad_input() {
        // plant zero at 0 with a constant-disturbance generator
        let p = tf(&[0.0, 1.0], &[1.0, 2.0, 1.0]);
        let t = prototype_poly(3, 10.0, false).unwrap();
        assert!(matches!(
            uido(&p, &Poly::monomial(1), &t),
            Err(Error::Observability(_))
        ));
        let p = tf(&[1.0], &[1.0, 1.0]);
        assert!(matches!(
            uido(&tf(&[1.0, 1.0], &[1.0, 1.0]), &Poly::monomial(1), &t),
            Err(Error::Improper(_))
        ));
        assert!(matches!(
            uido(&p, &Poly::monomial(1), &t),
            Err(Error::Dimension(_))
        ));
        assert!(prototype_poly(3, -1.0, false).is_err());
    }

    /// Section 3.3 both ways on a plant with a zero (`N = s + 3`, `rho_p = 2`): `to_def` is
    /// the eq. (21) filter with `N_u = N`, `rho_q = 3`, `n_q = 4`, equal to `Q_UIDO` of eq. (59)
    /// (two independent constructions), `from_def` of it gives back the observer gain, and the
    /// DEF loop built from either form has the same transfer functions.
    #[test]
    fn to_def_and_from_def_are_inverse() {
        let p = tf(&[3.0, 1.0], &[0.0, 2.0, 3.0, 1.0]);
        for butterworth in [false, true] {
            let poles = UidoPoles::Prototype {
                bandwidth: 40.0,
                butterworth,
            };
            let u = uido_with_poles(&p, &Poly::monomial(1), &poles).unwrap();
            let Def::Q { q, .. } = u.to_def().unwrap() else {
                panic!("1/s is a DEF with an eq. (21) filter")
            };
            assert_eq!(
                (q.n_u(), q.relative_degree(), q.order(), q.integrators()),
                (1, 3, 4, 1)
            );
            assert!(q.tf().coefficient_error(&u.q().unwrap()).unwrap() < 1e-12);
            let back = Uido::from_def(&q, &p).unwrap();
            for i in 0..u.l.len() {
                assert!((back.l[i] - u.l[i]).abs() <= 1e-9 * u.l[i].abs(), "l[{i}]");
            }
            let via_def = crate::def::loop_tfs(&p, crate::def::Dob::Def(&q), None).unwrap();
            let via_uido = crate::def::loop_tfs(&p, crate::def::Dob::Uido(&u), None).unwrap();
            let err = via_def
                .h_dy
                .minreal(None)
                .unwrap()
                .coefficient_error(&via_uido.h_dy.minreal(None).unwrap());
            assert!(err.unwrap() < 1e-9);
        }
    }

    /// A sinusoidal generator has no eq. (21) DEF (eq. 62); a Q of the wrong relative degree,
    /// with `N_u != N`, or designed for another plant has no UIDO (sections 3.4.1-3.4.2).
    #[test]
    fn what_has_no_counterpart() {
        let p = tf(&[3.0, 1.0], &[0.0, 2.0, 3.0, 1.0]);
        let sin = Poly::new(vec![25.0, 0.0, 1.0]).unwrap();
        let poles = UidoPoles::Prototype {
            bandwidth: 40.0,
            butterworth: false,
        };
        let u = uido_with_poles(&p, &sin, &poles).unwrap();
        assert!(matches!(u.to_def().unwrap(), Def::Filter(_)));
        let spec = |relative_degree, unstable_zeros| QSpec {
            cutoff: Some(40.0),
            integrators: 1,
            relative_degree,
            prototype: Prototype::Binomial,
            unstable_zeros,
            delay: 0,
        };
        let plain = design_q(&p, &spec(Some(3), UnstableZeros::Auto)).unwrap();
        let steep = design_q(&p, &spec(Some(4), UnstableZeros::Auto)).unwrap();
        for (q, why) in [(&plain, "N_u"), (&steep, "rho_q")] {
            match Uido::from_def(q, &p) {
                Err(Error::InvalidValue(m)) => assert!(m.contains(why), "{m}"),
                other => panic!("{other:?}"),
            }
        }
        let with_n = spec(
            Some(3),
            UnstableZeros::Given(vec![Complex64::new(-3.0, 0.0)]),
        );
        let q = design_q(&p, &with_n).unwrap();
        Uido::from_def(&q, &p).unwrap();
        let other = tf(&[2.0, 1.0], &[0.0, 2.0, 3.0, 1.0]);
        match Uido::from_def(&q, &other) {
            Err(Error::InvalidValue(m)) => assert!(m.contains("another plant"), "{m}"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn given_poles_are_checked() {
        let p = tf(&[1.0], &[0.0, 0.0, 1.0]);
        let g = Poly::monomial(1);
        let two = UidoPoles::Given(vec![Complex64::new(-1.0, 0.0); 2]);
        assert!(matches!(
            uido_with_poles(&p, &g, &two),
            Err(Error::Dimension(_))
        ));
        let rhp = UidoPoles::Given(vec![Complex64::new(1.0, 0.0); 3]);
        assert!(matches!(
            uido_with_poles(&p, &g, &rhp),
            Err(Error::Unstable(_))
        ));
    }
}
