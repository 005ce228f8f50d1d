//! Stability margins of a loop gain `L`: gain, phase, delay and modulus margins, with the
//! frequencies where they occur, from the exact crossing polynomials (no grid).
//!
//! With `p(jw) = E(w^2) + j w O(w^2)` for the numerator `N` and denominator `D` of `L` (of its
//! bilinear image in discrete time), the gain crossovers `|L| = 1` are the real positive roots
//! of `|N|^2 - |D|^2 = E_n^2 + y O_n^2 - E_d^2 - y O_d^2` in `y = w^2`, and the phase crossovers
//! `Im L = 0` those of `O_n E_d - E_n O_d` (the imaginary part of `N conj(D)` over `w`). Each
//! root is found at every scale ([`crate::poly::Poly::roots`]), polished on the real axis, and
//! `L` is then evaluated there. The modulus margin is `1 / ||1/(1 + L)||_inf` by the exact
//! [`crate::norm::peak_gain`].

use crate::error::{Error, Result};
use crate::norm::{continuous_image, peak_gain, polish_real, to_physical};
use crate::poly::maps::{even_odd, mag2_poly};
use crate::poly::{freq_scale, Poly};
use crate::tf::{ImagAxis, TransferFunction};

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

/// Real positive roots of `f` on the image frequency axis, located by sign changes of `f`
/// itself, never by a root finder's verdict on which roots are real.
///
/// The crossing polynomial's roots (in `y = w^2`, every one with `Re y > 0`, whatever its
/// imaginary part) only say where to look: each becomes a mark, with the geometric midpoints
/// between neighbours and a log grid of 4 points per decade over their span (and six decades
/// either side of the image's unit scale). Between consecutive marks where the evaluated `f`
/// changes sign a root is bisected to rounding; a mark where `|f| <= 1e-10` is a tangency (a
/// double root) and counts too. A complex pair near the axis is therefore never a crossover,
/// and a real root the root finder returned off the axis is still found.
fn sign_roots(p: &Poly, f: &dyn Fn(f64) -> f64) -> Result<Vec<f64>> {
    if p.is_zero() || p.degree() == 0 {
        return Ok(Vec::new());
    }
    let mut cands: Vec<f64> = p
        .roots()?
        .into_iter()
        .filter(|r| r.re > 0.0)
        .map(|r| {
            let y = if r.im.abs() <= 0.1 * r.norm() {
                polish_real(p, r.re)
            } else {
                r.norm()
            };
            y.sqrt()
        })
        .filter(|c| c.is_finite() && *c > 0.0)
        .collect();
    cands.sort_by(f64::total_cmp);
    let lo = cands.first().map_or(1e-6, |c| (c / 10.0).min(1e-6));
    let hi = cands.last().map_or(1e6, |c| (c * 10.0).max(1e6));
    let mut marks = cands.clone();
    marks.extend(cands.windows(2).map(|w| (w[0] * w[1]).sqrt()));
    let decades = (hi / lo).log10();
    let points = (decades * 4.0).ceil() as usize;
    marks.extend((0..=points).map(|i| lo * 10f64.powf(decades * i as f64 / points as f64)));
    marks.sort_by(f64::total_cmp);
    marks.dedup();
    let values: Vec<f64> = marks.iter().map(|&w| f(w)).collect();
    let mut roots = Vec::new();
    for i in 0..marks.len().saturating_sub(1) {
        let (fa, fb) = (values[i], values[i + 1]);
        if fa.is_finite() && fb.is_finite() && fa * fb < 0.0 {
            roots.push(bisect_log(f, (marks[i], fa), marks[i + 1]));
        } else if fa == 0.0 {
            roots.push(marks[i]);
        }
    }
    for (&c, w) in cands.iter().zip(cands.iter().map(|&c| f(c))) {
        let known = roots.iter().any(|r| (r / c - 1.0).abs() <= 1e-6);
        if w.abs() <= 1e-10 && !known {
            roots.push(c);
        }
    }
    roots.sort_by(f64::total_cmp);
    Ok(roots)
}

/// Bisection in `ln w` of a sign change of `f` between `a` (where `f = fa`) and `b`, to
/// adjacent doubles (at most 2100 halvings: the exponent range).
fn bisect_log(f: &dyn Fn(f64) -> f64, (mut a, mut fa): (f64, f64), mut b: f64) -> f64 {
    for _ in 0..2100 {
        let mid = (a * b).sqrt();
        if !(mid > a && mid < b) {
            break;
        }
        let fm = f(mid);
        if fm == 0.0 || !fm.is_finite() {
            return mid;
        }
        if (fm < 0.0) == (fa < 0.0) {
            (a, fa) = (mid, fm);
        } else {
            b = mid;
        }
    }
    (a * b).sqrt()
}

/// The margins of the loop gain `l` (continuous or discrete, proper).
///
/// Gain crossovers are the sign changes of `|L| - 1`, phase crossovers those of
/// `Im L / |L|` where `Re L < 0` (a sign change through a pole or zero of `L` on the axis is
/// not one), both evaluated on the exact image of `L` (see `sign_roots`); a discrete loop's
/// `L(-1)` and every loop's `L(0)`, when real negative and finite, are phase crossovers too
/// (python-control's convention), at `pi / Ts` and 0.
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
    let image = ImagAxis::new(&n, &d);
    let at = |wn: f64| -> Result<(f64, num_complex::Complex64)> {
        let w = to_physical(l, wn * w0);
        Ok((w, l.frequency_response(&[w])?[0]))
    };
    let mut out = Margins::none();
    let mut phase_crossing = |w: f64, v: num_complex::Complex64| {
        let r = v.norm();
        if v.re < 0.0 && r.is_finite() && r > 0.0 && v.im.abs() <= 1e-6 * r && 1.0 / r < out.gain {
            (out.gain, out.gain_omega) = (1.0 / r, w);
        }
    };
    for wn in sign_roots(&imag, &|wn| {
        let v = image.eval(wn);
        v.im / v.norm()
    })? {
        let (w, v) = at(wn)?;
        phase_crossing(w, v);
    }
    let dc = l.dcgain();
    if dc.is_finite() {
        phase_crossing(0.0, num_complex::Complex64::new(dc, 0.0));
    }
    if let Some(dt) = l.dt() {
        let w = std::f64::consts::PI / dt;
        phase_crossing(w, l.frequency_response(&[w])?[0]);
    }
    for wn in sign_roots(&mag, &|wn| image.eval(wn).norm() - 1.0)? {
        let (w, v) = at(wn)?;
        if !(w.is_finite() && w > 0.0 && v.norm().is_finite()) {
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
    // an uncancelled L (dob_loop's, with P_n^-1's factors) leaves 1/(1 + L) a pole-zero
    // pair on the axis: removable, so it is cancelled before the peak, not read as 1 + L = 0
    let peak = match peak_gain(&s_in) {
        Err(Error::Unstable(_)) => peak_gain(&s_in.minreal(None)?),
        other => other,
    };
    match peak {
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
    use crate::poly::Poly;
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

    /// Trust round 3: a complex root pair of the crossing polynomial near the axis (here at
    /// 178.7 rad/s, where |L| = 14.1) was taken for a crossover (PM -144.6 deg). The one true
    /// crossover is at 3.0115e6 rad/s, PM 90.147 deg (python-control and mpmath agree).
    #[test]
    fn a_complex_pair_is_not_a_crossover() {
        let l = tf(
            &[
                1.56553e17, 2.92226e16, 5.32056e14, 1.11215e12, 1.63371e10, 3.01148e6,
            ],
            &[0.0, 0.0, 2.40569e12, 4.98958e9, 4.23438e7, 13167.1, 1.0],
        );
        let m = margins(&l).unwrap();
        assert!((m.phase - 90.147_300_8).abs() <= 1e-6, "{m:?}");
        assert!(
            (m.phase_omega / 3.011_470_039e6 - 1.0).abs() <= 1e-9,
            "{m:?}"
        );
        let at = l.frequency_response(&[m.phase_omega]).unwrap()[0];
        assert!((at.norm() - 1.0).abs() <= 1e-12, "{at}");
        assert!(m.gain.is_infinite());
        // L = 72.5 (s^3 + ...) / (s^2 (s^3 + ...)): L stays off the negative real axis (Im L < 0
        // where Re L < 0), so no phase crossover, though the crossing polynomial has a near-real
        // pair at 38.9 rad/s
        let l = tf(
            &[207102.7816, 132579.0738, 404.3580339, 72.46666547],
            &[0.0, 0.0, 28096.46128, 2147.898733, 25.18646314, 1.0],
        );
        assert!(margins(&l).unwrap().gain.is_infinite());
    }

    /// A discrete loop's phase crossover at z = -1 (pi / Ts): GM = 1 / |L(-1)|.
    #[test]
    fn the_nyquist_frequency_is_a_phase_crossover() {
        // L = 0.5 / (z + 0.5): L(-1) = -1, GM 1 at pi / Ts; L(1) = 1/3 > 0
        let ts = 0.1;
        let l = TransferFunction::new(
            Poly::constant(0.5),
            Poly::new(vec![0.5, 1.0]).unwrap(),
            Some(ts),
        )
        .unwrap();
        let m = margins(&l).unwrap();
        assert!((m.gain - 1.0).abs() <= 1e-14, "{m:?}");
        assert!(
            (m.gain_omega - std::f64::consts::PI / ts).abs() <= 1e-12,
            "{m:?}"
        );
        // and DC: L = -0.5 / (s + 1) is real negative at w = 0, GM 2 there
        let m = margins(&tf(&[-0.5], &[1.0, 1.0])).unwrap();
        assert_eq!((m.gain, m.gain_omega), (2.0, 0.0), "{m:?}");
    }

    /// The uncancelled loop gain `s / (0.1 s^2)` of `P = 1/s` with `Q = 1/(0.1 s + 1)`: its
    /// `1/(1 + L) = 1 - Q` has a removable pole-zero pair at 0, and the modulus margin is 1.
    #[test]
    fn an_uncancelled_loop_gain_keeps_its_modulus_margin() {
        let m = margins(&tf(&[0.0, 1.0], &[0.0, 0.0, 0.1])).unwrap();
        assert!((m.modulus - 1.0).abs() <= 1e-12, "{m:?}");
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
