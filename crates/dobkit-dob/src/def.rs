//! The DEF loop of Figs. 1-2: transfer functions (eqs. 1-3, 13-17) for a true plant `P` that
//! may differ from the nominal `P_n`, internal stability from the loop's characteristic
//! polynomial, and the feedback form of section 2.5 (eqs. 24-30).
//!
//! Signals (docs/design.md): `u = u_a - d_hat` drives the plant, which sees `u + d`; the measurement
//! is `y_m = y + xi`; the DOB computes `d_hat = Q P_n^-1 y_m - Q u`; with a controller,
//! `u_a = C (r - y_m)`. The DOB is realised as the two filters `Q P_n^-1 = R D_n / (F N_s)` and
//! `Q = N_u R / F` (numerator of Q `= N_u R`, the `N_u` cancelled by construction).
//!
//! With `P = N_p / D_p`, `C = N_c / D_c`, `G = F N_s`, `A = R D_n`, `B = N_u R N_s`, eliminating
//! the loop gives
//! `Delta y = N_p G N_c r + D_c N_p (G - B) d - (N_p G N_c + D_c N_p A) xi` with the
//! characteristic polynomial `Delta = D_c (D_p (G - B) + N_p A) + N_p G N_c` (no controller:
//! `D_c = 1`, `N_c = 0`, and `u_a` enters like `r` with `N_c` replaced by 1). Internal stability
//! is `Delta` Hurwitz: a cancellation hidden in one transfer function cannot hide there.
//!
//! Sign of the noise: with `y_m = y + xi` the paper's eq. (3) is `H_xi_y = -P Q / (Q (P - P_n)
//! + P_n)` and eq. (17) `H_xi_y = -T`; the printed equations drop the minus (eq. 12's
//! "`-P/P = 1`" shows the slip). `T = 1 - S` holds with our sign.

use crate::error::{Error, Result};
use crate::poly::{gcd_cofactors, Poly};
use crate::qfilter::QFilter;
use crate::tf::TransferFunction;
use crate::uido::Uido;

/// The loop's closed-loop transfer functions.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopTfs {
    /// `y / r` (eq. 15) with a controller, `y / u_a` (eq. 1) without.
    pub h_ry: TransferFunction,
    /// `y / d` (eqs. 2, 16).
    pub h_dy: TransferFunction,
    /// `y / xi` (eqs. 3, 17, with our sign).
    pub h_xiy: TransferFunction,
    /// Sensitivity `S` (eq. 14; `S_c (1 - Q)` for `P = P_n` with a controller): `H_dy / P`.
    pub s: TransferFunction,
    /// Complementary sensitivity `T = 1 - S` (eqs. 13, 17): `-H_xi_y`.
    pub t: TransferFunction,
    /// Characteristic polynomial `Delta` of the whole loop: in `s`, or in
    /// `delta = (z - 1)/dt` for a sampled loop.
    pub char_poly: Poly,
    /// Sampling time of a sampled loop; `None` in continuous time.
    pub dt: Option<f64>,
    /// The loop gain broken at the plant input, `L = P (C + Q P_n^-1) / (1 - Q)`:
    /// `u = (C r - L v) ...` for the plant input `v`, so `1 + L` has the numerator `Delta`.
    /// Its margins are the DOB loop's ([`crate::margins::margins`]).
    pub l_in: TransferFunction,
}

/// The DOB of a loop, as the two filters it runs: `d_hat = Q P_n^-1 y_m - Q u = (A y_m - B u) / G`.
#[derive(Clone, Copy, Debug)]
pub enum Dob<'a> {
    /// No DOB: `d_hat = 0` (the plain feedback loop).
    None,
    /// A designed Q (eqs. 18, 21) on the plant it was designed for: `G = F N_s`, `A = R D_n`,
    /// `B = num(Q) N_s`, with `N_u` cancelled by construction.
    Def(&'a QFilter),
    /// Any proper Q with its nominal plant: `Q P_n^-1` made minimal by a gcd, both filters over
    /// their least common denominator. Use [`Dob::Def`] when `P_n` has right-half-plane zeros:
    /// only a Q with the eq. (21) structure cancels them exactly.
    Filter {
        q: &'a TransferFunction,
        nominal: &'a TransferFunction,
    },
    /// Johnson's UIDO (section 3): `Q P_n^-1 = H_yd = D Xi / Delta`, `Q = N Xi / Delta`
    /// (eqs. 56, 59). The time-domain engine runs it as its observer state space.
    Uido(&'a Uido),
}

impl Dob<'_> {
    /// `(G, A, B)` with `Q P_n^-1 = A / G` and `Q = B / G`; `(1, 0, 0)` without a DOB.
    pub fn polys(&self) -> Result<(Poly, Poly, Poly)> {
        match self {
            Dob::None => Ok((Poly::constant(1.0), Poly::zero(), Poly::zero())),
            Dob::Def(q) => q.dob_polys(),
            Dob::Uido(u) => {
                // Johnson's UIDO is continuous-time (section 3)
                let (n, d, _) = u.polys();
                let xi = u.xi();
                Ok((u.char_poly().clone(), d.try_mul(xi)?, n.try_mul(xi)?))
            }
            Dob::Filter { q, nominal } => {
                // one variable for the polynomial algebra: s, or delta for sampled blocks
                let (q, nominal) = match q.dt() {
                    None => {
                        check_continuous("the nominal plant", nominal)?;
                        ((*q).clone(), (*nominal).clone())
                    }
                    Some(t) => {
                        if nominal.dt() != Some(t) {
                            return Err(Error::Timebase(format!(
                                "Q has dt = {t} but its nominal plant {}",
                                nominal
                                    .dt()
                                    .map_or("is continuous".to_string(), |n| format!(
                                        "has dt = {n}"
                                    ))
                            )));
                        }
                        (q.to_delta()?, nominal.to_delta()?)
                    }
                };
                let (q, nominal) = (&q, &nominal);
                if !q.is_proper() {
                    return Err(Error::Improper(format!(
                        "Q must be proper, its numerator degree {} exceeds its denominator degree {}",
                        q.num().degree(),
                        q.den().degree()
                    )));
                }
                let qpn = q.try_mul(&nominal.inv()?)?.minreal(None)?;
                if !qpn.is_proper() {
                    return Err(Error::Improper(format!(
                        "Q P_n^-1 is improper: Q's relative degree {} is below the nominal plant's {}",
                        q.relative_degree().unwrap_or(0),
                        nominal.relative_degree().unwrap_or(0)
                    )));
                }
                if qpn.is_zero() {
                    return Ok((q.den().clone(), Poly::zero(), q.num().clone()));
                }
                let (_, dq, d2) = gcd_cofactors(q.den(), qpn.den(), crate::tf::MINREAL_TOL)?;
                let g = q.den().try_mul(&d2)?;
                let a = qpn.num().try_mul(&dq)?;
                let b = q.num().try_mul(&d2)?;
                Ok((g, a, b))
            }
        }
    }
}

fn check_continuous(what: &str, g: &TransferFunction) -> Result<()> {
    if g.is_discrete() {
        return Err(Error::Timebase(format!(
            "{what} must be continuous time for the DEF loop"
        )));
    }
    Ok(())
}

impl Dob<'_> {
    /// The DOB's sampling time (`None`: continuous, or no DOB).
    fn dt(&self) -> Option<f64> {
        match self {
            Dob::Def(q) => q.dt(),
            Dob::Filter { q, .. } => q.dt(),
            Dob::None | Dob::Uido(_) => None,
        }
    }

    /// True when the DOB has a timebase of its own (a DOB at all).
    fn is_some(&self) -> bool {
        !matches!(self, Dob::None)
    }
}

/// The transfer functions and characteristic polynomial of Fig. 2 (Fig. 1 when `c` is None)
/// for the true plant `p` and the DOB `dob` (with its own nominal plant).
///
/// A sampled loop (eqs. 1-17 in z): a discrete DOB and controller with the discrete true
/// plant, typically the ZOH image of the continuous one (`c2d(P, Ts)`, times `z^-d` for a
/// computation delay). The same elimination holds with every polynomial in
/// `delta = (z - 1)/dt`, and internal stability is `Delta` with its roots in the unit disc.
/// All blocks must share one timebase: a continuous plant with a discrete DOB is a
/// `Timebase` error that says to sample the plant.
pub fn loop_tfs(
    p: &TransferFunction,
    dob: Dob<'_>,
    c: Option<&TransferFunction>,
) -> Result<LoopTfs> {
    let dt = loop_dt(p.dt(), &dob, c)?;
    // one variable for the algebra: s, or delta
    let to_var = |g: &TransferFunction| -> Result<TransferFunction> {
        if dt.is_some() {
            g.to_delta()
        } else {
            Ok(g.clone())
        }
    };
    let p = to_var(p)?;
    let c = c.map(to_var).transpose()?;
    let c = c.as_ref();
    let (g, a, b) = dob.polys()?;
    let (np, dp) = (p.num(), p.den());
    let one = Poly::constant(1.0);
    let (nc, dc, reference) = match c {
        Some(c) => (c.num().clone(), c.den().clone(), c.num().clone()),
        None => (Poly::zero(), one.clone(), one.clone()),
    };
    let g_minus_b = g.try_sub(&b)?;
    let (f1, f2) = char_factors(&g, &a, &b, &nc, &dc)?;
    let delta = f1.try_mul(dp)?.try_add(&f2.try_mul(np)?)?;
    if delta.is_zero() {
        return Err(Error::Numerical(
            "the loop's characteristic polynomial is identically zero".into(),
        ));
    }
    let tf = |n: Poly| match dt {
        None => TransferFunction::new(n, delta.clone(), None),
        Some(t) => TransferFunction::new_delta(n, delta.clone(), t),
    };
    let h_ry = tf(np.try_mul(&g)?.try_mul(&reference)?)?;
    let h_dy = tf(dc.try_mul(np)?.try_mul(&g_minus_b)?)?;
    let t_num = np
        .try_mul(&g)?
        .try_mul(&nc)?
        .try_add(&dc.try_mul(np)?.try_mul(&a)?)?;
    let h_xiy = tf(-&t_num)?;
    let s = tf(dc.try_mul(dp)?.try_mul(&g_minus_b)?)?;
    let t = tf(t_num)?;
    // L = (N_p / D_p) (N_c G + D_c A) / (D_c (G - B)); 1 + L = Delta / (D_p D_c (G - B))
    let l_num = np.try_mul(&nc.try_mul(&g)?.try_add(&dc.try_mul(&a)?)?)?;
    let l_den = dp.try_mul(&dc)?.try_mul(&g_minus_b)?;
    let l_in = match dt {
        None => TransferFunction::new(l_num, l_den, None)?,
        Some(t) => TransferFunction::new_delta(l_num, l_den, t)?,
    };
    Ok(LoopTfs {
        h_ry,
        h_dy,
        h_xiy,
        s,
        t,
        char_poly: delta,
        dt,
        l_in,
    })
}

/// `(F_1, F_2)` with `Delta = F_1 D_p + F_2 N_p`: `F_1 = D_c (G - B)`, `F_2 = D_c A + G N_c`.
/// The characteristic polynomial is linear in the plant's coefficients, which is what makes
/// the value set of a plant family with affine coefficients a polygon ([`crate::robust`]).
fn char_factors(g: &Poly, a: &Poly, b: &Poly, nc: &Poly, dc: &Poly) -> Result<(Poly, Poly)> {
    let f1 = dc.try_mul(&g.try_sub(b)?)?;
    let f2 = dc.try_mul(a)?.try_add(&g.try_mul(nc)?)?;
    Ok((f1, f2))
}

/// The sampling time of a loop of these blocks, or the `Timebase` error naming the block that
/// does not fit (a continuous plant in a sampled loop: sample it with `c2d(P, Ts)`).
fn loop_dt(pd: Option<f64>, dob: &Dob<'_>, c: Option<&TransferFunction>) -> Result<Option<f64>> {
    match (pd, dob.dt(), c.and_then(|c| c.dt())) {
        (None, None, None) => {
            if let Some(c) = c {
                check_continuous("the controller", c)?;
            }
            Ok(None)
        }
        (pd, qd, cd) => {
            let dt = pd.or(qd).or(cd);
            let mismatch = |what: &str, got: Option<f64>| {
                let want = dt.map_or(String::new(), |t| format!("{t}"));
                Error::Timebase(match got {
                    None if what == "the plant" => format!(
                        "the plant is continuous but the loop is sampled at dt = {want}: analyse the sampled-data loop with the plant's ZOH image, c2d(P, {want})"
                    ),
                    None => format!("{what} is continuous but the loop is sampled at dt = {want}"),
                    Some(t) => format!("{what} has dt = {t}, the loop dt = {want}"),
                })
            };
            if pd != dt {
                return Err(mismatch("the plant", pd));
            }
            if dob.is_some() && qd != dt {
                return Err(mismatch("the DOB", qd));
            }
            if let Some(c) = c {
                if c.dt() != dt {
                    return Err(mismatch("the controller", c.dt()));
                }
            }
            Ok(dt)
        }
    }
}

/// `(F_1, F_2, dt)` of the loop of `dob` and `c` around a plant with sampling time `pd`:
/// `Delta = F_1 D_p + F_2 N_p` for every plant `N_p / D_p` of that timebase, with the
/// polynomials in `s`, or in `delta = (z - 1)/dt` for a sampled loop (the plant's
/// coefficients then in delta too).
pub fn loop_char_factors(
    pd: Option<f64>,
    dob: Dob<'_>,
    c: Option<&TransferFunction>,
) -> Result<(Poly, Poly, Option<f64>)> {
    let dt = loop_dt(pd, &dob, c)?;
    let c = match (c, dt) {
        (Some(c), Some(_)) => Some(c.to_delta()?),
        (c, _) => c.cloned(),
    };
    let (g, a, b) = dob.polys()?;
    let (nc, dc) = match &c {
        Some(c) => (c.num().clone(), c.den().clone()),
        None => (Poly::zero(), Poly::constant(1.0)),
    };
    let (f1, f2) = char_factors(&g, &a, &b, &nc, &dc)?;
    Ok((f1, f2, dt))
}

/// [`loop_tfs`] of a sampled loop with a computation delay of `k` samples at the plant input:
/// the plant is `P z^-k` for the command, while `d` enters after the delay line
/// (`y = P (z^-k u + d)`), so `H_dy` is the delayed loop's times `z^k`. `P` must be discrete.
pub fn loop_tfs_delayed(
    p: &TransferFunction,
    dob: Dob<'_>,
    c: Option<&TransferFunction>,
    k: usize,
) -> Result<LoopTfs> {
    if k == 0 {
        return loop_tfs(p, dob, c);
    }
    let Some(dt) = p.dt() else {
        return Err(Error::Timebase(format!(
            "a delay of {k} samples needs a discrete plant (its ZOH image, c2d(P, Ts))"
        )));
    };
    crate::error::check_order("delay", k as i64)?;
    let p = p.to_delta()?;
    // z^k = (1 + dt delta)^k, the factor of the design's own P_n z^-k
    let with_zk = |poly: &Poly| crate::poly::maps::with_delay(poly, dt, k);
    let delayed = TransferFunction::new_delta(p.num().clone(), with_zk(p.den())?, dt)?;
    let mut l = loop_tfs(&delayed, dob, c)?;
    l.h_dy = TransferFunction::new_delta(with_zk(l.h_dy.num())?, l.h_dy.den().clone(), dt)?;
    Ok(l)
}

/// True when the loop's characteristic polynomial has all roots in the open left half plane
/// (a sampled loop: in the open unit disc).
pub fn is_internally_stable(l: &LoopTfs) -> Result<bool> {
    let one = Poly::constant(1.0);
    match l.dt {
        None => TransferFunction::new(one, l.char_poly.clone(), None)?.is_stable(),
        Some(t) => TransferFunction::new_delta(one, l.char_poly.clone(), t)?.is_stable(),
    }
}

/// The feedback form of Fig. 4 (section 2.5): `K = (1 - Q)^-1 Q P_n^-1` and the prefilter
/// `P_n Q^-1`, with the integrators of `1/(1 - Q)` cancelled exactly against the `s` factors of
/// `Q P_n^-1` and `N_u` by construction. Needs `rho_q = rho_p` (the paper's condition); the
/// results are minimal (`minreal` with exact powers of `s`).
pub fn feedback_form(q: &QFilter) -> Result<(TransferFunction, TransferFunction)> {
    let (ns, dn) = q.design_plant();
    let rho_p = dn.degree() - ns.degree() - q.nu_poly().degree();
    if q.relative_degree() != rho_p {
        return Err(Error::InvalidValue(format!(
            "the feedback form of Fig. 4 needs rho_q = rho_p (section 2.5); this Q has rho_q = {} and the plant rho_p = {rho_p}",
            q.relative_degree()
        )));
    }
    // K = (1 - Q)^-1 Q P_n^-1 = (A / G) / ((G - B) / G) = A / (G - B): R D_n / ((F - N_u R) N_s)
    // for eq. (21), with G - B = N_s (F - num Q) keeping the exact s^n_i (delta^n_i)
    let (g, a, b) = q.dob_polys()?;
    // in the design's variable: s, or delta for a discrete Q
    let tf = |n: Poly, d: Poly| match q.dt() {
        None => TransferFunction::new(n, d, None),
        Some(t) => TransferFunction::new_delta(n, d, t),
    };
    let k = tf(a, g.try_sub(&b)?)?.minreal(None)?;
    // P_n Q^-1 = N_u N_s / D_n * F / (N_u R) = N_s F / (D_n R)
    let pre = tf(ns.try_mul(q.tf().den())?, dn.try_mul(q.r_poly())?)?.minreal(None)?;
    Ok((k, pre))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::qfilter::{design_q, Prototype, QSpec, UnstableZeros};
    use crate::test_util::tf;

    fn spec(w: f64, n_i: usize, proto: Prototype) -> QSpec {
        QSpec {
            cutoff: Some(w),
            integrators: n_i,
            relative_degree: None,
            prototype: proto,
            unstable_zeros: UnstableZeros::Auto,
            delay: 0,
        }
    }

    #[test]
    fn feedback_form_eq26_and_eq30() {
        let m = 2.0;
        for &tau in &[1e-5, 1e-2, 1.0, 1e2] {
            let q = design_q(
                &tf(&[1.0], &[0.0, m]),
                &spec(1.0 / tau, 1, Prototype::Binomial),
            )
            .unwrap();
            let (k, _) = feedback_form(&q).unwrap();
            assert!(
                k.allclose(&tf(&[m / tau], &[1.0]), 1e-13, 0.0).unwrap(),
                "{k:?}"
            );
            let q = design_q(
                &tf(&[1.0], &[0.0, 0.0, m]),
                &spec(1.0 / tau, 2, Prototype::Butterworth),
            )
            .unwrap();
            let (k, pre) = feedback_form(&q).unwrap();
            let want = tf(&[m, 2.0 * m * tau], &[2.0 * tau * tau, tau.powi(3)]);
            assert!(k.coefficient_error(&want).unwrap() <= 1e-13, "{k:?}");
            // prefilter P_n Q^-1 = F / (m s^2 (2 tau s + 1))
            assert_eq!(pre.den().valuation(), 2);
        }
    }

    #[test]
    fn separation_property_and_char_poly() {
        // P = P_n = 1/(m s), Q = 1/(tau s + 1), C = kp: Delta = F (D_c D_p + N_c N_p) up to scale
        let (m, tau, kp) = (2.0, 1e-2, 30.0);
        let p = tf(&[1.0], &[0.0, m]);
        let q = design_q(&p, &spec(1.0 / tau, 1, Prototype::Binomial)).unwrap();
        let c = tf(&[kp], &[1.0]);
        let l = loop_tfs(&p, Dob::Def(&q), Some(&c)).unwrap();
        // T_c = P C / (1 + P C) = kp / (m s + kp)
        let want = tf(&[kp], &[kp, m]);
        assert!(l
            .h_ry
            .minreal(None)
            .unwrap()
            .allclose(&want.minreal(None).unwrap(), 1e-12, 0.0)
            .unwrap());
        assert!(is_internally_stable(&l).unwrap());
        // Without a controller the velocity loop has the plant's integrator: not stable.
        let l0 = loop_tfs(&p, Dob::Def(&q), None).unwrap();
        assert!(!is_internally_stable(&l0).unwrap());
    }

    #[test]
    fn rho_mismatch_for_feedback_form() {
        let mut s = spec(10.0, 1, Prototype::Binomial);
        s.relative_degree = Some(2);
        let q = design_q(&tf(&[1.0], &[0.0, 1.0]), &s).unwrap();
        assert!(matches!(feedback_form(&q), Err(Error::InvalidValue(_))));
    }

    #[test]
    fn sampled_loop_matches_the_closed_forms() {
        use num_complex::Complex64;
        // ZOH of 1/(2 s^2) at Ts = 1e-4, Q with n_i = 2 at 300 rad/s, a discrete PD controller
        let ts = 1e-4;
        let pz = |d: &[f64]| {
            TransferFunction::new(
                Poly::new(vec![ts * ts / 4.0, ts * ts / 4.0]).unwrap(),
                Poly::new(d.to_vec()).unwrap(),
                Some(ts),
            )
            .unwrap()
        };
        let p = pz(&[1.0, -2.0, 1.0]);
        let q = design_q(&p, &spec(300.0, 2, Prototype::Binomial)).unwrap();
        // C = kp + kd (z - 1)/(Ts z)
        let (kp, kd) = (200.0, 20.0);
        let c = TransferFunction::new(
            Poly::new(vec![-kd / ts, kp + kd / ts]).unwrap(),
            Poly::new(vec![0.0, 1.0]).unwrap(),
            Some(ts),
        )
        .unwrap();
        let l = loop_tfs(&p, Dob::Def(&q), Some(&c)).unwrap();
        assert_eq!(l.dt, Some(ts));
        // P = P_n: S = (1 - Q) / (1 + P C) and H_dy = P S, at points on the circle
        let one_minus = q.one_minus().unwrap();
        for theta in [1e-4, 1e-2, 0.5, 3.0] {
            let z = Complex64::from_polar(1.0, theta);
            let sc = (Complex64::new(1.0, 0.0) + p.eval(z) * c.eval(z)).inv();
            let want = one_minus.eval(z) * sc;
            let got = l.s.eval(z);
            assert!(
                (got - want).norm() <= 1e-9 * want.norm(),
                "theta={theta}: {got} {want}"
            );
            let got = l.h_dy.eval(z);
            assert!((got - want * p.eval(z)).norm() <= 1e-9 * (want * p.eval(z)).norm());
        }
        assert!(is_internally_stable(&l).unwrap());
        // a 40-sample computation delay the design ignores destabilises this loop
        let mut slow = Poly::new(vec![1.0, -2.0, 1.0]).unwrap();
        for _ in 0..40 {
            slow = slow.try_mul(&Poly::monomial(1)).unwrap();
        }
        let delayed = pz(slow.coeffs());
        let ld = loop_tfs(&delayed, Dob::Def(&q), Some(&c)).unwrap();
        assert!(!is_internally_stable(&ld).unwrap());
        // timebases must agree
        let cont = tf(&[1.0], &[0.0, 0.0, 2.0]);
        let e = loop_tfs(&cont, Dob::Def(&q), Some(&c)).unwrap_err();
        assert!(
            matches!(e, Error::Timebase(_)) && e.to_string().contains("c2d(P"),
            "{e}"
        );
        let qc = design_q(&cont, &spec(300.0, 2, Prototype::Binomial)).unwrap();
        assert!(matches!(
            loop_tfs(&p, Dob::Def(&qc), Some(&c)),
            Err(Error::Timebase(_))
        ));
        assert!(matches!(
            loop_tfs(&p, Dob::Def(&q), Some(&tf(&[1.0], &[1.0]))),
            Err(Error::Timebase(_))
        ));
        // the feedback form of a discrete Q: K = Q P_n^-1 / (1 - Q)
        let (k, _) = feedback_form(&q).unwrap();
        let z = Complex64::from_polar(1.0, 0.3);
        let want = q.q_pn_inv(&p).unwrap().eval(z) / one_minus.eval(z);
        assert!((k.eval(z) - want).norm() <= 1e-9 * want.norm());
    }

    #[test]
    fn a_delayed_sampled_loop_delays_the_command_not_d() {
        use num_complex::Complex64;
        let ts = 1e-3;
        let p = TransferFunction::new(
            Poly::new(vec![ts * ts / 4.0, ts * ts / 4.0]).unwrap(),
            Poly::new(vec![1.0, -2.0, 1.0]).unwrap(),
            Some(ts),
        )
        .unwrap();
        let q = design_q(&p, &spec(100.0, 2, Prototype::Binomial)).unwrap();
        let c = TransferFunction::new(Poly::constant(20.0), Poly::constant(1.0), Some(ts)).unwrap();
        let l3 = loop_tfs_delayed(&p, Dob::Def(&q), Some(&c), 3).unwrap();
        // y = P (z^-3 u + d): the loop with the plant P z^-3 (built here in z) and H_dy z^3;
        // S (= H_dy / P_true) is that loop's
        let z3 = |z: Complex64| z.powi(3);
        let pd = TransferFunction::new(
            p.num().clone(),
            p.den().try_mul(&Poly::monomial(3)).unwrap(),
            Some(ts),
        )
        .unwrap();
        let ld = loop_tfs(&pd, Dob::Def(&q), Some(&c)).unwrap();
        for theta in [1e-3, 0.2, 2.0] {
            let z = Complex64::from_polar(1.0, theta);
            let (a, b) = (l3.h_dy.eval(z), ld.h_dy.eval(z) * z3(z));
            assert!((a - b).norm() <= 1e-9 * b.norm(), "{a} {b}");
            assert!((l3.s.eval(z) - ld.s.eval(z)).norm() <= 1e-9 * ld.s.eval(z).norm());
        }
        let cont = tf(&[1.0], &[0.0, 0.0, 2.0]);
        let qc = design_q(&cont, &spec(100.0, 2, Prototype::Binomial)).unwrap();
        assert!(matches!(
            loop_tfs_delayed(&cont, Dob::Def(&qc), None, 1),
            Err(Error::Timebase(_))
        ));
    }
}
