//! Q-filter design for the Disturbance Estimating Filter: eqs. (18), (21) and (22).
//!
//! The denominator `F(s) = 1 + f_1 s + ... + f_nq s^nq` comes from a prototype whose poles are
//! known (binomial, Butterworth, or given), so they are never recomputed from coefficients.
//! The numerator has the eq. (21) structure: its lowest `n_i` coefficients *are* those of `F`
//! (so `1 - Q` has the factor `s^n_i` exactly, eq. 19), and its remaining `n_u` coefficients
//! `g_1 .. g_nu` make it divisible by `N_u`, the plant's unstable zeros (so `Q P_n^-1` is
//! stable for non-minimum-phase plants). Writing the numerator as `N_u(s) R(s)` with
//! `deg R = n_i - 1`, the divisibility conditions are the triangular system
//! `N_u R = F (mod s^n_i)`: `R` is the power-series quotient `F / N_u` truncated after `n_i`
//! terms (this needs `N_u(0) != 0`), and the `g_m` are the coefficients of `s^(n_i + m - 1)`
//! in `N_u R`. With `n_u = 0` this is eq. (18).
//!
//! Discrete time uses the same algebra in the delta operator `delta = (z - 1)/dt`
//! (docs/digital.md): `z = 1` is `delta = 0`, so matching the lowest `n_i` coefficients of the
//! numerator and `F(delta)` gives `1 - Q` the factor `delta^n_i = ((z - 1)/dt)^n_i` exactly and
//! `Q(1) = 1`. The poles are the continuous prototype's mapped exactly,
//! `delta = (e^{p dt} - 1)/dt`, or given in z; `N_u` takes the plant zeros on or outside the
//! unit circle (the ZOH sampling zeros among them), and the nominal's relative degree in z (its
//! one-sample ZOH delay plus any computation delay `z^-d`) sets `rho_q`.

use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::poly::maps::{bilinear_sub, with_delay};
use crate::poly::Poly;
use crate::tf::TransferFunction;

mod poles;
mod sample;

use poles::unit_dc_poly;
pub(crate) use poles::{butterworth_poles, conjugate_closed, stable_poles};

/// How the poles of Q are chosen (section 2.4, step 5).
#[derive(Clone, Debug, PartialEq)]
pub enum Prototype {
    /// All poles at `-cutoff`: `F = (s / cutoff + 1)^n_q`.
    Binomial,
    /// Butterworth poles on the circle of radius `cutoff`.
    Butterworth,
    /// Explicit stable poles in the `s` plane, conjugate-closed, `n_q` of them (mapped by
    /// `z = e^{p dt}` for a discrete design).
    Poles(Vec<Complex64>),
    /// Explicit poles in the `z` plane (discrete designs), inside the unit circle.
    ZPoles(Vec<Complex64>),
    /// An explicit denominator of degree `n_q` (any scaling; normalised to `F(0) = 1`). Its
    /// poles are not known, so they are computed once, for the stability check. In `s`; a
    /// discrete design maps its roots by `z = e^{p dt}`.
    Denominator(Poly),
}

/// Which plant zeros form `N_u` (eq. 20).
#[derive(Clone, Debug, PartialEq)]
pub enum UnstableZeros {
    /// Every plant zero with `Re >= 0` (right half plane and imaginary axis); in discrete time
    /// every zero with `|z| >= 1 - 1e-8` (on or outside the unit circle, sampling zeros too).
    Auto,
    /// An explicit conjugate-closed list; each must be a zero of the plant.
    Given(Vec<Complex64>),
}

/// Design choices of [`design_q`].
#[derive(Clone, Debug, PartialEq)]
pub struct QSpec {
    /// Cutoff frequency of the prototype, rad/s (unused with explicit poles).
    pub cutoff: Option<f64>,
    /// Number of integrators `n_i` of `1/(1 - Q)` (eq. 19), >= 1.
    pub integrators: usize,
    /// Relative degree `rho_q`; `None` means `rho_p`.
    pub relative_degree: Option<usize>,
    /// Pole prototype.
    pub prototype: Prototype,
    /// The `N_u` selection.
    pub unstable_zeros: UnstableZeros,
    /// Computation delay `d` in samples (discrete designs): the design nominal is `P_n z^-d`.
    pub delay: usize,
}

impl Default for QSpec {
    fn default() -> Self {
        Self {
            cutoff: None,
            integrators: 1,
            relative_degree: None,
            prototype: Prototype::Binomial,
            unstable_zeros: UnstableZeros::Auto,
            delay: 0,
        }
    }
}

/// Where the design's polynomials live: `s`, or `delta = (z - 1)/dt`.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Domain {
    S,
    Delta(f64),
}

impl Domain {
    /// Strictly stable: `Re v < 0`, or `|1 + dt v| < 1` written as `2 Re v + dt |v|^2 < 0` so
    /// that a pole near `z = 1` is not rounded onto it.
    fn is_stable(self, v: Complex64) -> bool {
        match self {
            Domain::S => v.re < 0.0,
            Domain::Delta(dt) => 2.0 * v.re + dt * v.norm_sqr() < 0.0,
        }
    }

    /// A zero that belongs in `N_u` under [`UnstableZeros::Auto`]: `Re >= 0`, or `|z|^2 >=
    /// 1 - 2e-8` (a computed sampling zero at `z = -1` lands within rounding of the circle).
    fn goes_to_nu(self, v: Complex64) -> bool {
        match self {
            Domain::S => v.re >= 0.0,
            Domain::Delta(dt) => dt * (2.0 * v.re + dt * v.norm_sqr()) >= -2e-8,
        }
    }

    /// A plane point (`s` or `z`) of a pole or zero in the design variable.
    fn plane(self, v: Complex64) -> Complex64 {
        match self {
            Domain::S => v,
            Domain::Delta(dt) => v * dt + 1.0,
        }
    }

    /// The image of a continuous-time pole: itself, or `(e^{p dt} - 1)/dt` computed without
    /// the cancellation of `e^{p dt} - 1`.
    fn map_s(self, p: Complex64) -> Complex64 {
        match self {
            Domain::S => p,
            Domain::Delta(dt) => {
                let (a, b) = (p.re * dt, p.im * dt);
                let h = (0.5 * b).sin();
                Complex64::new(a.exp_m1() * b.cos() - 2.0 * h * h, a.exp() * b.sin()) / dt
            }
        }
    }

    fn dt(self) -> Option<f64> {
        match self {
            Domain::S => None,
            Domain::Delta(dt) => Some(dt),
        }
    }

    fn tf(self, num: Poly, den: Poly) -> Result<TransferFunction> {
        match self {
            Domain::S => TransferFunction::new(num, den, None),
            Domain::Delta(dt) => TransferFunction::new_delta(num, den, dt),
        }
    }

    /// Where a plant zero lies, for messages.
    fn describe(self, v: Complex64) -> String {
        match self {
            Domain::S => format!("s = {v}"),
            Domain::Delta(_) => format!("z = {}", self.plane(v)),
        }
    }

    fn stable_region(self) -> &'static str {
        match self {
            Domain::S => "the open left half plane",
            Domain::Delta(_) => "the open unit disc",
        }
    }
}

/// A designed Q filter with the quantities of eqs. (18)-(22).
#[derive(Clone, Debug, PartialEq)]
pub struct QFilter {
    tf: TransferFunction,
    order: usize,
    relative_degree: usize,
    integrators: usize,
    // In the design variable (s or delta), as designed.
    poles: Vec<Complex64>,
    n_u: Poly,
    r: Poly,
    // The design plant P_n z^-d = gain * N_u N_s / D (delay included), for the exact Q P_n^-1.
    plant_den: Poly,
    plant_ns: Poly,
    domain: Domain,
    delay: usize,
    // Q P_n^-1 as (num, den, N_s) when it is not R D / (F N_s) of the fields above: the Tustin
    // image of the continuous block, whose (z + 1) factors cancel exactly only in this form,
    // over F times the image of N_s (without the nominal's (1 + dt delta / 2)^rho_p).
    block: Option<(Poly, Poly, Poly)>,
}

/// The refusal for a plant whose numerator's leading coefficient is at rounding level: its
/// relative degree, and so the structure of everything designed for it, is ambiguous.
pub(crate) fn rounding_leading_error(
    what: &str,
    k: usize,
    c: f64,
    rel: f64,
    plant: &TransferFunction,
) -> Error {
    let rho = plant.den().degree() - plant.num().degree();
    Error::InvalidValue(format!(
        "the {what}'s numerator coefficient {c:e} of s^{k} is at rounding level ({rel:.1e} of \
         the numerator's size in the plant's frequency scale), so its relative degree is \
         ambiguous: {rho} with it, at least {} without. A state-space round trip \
         (control.ss2tf) leaves such coefficients where exact zeros belong; strip them with \
         dobkit.tf(plant, tol=1e-12), or pass exact coefficients",
        rho + 1
    ))
}

/// The numerator of eq. (21), `N_u R`, with its lowest `n_i` coefficients set to those of `F`
/// exactly, so that `1 - Q = (F - N_u R)/F` has the factor `v^n_i` in its coefficients as
/// stored. `R`'s lowest `n_i` coefficients are the power series `F / N_u mod v^n_i`
/// (`N_u(0) = 1`); `r_high` are its coefficients above those (a Tustin image has some).
fn eq21_numerator(f: &Poly, n_u: &Poly, n_i: usize, r_high: &[f64]) -> Result<(Poly, Poly)> {
    let fc = f.coeffs();
    let nuc = n_u.coeffs();
    let mut r = vec![0.0; n_i];
    for k in 0..n_i {
        let mut acc = fc.get(k).copied().unwrap_or(0.0);
        for j in 1..=k.min(n_u.degree()) {
            acc -= nuc[j] * r[k - j];
        }
        r[k] = acc; // / nuc[0] == 1
    }
    r.extend_from_slice(r_high);
    let r = Poly::new(r)?;
    let mut numc: Vec<f64> = n_u.try_mul(&r)?.coeffs().to_vec();
    numc.resize(numc.len().max(n_i), 0.0);
    for (k, c) in numc.iter_mut().enumerate().take(n_i) {
        *c = fc.get(k).copied().unwrap_or(0.0);
    }
    Ok((r, Poly::new(numc)?))
}

/// The plant zeros that go into `N_u` by default, in the design variable.
fn auto_nu(zeros: &[Complex64], domain: Domain) -> Vec<Complex64> {
    zeros
        .iter()
        .copied()
        .filter(|&z| domain.goes_to_nu(z))
        .collect()
}

/// `"continuous"` or `"dt=T"`, for messages.
pub(crate) fn timebase(dt: Option<f64>) -> String {
    dt.map_or("continuous".to_string(), |t| format!("dt={t}"))
}

/// Designs Q for the nominal plant `plant` (eqs. 18, 21, 22): in `s` for a continuous plant,
/// in `delta = (z - 1)/dt` for a discrete one (its coefficients in z or delta).
pub fn design_q(plant: &TransferFunction, spec: &QSpec) -> Result<QFilter> {
    // read in s or z (a delta-form plant is judged on its z form: rounding_level_leading)
    let rounding = plant.rounding_level_leading();
    let original = plant;
    let (plant, domain) = match plant.dt() {
        None => (plant.clone(), Domain::S),
        Some(dt) => (plant.to_delta()?, Domain::Delta(dt)),
    };
    if plant.is_zero() {
        return Err(Error::InvalidValue(
            "the nominal plant is the zero transfer function".into(),
        ));
    }
    if !plant.is_proper() {
        return Err(Error::Improper(format!(
            "the nominal plant must be proper (eq. 20), numerator degree {} > denominator degree {}",
            plant.num().degree(),
            plant.den().degree()
        )));
    }
    if let Some((k, c, rel)) = rounding {
        return Err(rounding_leading_error("nominal plant", k, c, rel, original));
    }
    let delay = spec.delay;
    if delay > 0 && domain == Domain::S {
        return Err(Error::Timebase(format!(
            "delay = {delay} samples needs a discrete-time nominal plant; this one is continuous \
             (discretise it with c2d first)"
        )));
    }
    crate::error::check_order("delay", delay as i64)?;
    let plant_den = match domain {
        Domain::Delta(dt) => with_delay(plant.den(), dt, delay)?,
        Domain::S => plant.den().clone(),
    };
    let rho_p = plant_den.degree() - plant.num().degree();
    let rho_q = spec.relative_degree.unwrap_or(rho_p);
    crate::error::check_order("relative_degree", rho_q as i64)?;
    crate::error::check_order("integrators", spec.integrators as i64)?;
    if rho_q < rho_p {
        let why = if domain == Domain::S {
            String::new()
        } else {
            format!(" (in z: the ZOH nominal's one-sample delay and the {delay}-sample computation delay count)")
        };
        return Err(Error::InvalidValue(format!(
            "rho_q = {rho_q} < rho_p = {rho_p}{why}: Q P_n^-1 would be improper (section 2.1, requirement 1)"
        )));
    }
    let n_i = spec.integrators;
    if n_i == 0 {
        return Err(Error::InvalidValue(
            "integrators must be >= 1: the structure of eqs. (18)/(21) gives 1/(1 - Q) at least one integrator (n_i = n_q - rho_q - n_u + 1)".into(),
        ));
    }

    // N_u and N_s (eq. 20).
    let num = plant.num();
    let zeros = if num.degree() == 0 {
        Vec::new()
    } else {
        conjugate_closed(&num.roots()?, 1e-9)?
    };
    let to_var = |z: Complex64| match domain {
        Domain::S => z,
        Domain::Delta(dt) => (z - 1.0) / dt,
    };
    let nu_roots: Vec<Complex64> = match &spec.unstable_zeros {
        UnstableZeros::Auto => auto_nu(&zeros, domain),
        UnstableZeros::Given(list) => list.iter().map(|&z| to_var(z)).collect(),
    };
    let dc = if domain == Domain::S {
        "s = 0"
    } else {
        "z = 1"
    };
    if let Some(z0) = nu_roots
        .iter()
        .find(|z| z.norm() == 0.0 || z.norm() < 1e-12 * num.norm_inf())
    {
        return Err(Error::Observability(format!(
            "the plant zero at {} would go into N_u, but with n_i = {n_i} >= 1 it cancels an integrator of 1/(1 - Q) at {dc}: the augmented plant is unobservable (section 3.4.4); such a plant cannot reject constant disturbances with a DOB",
            domain.describe(*z0)
        )));
    }
    let n_u_poly = Poly::from_roots(&nu_roots)?;
    let n_u_poly = n_u_poly.scale(1.0 / n_u_poly.coeffs()[0])?; // N_u(0) = 1
    let ns = num.div_exact(&n_u_poly, 1e-8).map_err(|_| {
        let given: Vec<Complex64> = nu_roots.iter().map(|&v| domain.plane(v)).collect();
        Error::InvalidValue(format!(
            "the requested unstable zeros {given:?} are not zeros of the plant numerator"
        ))
    })?;
    if ns.degree() > 0 {
        let ns_roots = ns.roots()?;
        if let Some(bad) = ns_roots.iter().find(|&&z| domain.goes_to_nu(z)) {
            let what = if domain == Domain::S {
                "N_s must be stable (eq. 20)"
            } else {
                "N_s must have its zeros strictly inside the unit circle (eq. 20 in z; ZOH sampling zeros count)"
            };
            return Err(Error::Unstable(format!(
                "{what}, but it keeps the plant zero {}: add it to unstable_zeros",
                domain.describe(*bad)
            )));
        }
    }
    let n_u = n_u_poly.degree();
    let n_q = n_i + rho_q + n_u - 1; // eq. (22)
    crate::error::check_order(
        "the Q filter's order n_q = n_i + rho_q + n_u - 1",
        n_q as i64,
    )?;

    // Poles of Q, in the design variable.
    let count = format!(
        "the prototype needs n_q = n_i + rho_q + n_u - 1 = {n_i} + {rho_q} + {n_u} - 1 = {n_q} poles (eq. 22)"
    );
    let explicit_den = match &spec.prototype {
        Prototype::Denominator(d) => {
            if d.degree() != n_q {
                return Err(Error::Dimension(format!(
                    "the prototype denominator must have degree n_q = n_i + rho_q + n_u - 1 = {n_i} + {rho_q} + {n_u} - 1 = {n_q} (eq. 22), got {}",
                    d.degree()
                )));
            }
            if d.coeffs()[0] == 0.0 {
                return Err(Error::Unstable(
                    "the prototype denominator has a root at s = 0".into(),
                ));
            }
            // A continuous denominator is the design's own only in s.
            (domain == Domain::S)
                .then(|| d.scale(1.0 / d.coeffs()[0]))
                .transpose()?
        }
        _ => None,
    };
    let s_poles = match &spec.prototype {
        Prototype::Denominator(d) => {
            let r = d.roots()?;
            if let Some(bad) = r.iter().find(|z| z.re.is_nan() || z.re >= 0.0) {
                return Err(Error::Unstable(format!(
                    "prototype poles must be in the open left half plane, got {bad}"
                )));
            }
            Some(conjugate_closed(&r, 1e-9)?)
        }
        Prototype::Poles(p) => Some(stable_poles(p, n_q, &count, "prototype poles")?),
        Prototype::ZPoles(_) => None,
        other => {
            let w = spec.cutoff.ok_or_else(|| {
                Error::InvalidValue(
                    "cutoff is required for the binomial and Butterworth prototypes".into(),
                )
            })?;
            if !(w.is_finite() && w > 0.0) {
                return Err(Error::InvalidValue(format!(
                    "cutoff must be finite and > 0 rad/s, got {w}"
                )));
            }
            Some(match other {
                Prototype::Binomial => vec![Complex64::new(-w, 0.0); n_q],
                _ => butterworth_poles(n_q, w),
            })
        }
    };
    let poles: Vec<Complex64> = match (&spec.prototype, s_poles) {
        (Prototype::ZPoles(zp), _) => {
            let Domain::Delta(dt) = domain else {
                return Err(Error::Timebase(
                    "z-plane poles need a discrete-time nominal plant; give s-plane poles for a continuous design".into(),
                ));
            };
            if zp.len() != n_q {
                return Err(Error::Dimension(format!("{count}, got {}", zp.len())));
            }
            if let Some(bad) = zp.iter().find(|z| z.norm().is_nan() || z.norm() >= 1.0) {
                return Err(Error::Unstable(format!(
                    "z-plane poles must be inside the unit circle, got {bad}"
                )));
            }
            zp.iter().map(|&z| (z - 1.0) / dt).collect()
        }
        (_, Some(p)) => p.into_iter().map(|v| domain.map_s(v)).collect(),
        (_, None) => unreachable!("every prototype but ZPoles gives s-plane poles"),
    };
    if let Some(bad) = poles.iter().find(|&&v| !domain.is_stable(v)) {
        // Only an s pole so fast that e^{p dt} underflows to z = 0 ... or rounding at z = 1.
        return Err(Error::Unstable(format!(
            "a pole of Q at {} is not in {}",
            domain.describe(*bad),
            domain.stable_region()
        )));
    }
    let f = match explicit_den {
        Some(f) => f,
        None => unit_dc_poly(&poles)?,
    };

    let (r, qnum) = eq21_numerator(&f, &n_u_poly, n_i, &[])?;
    let tf = domain.tf(qnum, f)?;
    Ok(QFilter {
        tf,
        order: n_q,
        relative_degree: rho_q,
        integrators: n_i,
        poles,
        n_u: n_u_poly,
        r,
        plant_den,
        plant_ns: ns,
        domain,
        delay,
        block: None,
    })
}

impl QFilter {
    /// The same design (plant, `n_i`, `rho_q`, `N_u`, delay) with the denominator `f` (in the
    /// design variable, `f(0) = 1`, degree `n_q`) whose roots are `poles`: the numerator is
    /// rebuilt by eq. (21), so the structure holds exactly whatever chose `f` (the optimiser).
    /// `Unstable` when a pole is outside the stable region; not for Tustin images.
    pub(crate) fn with_denominator(&self, f: Poly, poles: Vec<Complex64>) -> Result<QFilter> {
        debug_assert!(self.block.is_none() && f.degree() == self.order);
        if let Some(bad) = poles.iter().find(|&&v| !self.domain.is_stable(v)) {
            return Err(Error::Unstable(format!(
                "a pole of Q at {} is not in {}",
                self.domain.describe(*bad),
                self.domain.stable_region()
            )));
        }
        let (r, qnum) = eq21_numerator(&f, &self.n_u, self.integrators, &[])?;
        Ok(QFilter {
            tf: self.domain.tf(qnum, f)?,
            poles,
            r,
            ..self.clone()
        })
    }

    /// Whether `v` (in the design variable) is strictly inside the stable region.
    pub(crate) fn is_stable_pole(&self, v: Complex64) -> bool {
        self.domain.is_stable(v)
    }

    /// Q as a transfer function.
    pub fn tf(&self) -> &TransferFunction {
        &self.tf
    }
    /// `n_q`.
    pub fn order(&self) -> usize {
        self.order
    }
    /// `rho_q`.
    pub fn relative_degree(&self) -> usize {
        self.relative_degree
    }
    /// `n_i`.
    pub fn integrators(&self) -> usize {
        self.integrators
    }
    /// `n_u = deg N_u`.
    pub fn n_u(&self) -> usize {
        self.n_u.degree()
    }
    /// The poles of Q, as designed (never recomputed), in the design variable: `s`, or
    /// `delta = (z - 1)/dt` for a discrete design (see [`Self::plane_poles`]).
    pub fn poles(&self) -> &[Complex64] {
        &self.poles
    }
    /// The poles in the `s` or `z` plane (`z = 1 + dt delta`).
    pub fn plane_poles(&self) -> Vec<Complex64> {
        self.poles.iter().map(|&v| self.domain.plane(v)).collect()
    }
    /// Sampling time of a discrete design; `None` in continuous time.
    pub fn dt(&self) -> Option<f64> {
        self.domain.dt()
    }
    /// The computation delay `d` (samples) the design nominal `P_n z^-d` includes.
    pub fn delay(&self) -> usize {
        self.delay
    }
    /// `N_u` with `N_u(0) = 1` (in the design variable).
    pub fn nu_poly(&self) -> &Poly {
        &self.n_u
    }
    /// `R` with numerator `= N_u R`.
    pub fn r_poly(&self) -> &Poly {
        &self.r
    }
    /// `f_1 .. f_nq` (ascending, `f[0]` multiplies `s^1`).
    pub fn f(&self) -> Vec<f64> {
        self.tf.den().coeffs()[1..].to_vec()
    }
    /// `g_1 .. g_nu`: the numerator coefficients of `s^n_i .. s^(n_i + n_u - 1)` (eq. 21).
    pub fn g(&self) -> Vec<f64> {
        let c = self.tf.num().coeffs();
        (self.integrators..self.integrators + self.n_u())
            .map(|k| c.get(k).copied().unwrap_or(0.0))
            .collect()
    }

    /// The design plant's `(N_s, D)`: `P_n z^-d = N_u N_s / D` with `N_u(0) = 1`.
    pub fn design_plant(&self) -> (&Poly, &Poly) {
        (&self.plant_ns, &self.plant_den)
    }

    /// The design plant `P_n = N_u N_s / D` (with the computation delay: `P_n z^-d`).
    pub fn nominal(&self) -> Result<TransferFunction> {
        self.domain
            .tf(self.n_u.try_mul(&self.plant_ns)?, self.plant_den.clone())
    }

    /// `1 - Q`, whose numerator has exactly `n_i` zeros at `s = 0` (eq. 19), or the factor
    /// `delta^n_i = ((z - 1)/dt)^n_i` in discrete time.
    pub fn one_minus(&self) -> Result<TransferFunction> {
        TransferFunction::gain(1.0, self.dt())?.try_sub(&self.tf)
    }

    /// `Q P_n^-1` for the design plant with `N_u` cancelled by construction:
    /// `R D / (F N_s)` (proper because `rho_q >= rho_p`, stable because `F` and `N_s` are).
    pub fn q_pn_inv(&self, plant: &TransferFunction) -> Result<TransferFunction> {
        // The gain of P_n sits in N_s (N_u(0) = 1), so Q / P_n = N_u R / F * D / (N_u N_s).
        let plant = match self.domain {
            Domain::S if !plant.is_discrete() => plant.clone(),
            // P_n itself, or P_n z^-d as `nominal()` returns it
            Domain::Delta(dt) if plant.dt() == Some(dt) => {
                let p = plant.to_delta()?;
                let delayed = TransferFunction::new_delta(
                    p.num().clone(),
                    with_delay(p.den(), dt, self.delay)?,
                    dt,
                )?;
                let nominal = self.nominal()?;
                if self.delay > 0 && p.allclose(&nominal, 1e-9, 0.0).unwrap_or(false) {
                    p
                } else {
                    delayed
                }
            }
            _ => {
                return Err(Error::Timebase(format!(
                "q_pn_inv needs the nominal plant in the timebase Q was designed in ({}), got {}",
                timebase(self.dt()),
                timebase(plant.dt())
            )))
            }
        };
        let same = match self.domain {
            // a continuous nominal is the design's own polynomials
            Domain::S => {
                plant.den().coeffs() == self.plant_den.coeffs()
                    && plant
                        .num()
                        .div_exact(&self.n_u, 1e-8)
                        .ok()
                        .and_then(|ns| {
                            let a = TransferFunction::new(ns, Poly::constant(1.0), None).ok()?;
                            let b = TransferFunction::new(
                                self.plant_ns.clone(),
                                Poly::constant(1.0),
                                None,
                            )
                            .ok()?;
                            a.allclose(&b, 1e-12, 0.0).ok()
                        })
                        .unwrap_or(false)
            }
            // a sampled one comes from the user's own c2d: the same function to rounding
            Domain::Delta(_) => plant.allclose(&self.nominal()?, 1e-9, 0.0).unwrap_or(false),
        };
        if !same {
            return Err(Error::InvalidValue(
                "q_pn_inv needs the nominal plant Q was designed for".into(),
            ));
        }
        self.design_block()
    }

    /// The DOB as the two filters it runs, over one denominator: `(G, A, B)` with
    /// `Q P_n^-1 = A / G` and `Q = B / G`. For eq. (21) `G = F N_s`, `A = R D`, `B = num(Q) N_s`
    /// (Q's own numerator, whose lowest `n_i` coefficients are F's exactly, so
    /// `G - B = N_s (F - num Q)` keeps the exact `s^n_i`); for a Tustin image the block's own
    /// polynomials, so that no `(z + 1)` factor is shared by all three.
    pub fn dob_polys(&self) -> Result<(Poly, Poly, Poly)> {
        let (g, a, ns) = match &self.block {
            Some((n, d, ns)) => (d.clone(), n.clone(), ns),
            None => (
                self.tf.den().try_mul(&self.plant_ns)?,
                self.r.try_mul(&self.plant_den)?,
                &self.plant_ns,
            ),
        };
        Ok((g, a, self.tf.num().try_mul(ns)?))
    }

    /// `Q (P_n z^-d)^-1` of the design itself: `R D / (F N_s)` with the design's polynomials
    /// (no plant to check against; [`Self::q_pn_inv`] is the checked form).
    pub fn design_block(&self) -> Result<TransferFunction> {
        if let Some((n, d, _)) = &self.block {
            return self.domain.tf(n.clone(), d.clone());
        }
        self.domain.tf(
            self.r.try_mul(&self.plant_den)?,
            self.tf.den().try_mul(&self.plant_ns)?,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::tf;

    fn spec(cutoff: f64, n_i: usize) -> QSpec {
        QSpec {
            cutoff: Some(cutoff),
            integrators: n_i,
            relative_degree: None,
            prototype: Prototype::Binomial,
            unstable_zeros: UnstableZeros::Auto,
            delay: 0,
        }
    }

    #[test]
    fn eq24_and_eq29_are_reproduced() {
        // P_n = 1/(m s), n_i = 1: Q = 1/(tau s + 1) (eq. 24)
        let tau = 1e-3;
        let q = design_q(&tf(&[1.0], &[0.0, 2.0]), &spec(1.0 / tau, 1)).unwrap();
        assert_eq!(q.order(), 1);
        assert!(q
            .tf()
            .allclose(&tf(&[1.0], &[1.0, tau]), 1e-14, 0.0)
            .unwrap());
        // P_n = 1/(m s^2), n_i = 2, Butterworth: Q of eq. (29)
        let mut s = spec(1.0 / tau, 2);
        s.prototype = Prototype::Butterworth;
        let q = design_q(&tf(&[1.0], &[0.0, 0.0, 2.0]), &s).unwrap();
        assert_eq!(q.order(), 3);
        let want = tf(
            &[1.0, 2.0 * tau],
            &[1.0, 2.0 * tau, 2.0 * tau * tau, tau.powi(3)],
        );
        assert!(q.tf().coefficient_error(&want).unwrap() <= 1e-15);
    }

    #[test]
    fn non_minimum_phase_structure() {
        // P_n = (1 - s)(s + 2) / ((s + 1)^2 (s + 3)), rho_p = 1, zero at +1 in N_u
        let num = Poly::new(vec![2.0, -1.0, -1.0]).unwrap(); // (1 - s)(s + 2) = 2 - s - s^2
        let den = Poly::from_roots(&[-1.0, -1.0, -3.0].map(|r| Complex64::new(r, 0.0))).unwrap();
        let p = TransferFunction::new(num, den, None).unwrap();
        for n_i in 1..=3 {
            let q = design_q(&p, &spec(10.0, n_i)).unwrap();
            assert_eq!(q.n_u(), 1);
            assert_eq!(q.order(), n_i + 1 + 1 - 1);
            // numerator divisible by (1 - s): Q(1) = 0
            assert!(q.tf().num().eval(1.0).abs() <= 1e-12 * q.tf().num().norm_inf());
            // 1 - Q: exactly n_i zeros at s = 0
            assert_eq!(q.one_minus().unwrap().num().valuation(), n_i);
            assert_eq!(q.tf().dcgain(), 1.0);
            let qp = q.q_pn_inv(&p).unwrap();
            assert!(qp.is_proper() && qp.is_stable().unwrap());
        }
    }

    #[test]
    fn bad_designs() {
        let p = tf(&[1.0], &[0.0, 0.0, 1.0]);
        let mut s = spec(10.0, 1);
        s.relative_degree = Some(1);
        assert!(matches!(design_q(&p, &s), Err(Error::InvalidValue(_))));
        for w in [0.0, -1.0, f64::NAN] {
            assert!(design_q(&p, &spec(w, 1)).is_err());
        }
        assert!(matches!(
            design_q(&p, &spec(1.0, 0)),
            Err(Error::InvalidValue(_))
        ));
        // zero at s = 0 forced into N_u
        let p0 = tf(&[0.0, -1.0], &[1.0, 2.0, 1.0]);
        assert!(matches!(
            design_q(&p0, &spec(1.0, 1)),
            Err(Error::Observability(_))
        ));
        // unstable zero left out of N_u
        let pn = tf(&[1.0, -1.0], &[1.0, 2.0, 1.0]);
        let mut s = spec(1.0, 1);
        s.unstable_zeros = UnstableZeros::Given(vec![]);
        assert!(matches!(design_q(&pn, &s), Err(Error::Unstable(_))));
        // improper plant
        assert!(matches!(
            design_q(&tf(&[0.0, 0.0, 1.0], &[1.0, 1.0]), &spec(1.0, 1)),
            Err(Error::Improper(_))
        ));
    }

    /// A z-domain transfer function from ascending z coefficients.
    fn ztf(n: &[f64], d: &[f64], dt: f64) -> TransferFunction {
        TransferFunction::new(
            Poly::new(n.to_vec()).unwrap(),
            Poly::new(d.to_vec()).unwrap(),
            Some(dt),
        )
        .unwrap()
    }

    #[test]
    fn discrete_first_order_is_the_closed_form() {
        // ZOH of 1/(m s): Ts/(m (z - 1)); n_i = 1 binomial: Q = (1 - a)/(z - a), a = e^{-w Ts}
        let (m, ts, w) = (2.0, 1e-4, 300.0);
        let p = ztf(&[ts / m], &[-1.0 / m, 1.0 / m], ts);
        let q = design_q(&p, &spec(w, 1)).unwrap();
        assert_eq!(q.dt(), Some(ts));
        let a = (-w * ts).exp();
        let want = ztf(&[1.0 - a], &[-a, 1.0], ts);
        for theta in [1e-6, 1e-3, 0.3, 3.0] {
            let z = Complex64::from_polar(1.0, theta);
            let (g, h) = (q.tf().eval(z), want.eval(z));
            assert!(
                (g - h).norm() <= 1e-12 * h.norm(),
                "theta={theta}: {g} vs {h}"
            );
        }
        assert_eq!(q.tf().dcgain(), 1.0);
        assert!((q.plane_poles()[0].re - a).abs() <= 1e-15);
    }

    #[test]
    fn discrete_structure_keeps_integrators_and_sampling_zeros() {
        let ts = 1e-5;
        // ZOH images: 1/s^2 -> Ts^2 (z + 1) / (2 (z - 1)^2); 1/s^3 -> Ts^3 (z^2 + 4 z + 1) / (6 (z - 1)^3)
        let p2 = ztf(&[ts * ts / 2.0, ts * ts / 2.0], &[1.0, -2.0, 1.0], ts);
        let p3 = ztf(
            &[ts.powi(3) / 6.0, 4.0 * ts.powi(3) / 6.0, ts.powi(3) / 6.0],
            &[-1.0, 3.0, -3.0, 1.0],
            ts,
        );
        for (p, n_u) in [(&p2, 1), (&p3, 1)] {
            for n_i in 1..=4 {
                for w in [1e1, 1e3, 1e5] {
                    let q = design_q(p, &spec(w, n_i)).unwrap();
                    assert_eq!(q.n_u(), n_u);
                    assert_eq!(q.relative_degree(), 1, "rho_q in z is the ZOH nominal's");
                    assert_eq!(q.order(), n_i + 1 + n_u - 1);
                    assert_eq!(q.tf().dcgain(), 1.0);
                    assert_eq!(q.one_minus().unwrap().zeros_at_dc(), n_i as i64);
                    let qp = q.q_pn_inv(p).unwrap();
                    assert!(qp.is_proper() && qp.is_stable().unwrap(), "n_i={n_i} w={w}");
                }
            }
        }
        // the sampling zero at z = -1 (1/s^2) and near -3.73 (1/s^3) are zeros of Q
        let q2 = design_q(&p2, &spec(1e3, 2)).unwrap();
        assert!(q2.tf().eval(Complex64::new(-1.0, 0.0)).norm() <= 1e-12);
        let q3 = design_q(&p3, &spec(1e3, 2)).unwrap();
        let z_out = Complex64::new(-2.0 - 3f64.sqrt(), 0.0);
        assert!(q3.tf().eval(z_out).norm() <= 1e-10);
        // ... and the inside one, -2 + sqrt 3, stays in N_s: Q P_n^-1 has it as a pole
        let qp = q3.q_pn_inv(&p3).unwrap();
        assert!(qp
            .poles()
            .unwrap()
            .iter()
            .any(|z| (z - Complex64::new(-2.0 + 3f64.sqrt(), 0.0)).norm() <= 1e-9));
    }

    #[test]
    fn discrete_delay_and_refusals() {
        let ts = 1e-3;
        let p = ztf(&[ts], &[-1.0, 1.0], ts);
        let mut s = spec(100.0, 2);
        s.delay = 2;
        let q = design_q(&p, &s).unwrap();
        assert_eq!(q.relative_degree(), 3);
        assert_eq!(q.order(), 2 + 3 - 1);
        let qp = q.q_pn_inv(&p).unwrap();
        assert!(qp.is_proper() && qp.is_stable().unwrap());
        assert_eq!(q.nominal().unwrap().relative_degree(), Some(3));
        // rho_q below the delayed nominal's
        s.relative_degree = Some(2);
        assert!(matches!(design_q(&p, &s), Err(Error::InvalidValue(_))));
        // delay on a continuous plant
        let mut c = spec(1.0, 1);
        c.delay = 1;
        assert!(matches!(
            design_q(&tf(&[1.0], &[0.0, 1.0]), &c),
            Err(Error::Timebase(_))
        ));
        // z poles: count, inside the circle, continuous plant
        let mut z = spec(1.0, 1);
        z.prototype = Prototype::ZPoles(vec![Complex64::new(0.5, 0.0)]);
        let qz = design_q(&p, &z).unwrap();
        assert!((qz.plane_poles()[0] - 0.5).norm() <= 1e-15);
        z.prototype = Prototype::ZPoles(vec![Complex64::new(1.0, 0.0)]);
        assert!(matches!(design_q(&p, &z), Err(Error::Unstable(_))));
        z.prototype = Prototype::ZPoles(vec![Complex64::new(0.5, 0.0); 2]);
        assert!(matches!(design_q(&p, &z), Err(Error::Dimension(_))));
        z.prototype = Prototype::ZPoles(vec![Complex64::new(0.5, 0.0)]);
        assert!(matches!(
            design_q(&tf(&[1.0], &[0.0, 1.0]), &z),
            Err(Error::Timebase(_))
        ));
        // the sampling zero at z = -1 kept out of N_u
        let p2 = ztf(&[ts * ts / 2.0, ts * ts / 2.0], &[1.0, -2.0, 1.0], ts);
        let mut s = spec(100.0, 2);
        s.unstable_zeros = UnstableZeros::Given(vec![]);
        let e = design_q(&p2, &s).unwrap_err();
        assert!(
            matches!(e, Error::Unstable(_)) && e.to_string().contains("z = -0.99999"),
            "{e}"
        );
        // a zero at z = 1 cancels an integrator
        let p1 = ztf(&[-ts, ts], &[0.25, -1.0, 1.0], ts);
        assert!(matches!(
            design_q(&p1, &spec(10.0, 1)),
            Err(Error::Observability(_))
        ));
        // Q for another timebase
        let other = ztf(&[2.0 * ts], &[-1.0, 1.0], 2.0 * ts);
        assert!(matches!(q.q_pn_inv(&other), Err(Error::Timebase(_))));
    }

    #[test]
    fn c2d_keeps_the_structure() {
        use crate::discrete::Method;
        // P_n = 1/(m s^2) and a non-minimum-phase plant; Ts * cutoff from 1e-4 to 0.5
        let num = Poly::new(vec![2.0, -1.0, -1.0]).unwrap();
        let den = Poly::from_roots(&[-1.0, -1.0, -3.0].map(|r| Complex64::new(r, 0.0))).unwrap();
        let nmp = TransferFunction::new(num, den, None).unwrap();
        let rigid = tf(&[1.0], &[0.0, 0.0, 2.0]);
        for p in [&rigid, &nmp] {
            for n_i in 1..=4 {
                for (w, ts) in [(1e3, 1e-7), (1e3, 1e-4), (10.0, 0.05)] {
                    let q = design_q(p, &spec(w, n_i)).unwrap();
                    for method in [
                        Method::Zoh,
                        Method::Tustin { prewarp: None },
                        Method::Tustin { prewarp: Some(w) },
                    ] {
                        let qd = q.c2d(ts, method).unwrap();
                        assert_eq!(qd.order(), q.order(), "{method:?}");
                        assert_eq!(qd.tf().dcgain(), 1.0, "{method:?} n_i={n_i} w={w} ts={ts}");
                        assert_eq!(qd.one_minus().unwrap().zeros_at_dc(), n_i as i64);
                        let block = qd.q_pn_inv(&qd.nominal().unwrap()).unwrap();
                        assert!(
                            block.is_proper() && block.is_stable().unwrap(),
                            "{method:?} n_i={n_i} w={w} ts={ts} {:?} {:?}",
                            block.poles().unwrap(),
                            p.zeros()
                        );
                        if let Method::Tustin { prewarp } = method {
                            // Q_d(z) = Q(c (z - 1)/(z + 1)), and the same for Q P_n^-1
                            let c = prewarp.map_or(2.0 / ts, |w| w / (w * ts / 2.0).tan());
                            let qp = q.q_pn_inv(p).unwrap();
                            for theta in [1e-3, 0.1, 1.0, 2.5] {
                                let z = Complex64::from_polar(1.0, theta);
                                let s = (z - 1.0) / (z + 1.0) * c;
                                let (a, b) = (qd.tf().eval(z), q.tf().eval(s));
                                assert!((a - b).norm() <= 1e-9 * b.norm().max(1e-3), "{a} {b}");
                                let (a, b) = (block.eval(z), qp.eval(s));
                                assert!((a - b).norm() <= 1e-8 * b.norm(), "{a} {b}");
                            }
                        }
                    }
                }
            }
        }
        let q = design_q(&rigid, &spec(1e3, 2)).unwrap();
        let qd = q.c2d(1e-4, Method::Zoh).unwrap();
        assert!(matches!(qd.c2d(1e-4, Method::Zoh), Err(Error::Timebase(_))));
        for bad in [0.0, -1.0, f64::NAN] {
            assert!(matches!(
                q.c2d(bad, Method::Zoh),
                Err(Error::InvalidValue(_))
            ));
        }
        assert!(matches!(
            q.c2d(1e-3, Method::Tustin { prewarp: Some(1e4) }),
            Err(Error::InvalidValue(_))
        ));
    }
}
