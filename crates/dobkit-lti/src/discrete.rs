//! Discretisation: exact zero-order hold by the matrix exponential, and Tustin (bilinear) with
//! optional frequency prewarping. Always in state space: a high-order Q as a z-polynomial loses
//! its unit DC gain to coefficient rounding (docs/numerics.md), its state-space form does not.

use nalgebra::DMatrix;

use crate::error::{Error, Result};
use crate::poly::maps::bilinear_sub;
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

pub fn check_ts(ts: f64) -> Result<()> {
    if ts.is_finite() && ts > 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidValue(format!(
            "sampling time Ts must be finite and > 0, got {ts}"
        )))
    }
}

pub fn check_prewarp(w: f64, ts: f64) -> Result<()> {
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
            let num = bilinear_sub(g.num(), n, a, ts / 2.0)?;
            let den = bilinear_sub(g.den(), n, a, ts / 2.0)?;
            TransferFunction::new_delta(num, den, ts)
        }
    }
}

/// The ZOH image of a continuous-time transfer function in the delta operator, exact to
/// rounding at every relative degree and every `Ts |p|`.
///
/// In `w = z - 1 = Ts delta` the image of `(A, B, C, D)` is `C (w I - A Psi)^-1 Psi B + D` with
/// `Psi = int_0^Ts e^(A s) ds` (`Phi - I = A Psi`, formed without its cancellation; the top-right
/// block of `exp([[A, I], [0, 0]] Ts)`). Its denominator is the characteristic polynomial of
/// `A Psi`, each integrator an exact zero coefficient.
///
/// Its numerator is where the digits go: the leading coefficient `C Psi B ~ Ts^r / r!` of a
/// relative degree `r` plant is a sum of terms of size `Ts`, so a state-space `ss -> tf`
/// leaves `eps / (Ts |p|)^(r-1)` relative error (and loses whole coefficients at `r >= 4`). With
/// `Ts |p| <= SERIES_RHO` it is instead built from the Markov parameters of the
/// step-normalised plant, shifted to the poles' mean `x0`, `M'_j = C (A - x0 I)^j B`: exact
/// recursions of the coefficients. The image's own Markov parameters are
/// `eta_k = C (A Psi)^k Psi B = sum_m c(k, m) M'_m`, with `c(k, m)` the Taylor coefficients at
/// `x0` of `x^k ((e^x - 1)/x)^(k+1)`, and the numerator is the polynomial part of
/// `den(w) (D + sum_k eta_k w^(-k-1))`, its constant coefficient from the DC gain. Above
/// `SERIES_RHO` (the series would cancel) the state-space numerator is kept: there `C Psi B`
/// is not small.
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
    // there a sampling zero near z = -1 sits at |w| ~ 1, not at 1/Ts; then w = Ts delta,
    // one rounding per coefficient.
    let a_w = sys.a() * &psi;
    let b_w = &psi * sys.b();
    let g_w = StateSpace::new(a_w, b_w, sys.c().clone(), sys.d().clone(), None)?.to_tf()?;
    // each integrator s = 0 of the plant is a pole z = 1, w = 0, exactly: its coefficients
    // are exact zeros, not the rounding the characteristic polynomial leaves there
    let mut den = g_w.den().coeffs().to_vec();
    let k = g.den().valuation().min(den.len().saturating_sub(1));
    den[..k].iter_mut().for_each(|c| *c = 0.0);
    let lead = den[n];
    den.iter_mut().for_each(|c| *c /= lead);
    let den = Poly::new(den)?;
    let num = match zoh_markov_numerator(g, ts, &den)? {
        Some(num) => num,
        None => g_w.num().scale(1.0 / lead)?,
    };
    TransferFunction::new_delta(num.scale_var(ts)?, den.scale_var(ts)?, ts)
}

fn factorial(m: usize) -> f64 {
    (1..=m).fold(1.0, |a, k| a * k as f64)
}

/// The largest `|p| Ts` for which [`zoh_markov_numerator`] is used: the series terms then
/// stay within a few decades of their sum for every order a DOB loop has.
const SERIES_RHO: f64 = 2.0;

/// The ZOH numerator in `w = z - 1` over the monic `den_w`, from the Markov series of
/// [`zoh_delta`]; `None` when `Ts max |p| > SERIES_RHO`.
fn zoh_markov_numerator(g: &TransferFunction, ts: f64, den_w: &Poly) -> Result<Option<Poly>> {
    let n = g.den().degree();
    let lead = g.den().leading();
    // step-normalised plant: sigma = s Ts, d(sigma) = Ts^n den(sigma / Ts) / lead, monic;
    // Ts^(n-i) by repeated products so that no power under- or overflows on its own
    let normalise = |p: &Poly| -> Vec<f64> {
        (0..=n)
            .map(|i| {
                let c = p.coeffs().get(i).copied().unwrap_or(0.0) / lead;
                (i..n).fold(c, |c, _| c * ts)
            })
            .collect()
    };
    let d = normalise(g.den());
    let full_num = normalise(g.num());
    let feedthrough = full_num[n];
    let mut num = full_num.clone();
    for (c, &di) in num.iter_mut().zip(&d) {
        *c -= feedthrough * di;
    }
    if d.iter().chain(&num).any(|c| !c.is_finite()) {
        return Ok(None);
    }
    let largest_root = |c: &[f64]| -> Result<f64> {
        let roots = Poly::new(c.to_vec())?.roots()?;
        Ok(roots.iter().map(|r| r.norm()).fold(0.0, f64::max))
    };
    let rho = largest_root(&d)?;
    if rho.is_nan() || rho > SERIES_RHO {
        return Ok(None);
    }
    // The series is taken about the poles' mean x0 (exact from the coefficients): the
    // shifted Markov parameters M'_j = C (A - x0 I)^j B of a cluster of poles (a binomial
    // filter's repeated pole) vanish instead of alternating through large values.
    let x0 = -d[n - 1] / n as f64;
    let shifted = |c: &[f64]| -> Result<Vec<f64>> {
        let mut v = Poly::new(c.to_vec())?.taylor_shift(x0).coeffs().to_vec();
        v.resize(n + 1, 0.0);
        Ok(v)
    };
    // (the unshifted `d0` and `full_num` give the DC coefficient: integrators and G1(0))
    let d0 = d;
    let (d, num) = (shifted(&d0)?, shifted(&num)?);
    let radius = largest_root(&d)?;
    // enough series terms that (n (|x0| + radius))^m / m! is below 1e-20 of the leading ones
    let x = (n as f64 * (radius + x0.abs())).max(1.0);
    let mut terms = 1;
    let mut bound = 1.0;
    while bound > 1e-20 && terms < 400 {
        terms += 1;
        bound *= x / terms as f64;
    }
    // shifted Markov parameters: sum_j M'_j t^(-j-1) d'(t) = num'(t)
    let count = n + terms;
    let mut markov = vec![0.0; count];
    for j in 0..count {
        let mut m = if j < n { num[n - 1 - j] } else { 0.0 };
        for i in 1..=j.min(n) {
            m -= d[n - i] * markov[j - i];
        }
        markov[j] = m;
    }
    if markov.iter().any(|m| !m.is_finite()) {
        return Ok(None);
    }
    // eta_k = C F_k(A) B with F_k(x) = x^k phi(x)^(k+1), phi(x) = (e^x - 1)/x, so
    // eta_k = sum_m [F_k]_m M'_m with [F_k]_m the Taylor coefficients of F_k at x0. Those of
    // phi are beta_m = int_0^1 u^m e^(x0 u) du / m! = sum_j x0^j / (j! m! (m + j + 1)).
    let beta: Vec<f64> = (0..terms)
        .map(|m| {
            let mut term = 1.0 / factorial(m);
            let mut sum = 0.0;
            for j in 0..terms + 40 {
                let t = term / (m + j + 1) as f64;
                sum += t;
                if t.abs() <= 1e-18 * sum.abs() && j > 2 {
                    break;
                }
                term *= x0 / (j + 1) as f64;
            }
            sum
        })
        .collect();
    let mul = |a: &[f64], b: &[f64]| -> Vec<f64> {
        (0..terms)
            .map(|m| (0..=m).map(|i| a[i] * b[m - i]).sum())
            .collect()
    };
    let mut x_pow = vec![0.0; terms]; // (x0 + t)^k
    x_pow[0] = 1.0;
    let linear = {
        let mut v = vec![0.0; terms];
        v[0] = x0;
        if terms > 1 {
            v[1] = 1.0;
        }
        v
    };
    let mut phi_pow = beta.clone(); // phi^(k+1)
    let mut eta = vec![0.0; n];
    for (k, e) in eta.iter_mut().enumerate() {
        if k > 0 {
            x_pow = mul(&x_pow, &linear);
            phi_pow = mul(&phi_pow, &beta);
        }
        let f = mul(&x_pow, &phi_pow);
        // smallest terms first
        *e = (0..terms).rev().map(|m| f[m] * markov[m]).sum();
    }
    // numerator = polynomial part of den_w(w) sum_k eta_k w^(-k-1), plus D den_w
    let a = den_w.coeffs();
    let mut out = vec![0.0; n];
    for (j, o) in out.iter_mut().enumerate() {
        // coefficient of w^(n-1-j): sum_i a_(n-i) eta_(j-i)
        *o = (0..=j).rev().map(|i| a[n - i] * eta[j - i]).sum();
    }
    out.reverse();
    let mut full = Poly::new(out)?
        .try_add(&den_w.scale(feedthrough)?)?
        .coeffs()
        .to_vec();
    full.resize(n, 0.0);
    // The constant coefficient is a sum that cancels to `den_w`'s own size; it is known
    // exactly instead: ZOH keeps the DC behaviour, `G_w(w) ~ G1(0) w^-k` with `k`
    // integrators and `G = G1 / sigma^k` (here in the step-normalised `sigma`, where
    // `w ~ sigma` at DC), so `num_w(0) = den_w[k] G1(0)` (0 for a zero at DC).
    let k = d0.iter().take_while(|&&c| c == 0.0).count();
    if k < n {
        full[0] = a[k] * full_num[0] / d0[k];
    }
    Ok(Some(Poly::new(full)?))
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

    /// `1/s^r` is held exactly as `(Ts^r / r!) E_r(z) / (z - 1)^r` with the Eulerian
    /// polynomial `E_r(z) = sum_k A(r, k) z^(r-1-k)`; in `w = z - 1` the numerator is
    /// `E_r(w + 1)`, integers. The state-space numerator lost whole coefficients at `r >= 4`
    /// and small `Ts` (trust round 3).
    #[test]
    fn zoh_of_pure_integrators_is_eulerian_at_every_ts() {
        fn eulerian(r: usize) -> Vec<f64> {
            // A(r, k) = (k + 1) A(r - 1, k) + (r - k) A(r - 1, k - 1), descending in z
            let mut a = vec![1.0];
            for m in 2..=r {
                let mut next = vec![0.0; m];
                for k in 0..m {
                    let keep = if k < a.len() {
                        (k + 1) as f64 * a[k]
                    } else {
                        0.0
                    };
                    let up = if k >= 1 {
                        (m - k) as f64 * a[k - 1]
                    } else {
                        0.0
                    };
                    next[k] = keep + up;
                }
                a = next;
            }
            a
        }
        for r in 1..=8 {
            // E_r(w + 1), ascending in w: Taylor shift of the ascending z coefficients
            let mut z_asc = eulerian(r);
            z_asc.reverse();
            let w_asc = Poly::new(z_asc).unwrap().taylor_shift(1.0);
            let fact: f64 = (1..=r).map(|k| k as f64).product();
            for ts in [1e-7, 1e-3, 1.0] {
                let g =
                    TransferFunction::new(Poly::constant(1.0), Poly::monomial(r), None).unwrap();
                let d = c2d_tf(&g, ts, Method::Zoh).unwrap();
                let lead = d.den().leading();
                assert_eq!(d.den().coeffs()[..r], vec![0.0; r][..], "r {r}: {d:?}");
                // delta numerator: E_r(Ts delta + 1) / r!, coefficient j is c_j Ts^j / r!
                assert_eq!(d.num().degree(), r - 1, "r {r} Ts {ts}: {d:?}");
                for (j, (&got, &c)) in d.num().coeffs().iter().zip(w_asc.coeffs()).enumerate() {
                    let want = c * ts.powi(j as i32) / fact;
                    let got = got / lead;
                    assert!(
                        (got - want).abs() <= 4e-15 * want,
                        "r {r} Ts {ts} j {j}: {got} {want}"
                    );
                }
            }
        }
    }

    /// `1/(s + a)^2`: `Gamma` and `Phi - I` in closed form give the delta numerator
    /// `(b1 delta + b0)` with `b0 = k^2 / a^2`, `k = (1 - e^(-a Ts)) / Ts`, and
    /// `b1 = (1 - e (1 + a Ts)) / a^2` over `Ts` scaled, at Ts |p| from 1e-7 to 1.
    #[test]
    fn zoh_of_a_double_pole_closed_form() {
        for (a, ts) in [(1.0, 1e-7), (3.0, 1e-4), (2.0, 0.1), (1.0, 1.0)] {
            let g = TransferFunction::new(
                Poly::constant(1.0),
                Poly::new(vec![a * a, 2.0 * a, 1.0]).unwrap(),
                None,
            )
            .unwrap();
            let d = c2d_tf(&g, ts, Method::Zoh).unwrap();
            // z-domain: ZOH of 1/(s+a)^2 = (c1 z + c0) / (z - e)^2 with e = e^(-a T),
            // c1 = (1 - e - a T e) / a^2, c0 = (e^2 - e + a T e) / a^2; in w = z - 1:
            // numerator c1 w + (c1 + c0), c1 + c0 = (1 - e)^2 / a^2
            let x = a * ts;
            let e = (-x).exp();
            let em1 = -(-x).exp_m1(); // 1 - e, exactly
                                      // 1 - e - x e = em1 - x e, computed by its series for small x
            let c1 = if x < 0.1 {
                // x^2/2 - x^3/3 + x^4/8 - ... = sum (-1)^k x^(k+2) (k+1) / (k+2)!
                let mut sum = 0.0;
                let mut term = x * x / 2.0;
                for k in 0..30 {
                    sum += term * (k + 1) as f64;
                    term *= -x / (k + 3) as f64;
                }
                sum / (a * a)
            } else {
                (em1 - x * e) / (a * a)
            };
            let c01 = em1 * em1 / (a * a);
            // delta: numerator c1 Ts delta + c01 over (Ts delta + em1)^2: divide by Ts^2
            let lead = d.den().leading();
            let got = d.num().coeffs();
            let want = [c01 / (ts * ts), c1 / ts];
            for j in 0..2 {
                let g = got[j] / lead;
                assert!(
                    (g - want[j]).abs() <= 1e-13 * want[j].abs(),
                    "a {a} Ts {ts} j {j}: {g} {}",
                    want[j]
                );
            }
        }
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
