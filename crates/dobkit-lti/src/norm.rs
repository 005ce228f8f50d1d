//! Exact peak gain `sup_w |G(jw)|` of SISO transfer functions.
//!
//! A grid misses lightly damped peaks and python-control's `linfnorm` is wrong for small `tau`
//! (docs/numerics.md). Here the supremum is taken over a finite candidate set that provably
//! contains it: with `x = w^2`, `|G(jw)|^2 = A(x)/B(x)` for real polynomials `A = |N(jw)|^2`,
//! `B = |D(jw)|^2`, and an interior maximum is a real positive root of `A' B - A B'`. The
//! candidates are those roots (taken generously: any root near the positive real axis, found
//! at every scale by [`Poly::roots`]' Newton-polygon split), `x = 0` and `x -> inf`; `|G|` is
//! then *evaluated* at each with the overflow-free frequency response, so a spurious candidate
//! can only lower nothing, and the answer is a value of `|G|`. A verification grid over the
//! span of the pole and zero scales refines from any evaluated point above the answer.
//! Everything runs in frequency-normalised coordinates (`s = w0 s'`).
//!
//! Discrete systems are mapped to continuous time by the bilinear substitution
//! `z = (1 + s')/(1 - s')`, which maps the unit circle onto the imaginary axis
//! (`theta = 2 atan(w')`); the image's coefficients are exact sums rounded once, so `(z + 1)^k`
//! factors give exact zeros and poles clustered at `z = 1` keep their small image coefficients.

use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::poly::maps::{bilinear, bilinear_delta, mag2_poly};
use crate::poly::{freq_scale, Poly};
use crate::tf::{ImagAxis, TransferFunction, Var};

/// Result of a peak-gain computation: the supremum and where it is attained, in rad/s
/// (`f64::INFINITY` when approached as `w -> inf`, `0` at DC).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Peak {
    /// `sup_w |G(jw)|`.
    pub gain: f64,
    /// Angular frequency of the supremum, rad/s.
    pub omega: f64,
}

/// The continuous-time equivalent used for the peak: itself, or its bilinear image.
pub fn continuous_image(g: &TransferFunction) -> Result<(Poly, Poly)> {
    let n = g.num().degree().max(g.den().degree());
    match (g.var(), g.dt()) {
        (Var::Delta, Some(dt)) => Ok((
            bilinear_delta(g.num(), n, dt)?,
            bilinear_delta(g.den(), n, dt)?,
        )),
        (_, None) => Ok((g.num().clone(), g.den().clone())),
        _ => Ok((bilinear(g.num(), n)?, bilinear(g.den(), n)?)),
    }
}

/// `sup_{w >= 0} |G(jw)|` (continuous) or `sup_theta |G(e^{j theta})|` (discrete), exactly to
/// rounding, whatever the coefficients' scale.
///
/// The supremum is the largest of `|G|` at DC, in the limit `w -> inf` (`z = -1`) and at the real
/// positive roots of the stationary polynomial of `|G(jw)|^2` (roots at every scale: see
/// [`Poly::roots`]); each candidate is refined locally and every value returned is an evaluated
/// `|G|`. A verification grid over the span of the poles' and zeros' scales then checks that no
/// evaluated point exceeds the answer (and refines from it if one did).
///
/// Errors: `Unstable` when a pole lies on the imaginary axis / unit circle (the supremum is
/// infinite), `Numerical` when a pole is so close to it that double precision cannot tell the
/// peak (relative distance below ~1e-14), `Improper` for improper continuous systems.
pub fn peak_gain(g: &TransferFunction) -> Result<Peak> {
    peak_gain_from(g, 0.0)
}

/// `sup_{w >= from} |G(jw)|` (continuous) or `sup_{from <= theta/dt <= pi/dt}` (discrete): the
/// [`peak_gain`] of the band above `from` rad/s, from the same candidate set restricted to the
/// band with `from` itself as its lower end. Where the supremum is at `from`, `omega = from`.
///
/// Errors: those of [`peak_gain`]; `InvalidValue` when `from` is negative, not finite, or (for
/// a discrete system) at or above the Nyquist frequency `pi/dt`.
pub fn peak_gain_from(g: &TransferFunction, from: f64) -> Result<Peak> {
    let nyquist = g.dt().map_or(f64::INFINITY, |dt| std::f64::consts::PI / dt);
    if !(from.is_finite() && from >= 0.0 && from < nyquist) {
        return Err(Error::InvalidValue(format!(
            "the band's lower end must be finite, >= 0 and below the Nyquist frequency \
             {nyquist:e} rad/s, got {from}"
        )));
    }
    if g.is_zero() {
        return Ok(Peak {
            gain: 0.0,
            omega: 0.0,
        });
    }
    if !g.is_proper() {
        return Err(Error::Improper(format!(
            "the peak gain of an improper system is infinite (numerator degree {} > denominator degree {})",
            g.num().degree(),
            g.den().degree()
        )));
    }
    let (num, den) = continuous_image(g)?;
    if den.valuation() > 0 {
        return Err(axis_pole(g, 0.0));
    }
    if num.degree() > den.degree() {
        // Only a discrete image gets here: its denominator lost degree, a pole at z = -1.
        return Err(axis_pole(g, to_physical(g, f64::INFINITY)));
    }
    // Frequency normalisation: s = w0 s', so the work is on coefficients of order one.
    let w0 = freq_scale(&den);
    let n = num.scale_var(w0)?;
    let d = den.scale_var(w0)?;
    let a = mag2_poly(&n)?;
    let b = mag2_poly(&d)?;
    let stationary = stationary_poly(&a, &b)?;
    // One evaluator for every candidate, refinement step and grid point.
    let axis = ImagAxis::new(&n, &d);
    let mag = |wn: f64| -> f64 { axis.eval(wn).norm() };
    // The band's lower end in the scaled image's frequency (the bilinear map is monotone).
    let lo = match g.dt() {
        None => from / w0,
        Some(dt) => (0.5 * from * dt).tan() / w0,
    };

    // Candidates: the band's lower end (DC), infinity, real positive stationary points in it.
    let mut best = Peak {
        gain: mag(lo),
        omega: lo,
    };
    let at_inf = if n.degree() == d.degree() {
        (n.leading() / d.leading()).abs()
    } else {
        0.0
    };
    if !stationary.is_zero() && stationary.degree() > 0 {
        for x in candidate_points(&stationary)? {
            let wn = x.sqrt();
            check_axis_distance(g, &d, wn, w0)?;
            if wn < lo {
                continue;
            }
            let (gain, w) = refine(&n, &d, wn, &mag);
            if gain > best.gain && w >= lo {
                best = Peak { gain, omega: w };
            }
        }
    }
    if at_inf > best.gain {
        best = Peak {
            gain: at_inf,
            omega: f64::INFINITY,
        };
    }
    verify_on_grid(&n, &d, &mag, lo, &mut best);
    let omega = if best.omega == lo {
        from
    } else if best.omega.is_finite() {
        to_physical(g, best.omega * w0)
    } else {
        to_physical(g, f64::INFINITY)
    };
    if !best.gain.is_finite() {
        return Err(axis_pole(g, omega));
    }
    Ok(Peak {
        gain: best.gain,
        omega,
    })
}

/// At a stationary point `wn` of the scaled image: a pole exactly on the axis (`D(j wn) = 0`)
/// is `Unstable`; one whose distance is at rounding level relative to the terms of `D(j wn)`
/// makes `|G|` there a matter of rounding, which is a `Numerical` error, never a false claim
/// either way. Lightly damped modes (zeta down to ~1e-13) pass.
fn check_axis_distance(g: &TransferFunction, d: &Poly, wn: f64, w0: f64) -> Result<()> {
    let value = d.eval_complex(Complex64::new(0.0, wn)).norm();
    let terms = abs_eval(d, wn);
    if !(value.is_finite() && terms.is_finite()) {
        // The evaluation overflowed far out on the axis: no pole is within rounding there
        // that the evaluation could tell; the candidate is judged by its (scaled) |G|.
        return Ok(());
    }
    if value == 0.0 {
        return Err(axis_pole(g, to_physical(g, wn * w0)));
    }
    if value <= 64.0 * f64::EPSILON * terms {
        let place = if g.is_discrete() {
            "the unit circle"
        } else {
            "the imaginary axis"
        };
        return Err(Error::Numerical(format!(
            "peak gain: a pole lies within rounding of {place} near omega = {:e} rad/s \
             (|D| / sum |d_k w^k| = {:.1e}); the peak is not determined in double precision",
            to_physical(g, wn * w0),
            value / terms
        )));
    }
    Ok(())
}

/// Evaluates `|G|` on a log grid spanning the scales of all poles and zeros (two decades
/// beyond each side, 16 points per decade) and, should a point exceed the candidate answer,
/// refines the peak from there by golden-section search on `ln w`. With a complete
/// candidate set this changes nothing; it makes the answer at least every evaluated value.
fn verify_on_grid(n: &Poly, d: &Poly, mag: &dyn Fn(f64) -> f64, from: f64, best: &mut Peak) {
    let spans: Vec<(f64, f64)> = [n, d].iter().filter_map(|p| root_scale_span(p)).collect();
    let (lo, hi) = spans
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &(a, b)| {
            (l.min(a), h.max(b))
        });
    let (lo, hi) = if lo.is_finite() && hi.is_finite() {
        (lo.max(1e-300) / 100.0, hi.min(1e300) * 100.0)
    } else {
        (1e-2, 1e2)
    };
    let (lo, hi) = (lo.max(from), hi.max(from * 100.0));
    let (llo, lhi) = (lo.ln(), hi.ln());
    let points = (((lhi - llo) / std::f64::consts::LN_10 * 16.0).ceil() as usize).clamp(32, 1600);
    let step = (lhi - llo) / (points - 1) as f64;
    let tol = best.gain * (1.0 + 16.0 * f64::EPSILON);
    let grid = |k: usize| llo + step * k as f64;
    let above: Vec<usize> = (0..points).filter(|&k| mag(grid(k).exp()) > tol).collect();
    for k in above {
        let a0 = if from > 0.0 && k == 0 {
            llo
        } else {
            llo + step * (k as f64 - 1.0)
        };
        let (mut a, mut b) = (a0, llo + step * (k as f64 + 1.0));
        let phi = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..80 {
            let (c1, c2) = (b - phi * (b - a), a + phi * (b - a));
            if mag(c1.exp()) >= mag(c2.exp()) {
                b = c2;
            } else {
                a = c1;
            }
        }
        for w in [(0.5 * (a + b)).exp(), (llo + step * k as f64).exp()] {
            let v = mag(w);
            if v > best.gain {
                *best = Peak { gain: v, omega: w };
            }
        }
    }
}

/// The smallest and largest root magnitudes of `p` estimated from its Newton polygon (the
/// tropical roots), ignoring roots at zero; `None` for a constant.
fn root_scale_span(p: &Poly) -> Option<(f64, f64)> {
    let p = p.shift_down(p.valuation()).ok()?;
    let c = p.coeffs();
    let (deg, lead, c0) = (p.degree(), p.leading().abs(), c[0].abs());
    if deg == 0 {
        return None;
    }
    // Slopes of the first and last hull edges bound the root magnitudes (Fujiwara-type bounds
    // in the tropical sense): the largest is max_k (|c_k| / |c_n|)^(1/(n-k)), the smallest
    // min_k (|c_0| / |c_k|)^(1/k).
    let mut big: f64 = 0.0;
    let mut small = f64::INFINITY;
    for (k, &v) in c.iter().enumerate() {
        if v == 0.0 {
            continue;
        }
        if k < deg {
            big = big.max(((v.abs().ln() - lead.ln()) / (deg - k) as f64).exp());
        }
        if k > 0 {
            small = small.min(((c0.ln() - v.abs().ln()) / k as f64).exp());
        }
    }
    Some((small, big))
}

/// `A' B - A B' = sum_{i,j} (i - j) a_i b_j x^(i+j-1)`, with the `i = j` terms left out: they
/// cancel exactly, and computing them would leave rounding where the polynomial has an exact
/// zero (for `1 - Q` over a Butterworth denominator all non-constant terms cancel).
fn stationary_poly(a: &Poly, b: &Poly) -> Result<Poly> {
    let (ac, bc) = (a.coeffs(), b.coeffs());
    let n = (ac.len() + bc.len()).saturating_sub(2).max(1);
    let mut out = vec![0.0; n];
    for (i, &ai) in ac.iter().enumerate() {
        for (j, &bj) in bc.iter().enumerate() {
            if i != j && i + j >= 1 {
                out[i + j - 1] += (i as f64 - j as f64) * ai * bj;
            }
        }
    }
    if out.iter().any(|v| !v.is_finite()) {
        return Err(Error::Numerical(
            "peak gain: the stationary polynomial overflowed".into(),
        ));
    }
    Poly::new(out)
}

/// `sum |c_k| x^k`: the scale against which a polynomial value counts as zero.
fn abs_eval(p: &Poly, x: f64) -> f64 {
    p.coeffs()
        .iter()
        .rev()
        .fold(0.0, |acc, c| acc * x.abs() + c.abs())
}

/// Maps a frequency of the continuous image back to the system's own axis.
pub fn to_physical(g: &TransferFunction, w: f64) -> f64 {
    match g.dt() {
        None => w,
        Some(dt) if w.is_infinite() => std::f64::consts::PI / dt,
        Some(dt) => 2.0 * w.atan() / dt,
    }
}

fn axis_pole(g: &TransferFunction, omega: f64) -> Error {
    let place = if g.is_discrete() {
        "on the unit circle"
    } else {
        "on the imaginary axis"
    };
    Error::Unstable(format!(
        "the system has a pole {place} at omega = {omega:e} rad/s: its peak gain is infinite"
    ))
}

/// Real positive roots of `p`, generously: every computed root with positive real part and an
/// imaginary part within `1e-6` of its magnitude, Newton-polished on the real axis. Extra
/// candidates are harmless (the gain is evaluated at each); a missed one would not be.
pub fn candidate_points(p: &Poly) -> Result<Vec<f64>> {
    let mut out = Vec::new();
    for r in p.roots()? {
        if r.re > 0.0 && r.im.abs() <= 0.1 * r.norm() {
            out.push(polish_real(p, r.re));
        }
    }
    Ok(out)
}

/// Local refinement of a stationary point of `|G(jw)|` by secant steps on
/// `h(w) = d/dw ln|G(jw)| = Re[j (N'/N - D'/D)(jw)]`, which is well conditioned even where the
/// stationary polynomial's roots are clustered (high-order binomial filters). Returns the
/// largest `|G|` seen and where; never worse than the starting point.
fn refine(n: &Poly, d: &Poly, w_start: f64, mag: &dyn Fn(f64) -> f64) -> (f64, f64) {
    let (dn, dd) = (n.deriv(), d.deriv());
    let h = |w: f64| -> f64 {
        let s = Complex64::new(0.0, w);
        let r = dn.eval_complex(s) / n.eval_complex(s) - dd.eval_complex(s) / d.eval_complex(s);
        (Complex64::new(0.0, 1.0) * r).re
    };
    let mut best = (mag(w_start), w_start);
    let (mut w0, mut w1) = (w_start, w_start * (1.0 + 1e-7));
    let (mut h0, mut h1) = (h(w0), h(w1));
    for _ in 0..12 {
        if !(h1.is_finite() && h0.is_finite()) || h1 == h0 {
            break;
        }
        let w2 = w1 - h1 * (w1 - w0) / (h1 - h0);
        if !(w2.is_finite() && w2 > 0.0) || (w2 - w1).abs() > 0.5 * w1 {
            break;
        }
        let g2 = mag(w2);
        if g2 > best.0 {
            best = (g2, w2);
        }
        if (w2 - w1).abs() <= 4.0 * f64::EPSILON * w1 {
            break;
        }
        (w0, h0, w1) = (w1, h1, w2);
        h1 = h(w1);
    }
    best
}

pub fn polish_real(p: &Poly, mut x: f64) -> f64 {
    let dp = p.deriv();
    for _ in 0..6 {
        let (v, d) = (p.eval(x), dp.eval(x));
        if d == 0.0 || v == 0.0 {
            break;
        }
        let cand = x - v / d;
        if cand.is_nan() || cand <= 0.0 || p.eval(cand).abs() >= v.abs() {
            break;
        }
        x = cand;
    }
    x
}

/// The H-infinity norm: [`peak_gain`] of a stable system; `Unstable` otherwise.
pub fn hinf_norm(g: &TransferFunction) -> Result<Peak> {
    if !g.is_stable()? {
        let poles = g.poles()?;
        let worst = poles
            .iter()
            .copied()
            .max_by(|a, b| {
                let key = |z: &Complex64| if g.is_discrete() { z.norm() } else { z.re };
                key(a).total_cmp(&key(b))
            })
            .unwrap_or_default();
        return Err(Error::Unstable(format!(
            "the H-infinity norm needs a stable system; pole at {worst}"
        )));
    }
    peak_gain(g)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::tf;

    #[test]
    fn first_order_low_pass_peaks_at_dc() {
        for &tau in &[1e-5, 1.0, 1e2] {
            let p = peak_gain(&tf(&[1.0], &[1.0, tau])).unwrap();
            assert_eq!(p.gain, 1.0);
            assert_eq!(p.omega, 0.0);
            // 1 - Q = tau s / (tau s + 1): supremum 1 approached at infinity
            let p = peak_gain(&tf(&[0.0, tau], &[1.0, tau])).unwrap();
            assert!((p.gain - 1.0).abs() <= 1e-15);
            assert!(p.omega.is_infinite());
        }
    }

    #[test]
    fn lightly_damped_resonance_closed_form() {
        // 1/(s^2 + 2 zeta wn s + wn^2): peak 1/(2 zeta sqrt(1 - zeta^2) wn^2) at wn sqrt(1 - 2 zeta^2)
        for &zeta in &[1e-6, 1e-3, 0.1, 0.5] {
            for &wn in &[1e-3, 1.0, 1e4] {
                let g = tf(&[1.0], &[wn * wn, 2.0 * zeta * wn, 1.0]);
                let p = peak_gain(&g).unwrap();
                let want = 1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt() * wn * wn);
                assert!(
                    (p.gain - want).abs() <= 1e-12 * want,
                    "zeta={zeta} wn={wn}: {} vs {want}",
                    p.gain
                );
                let wpk = wn * (1.0 - 2.0 * zeta * zeta).sqrt();
                assert!((p.omega - wpk).abs() <= 1e-6 * wn);
            }
        }
    }

    #[test]
    fn axis_poles_and_improper_are_errors() {
        assert!(matches!(
            peak_gain(&tf(&[1.0], &[0.0, 1.0])),
            Err(Error::Unstable(_))
        ));
        assert!(matches!(
            peak_gain(&tf(&[1.0], &[4.0, 0.0, 1.0])),
            Err(Error::Unstable(_))
        ));
        assert!(matches!(
            peak_gain(&tf(&[0.0, 0.0, 1.0], &[1.0, 1.0])),
            Err(Error::Improper(_))
        ));
        assert!(matches!(
            hinf_norm(&tf(&[1.0], &[-1.0, 1.0])),
            Err(Error::Unstable(_))
        ));
        // Unstable but no axis pole: the peak exists
        let p = peak_gain(&tf(&[1.0], &[-1.0, 1.0])).unwrap();
        assert_eq!(p.gain, 1.0);
    }

    #[test]
    fn rounding_level_leading_coefficients_do_not_hide_the_peak() {
        // (1e-16 s^3 + 2 s + 1)/(s^3 + 2 s^2 + 2 s + 1): the 1e-16 term matters only above
        // 1e16 rad/s; the peak of (2 s + 1)/(s^3 + 2 s^2 + 2 s + 1) is at w^2 = 0.5^(...)
        // and must be the same to rounding.
        let with = peak_gain(&tf(&[1.0, 2.0, 0.0, 1e-16], &[1.0, 2.0, 2.0, 1.0])).unwrap();
        let without = peak_gain(&tf(&[1.0, 2.0], &[1.0, 2.0, 2.0, 1.0])).unwrap();
        assert!((with.gain - without.gain).abs() <= 1e-14 * without.gain);
        assert!(with.gain > 1.68, "{}", with.gain);
        for lead in [1e-18, 1e-14, 1e-10, 1e-8] {
            let p = peak_gain(&tf(&[1.0, 2.0, lead], &[1.0, 2.0, 1.5])).unwrap();
            let q = peak_gain(&tf(&[1.0, 2.0], &[1.0, 2.0, 1.5])).unwrap();
            assert!(
                (p.gain - q.gain).abs() <= 4.0 * lead * q.gain + 1e-15,
                "{lead}"
            );
        }
    }

    #[test]
    fn bilinear_image_of_z_plus_one_powers_is_exact() {
        // (z + 1)^3 -> 8 exactly, with exact zeros above: p((1+s)/(1-s)) (1-s)^3 = 8
        let p = Poly::new(vec![1.0, 3.0, 3.0, 1.0]).unwrap();
        let img = bilinear(&p, 3).unwrap();
        assert_eq!(img.coeffs(), &[8.0]);
    }

    #[test]
    fn lightly_damped_modes_are_not_called_unstable() {
        for &zeta in &[1e-7, 1e-9, 1e-11] {
            let g = tf(&[1.0], &[1.0, 2.0 * zeta, 1.0]);
            let p = peak_gain(&g).unwrap();
            let want = 1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt());
            // |D| at the peak is 2 zeta, known to eps: relative error ~ eps / zeta
            assert!(
                (p.gain - want).abs() <= 8.0 * f64::EPSILON / zeta * want,
                "{zeta}"
            );
        }
        // exactly on the axis: unstable; within rounding of it (zeta 1e-17 .. 1e-14, a stable
        // system): a precision error, never the false claim "unstable"
        assert!(matches!(
            peak_gain(&tf(&[1.0], &[1.0, 0.0, 1.0])),
            Err(Error::Unstable(_))
        ));
        for zeta in [1e-17, 1e-16, 5e-15] {
            assert!(matches!(
                peak_gain(&tf(&[1.0], &[1.0, 2.0 * zeta, 1.0])),
                Err(Error::Numerical(_))
            ));
        }
    }

    #[test]
    fn discrete_peak_via_bilinear_map() {
        // 1/(z - a): peak 1/(1 - |a|) at theta = 0 for a > 0, at theta = pi for a < 0
        let dt = 0.01;
        for &a in &[0.5, 0.9, -0.7] {
            let g = TransferFunction::new(
                Poly::constant(1.0),
                Poly::new(vec![-a, 1.0]).unwrap(),
                Some(dt),
            )
            .unwrap();
            let p = peak_gain(&g).unwrap();
            let want = 1.0 / (1.0 - f64::abs(a));
            assert!((p.gain - want).abs() <= 1e-13 * want, "a={a}: {}", p.gain);
            let wpk = if a > 0.0 {
                0.0
            } else {
                std::f64::consts::PI / dt
            };
            assert!((p.omega - wpk).abs() <= 1e-9 / dt, "a={a}: {}", p.omega);
        }
    }
}
