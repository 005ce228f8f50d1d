//! Stability margins of a loop gain `L`: gain, phase, delay and modulus margins, with the
//! frequencies where they occur, from the exact crossing polynomials (no grid).
//!
//! With `p(jw) = E(w^2) + j w O(w^2)` for the numerator `N` and denominator `D` of `L` (of its
//! bilinear image in discrete time), the gain crossovers `|L| = 1` are the real positive roots
//! of `|N|^2 - |D|^2 = E_n^2 + y O_n^2 - E_d^2 - y O_d^2` in `y = w^2`, and the phase crossovers
//! `Im L = 0` those of `O_n E_d - E_n O_d` (the imaginary part of `N conj(D)` over `w`). Each
//! root is found at every scale ([`crate::poly::Poly::roots`]), polished on the real axis, and
//! `L` is then evaluated there. The modulus margin is `1 / ||1/(1 + L)||_inf` by the exact
//! [`crate::peak_gain`].

use crate::error::{Error, Result};
use crate::norm::{
    candidate_points, continuous_image, even_odd, mag2_poly, peak_gain, to_physical,
};
use crate::poly::{freq_scale, Poly};
use crate::tf::TransferFunction;

/// Stability margins of a loop gain, each with the angular frequency (rad/s) where it occurs;
/// `f64::INFINITY` (frequency NaN) when there is no crossover of that kind.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Margins {
    /// Gain margin `1 / |L|` at the phase crossover (`L` real negative) where it is smallest.
    pub gain: f64,
    /// Frequency of the gain margin.
    pub gain_omega: f64,
    /// Phase margin in degrees, `180 + arg L` at the gain crossover (`|L| = 1`) where it is
    /// smallest, in `(-180, 180]`.
    pub phase: f64,
    /// Frequency of the phase margin.
    pub phase_omega: f64,
    /// Delay margin in seconds: the smallest `PM / w` over the gain crossovers (0 when a phase
    /// margin is not positive).
    pub delay: f64,
    /// Frequency of the delay margin.
    pub delay_omega: f64,
    /// Modulus margin `min |1 + L| = 1 / ||1/(1 + L)||_inf`.
    pub modulus: f64,
    /// Frequency of the modulus margin.
    pub modulus_omega: f64,
}

impl Margins {
    /// No crossover of any kind yet: every margin infinite, every frequency NaN.
    pub fn none() -> Self {
        Self {
            gain: f64::INFINITY,
            gain_omega: f64::NAN,
            phase: f64::INFINITY,
            phase_omega: f64::NAN,
            delay: f64::INFINITY,
            delay_omega: f64::NAN,
            modulus: f64::INFINITY,
            modulus_omega: f64::NAN,
        }
    }
}

/// Positive frequencies (of the scaled image) where the polynomial in `y = w^2` vanishes.
fn crossings(p: &Poly) -> Result<Vec<f64>> {
    if p.is_zero() || p.degree() == 0 {
        return Ok(Vec::new());
    }
    Ok(candidate_points(p)?.into_iter().map(f64::sqrt).collect())
}

/// The margins of the loop gain `l` (continuous or discrete, proper).
pub fn margins(l: &TransferFunction) -> Result<Margins> {
    if l.is_zero() {
        return Err(Error::InvalidValue(
            "margins of the zero loop gain are all infinite; give the loop gain L".into(),
        ));
    }
    if !l.is_proper() {
        return Err(Error::Improper(format!(
            "the loop gain must be proper for margins (numerator degree {} > denominator degree {})",
            l.num().degree(),
            l.den().degree()
        )));
    }
    let (n, d) = continuous_image(l)?;
    let w0 = freq_scale(&d);
    let (n, d) = (n.scale_var(w0)?, d.scale_var(w0)?);
    let (en, on) = even_odd(&n)?;
    let (ed, od) = even_odd(&d)?;
    let mag = mag2_poly(&n)?.try_sub(&mag2_poly(&d)?)?;
    let imag = on.try_mul(&ed)?.try_sub(&en.try_mul(&od)?)?;
    let at = |wn: f64| -> Result<(f64, num_complex::Complex64)> {
        let w = to_physical(l, wn * w0);
        Ok((w, l.frequency_response(&[w])?[0]))
    };
    let mut out = Margins::none();
    for wn in crossings(&imag)? {
        let (w, v) = at(wn)?;
        if v.re < 0.0 && v.norm().is_finite() {
            let gm = 1.0 / v.norm();
            if gm < out.gain {
                (out.gain, out.gain_omega) = (gm, w);
            }
        }
    }
    for wn in crossings(&mag)? {
        let (w, v) = at(wn)?;
        if !(w.is_finite() && w > 0.0) {
            continue;
        }
        let pm = {
            let p = 180.0 + v.arg().to_degrees();
            if p > 180.0 {
                p - 360.0
            } else {
                p
            }
        };
        if pm < out.phase {
            (out.phase, out.phase_omega) = (pm, w);
        }
        let dm = if pm > 0.0 { pm.to_radians() / w } else { 0.0 };
        if dm < out.delay {
            (out.delay, out.delay_omega) = (dm, w);
        }
    }
    // 1/(1 + L): the same variable as L, by its own algebra
    let s_in = TransferFunction::gain(1.0, l.dt())?.feedback(l, -1.0)?;
    match peak_gain(&s_in) {
        Ok(p) => (out.modulus, out.modulus_omega) = (1.0 / p.gain, p.omega),
        // a pole of 1/(1 + L) on the axis: 1 + L = 0 there, no margin at all
        Err(Error::Unstable(_)) => (out.modulus, out.modulus_omega) = (0.0, f64::NAN),
        Err(e) => return Err(e),
    }
    Ok(out)
}

/// Whether the DOB loop with Q designed at `cutoff` (the other choices in `spec`) is stable
/// with an extra delay `delay` (seconds, exact `e^(-s T)`) at the plant input: internally
/// stable without it (its characteristic polynomial) and with a delay margin above `delay`.
fn stable_with_delay(
    plant: &TransferFunction,
    spec: &crate::qfilter::QSpec,
    controller: Option<&TransferFunction>,
    cutoff: f64,
    delay: f64,
) -> Result<bool> {
    let mut spec = spec.clone();
    spec.cutoff = Some(cutoff);
    let q = crate::qfilter::design_q(plant, &spec)?;
    let l = crate::def::loop_tfs(plant, crate::def::Dob::Def(&q), controller)?;
    if !crate::def::is_internally_stable(&l)? {
        return Ok(false);
    }
    Ok(margins(&l.l_in)?.delay > delay)
}

/// The largest cutoff (rad/s) of Q, designed by `spec` on the nominal `plant`, for which the
/// DOB loop stays stable with an extra plant-input delay `delay` (seconds, the exact
/// `e^(-s T)`, no Pade): the first stability boundary above `lo`, found from a log grid of
/// 16 points per decade up to `hi` and bisected to `rtol` relative. `None` when the loop is
/// not stable at `lo`; `hi` when it is stable on the whole grid.
pub fn max_cutoff_for_delay(
    plant: &TransferFunction,
    spec: &crate::qfilter::QSpec,
    controller: Option<&TransferFunction>,
    delay: f64,
    (lo, hi): (f64, f64),
    rtol: f64,
) -> Result<Option<f64>> {
    if !(delay.is_finite() && delay >= 0.0) {
        return Err(Error::InvalidValue(format!(
            "delay must be finite and >= 0 seconds, got {delay}"
        )));
    }
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
        return Err(Error::InvalidValue(format!(
            "the cutoff range must satisfy 0 < low < high (finite), got ({lo}, {hi})"
        )));
    }
    if !(rtol.is_finite() && rtol > 0.0 && rtol < 1.0) {
        return Err(Error::InvalidValue(format!(
            "rtol must be in (0, 1), got {rtol}"
        )));
    }
    let ok = |w: f64| stable_with_delay(plant, spec, controller, w, delay);
    if !ok(lo)? {
        return Ok(None);
    }
    let points = ((hi / lo).log10() * 16.0).ceil().max(1.0) as usize;
    let ratio = (hi / lo).powf(1.0 / points as f64);
    let (mut a, mut b) = (lo, lo);
    let mut found = false;
    for _ in 0..points {
        b = (a * ratio).min(hi);
        if !ok(b)? {
            found = true;
            break;
        }
        a = b;
    }
    if !found {
        return Ok(Some(hi));
    }
    while b / a > 1.0 + rtol {
        let mid = (a * b).sqrt();
        if ok(mid)? {
            a = mid;
        } else {
            b = mid;
        }
    }
    Ok(Some(a))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::tf;

    #[test]
    fn integrator_loop_closed_forms() {
        // L = 1/(tau s): crossover at 1/tau, PM = 90 deg, delay margin pi tau / 2, no phase
        // crossover, modulus margin 1 (|1 + L| -> 1 as w -> inf)
        for tau in [1e-5, 1e-2, 1.0, 1e2] {
            let m = margins(&tf(&[1.0], &[0.0, tau])).unwrap();
            assert!((m.phase - 90.0).abs() <= 1e-9, "{m:?}");
            assert!((m.phase_omega * tau - 1.0).abs() <= 1e-12);
            let want = std::f64::consts::PI * tau / 2.0;
            assert!((m.delay - want).abs() <= 1e-12 * want, "{m:?}");
            assert!(m.gain.is_infinite());
            assert!((m.modulus - 1.0).abs() <= 1e-12);
        }
    }

    #[test]
    fn third_order_gain_margin() {
        // L = k / (s + 1)^3: phase crossover at sqrt 3, |L| = k / 8 there, GM = 8 / k
        let k = 2.0;
        let m = margins(&tf(&[k], &[1.0, 3.0, 3.0, 1.0])).unwrap();
        assert!((m.gain - 8.0 / k).abs() <= 1e-12 * 4.0, "{m:?}");
        assert!((m.gain_omega - 3f64.sqrt()).abs() <= 1e-12);
        // |L| = 1: (1 + w^2)^3 = k^2
        let wc = (k.powf(2.0 / 3.0) - 1.0).sqrt();
        assert!((m.phase_omega - wc).abs() <= 1e-12, "{m:?}");
        let pm = 180.0 - 3.0 * wc.atan().to_degrees();
        assert!((m.phase - pm).abs() <= 1e-9);
    }

    #[test]
    fn the_integrator_dob_limit_is_pi_over_2t() {
        // P = P_n = 1/(s + 1), Q = 1/(s/w + 1): L = Q / (1 - Q) = w / s, delay margin
        // pi / (2 w), so w < pi / (2 T); Delta = (s + 1)(s/w + 1) is stable for every w
        let p = tf(&[1.0], &[1.0, 1.0]);
        let spec = crate::qfilter::QSpec::default();
        for t in [1e-4, 1e-2] {
            let w = max_cutoff_for_delay(&p, &spec, None, t, (1.0, 1e6), 1e-9)
                .unwrap()
                .unwrap();
            let want = std::f64::consts::PI / (2.0 * t);
            assert!((w / want - 1.0).abs() <= 2e-9, "T={t}: {w} vs {want}");
        }
        let e = max_cutoff_for_delay(&p, &spec, None, -1.0, (1.0, 1e6), 1e-6);
        assert!(matches!(e, Err(Error::InvalidValue(_))));
        let e = max_cutoff_for_delay(&p, &spec, None, 1.0, (1e3, 1.0), 1e-6);
        assert!(matches!(e, Err(Error::InvalidValue(_))));
    }

    #[test]
    fn refusals() {
        assert!(matches!(
            margins(&tf(&[0.0], &[1.0])),
            Err(Error::InvalidValue(_))
        ));
        assert!(matches!(
            margins(&tf(&[0.0, 1.0], &[1.0])),
            Err(Error::Improper(_))
        ));
    }
}
