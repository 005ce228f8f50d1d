//! The design problem of [`super::optimal_q`]: its objective and requirements, and their checks
//! before any step.

use crate::error::{Error, Result};
use crate::qfilter::{timebase, Prototype, QSpec, UnstableZeros};
use crate::tf::TransferFunction;

/// What the design minimises.
#[derive(Clone, Debug, PartialEq)]
pub enum Objective {
    /// `max(||Q||_inf, ||1 - Q||_inf)`.
    MinPeaks,
    /// `max_k |1 - Q(j w_k)|` over the given frequencies (rad/s).
    MaxRejection(Vec<f64>),
}

/// The design's requirements; each is optional and they combine.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Requirements {
    /// `|1 - Q(j omega)| <= bound` for each `(omega, bound)`.
    pub rejection: Vec<(f64, f64)>,
    /// `|Q(j omega)| <= bound` for each `(omega, bound)`.
    pub roll_off: Vec<(f64, f64)>,
    /// `||Q||_inf <= gamma_1`.
    pub q_peak: Option<f64>,
    /// `||1 - Q||_inf <= gamma_2`.
    pub one_minus_peak: Option<f64>,
    /// `||W Q||_inf < 1` (robust stability against `|Delta| <= |W|`, section 2.4).
    pub weight: Option<TransferFunction>,
    /// `sup_{w >= omega} |Q P_n^-1(j w)| <= bound` for each `(omega, bound)`.
    pub noise: Vec<(f64, f64)>,
    /// Every pole of Q at least this fast, rad/s (its magnitude in `s`, or in `delta`): how
    /// quickly the disturbance estimate settles. It rules out the slow pole-zero pairs that
    /// lower `|1 - Q|` everywhere above them.
    pub slowest_pole: Option<f64>,
}

/// The design problem of [`optimal_q`](super::optimal_q).
#[derive(Clone, Debug, PartialEq)]
pub struct OptimalSpec {
    /// `n_i` (eq. 19), >= 1.
    pub integrators: usize,
    /// `rho_q`; `None` means `rho_p`.
    pub relative_degree: Option<usize>,
    /// `n_q`; `None` means eq. (22)'s `n_i + rho_q + n_u - 1` (the only order built).
    pub order: Option<usize>,
    /// The `N_u` selection.
    pub unstable_zeros: UnstableZeros,
    /// Computation delay in samples (discrete designs).
    pub delay: usize,
    /// What is minimised.
    pub objective: Objective,
    /// The requirements.
    pub requirements: Requirements,
    /// Grid points (log-spaced, before the requirement frequencies are added).
    pub grid: usize,
    /// Convex steps at most, over all phases and refinements.
    pub max_iter: usize,
}

impl Default for OptimalSpec {
    fn default() -> Self {
        Self {
            integrators: 1,
            relative_degree: None,
            order: None,
            unstable_zeros: UnstableZeros::Auto,
            delay: 0,
            objective: Objective::MinPeaks,
            requirements: Requirements::default(),
            grid: 200,
            max_iter: 300,
        }
    }
}

pub(super) fn check_pairs(what: &str, pairs: &[(f64, f64)], nyquist: f64) -> Result<()> {
    for &(w, b) in pairs {
        if !(w.is_finite() && w > 0.0 && w < nyquist) {
            let below = if nyquist.is_finite() {
                format!(" and below the Nyquist frequency {nyquist:e} rad/s")
            } else {
                String::new()
            };
            return Err(Error::InvalidValue(format!(
                "{what}: the frequency must be finite and > 0{below}, got {w}"
            )));
        }
        if !(b.is_finite() && b > 0.0) {
            return Err(Error::InvalidValue(format!(
                "{what}: the bound at omega = {w} must be finite and > 0, got {b}"
            )));
        }
    }
    Ok(())
}

pub(super) fn prototype_spec(spec: &OptimalSpec, cutoff: f64, prototype: Prototype) -> QSpec {
    QSpec {
        cutoff: Some(cutoff),
        integrators: spec.integrators,
        relative_degree: spec.relative_degree,
        prototype,
        unstable_zeros: spec.unstable_zeros.clone(),
        delay: spec.delay,
    }
}

/// Checks the spec's numbers; returns every requirement frequency (the problem's scale).
pub(super) fn validate(plant: &TransferFunction, spec: &OptimalSpec) -> Result<Vec<f64>> {
    let req = &spec.requirements;
    let nyquist = plant
        .dt()
        .map_or(f64::INFINITY, |dt| std::f64::consts::PI / dt);
    check_pairs("rejection", &req.rejection, nyquist)?;
    check_pairs("roll_off", &req.roll_off, nyquist)?;
    check_pairs("noise", &req.noise, nyquist)?;
    let mut freqs = Vec::new();
    if let Objective::MaxRejection(at) = &spec.objective {
        if at.is_empty() {
            return Err(Error::InvalidValue(
                "max_rejection needs at least one frequency in `at`".into(),
            ));
        }
        let pairs: Vec<(f64, f64)> = at.iter().map(|&w| (w, 1.0)).collect();
        check_pairs("at", &pairs, nyquist)?;
        freqs.extend(at);
        // Without a bound on |Q| everywhere a resonance (or a higher bandwidth) lowers
        // |1 - Q(j w)| at no cost to the objective: there is no optimum.
        if req.q_peak.is_none() && req.one_minus_peak.is_none() && req.weight.is_none() {
            return Err(Error::InvalidValue(
                "max_rejection has no optimum without a bound on |Q| at every frequency: a \
                 resonance or a higher bandwidth lowers |1 - Q(j w)| for free. Give q_peak=, \
                 one_minus_peak= or weight="
                    .into(),
            ));
        }
    }
    for (what, v) in [
        ("q_peak", req.q_peak),
        ("one_minus_peak", req.one_minus_peak),
    ] {
        if let Some(g) = v {
            if !(g.is_finite() && g > 0.0) {
                return Err(Error::InvalidValue(format!(
                    "{what} must be finite and > 0, got {g}"
                )));
            }
        }
    }
    if !(16..=4000).contains(&spec.grid) {
        return Err(Error::InvalidValue(format!(
            "grid must be between 16 and 4000 points, got {}",
            spec.grid
        )));
    }
    if let Some(w) = &req.weight {
        if w.dt() != plant.dt() {
            return Err(Error::Timebase(format!(
                "the weight W must be in the plant's timebase ({}), got {}",
                timebase(plant.dt()),
                timebase(w.dt())
            )));
        }
        if !w.is_proper() || !w.is_stable()? {
            return Err(Error::InvalidValue(
                "the weight W must be a proper, stable transfer function".into(),
            ));
        }
    }
    freqs.extend(req.rejection.iter().map(|p| p.0));
    freqs.extend(req.roll_off.iter().map(|p| p.0));
    freqs.extend(req.noise.iter().map(|p| p.0));
    if let Some(w) = &req.weight {
        freqs.extend(weight_frequencies(w)?.into_iter().filter(|&f| f < nyquist));
    }
    if let Some(r) = req.slowest_pole {
        if !(r.is_finite() && r > 0.0) {
            return Err(Error::InvalidValue(format!(
                "slowest_pole must be finite and > 0 rad/s, got {r}"
            )));
        }
        freqs.push(r.min(nyquist / 2.0));
    }
    if freqs.is_empty() {
        // Every peak is invariant under s -> a s, and without a bound above the bandwidth
        // max(||Q||, ||1 - Q||) falls towards 1 as a pole of Q goes to infinity (Q tends to a
        // first-order filter; closed form for n_i = 1): no optimum exists, at any bandwidth.
        return Err(Error::InvalidValue(
            "the problem has no frequency scale and no optimum: the peaks are unchanged by \
             s -> a s, and they fall towards 1 as a pole of Q goes to infinity (at any fixed \
             bandwidth). Give rejection= bounds (low frequencies) and roll_off= or noise= \
             bounds (high frequencies), or a weight that is not a constant"
                .into(),
        ));
    }
    Ok(freqs)
}

/// The frequencies of a weight's poles and zeros (rad/s; `|ln z| / dt` in discrete time):
/// where `|W|` changes, so where the grid must see `W Q`.
pub(super) fn weight_frequencies(w: &TransferFunction) -> Result<Vec<f64>> {
    let mut roots = w.poles()?;
    roots.extend(w.zeros()?);
    Ok(roots
        .iter()
        .map(|&r| match w.dt() {
            None => r.norm(),
            Some(dt) => r.ln().norm() / dt,
        })
        .filter(|m| *m > 0.0 && m.is_finite())
        .collect())
}
