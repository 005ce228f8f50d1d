//! Exact peak gain `sup_w |G(jw)|` of SISO transfer functions.
//!
//! A grid misses lightly damped peaks and python-control's `linfnorm` is wrong for small `tau`
//! (NUMERICS.md). Here the supremum is taken over a finite candidate set that provably contains
//! it: with `x = w^2`, `|G(jw)|^2 = A(x)/B(x)` for real polynomials `A = |N(jw)|^2`,
//! `B = |D(jw)|^2`, and an interior maximum is a real positive root of `A' B - A B'`. The
//! candidates are those roots (taken generously: any root near the positive real axis), `x = 0`
//! and `x -> inf`; `|G|` is then *evaluated* at each with the overflow-free frequency response,
//! so a spurious candidate can only lower nothing, and the answer is a value of `|G|`.
//! Everything runs in frequency-normalised coordinates (`s = w0 s'`).
//!
//! Discrete systems are mapped to continuous time by the exact bilinear substitution
//! `z = (1 + s')/(1 - s')`, which maps the unit circle onto the imaginary axis
//! (`theta = 2 atan(w')`), and handled the same way.

use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::poly::{freq_scale, Poly};
use crate::tf::TransferFunction;

/// Result of a peak-gain computation: the supremum and where it is attained, in rad/s
/// (`f64::INFINITY` when approached as `w -> inf`, `0` at DC).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Peak {
    /// `sup_w |G(jw)|`.
    pub gain: f64,
    /// Angular frequency of the supremum, rad/s.
    pub omega: f64,
}

/// `|p(jw)|^2` as a real polynomial in `x = w^2`: `E(-x)^2 + x O(-x)^2` with `p = E(s^2) + s O(s^2)`.
fn mag2_poly(p: &Poly) -> Result<Poly> {
    let c = p.coeffs();
    let flip = |v: Vec<f64>| -> Vec<f64> {
        v.into_iter()
            .enumerate()
            .map(|(i, a)| if i % 2 == 1 { -a } else { a })
            .collect()
    };
    let e = Poly::new(flip(c.iter().step_by(2).copied().collect()))?;
    let o = if c.len() > 1 {
        Poly::new(flip(c.iter().skip(1).step_by(2).copied().collect()))?
    } else {
        Poly::zero()
    };
    e.try_mul(&e)?.try_add(&o.try_mul(&o)?.shift_up(1))
}

/// `p((1 + s)/(1 - s)) (1 - s)^n` for `n = deg`: the bilinear image of a z-polynomial, as a
/// polynomial in `s` (exact algebra, no roots).
fn bilinear(p: &Poly, n: usize) -> Result<Poly> {
    let plus = Poly::new(vec![1.0, 1.0])?;
    let minus = Poly::new(vec![1.0, -1.0])?;
    let mut out = Poly::zero();
    for (k, &c) in p.coeffs().iter().enumerate() {
        if c == 0.0 {
            continue;
        }
        let mut term = Poly::constant(c);
        for _ in 0..k {
            term = term.try_mul(&plus)?;
        }
        for _ in k..n {
            term = term.try_mul(&minus)?;
        }
        out = out.try_add(&term)?;
    }
    Ok(out)
}

/// The continuous-time equivalent used for the peak: itself, or its bilinear image.
fn continuous_image(g: &TransferFunction) -> Result<(Poly, Poly)> {
    match g.dt() {
        None => Ok((g.num().clone(), g.den().clone())),
        Some(_) => {
            let n = g.num().degree().max(g.den().degree());
            Ok((bilinear(g.num(), n)?, bilinear(g.den(), n)?))
        }
    }
}

/// `sup_{w >= 0} |G(jw)|` (continuous) or `sup_theta |G(e^{j theta})|` (discrete), exactly to
/// rounding. Errors with `Unstable` when a pole lies on the imaginary axis / unit circle (the
/// supremum is infinite) and with `Improper` for improper continuous systems (it is infinite at
/// `w -> inf`).
pub fn peak_gain(g: &TransferFunction) -> Result<Peak> {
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
    // Frequency normalisation: s = w0 s', so the work is on coefficients of order one.
    let w0 = freq_scale(&den);
    let n = num.scale_var(w0)?;
    let d = den.scale_var(w0)?;
    let a = mag2_poly(&n)?;
    let b = mag2_poly(&d)?;
    let stationary = stationary_poly(&a, &b)?;
    let scaled = TransferFunction::new(n.clone(), d.clone(), None)?;
    let mag = |wn: f64| -> f64 {
        scaled
            .frequency_response(&[wn])
            .map_or(f64::NAN, |v| v[0].norm())
    };

    // Candidates: DC, infinity, real positive stationary points.
    let mut best = Peak {
        gain: mag(0.0),
        omega: 0.0,
    };
    let at_inf = if n.degree() == d.degree() {
        (n.leading() / d.leading()).abs()
    } else {
        0.0
    };
    if !stationary.is_zero() && stationary.degree() > 0 {
        for x in candidate_points(&stationary)? {
            let wn = x.sqrt();
            // A root of B on the positive axis is a pole on the imaginary axis.
            if b.eval(x).abs() <= 64.0 * f64::EPSILON * abs_eval(&b, x) {
                return Err(axis_pole(g, to_physical(g, wn * w0)));
            }
            let (gain, w) = refine(&n, &d, wn, &mag);
            if gain > best.gain {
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
    let omega = if best.omega.is_finite() {
        to_physical(g, best.omega * w0)
    } else {
        match g.dt() {
            None => f64::INFINITY,
            Some(dt) => std::f64::consts::PI / dt,
        }
    };
    if !best.gain.is_finite() {
        return Err(axis_pole(g, omega));
    }
    Ok(Peak {
        gain: best.gain,
        omega,
    })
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
fn to_physical(g: &TransferFunction, w: f64) -> f64 {
    match g.dt() {
        None => w,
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
fn candidate_points(p: &Poly) -> Result<Vec<f64>> {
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

fn polish_real(p: &Poly, mut x: f64) -> f64 {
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
