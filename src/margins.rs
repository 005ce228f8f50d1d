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
use crate::norm::{candidate_points, continuous_image, peak_gain, to_physical};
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

/// `(E, O)` with `p(jw) = E(w^2) + j w O(w^2)`.
fn even_odd(p: &Poly) -> Result<(Poly, Poly)> {
    let c = p.coeffs();
    let part = |start: usize| -> Result<Poly> {
        let v: Vec<f64> = c
            .iter()
            .skip(start)
            .step_by(2)
            .enumerate()
            .map(|(k, &a)| if k % 2 == 1 { -a } else { a })
            .collect();
        if v.is_empty() {
            Ok(Poly::zero())
        } else {
            Poly::new(v)
        }
    };
    Ok((part(0)?, part(1)?))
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
    let y = Poly::monomial(1);
    let mag = en
        .try_mul(&en)?
        .try_add(&y.try_mul(&on.try_mul(&on)?)?)?
        .try_sub(&ed.try_mul(&ed)?.try_add(&y.try_mul(&od.try_mul(&od)?)?)?)?;
    let imag = on.try_mul(&ed)?.try_sub(&en.try_mul(&od)?)?;
    let at = |wn: f64| -> Result<(f64, num_complex::Complex64)> {
        let w = to_physical(l, wn * w0);
        Ok((w, l.frequency_response(&[w])?[0]))
    };
    let mut out = Margins {
        gain: f64::INFINITY,
        gain_omega: f64::NAN,
        phase: f64::INFINITY,
        phase_omega: f64::NAN,
        delay: f64::INFINITY,
        delay_omega: f64::NAN,
        modulus: f64::INFINITY,
        modulus_omega: f64::NAN,
    };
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
