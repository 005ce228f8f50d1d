//! Discretisation: exact zero-order hold by the matrix exponential, and Tustin (bilinear) with
//! optional frequency prewarping. Always in state space: a high-order Q as a z-polynomial loses
//! its unit DC gain to coefficient rounding (docs/numerics.md), its state-space form does not.

use nalgebra::DMatrix;

use crate::error::{Error, Result};
use crate::poly::Poly;
use crate::ss::{tf_to_ss, Form, StateSpace};
use crate::tf::TransferFunction;

/// Discretisation methods.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Zero-order hold on the input: exact for piecewise-constant inputs.
    Zoh,
    /// Tustin / bilinear `s = (2/T) (z - 1)/(z + 1)`; with `prewarp = Some(w)` the map is
    /// scaled so that the response at `w` rad/s is matched exactly.
    Tustin { prewarp: Option<f64> },
}

pub(crate) fn check_ts(ts: f64) -> Result<()> {
    if ts.is_finite() && ts > 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidValue(format!(
            "sampling time Ts must be finite and > 0, got {ts}"
        )))
    }
}

pub(crate) fn check_prewarp(w: f64, ts: f64) -> Result<()> {
    if w.is_finite() && w > 0.0 && w * ts < std::f64::consts::PI {
        Ok(())
    } else {
        Err(Error::InvalidValue(format!(
            "prewarp frequency must be finite, > 0 and below the Nyquist frequency pi/Ts = {:e} rad/s, got {w}",
            std::f64::consts::PI / ts
        )))
    }
}

/// `exp(M)` computed on the power-of-two balancing `D^-1 M D` and transformed back exactly
/// (`exp(M) = D exp(D^-1 M D) D^-1`): the observer canonical form of a high-order Q has entries
/// spanning 1/tau^n, which the Pade approximation handles far better balanced. A balanced
/// `|M|` above 1e6 means `|lambda| Ts` of that order: the exponential is meaningless (it
/// overflows, or the step skips the dynamics entirely), so it is refused rather than computed.
fn expm_balanced(m: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    const LIMIT: f64 = 1e6;
    let too_large = |x: f64| {
        Error::Numerical(format!(
            "zoh: |A| h = {x:.3e} (balanced) is too large for the matrix exponential; use a smaller step h (the sampling time, or the step of t)"
        ))
    };
    if m.amax() > 1e100 {
        return Err(too_large(m.amax()));
    }
    let mut b = m.clone();
    let d = nalgebra::linalg::balancing::balance_parlett_reinsch(&mut b);
    if b.amax() > LIMIT {
        return Err(too_large(b.amax()));
    }
    let e = b.exp();
    Ok(DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| {
        e[(i, j)] * d[i] / d[j]
    }))
}

/// The one-step matrices of `x' = A x + B w` over a step `h` for a held input:
/// `x(h) = Phi x(0) + Gamma0 w(0) + Gamma1 (w(h) - w(0))`.
///
/// Zero-order hold (`foh = false`): `Gamma1 = 0`. First-order hold (`w` linear over the step,
/// python-control's `forced_response` interpretation): from `exp(M h)` with
/// `M = [[A, B, 0], [0, 0, I/h], [0, 0, 0]]`, whose blocks are `Phi`, `Gamma0 = int_0^h e^(A s) ds B`
/// and `Gamma1 = int_0^h e^(A (h - s)) B s/h ds` (the response to the unit ramp `s/h`).
pub fn hold_matrices(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    h: f64,
    foh: bool,
) -> Result<(DMatrix<f64>, DMatrix<f64>, DMatrix<f64>)> {
    check_ts(h)?;
    let (n, m) = (a.nrows(), b.ncols());
    let size = if foh { n + 2 * m } else { n + m };
    let mut aug = DMatrix::zeros(size, size);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * h));
    aug.view_mut((0, n), (n, m)).copy_from(&(b * h));
    if foh {
        for i in 0..m {
            aug[(n + i, n + m + i)] = 1.0;
        }
    }
    let e = expm_balanced(&aug)?;
    if e.iter().any(|v| !v.is_finite()) {
        return Err(Error::Numerical(format!(
            "the matrix exponential overflowed (|A| h too large at h = {h})"
        )));
    }
    let phi = e.view((0, 0), (n, n)).into_owned();
    let gamma0 = e.view((0, n), (n, m)).into_owned();
    let gamma1 = if foh {
        e.view((0, n + m), (n, m)).into_owned()
    } else {
        DMatrix::zeros(n, m)
    };
    Ok((phi, gamma0, gamma1))
}

/// Discretises a continuous-time state-space system with sampling time `ts`.
///
/// ZOH: `exp([[A, B], [0, 0]] Ts) = [[Phi, Gamma], [0, I]]`, `C` and `D` unchanged.
/// Tustin: with `h = Ts` (or `2 tan(w Ts / 2) / w` when prewarped at `w`),
/// `M = I - h A / 2`, `Phi = M^-1 (I + h A / 2)`, `Gamma = M^-1 B h`, `Cd = C M^-1`,
/// `Dd = D + Cd B h / 2`.
pub fn c2d(sys: &StateSpace, ts: f64, method: Method) -> Result<StateSpace> {
    check_ts(ts)?;
    if sys.dt().is_some() {
        return Err(Error::Timebase(
            "c2d needs a continuous-time system; this one is already discrete".into(),
        ));
    }
    let n = sys.n_states();
    if n == 0 {
        // A static gain (eq. (26)'s m/tau) is the same gain in discrete time, for every method.
        if let Method::Tustin { prewarp: Some(w) } = method {
            check_prewarp(w, ts)?;
        }
        return StateSpace::new(
            sys.a().clone(),
            sys.b().clone(),
            sys.c().clone(),
            sys.d().clone(),
            Some(ts),
        );
    }
    match method {
        Method::Zoh => {
            let (phi, gamma, _) = hold_matrices(sys.a(), sys.b(), ts, false)?;
            StateSpace::new(phi, gamma, sys.c().clone(), sys.d().clone(), Some(ts))
        }
        Method::Tustin { prewarp } => {
            let h = match prewarp {
                None => ts,
                Some(w) => {
                    check_prewarp(w, ts)?;
                    2.0 * (w * ts / 2.0).tan() / w
                }
            };
            let eye = DMatrix::<f64>::identity(n, n);
            let half = sys.a() * (h / 2.0);
            let lu = (&eye - &half).lu();
            let singular = || {
                Error::Numerical(format!(
                    "tustin: I - A h/2 is singular (a pole at s = 2/h = {:e})",
                    2.0 / h
                ))
            };
            let phi = lu.solve(&(&eye + &half)).ok_or_else(singular)?;
            let gamma = lu.solve(&(sys.b() * h)).ok_or_else(singular)?;
            let minv_t = lu.try_inverse().ok_or_else(singular)?;
            let cd = sys.c() * &minv_t;
            let dd = sys.d() + &cd * sys.b() * (h / 2.0);
            StateSpace::new(phi, gamma, cd, dd, Some(ts))
        }
    }
}

/// Discretises a continuous-time transfer function, in the delta operator: ZOH by
/// [`zoh_delta`] (the exact image without forming `Phi - I`), Tustin by substituting
/// `s = c delta / (1 + (dt/2) delta)` (`c = 1`, or `tan`-prewarped) into the coefficients.
///
/// Through z coefficients a fast-sampled image loses everything: the ZOH image of `1/s^3` at
/// `Ts = 1.3e-8` has the numerator `Ts^3 (z^2 + 4 z + 1)/6 ~ 4e-25`, which a state-space
/// round trip to z returns as exactly 0. In delta it is exact at low frequency; the far
/// sampling zero (`z = -3.73`) comes out to ~4e-8 relative there.
pub fn c2d_tf(g: &TransferFunction, ts: f64, method: Method) -> Result<TransferFunction> {
    check_ts(ts)?;
    if g.is_discrete() {
        return Err(Error::Timebase(
            "c2d needs a continuous-time system; this one is already discrete".into(),
        ));
    }
    if !g.is_proper() {
        return Err(Error::Improper(format!(
            "an improper transfer function has no discretisation here (numerator degree {} > denominator degree {})",
            g.num().degree(),
            g.den().degree()
        )));
    }
    match method {
        Method::Zoh => zoh_delta(g, ts),
        Method::Tustin { prewarp } => {
            let a = match prewarp {
                None => 1.0,
                Some(w) => {
                    check_prewarp(w, ts)?;
                    w * ts / 2.0 / (w * ts / 2.0).tan()
                }
            };
            let n = g.den().degree();
            let num = crate::qfilter::bilinear_sub(g.num(), n, a, ts / 2.0)?;
            let den = crate::qfilter::bilinear_sub(g.den(), n, a, ts / 2.0)?;
            TransferFunction::new_delta(num, den, ts)
        }
    }
}

/// The ZOH image of a continuous-time transfer function in the delta operator, computed without
/// passing through z coefficients: with `Psi = int_0^Ts e^(A s) ds` (the top-right block of
/// `exp([[A, I], [0, 0]] Ts)`), `Phi - I = A Psi` is formed without its cancellation, and
/// `C (w I - A Psi)^-1 Psi B + D` with `w = z - 1 = Ts delta` is the exact ZOH image
/// (`A_delta = A Psi / Ts`, `B_delta = Psi B / Ts`). A fast-sampled plant (poles
/// within `1e-4` of `z = 1`) keeps every digit its z form would lose.
pub fn zoh_delta(g: &TransferFunction, ts: f64) -> Result<TransferFunction> {
    check_ts(ts)?;
    if g.is_discrete() {
        return Err(Error::Timebase(
            "c2d needs a continuous-time system; this one is already discrete".into(),
        ));
    }
    let sys = tf_to_ss(g, Form::Observer)?;
    let n = sys.n_states();
    if n == 0 {
        return TransferFunction::new_delta(g.num().clone(), g.den().clone(), ts);
    }
    let mut aug = DMatrix::zeros(2 * n, 2 * n);
    aug.view_mut((0, 0), (n, n)).copy_from(&(sys.a() * ts));
    aug.view_mut((0, n), (n, n))
        .copy_from(&(DMatrix::<f64>::identity(n, n) * ts));
    let e = expm_balanced(&aug)?;
    let psi = e.view((0, n), (n, n)).into_owned();
    // The transfer function in w = Ts delta = z - 1 (A_w = Phi - I = A Psi, B_w = Gamma):
    // there a sampling zero near z = -1 sits at |w| ~ 1, not at 1/Ts, and ss -> tf keeps its
    // coefficient; then w = Ts delta, one rounding per coefficient.
    let a_w = sys.a() * &psi;
    let b_w = &psi * sys.b();
    let g_w = StateSpace::new(a_w, b_w, sys.c().clone(), sys.d().clone(), None)?.to_tf()?;
    // each integrator s = 0 of the plant is a pole z = 1, w = 0, exactly: its coefficients
    // are exact zeros, not the rounding the characteristic polynomial leaves there
    let mut den = g_w.den().coeffs().to_vec();
    let k = g.den().valuation().min(den.len().saturating_sub(1));
    den[..k].iter_mut().for_each(|c| *c = 0.0);
    let den = Poly::new(den)?;
    TransferFunction::new_delta(g_w.num().scale_var(ts)?, den.scale_var(ts)?, ts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::poly::Poly;

    #[test]
    fn c2d_tf_survives_fast_sampling() {
        use num_complex::Complex64;
        // 1/s^3 at Ts = 1.3e-8: Ts^3 (z^2 + 4 z + 1) / (6 (z - 1)^3); in delta
        // (1 + Ts delta + Ts^2 delta^2 / 6) / delta^3
        let ts = 1.3e-8;
        let g = TransferFunction::new(Poly::constant(1.0), Poly::monomial(3), None).unwrap();
        let d = c2d_tf(&g, ts, Method::Zoh).unwrap();
        let want = TransferFunction::new_delta(
            Poly::new(vec![1.0, ts, ts * ts / 6.0]).unwrap(),
            Poly::monomial(3),
            ts,
        )
        .unwrap();
        assert_eq!(d.den().valuation(), 3, "the integrators are exact: {d:?}");
        assert_eq!(d.zeros_at_dc(), -3);
        // exact at low frequency; the far sampling zero (z = -3.73, |delta| ~ 4.7/Ts) is
        // carried by the numerator's smallest coefficient, to ~4e-8 here
        for (theta, tol) in [(1e-6, 1e-14), (1e-3, 1e-13), (0.3, 1e-9), (3.0, 1e-7)] {
            let z = Complex64::from_polar(1.0, theta);
            let (a, b) = (d.eval(z), want.eval(z));
            assert!((a - b).norm() <= tol * b.norm(), "theta {theta}: {a} {b}");
        }
        // Tustin: G_d(z) = G(c (z - 1)/(z + 1)), with and without prewarping
        let g = TransferFunction::new(
            Poly::new(vec![3.0, 1.0]).unwrap(),
            Poly::new(vec![2.0, 3.0, 1.0]).unwrap(),
            None,
        )
        .unwrap();
        for (ts, pre) in [(1e-6, None), (0.1, None), (0.1, Some(5.0))] {
            let d = c2d_tf(&g, ts, Method::Tustin { prewarp: pre }).unwrap();
            let c = pre.map_or(2.0 / ts, |w: f64| w / (w * ts / 2.0).tan());
            for theta in [1e-6, 0.3, 3.0] {
                let z = Complex64::from_polar(1.0, theta);
                let (a, b) = (d.eval(z), g.eval((z - 1.0) / (z + 1.0) * c));
                assert!((a - b).norm() <= 1e-9 * b.norm(), "{a} {b}");
            }
        }
    }

    #[test]
    fn zoh_delta_matches_the_closed_forms() {
        // 1/s^2 -> Ts^2 (z + 1) / (2 (z - 1)^2): in delta, (1 + Ts delta / 2) / delta^2
        let ts = 1e-5;
        let g = TransferFunction::new(Poly::constant(1.0), Poly::monomial(2), None).unwrap();
        let d = zoh_delta(&g, ts).unwrap();
        let want = TransferFunction::new_delta(
            Poly::new(vec![1.0, ts / 2.0]).unwrap(),
            Poly::monomial(2),
            ts,
        )
        .unwrap();
        assert!(d.coefficient_error(&want).unwrap() <= 1e-13, "{d:?}");
        // 1/(s + a): ((1 - e)/a) / (z - e), e = e^{-a Ts}; in delta ((1 - e)/(a Ts)) / (delta + (1 - e)/Ts)
        let a = 3.0;
        let g = TransferFunction::new(Poly::constant(1.0), Poly::new(vec![a, 1.0]).unwrap(), None)
            .unwrap();
        let d = zoh_delta(&g, ts).unwrap();
        let k = -(-a * ts).exp_m1() / ts;
        let want = TransferFunction::new_delta(
            Poly::constant(k / a),
            Poly::new(vec![k, 1.0]).unwrap(),
            ts,
        )
        .unwrap();
        assert!(d.coefficient_error(&want).unwrap() <= 1e-14, "{d:?}");
    }

    #[test]
    fn zoh_of_double_integrator_closed_form() {
        // 1/(m s^2): Phi = [[1, T], [0, 1]], Gamma = [T^2/(2m), T/m] in (position, velocity).
        let (m, t) = (2.0, 1e-3);
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0 / m]);
        let c = DMatrix::from_row_slice(1, 2, &[1.0, 0.0]);
        let sys = StateSpace::new(a, b, c, DMatrix::zeros(1, 1), None).unwrap();
        let d = c2d(&sys, t, Method::Zoh).unwrap();
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-15 * y.abs().max(1e-300);
        assert!(close(d.a()[(0, 0)], 1.0) && close(d.a()[(0, 1)], t) && d.a()[(1, 0)] == 0.0);
        assert!(close(d.b()[(0, 0)], t * t / (2.0 * m)), "{}", d.b()[(0, 0)]);
        assert!(close(d.b()[(1, 0)], t / m));
    }

    #[test]
    fn foh_of_integrator_closed_form() {
        // x' = w with w linear over the step: x(h) = x0 + h w0 + (h/2)(w1 - w0).
        let a = DMatrix::zeros(1, 1);
        let b = DMatrix::from_element(1, 1, 3.0);
        let h = 0.25;
        let (phi, g0, g1) = hold_matrices(&a, &b, h, true).unwrap();
        assert_eq!(phi[(0, 0)], 1.0);
        assert!((g0[(0, 0)] - 3.0 * h).abs() < 1e-15);
        assert!((g1[(0, 0)] - 1.5 * h).abs() < 1e-15, "{}", g1[(0, 0)]);
        // a pole at -p: Gamma1 = b (1/p - (1 - e^(-p h))/(p^2 h))
        let p = 40.0;
        let a = DMatrix::from_element(1, 1, -p);
        let (_, _, g1) = hold_matrices(&a, &b, h, true).unwrap();
        let exact = 3.0 * (1.0 / p - (1.0 - (-p * h).exp()) / (p * p * h));
        assert!(
            (g1[(0, 0)] - exact).abs() < 1e-14 * exact,
            "{} {exact}",
            g1[(0, 0)]
        );
    }

    #[test]
    fn static_gain_discretises_to_itself() {
        let k = TransferFunction::new(Poly::constant(2e4), Poly::constant(1.0), None).unwrap();
        for method in [
            Method::Zoh,
            Method::Tustin { prewarp: None },
            Method::Tustin {
                prewarp: Some(100.0),
            },
        ] {
            let kd = c2d_tf(&k, 1e-3, method).unwrap();
            assert_eq!(kd.dt(), Some(1e-3));
            assert_eq!(kd.dcgain(), 2e4);
            assert_eq!(kd.den().degree(), 0);
        }
    }

    #[test]
    fn subnormal_state_matrix_converts_without_hanging() {
        // exp(-745) is subnormal: c2d of 1/(s + 1)^2 at Ts = 745 s has A ~ 1e-322
        let g = TransferFunction::new(
            Poly::constant(1.0),
            Poly::new(vec![1.0, 2.0, 1.0]).unwrap(),
            None,
        )
        .unwrap();
        for ts in [745.0, 5e-324, 700.0] {
            match c2d_tf(&g, ts, Method::Zoh) {
                Ok(gd) => assert!(gd.num().coeffs().iter().all(|v| v.is_finite())),
                Err(e) => assert!(matches!(e, Error::Numerical(_) | Error::InvalidValue(_))),
            }
        }
    }

    #[test]
    fn bad_arguments() {
        let g = TransferFunction::new(
            Poly::constant(1.0),
            Poly::new(vec![1.0, 1.0]).unwrap(),
            None,
        )
        .unwrap();
        for ts in [0.0, -1.0, f64::NAN] {
            assert!(matches!(
                c2d_tf(&g, ts, Method::Zoh),
                Err(Error::InvalidValue(_))
            ));
        }
        let bad = Method::Tustin { prewarp: Some(1e4) };
        assert!(matches!(c2d_tf(&g, 1e-3, bad), Err(Error::InvalidValue(_))));
    }
}
