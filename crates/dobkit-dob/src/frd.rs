//! Measured frequency-response data (FRD) of the true plant in the DOB loop (section 2.4):
//! the loop's sensitivities on the data, Nyquist stability with a measured plant, the
//! multiplicative uncertainty against `P_n` and its robust check, and a fitted upper-bound
//! weight `W(s)`.
//!
//! With `Q P_n^-1 = A / G`, `Q = B / G` and `C = N_c / D_c`, dividing the characteristic
//! polynomial by `D_p D_c G` gives `1 - Q + P (K + C)` (`K = Q P_n^-1`), so on data
//! `S = (1 - Q) / (1 - Q + P (K + C))`, `T = 1 - S`, and the loop gain broken at the plant input
//! is `L = P M` with the model part `M = (K + C) / (1 - Q) = F_2 / F_1`
//! ([`crate::def::loop_char_factors`]). Everything but `P` is a model, evaluated exactly once.

use num_complex::Complex64;
use rayon::prelude::*;

use crate::def::{loop_char_factors, Dob};
use crate::error::{Error, Result};
use crate::poly::Poly;
use crate::tf::TransferFunction;

/// Frequency-response measurements of one plant, borrowed: `h` is row-major, measurement `m`
/// at `omega[i]` is `h[m * omega.len() + i]` (a numpy array's own memory, not copied).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrequencyData<'a> {
    omega: &'a [f64],
    h: &'a [Complex64],
}

/// A measured frequency grid: at least 2 frequencies, finite, positive, strictly increasing.
fn check_grid(omega: &[f64]) -> Result<()> {
    if omega.len() < 2 {
        return Err(Error::InvalidValue(format!(
            "frequency data need at least 2 frequencies, got {}",
            omega.len()
        )));
    }
    if let Some((i, w)) = omega
        .iter()
        .enumerate()
        .find(|(_, w)| !(w.is_finite() && **w > 0.0))
    {
        return Err(Error::InvalidValue(format!(
            "frequencies must be finite and > 0, got omega[{i}] = {w}"
        )));
    }
    if let Some(i) = (1..omega.len()).find(|&i| omega[i] <= omega[i - 1]) {
        return Err(Error::InvalidValue(format!(
            "frequencies must be strictly increasing: omega[{i}] = {} after omega[{}] = {}",
            omega[i],
            i - 1,
            omega[i - 1]
        )));
    }
    Ok(())
}

impl<'a> FrequencyData<'a> {
    /// Checks: at least 2 frequencies, finite, positive and strictly increasing; at least one
    /// measurement, every value finite; `h.len()` a multiple of `omega.len()`.
    pub fn new(omega: &'a [f64], h: &'a [Complex64]) -> Result<Self> {
        check_grid(omega)?;
        if h.is_empty() || h.len() % omega.len() != 0 {
            return Err(Error::Dimension(format!(
                "{} values are not whole measurements of {} frequencies",
                h.len(),
                omega.len()
            )));
        }
        // one branch-free (vectorised) pass says whether any value is bad; the search for
        // which one runs only then
        let finite = h
            .iter()
            .fold(true, |ok, v| ok & v.re.is_finite() & v.im.is_finite());
        if !finite {
            let k = h
                .iter()
                .position(|v| !(v.re.is_finite() && v.im.is_finite()))
                .unwrap_or(0);
            let (m, i) = (k / omega.len(), k % omega.len());
            return Err(Error::InvalidValue(format!(
                "measurement {m} has a non-finite value {} at omega[{i}] = {}",
                h[k], omega[i]
            )));
        }
        Ok(Self { omega, h })
    }
    /// The frequencies, rad/s.
    pub fn omega(&self) -> &'a [f64] {
        self.omega
    }
    /// Number of measurements.
    pub fn len(&self) -> usize {
        self.h.len() / self.omega.len()
    }
    /// Never true (there is at least one measurement).
    pub fn is_empty(&self) -> bool {
        self.h.is_empty()
    }
    /// The measurements, one slice each.
    pub fn rows(&self) -> std::slice::Chunks<'a, Complex64> {
        self.h.chunks(self.omega.len())
    }
}

/// The model part of the loop on the data grid: `Q`, `1 - Q`, `K + C` and the nominal `P_n`.
struct Model {
    q: Vec<Complex64>,
    one_minus_q: Vec<Complex64>,
    k_plus_c: Vec<Complex64>,
    /// `M = F_2 / F_1`, the loop gain per unit plant (exact polynomials).
    f1: Poly,
    f2: Poly,
}

fn model(omega: &[f64], dob: Dob<'_>, c: Option<&TransferFunction>) -> Result<Model> {
    if c.is_some_and(|c| c.is_discrete()) || matches!(dob, Dob::Def(q) if q.dt().is_some()) {
        return Err(Error::Timebase(
            "frequency data are of a continuous plant: the DOB and controller must be continuous"
                .into(),
        ));
    }
    let (g, a, b) = dob.polys()?;
    let q_tf = TransferFunction::new(b.clone(), g.clone(), None)?;
    let omq_tf = TransferFunction::new(g.try_sub(&b)?, g.clone(), None)?;
    let k_tf = TransferFunction::new(a, g, None)?;
    // four independent responses on the data grid, two at a time
    let resp = |g: &TransferFunction| g.frequency_response(omega);
    let ((q, one_minus_q), (k, cv)) = rayon::join(
        || rayon::join(|| resp(&q_tf), || resp(&omq_tf)),
        || {
            rayon::join(
                || resp(&k_tf),
                || match c {
                    Some(c) => resp(c),
                    None => Ok(vec![Complex64::new(0.0, 0.0); omega.len()]),
                },
            )
        },
    );
    let (q, one_minus_q, k, cv) = (q?, one_minus_q?, k?, cv?);
    let k_plus_c: Vec<Complex64> = k.iter().zip(&cv).map(|(a, b)| a + b).collect();
    let bad = |v: &Complex64| !(v.re.is_finite() && v.im.is_finite());
    if let Some(i) = (0..omega.len()).find(|&i| bad(&q[i]) || bad(&k_plus_c[i])) {
        return Err(Error::InvalidValue(format!(
            "the loop's model has a pole on the imaginary axis at omega = {} rad/s (a data \
             frequency): Q P_n^-1 or C is infinite there",
            omega[i]
        )));
    }
    let (f1, f2, _) = loop_char_factors(None, dob, c)?;
    Ok(Model {
        q,
        one_minus_q,
        k_plus_c,
        f1,
        f2,
    })
}

/// The model part of the loop on the data grid: `(Q, 1 - Q)`.
pub type ModelResponse = (Vec<Complex64>, Vec<Complex64>);

/// `S`, `T` and `L = P (K + C) / (1 - Q)` of the DOB loop with the measured plant, written
/// row-major into `s`, `t`, `l` (each `data.len() * omega.len()`); returns `Q` and `1 - Q`.
/// One pass per measurement, in parallel: `1 / (1 - Q + P (K + C))` once per point.
pub fn frd_loop_into(
    data: &FrequencyData<'_>,
    dob: Dob<'_>,
    c: Option<&TransferFunction>,
    s: &mut [Complex64],
    t: &mut [Complex64],
    l: &mut [Complex64],
) -> Result<ModelResponse> {
    let n = data.omega.len();
    if [s.len(), t.len(), l.len()]
        .iter()
        .any(|&k| k != data.h.len())
    {
        return Err(Error::Dimension(format!(
            "frd_loop: the output buffers must hold {} values",
            data.h.len()
        )));
    }
    let m = model(data.omega, dob, c)?;
    let inv_omq: Vec<Complex64> = m.one_minus_q.iter().map(|v| v.inv()).collect();
    s.par_chunks_mut(n)
        .zip(t.par_chunks_mut(n))
        .zip(l.par_chunks_mut(n))
        .zip(data.h.par_chunks(n))
        .for_each(|(((s, t), l), p)| {
            for i in 0..n {
                let pk = p[i] * m.k_plus_c[i];
                let inv = (m.one_minus_q[i] + pk).inv();
                s[i] = m.one_minus_q[i] * inv;
                t[i] = pk * inv;
                l[i] = pk * inv_omq[i];
            }
        });
    Ok((m.q, m.one_minus_q))
}

/// The analysis of section 2.4 on data, per measurement, in one pass over the data (nothing
/// per point is kept): the peaks of `|S|` and `|T|` on the data, the robust check
/// `max |Delta T_n|` (`Delta = P / P_n - 1`, `T_n` the nominal loop's `T`), each with its
/// frequency, and the envelope `max_k |Delta_k|` over the measurements at each frequency.
#[derive(Clone, Debug, PartialEq)]
pub struct FrdSummary {
    /// `(max |S|, omega)` per measurement.
    pub s_peak: Vec<(f64, f64)>,
    /// `(max |T|, omega)` per measurement.
    pub t_peak: Vec<(f64, f64)>,
    /// `(max |Delta T_n|, omega)` per measurement.
    pub robust: Vec<(f64, f64)>,
    /// `max_k |Delta_k(j omega_i)|`.
    pub envelope: Vec<f64>,
}

/// [`FrdSummary`] of the DOB loop with the measured plant and the nominal `nominal`.
pub fn frd_summary(
    data: &FrequencyData<'_>,
    dob: Dob<'_>,
    c: Option<&TransferFunction>,
    nominal: &TransferFunction,
) -> Result<FrdSummary> {
    let w = data.omega;
    let n = w.len();
    let m = model(w, dob, c)?;
    if nominal.is_discrete() {
        return Err(Error::Timebase(
            "the nominal plant must be continuous for frequency data".into(),
        ));
    }
    let pn = nominal_response(nominal, w)?;
    let inv_pn: Vec<Complex64> = pn.iter().map(|v| v.inv()).collect();
    // |T_n|^2 of the nominal loop, a model; squares throughout (a hypot per point would
    // cost more than the rest of the pass)
    let t_n2: Vec<f64> = (0..n)
        .map(|i| {
            let pk = pn[i] * m.k_plus_c[i];
            (pk / (m.one_minus_q[i] + pk)).norm_sqr()
        })
        .collect();
    // the models as separate real and imaginary arrays, so that the per-point pass below is
    // plain f64 arithmetic the compiler vectorises; squares throughout (no hypot), one
    // division per point
    let split =
        |v: &[Complex64]| -> (Vec<f64>, Vec<f64>) { v.iter().map(|c| (c.re, c.im)).unzip() };
    let (kr, ki) = split(&m.k_plus_c);
    let (or, oi) = split(&m.one_minus_q);
    let (pr_, pi_) = split(&inv_pn);
    let omq2: Vec<f64> = m.one_minus_q.iter().map(|v| v.norm_sqr()).collect();
    type Row = ((f64, f64), (f64, f64), (f64, f64));
    let (rows, envelope2): (Vec<Row>, Vec<f64>) = data
        .h
        .par_chunks(n)
        .fold(
            || (Vec::new(), vec![0.0f64; n]),
            |(mut rows, mut env), p| {
                // blocks of B points: the values go to stack arrays that stay in L1, the
                // block's maxima are branch-free reductions, and a position is searched only
                // in a block that beats the running maximum
                const B: usize = 64;
                let none = (0.0f64, f64::NAN);
                let (mut sp, mut tp, mut rp) = (none, none, none);
                let mut start = 0;
                while start < n {
                    let len = B.min(n - start);
                    let (mut s2, mut t2, mut r2) = ([0.0f64; B], [0.0f64; B], [0.0f64; B]);
                    let range = start..start + len;
                    let (p, kr, ki) = (&p[range.clone()], &kr[range.clone()], &ki[range.clone()]);
                    let (or, oi, omq2) =
                        (&or[range.clone()], &oi[range.clone()], &omq2[range.clone()]);
                    let (pr_, pi_) = (&pr_[range.clone()], &pi_[range.clone()]);
                    let (t_n2, envb) = (&t_n2[range.clone()], &mut env[range]);
                    for i in 0..len {
                        let (a, b) = (p[i].re, p[i].im);
                        let (pkr, pki) = (a * kr[i] - b * ki[i], a * ki[i] + b * kr[i]);
                        let (dr, di) = (or[i] + pkr, oi[i] + pki);
                        let r = 1.0 / (dr * dr + di * di);
                        s2[i] = omq2[i] * r;
                        t2[i] = (pkr * pkr + pki * pki) * r;
                        let (er, ei) = (a * pr_[i] - b * pi_[i] - 1.0, a * pi_[i] + b * pr_[i]);
                        let d2 = er * er + ei * ei;
                        r2[i] = d2 * t_n2[i];
                        envb[i] = if d2 > envb[i] { d2 } else { envb[i] };
                    }
                    for (best, vals) in [(&mut sp, &s2), (&mut tp, &t2), (&mut rp, &r2)] {
                        let vals = &vals[..len];
                        let top = vals.iter().fold(0.0f64, |a, &b| if b > a { b } else { a });
                        if top > best.0 {
                            if let Some(k) = vals.iter().position(|&x| x == top) {
                                *best = (top, w[start + k]);
                            }
                        }
                    }
                    start += len;
                }
                rows.push((sp, tp, rp));
                (rows, env)
            },
        )
        .reduce(
            || (Vec::new(), vec![0.0f64; n]),
            |(mut a, mut ea), (b, eb)| {
                a.extend(b);
                for (x, y) in ea.iter_mut().zip(eb) {
                    *x = x.max(y);
                }
                (a, ea)
            },
        );
    let root = |(v, w): (f64, f64)| (v.sqrt(), w);
    Ok(FrdSummary {
        s_peak: rows.iter().map(|r| root(r.0)).collect(),
        t_peak: rows.iter().map(|r| root(r.1)).collect(),
        robust: rows.iter().map(|r| root(r.2)).collect(),
        envelope: envelope2.into_iter().map(f64::sqrt).collect(),
    })
}

/// Stability margins of a loop gain known at samples `l` on `omega`: the crossovers located
/// between samples by interpolation (log-magnitude and phase linear in `log omega` for the
/// gain crossovers, `L` linear for the phase crossovers), the modulus margin the smallest
/// sampled `|1 + L|`. Data margins, not exact: between samples the data say nothing.
pub fn data_margins(omega: &[f64], l: &[Complex64]) -> Result<crate::margins::Margins> {
    if omega.len() != l.len() || omega.len() < 2 {
        return Err(Error::Dimension(format!(
            "data margins need the loop at every frequency (>= 2), got {} values for {}",
            l.len(),
            omega.len()
        )));
    }
    let mut out = crate::margins::Margins::none();
    for i in 0..l.len() {
        let m = (l[i] + 1.0).norm();
        if m < out.modulus {
            out.modulus = m;
            out.modulus_omega = omega[i];
        }
        if i + 1 == l.len() {
            break;
        }
        let (a, b) = (l[i], l[i + 1]);
        let (la, lb) = (a.norm().ln(), b.norm().ln());
        if la * lb <= 0.0 && la != lb {
            let t = la / (la - lb);
            let wc = (omega[i].ln() + t * (omega[i + 1] / omega[i]).ln()).exp();
            let phase = a.arg() + t * (b / a).arg();
            // 180 + arg L wrapped into (-180, 180]
            let mut pm = (phase.to_degrees() + 360.0).rem_euclid(360.0) - 180.0;
            if pm <= -180.0 {
                pm += 360.0;
            }
            if pm < out.phase {
                out.phase = pm;
                out.phase_omega = wc;
            }
            let delay = if pm > 0.0 { pm.to_radians() / wc } else { 0.0 };
            if delay < out.delay {
                out.delay = delay;
                out.delay_omega = wc;
            }
        }
        if a.im * b.im <= 0.0 && a.im != b.im {
            let t = a.im / (a.im - b.im);
            let x = a.re + t * (b.re - a.re);
            if x < 0.0 {
                let gm = 1.0 / -x;
                if gm < out.gain {
                    out.gain = gm;
                    out.gain_omega = omega[i] + t * (omega[i + 1] - omega[i]);
                }
            }
        }
    }
    Ok(out)
}

/// Nyquist's verdict on the loop with one measured plant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nyquist {
    /// The closed loop has no pole in the closed right half plane.
    pub stable: bool,
    /// `Z`: closed-loop poles in the right half plane, `P - N`.
    pub closed_loop_unstable: i64,
    /// `P`: the loop gain's open right-half-plane poles (the plant's, as given, and the model
    /// part's, exact).
    pub open_loop_unstable: usize,
    /// Poles of `L` at `s = 0` (the indentation of the Nyquist contour).
    pub integrators: usize,
    /// Counter-clockwise encirclements of `-1` by `L` over the whole contour.
    pub encirclements: i64,
    /// A closed-loop pole at `s = 0` (the plant's integrator cancelled by a zero of the model
    /// part), which the encirclement count cannot see; `stable` is then false.
    pub pole_at_zero: bool,
}

/// Nyquist stability of the DOB loop with a measured plant.
///
/// `plant_unstable`: the plant's poles in the open right half plane (the data cannot tell);
/// `plant_integrators`: its poles at `s = 0`, or `None` to read them off the slope of the
/// lowest half-decade of data (least squares; then that half-decade must lie below every
/// other pole and zero of the plant, which data cannot check). The data must start on the
/// plant's low-frequency asymptote (slope within 0.15, phase within 20 degrees: this fixes
/// the sign of its gain, and with the exact model part the direction of `L` as `w -> 0`), with
/// `|L| > 2` when the loop has integrators, and end where `|L| < 0.5`; consecutive points may
/// not turn `1 + L` by more than 90 degrees. Errors name which.
pub fn nyquist(
    data: &FrequencyData<'_>,
    dob: Dob<'_>,
    c: Option<&TransferFunction>,
    plant_unstable: usize,
    plant_integrators: Option<usize>,
) -> Result<Vec<Nyquist>> {
    let m = model(data.omega, dob, c)?;
    if m.f2.is_zero() {
        return Err(Error::InvalidValue(
            "the loop gain is identically zero (no DOB and no controller): nothing to count".into(),
        ));
    }
    // the model part M = F_2 / F_1: its RHP poles exact, its integrators from the valuations
    let v1 = m.f1.valuation();
    let v2 = m.f2.valuation();
    let f1 = m.f1.shift_down(v1)?;
    let mut model_unstable = 0;
    for r in f1.roots()? {
        if r.re.abs() <= 1e-12 * r.norm() {
            return Err(Error::InvalidValue(format!(
                "the loop's model part has a pole on the imaginary axis at {r}: Nyquist's \
                 contour would need an indentation there"
            )));
        }
        if r.re > 0.0 {
            model_unstable += 1;
        }
    }
    let model_int = v1 as i64 - v2 as i64;
    // M ~ m0 / s^(v1 - v2) at low frequency, m0 exact: the model's share of L's asymptote
    let m0 = m.f2.coeffs()[v2] / m.f1.coeffs()[v1];
    let pi = std::f64::consts::PI;
    let half_pi = std::f64::consts::FRAC_PI_2;
    let w = data.omega;
    data.rows()
        .enumerate()
        .map(|(k, p)| {
            // the plant's low end: the slope (least squares over the lowest half-decade, at
            // least two points) and the phase at the first point must both be those of its
            // low-frequency asymptote p0 / s^n_p, which fixes the sign of p0 and so L's
            // direction as w -> 0 without the ambiguity of a half turn
            let top = w[0] * 10f64.sqrt();
            let n_low = w.iter().take_while(|&&x| x <= top).count().max(2);
            let (xs, ys): (Vec<f64>, Vec<f64>) =
                (0..n_low).map(|i| (w[i].ln(), p[i].norm().ln())).unzip();
            let (mx, my) = (
                xs.iter().sum::<f64>() / n_low as f64,
                ys.iter().sum::<f64>() / n_low as f64,
            );
            let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
            let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
            let slope = -sxy / sxx;
            let np = match plant_integrators {
                Some(n) => n as i64,
                None => {
                    let n = slope.round();
                    if (slope - n).abs() > 0.25 || n < 0.0 {
                        return Err(Error::InvalidValue(format!(
                            "measurement {k}: the plant's low-frequency slope is {slope:.3} \
                             decades per decade, not an integer: give the plant's integrators"
                        )));
                    }
                    n as i64
                }
            };
            if (slope - np as f64).abs() > 0.15 {
                return Err(Error::InvalidValue(format!(
                    "measurement {k}: over the lowest half-decade from {} rad/s the plant's \
                     slope is {slope:.3}, not the -{np} of {np} integrator(s): the data must \
                     start on the plant's low-frequency asymptote (lower)",
                    w[0]
                )));
            }
            let turns = (p[0].arg() + np as f64 * half_pi) / pi;
            if (turns - turns.round()).abs() * 180.0 > 20.0 {
                return Err(Error::InvalidValue(format!(
                    "measurement {k}: at {} rad/s the plant's phase is {:.1} degrees off its \
                     low-frequency asymptote: the data must start lower",
                    w[0],
                    (turns - turns.round()) * 180.0
                )));
            }
            let p0_arg = turns.round() * pi; // 0 or pi (mod 2 pi): the sign of p0
            let ints = model_int + np;
            if ints < 0 {
                return Err(Error::InvalidValue(format!(
                    "measurement {k}: the loop gain has {} zeros at s = 0",
                    -ints
                )));
            }
            let l: Vec<Complex64> = (0..w.len())
                .map(|i| p[i] * m.k_plus_c[i] / m.one_minus_q[i])
                .collect();
            let one = Complex64::new(1.0, 0.0);
            let f: Vec<Complex64> = l.iter().map(|l| one + l).collect();
            // L's direction as w -> 0, exact: arg m0 + arg p0 - k pi/2
            let dir = (if m0 < 0.0 { pi } else { 0.0 }) + p0_arg - ints as f64 * half_pi;
            let (reference, slack) = if ints > 0 {
                // 1 + L -> L: within 30 degrees of it where |L| > 2
                if l[0].norm() <= 2.0 {
                    return Err(Error::InvalidValue(format!(
                        "measurement {k}: |L| = {:.3} at the lowest frequency {} rad/s, but the \
                         loop has {ints} integrator(s): the data must start where |L| > 2 (lower)",
                        l[0].norm(),
                        w[0]
                    )));
                }
                (dir, 60f64.to_radians())
            } else {
                // L(0) = K real, of L's sign and |L(w_0)|: 1 + K must be clear of 0
                let kdc = l[0].norm() * dir.cos().signum();
                if (1.0 + kdc).abs() < 0.2 * kdc.abs().max(1.0) {
                    return Err(Error::InvalidValue(format!(
                        "measurement {k}: the loop is near -1 at DC (L(0) ~ {kdc:.3}): the count \
                         is ambiguous"
                    )));
                }
                (if 1.0 + kdc < 0.0 { pi } else { 0.0 }, 30f64.to_radians())
            };
            // the turn of 1 + L from its start at 0+ to the first point, in (-pi, pi]
            let start_off = (f[0] * Complex64::from_polar(1.0, -reference)).arg();
            if start_off.abs() > slack {
                return Err(Error::InvalidValue(format!(
                    "measurement {k}: at the lowest frequency {} rad/s the loop is {:.1} degrees \
                     off its low-frequency asymptote; the data must start lower",
                    w[0],
                    start_off.to_degrees()
                )));
            }
            let mut total = start_off;
            for i in 1..f.len() {
                let step = (f[i] / f[i - 1]).arg();
                if step.abs() > half_pi {
                    return Err(Error::InvalidValue(format!(
                        "measurement {k}: 1 + L turns by {:.0} degrees between {} and {} rad/s; \
                         the data are too coarse there to count encirclements",
                        step.to_degrees(),
                        w[i - 1],
                        w[i]
                    )));
                }
                total += step;
            }
            let end = *l.last().unwrap_or(&Complex64::new(0.0, 0.0));
            if end.norm() >= 0.5 {
                return Err(Error::InvalidValue(format!(
                    "measurement {k}: |L| = {:.3} at the highest frequency {} rad/s; the data \
                     must extend past the loop's crossover (|L| < 0.5)",
                    end.norm(),
                    w[w.len() - 1]
                )));
            }
            // beyond the data: 1 + L stays in the right half plane and ends on the real axis
            total -= f[f.len() - 1].arg();
            let around = 2.0 * total - ints as f64 * std::f64::consts::PI;
            let n_ccw = around / (2.0 * std::f64::consts::PI);
            let n = n_ccw.round();
            if (n_ccw - n).abs() > 0.05 {
                return Err(Error::Numerical(format!(
                    "measurement {k}: the winding number {n_ccw:.3} is not an integer"
                )));
            }
            let open = plant_unstable + model_unstable;
            let z = open as i64 - n as i64;
            // Delta(0) = F_1(0) D_p(0) + F_2(0) N_p(0): zero when the model's numerator vanishes
            // at s = 0 and the plant or F_1 does too, a closed-loop pole at s = 0 that L's
            // cancellation hides from the count
            let pole_at_zero = v2 > 0 && (v1 > 0 || np > 0);
            Ok(Nyquist {
                stable: z == 0 && !pole_at_zero,
                pole_at_zero,
                closed_loop_unstable: z,
                open_loop_unstable: open,
                integrators: ints as usize,
                encirclements: n as i64,
            })
        })
        .collect()
}

/// `P_n(j w)` on the data grid, finite and nonzero (`Delta = P / P_n - 1` divides by it).
fn nominal_response(nominal: &TransferFunction, omega: &[f64]) -> Result<Vec<Complex64>> {
    let pn = nominal.frequency_response(omega)?;
    if let Some(i) = pn.iter().position(|v| v.norm() == 0.0) {
        return Err(Error::ZeroDivision(format!(
            "the nominal plant is zero at omega = {} rad/s",
            omega[i]
        )));
    }
    if let Some(i) = pn
        .iter()
        .position(|v| !(v.re.is_finite() && v.im.is_finite()))
    {
        return Err(Error::InvalidValue(format!(
            "the nominal plant has a pole on the imaginary axis at omega = {} rad/s (a data \
             frequency)",
            omega[i]
        )));
    }
    Ok(pn)
}

/// `|P / P_n - 1|` per measurement (the multiplicative uncertainty of the data), row-major
/// into `out`.
pub fn multiplicative_uncertainty_into(
    data: &FrequencyData<'_>,
    nominal: &TransferFunction,
    out: &mut [f64],
) -> Result<()> {
    if nominal.is_discrete() {
        return Err(Error::Timebase(
            "the nominal plant must be continuous for frequency data".into(),
        ));
    }
    if out.len() != data.h.len() {
        return Err(Error::Dimension(format!(
            "multiplicative_uncertainty: the output must hold {} values",
            data.h.len()
        )));
    }
    let pn = nominal_response(nominal, data.omega)?;
    let inv: Vec<Complex64> = pn.iter().map(|v| v.inv()).collect();
    let n = data.omega.len();
    out.par_chunks_mut(n)
        .zip(data.h.par_chunks(n))
        .for_each(|(o, p)| {
            for i in 0..n {
                o[i] = (p[i] * inv[i] - 1.0).norm();
            }
        });
    Ok(())
}

/// A stable, minimum-phase `W(s)` of order `order` with `|W(j w_i)| >= bound_i` at every given
/// frequency.
///
/// `W = K prod (s/z_k + 1) / prod (s/p_k + 1)` with real `z_k, p_k > 0` (stable and
/// minimum-phase by construction) is fitted to `log bound` by Levenberg-Marquardt in
/// `log z`, `log p`, with points under the fit weighted 100 times those above (an upper
/// envelope), from a few starting shapes. The poles and zeros are kept within two decades of
/// the data (beyond, they shape nothing on it but set `|W|` past it); then `K` is raised until
/// `W` bounds every point. Order 0 is the constant `max bound`. Returns `W` and the order.
pub fn fit_weight(omega: &[f64], bound: &[f64], order: usize) -> Result<(TransferFunction, usize)> {
    if omega.len() != bound.len() || omega.len() < 2 {
        return Err(Error::Dimension(format!(
            "fit_weight needs as many bounds as frequencies (>= 2), got {} and {}",
            bound.len(),
            omega.len()
        )));
    }
    if let Some(b) = bound.iter().find(|b| !(b.is_finite() && **b >= 0.0)) {
        return Err(Error::InvalidValue(format!(
            "uncertainty bounds must be finite and >= 0, got {b}"
        )));
    }
    check_grid(omega)?;
    crate::error::check_order("order", order as i64)?;
    let top = bound.iter().cloned().fold(0.0, f64::max);
    if top == 0.0 || order == 0 {
        return Ok((
            TransferFunction::new(Poly::constant(top), Poly::constant(1.0), None)?,
            0,
        ));
    }
    let floor = top * 1e-9;
    let target: Vec<f64> = bound.iter().map(|b| b.max(floor).ln()).collect();
    let x: Vec<f64> = omega.iter().map(|w| w.ln()).collect();
    let (lo, hi) = (x[0].min(x[x.len() - 1]), x[0].max(x[x.len() - 1]));
    let n = order;
    let mut best: Option<(f64, Vec<f64>)> = None;
    // starting shapes: zeros and poles interleaved both ways, and all zeros low / poles high
    for start in 0..3 {
        let mut th = vec![0.0; 2 * n + 1];
        th[0] = target.iter().sum::<f64>() / target.len() as f64;
        for k in 0..n {
            let f = (k as f64 + 0.5) / n as f64;
            let (zf, pf) = match start {
                0 => (f - 0.25 / n as f64, f + 0.25 / n as f64),
                1 => (f + 0.25 / n as f64, f - 0.25 / n as f64),
                _ => (0.5 * f, 0.5 + 0.5 * f),
            };
            th[1 + k] = lo + (hi - lo) * zf;
            th[1 + n + k] = lo + (hi - lo) * pf;
        }
        let (cost, th) = levenberg_marquardt(&x, &target, th, n);
        if best.as_ref().map_or(true, |b| cost < b.0) {
            best = Some((cost, th));
        }
    }
    let (_, mut th) = best.ok_or_else(|| Error::Numerical("fit_weight: no fit".into()))?;
    // A pole or zero far outside the data shapes nothing on it, but sets |W| beyond it (an
    // envelope growing like w^2 then w drove a pole to 1e59 rad/s: |W(j inf)| = 2.6e54).
    // Two decades past either end its effect on the data is a constant factor (which K
    // absorbs below) or below 5e-5.
    let (lo_c, hi_c) = (lo - 100f64.ln(), hi + 100f64.ln());
    for v in th.iter_mut().skip(1) {
        *v = v.clamp(lo_c, hi_c);
    }
    let mut num = Poly::constant(1.0);
    let mut den = Poly::constant(1.0);
    for k in 0..n {
        num = num.try_mul(&Poly::new(vec![1.0, (-th[1 + k]).exp()])?)?;
        den = den.try_mul(&Poly::new(vec![1.0, (-th[1 + n + k]).exp()])?)?;
    }
    let w = TransferFunction::new(num, den, None)?;
    let resp = w.frequency_response(omega)?;
    let k = bound
        .iter()
        .zip(&resp)
        .map(|(b, r)| b / r.norm())
        .fold(0.0, f64::max);
    if !(k.is_finite() && k > 0.0) {
        return Err(Error::Numerical(format!(
            "fit_weight: the fitted shape does not scale to a bound (gain {k})"
        )));
    }
    Ok((w.scale(k * (1.0 + 1e-12))?, n))
}

/// `log |W(j e^x)|` for the parameters `[log K, log z_1.., log p_1..]`, with its gradient.
fn log_mag(th: &[f64], n: usize, x: f64, grad: &mut [f64]) -> f64 {
    let w2 = (2.0 * x).exp();
    let mut v = th[0];
    grad[0] = 1.0;
    for k in 0..n {
        let xz = w2 * (-2.0 * th[1 + k]).exp();
        let xp = w2 * (-2.0 * th[1 + n + k]).exp();
        v += 0.5 * xz.ln_1p() - 0.5 * xp.ln_1p();
        grad[1 + k] = -xz / (1.0 + xz);
        grad[1 + n + k] = xp / (1.0 + xp);
    }
    v
}

/// Weighted least squares of `log |W| - target` (under-estimates weigh 100x) by
/// Levenberg-Marquardt; returns the cost and the parameters.
fn levenberg_marquardt(x: &[f64], target: &[f64], mut th: Vec<f64>, n: usize) -> (f64, Vec<f64>) {
    use nalgebra::{DMatrix, DVector};
    let p = th.len();
    let mut grad = vec![0.0; p];
    let cost_of = |th: &[f64], grad: &mut [f64]| -> f64 {
        x.iter()
            .zip(target)
            .map(|(&xi, &ti)| {
                let r = log_mag(th, n, xi, grad) - ti;
                if r < 0.0 {
                    100.0 * r * r
                } else {
                    r * r
                }
            })
            .sum()
    };
    let mut cost = cost_of(&th, &mut grad);
    let mut lambda = 1e-3;
    for _ in 0..200 {
        let mut jtj = DMatrix::<f64>::zeros(p, p);
        let mut jtr = DVector::<f64>::zeros(p);
        for (&xi, &ti) in x.iter().zip(target) {
            let r = log_mag(&th, n, xi, &mut grad) - ti;
            let wt = if r < 0.0 { 100.0 } else { 1.0 };
            for a in 0..p {
                jtr[a] += wt * grad[a] * r;
                for b in 0..p {
                    jtj[(a, b)] += wt * grad[a] * grad[b];
                }
            }
        }
        let mut improved = false;
        for _ in 0..10 {
            let mut m = jtj.clone();
            for a in 0..p {
                m[(a, a)] += lambda * (1.0 + jtj[(a, a)]);
            }
            let Some(step) = m.lu().solve(&jtr) else {
                lambda *= 10.0;
                continue;
            };
            let trial: Vec<f64> = th.iter().zip(step.iter()).map(|(t, d)| t - d).collect();
            let c = cost_of(&trial, &mut grad);
            if c.is_finite() && c < cost {
                let rel = (cost - c) / cost.max(1e-300);
                th = trial;
                cost = c;
                lambda = (lambda / 3.0).max(1e-12);
                improved = rel > 1e-12;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    (cost, th)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::tf;

    fn sample(g: &TransferFunction, w: &[f64]) -> Vec<Complex64> {
        g.frequency_response(w).unwrap()
    }

    fn logspace(a: f64, b: f64, n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| 10f64.powf(a + (b - a) * i as f64 / (n - 1) as f64))
            .collect()
    }

    #[test]
    fn nyquist_counts_against_the_characteristic_polynomial() {
        // P = k/(s + 1)^3 with C = 1 and no DOB: stable iff k < 8
        let w = logspace(-3.0, 3.0, 2000);
        let c = tf(&[1.0], &[1.0]);
        for k in [0.5, 4.0, 7.5, 8.5, 20.0] {
            let p = tf(&[k], &[1.0, 3.0, 3.0, 1.0]);
            let h = sample(&p, &w);
            let n = nyquist(
                &FrequencyData::new(&w, &h).unwrap(),
                Dob::None,
                Some(&c),
                0,
                Some(0),
            )
            .unwrap();
            assert_eq!(n[0].stable, k < 8.0, "k = {k}: {:?}", n[0]);
            if k > 8.0 {
                assert_eq!(n[0].closed_loop_unstable, 2);
            }
        }
        // an unstable plant 2/(s - 1) with C = 1: stable (s + 1) with P = 1 counted
        let p = tf(&[2.0], &[-1.0, 1.0]);
        let h = sample(&p, &w);
        let d = FrequencyData::new(&w, &h).unwrap();
        let n = nyquist(&d, Dob::None, Some(&c), 1, Some(0)).unwrap();
        assert!(n[0].stable && n[0].encirclements == 1, "{:?}", n[0]);
        let n = nyquist(
            &FrequencyData::new(&w, &h).unwrap(),
            Dob::None,
            Some(&c),
            0,
            Some(0),
        )
        .unwrap();
        assert!(!n[0].stable);
    }

    #[test]
    fn data_margins_approach_the_exact_ones() {
        // L = k / (s + 1)^3 sampled densely: GM 8/k at sqrt 3, PM and the crossover closed form
        let k = 2.0;
        let l = tf(&[k], &[1.0, 3.0, 3.0, 1.0]);
        let w = logspace(-2.0, 2.0, 4001);
        let h = sample(&l, &w);
        let got = data_margins(&w, &h).unwrap();
        let exact = crate::margins::margins(&l).unwrap();
        assert!(
            (got.gain - exact.gain).abs() <= 1e-5 * exact.gain,
            "{got:?}"
        );
        assert!((got.gain_omega - exact.gain_omega).abs() <= 1e-3, "{got:?}");
        assert!((got.phase - exact.phase).abs() <= 1e-3, "{got:?}");
        assert!(
            (got.delay - exact.delay).abs() <= 1e-4 * exact.delay,
            "{got:?}"
        );
        assert!((got.modulus - exact.modulus).abs() <= 1e-5, "{got:?}");
    }

    #[test]
    fn bad_data_are_named() {
        let one = Complex64::new(1.0, 0.0);
        let e = FrequencyData::new(&[1.0], &[one]).unwrap_err();
        assert!(e.to_string().contains("at least 2"), "{e}");
        let e = FrequencyData::new(&[1.0, 1.0], &[one, one]).unwrap_err();
        assert!(e.to_string().contains("strictly increasing"), "{e}");
        let nan = Complex64::new(f64::NAN, 0.0);
        let e = FrequencyData::new(&[1.0, 2.0], &[one, one, one, nan]).unwrap_err();
        assert!(e.to_string().contains("measurement 1"), "{e}");
        assert!(e.to_string().contains("omega[1] = 2"), "{e}");
    }

    #[test]
    fn fitted_weight_bounds_and_is_minimum_phase() {
        // a lead-like uncertainty 0.1 (s/2 + 1)/(s/200 + 1), sampled, bounded by a fit of order 1
        let u = tf(&[0.1, 0.05], &[1.0, 0.005]);
        let w = logspace(-1.0, 4.0, 300);
        let m: Vec<f64> = u
            .frequency_response(&w)
            .unwrap()
            .iter()
            .map(|v| v.norm())
            .collect();
        let (fit, order) = fit_weight(&w, &m, 1).unwrap();
        assert_eq!(order, 1);
        let r = fit.frequency_response(&w).unwrap();
        for (r, m) in r.iter().zip(&m) {
            assert!(
                r.norm() >= *m && r.norm() <= m * 1.01,
                "{} vs {m}",
                r.norm()
            );
        }
        assert!(fit.is_stable().unwrap());
        assert!(fit.zeros().unwrap().iter().all(|z| z.re < 0.0));
    }

    #[test]
    fn fit_weight_keeps_its_poles_and_zeros_near_the_data() {
        // |1 + 0.2 (s/80)^2 / (1 + 0.02 s/80) - 1| grows like w^2 and then like w: an order-2
        // fit once drove a pole to 1e59 rad/s (|W(j inf)| = 2.6e54) although the data end at
        // 1e3 rad/s
        let w = logspace(-1.0, 3.0, 300);
        let m: Vec<f64> = w
            .iter()
            .map(|&x| {
                let s = Complex64::new(0.0, x / 80.0);
                (0.2 * s * s / (1.0 + 0.02 * s)).norm()
            })
            .collect();
        let (fit, _) = fit_weight(&w, &m, 2).unwrap();
        let mut roots = fit.poles().unwrap();
        roots.extend(fit.zeros().unwrap());
        for r in &roots {
            assert!((1e-3 * 0.999..=1e5 * 1.001).contains(&r.norm()), "{r}");
        }
        let r = fit.frequency_response(&w).unwrap();
        assert!(r.iter().zip(&m).all(|(r, m)| r.norm() >= *m));
        // and it stays a sane bound beyond the data: |W(j inf)| within 1e3 of the data's top
        let top = m.iter().cloned().fold(0.0, f64::max);
        let inf = (fit.num().leading() / fit.den().leading()).abs();
        assert!(inf < 1e3 * top, "|W(j inf)| = {inf}, data top {top}");
    }
}
