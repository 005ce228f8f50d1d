//! Signals of the time-domain engine: time signals sampled on the simulation grid, and the
//! plant-side nonlinear forces of mechanical systems (friction, cogging) and actuator
//! saturation, which the abstract of the paper names as the reason DOBs exist.
//!
//! Time signals are evaluated once on the grid and then held over each step (zero- or
//! first-order hold, as the simulation's `hold` says), exactly like a sampled array.
//! Frequencies are angular, rad/s, as everywhere in dobkit.

use crate::error::{check_finite, Error, Result};

/// A time signal `w(t)`.
#[derive(Clone, Debug, PartialEq)]
pub enum Signal {
    /// `amplitude` for `t >= t0`, else 0.
    Step { amplitude: f64, t0: f64 },
    /// `slope (t - t0)` for `t >= t0`, else 0.
    Ramp { slope: f64, t0: f64 },
    /// `amplitude sin(omega t + phase)`.
    Sine {
        amplitude: f64,
        omega: f64,
        phase: f64,
    },
    /// Linear chirp: `amplitude sin(phi(t))` with instantaneous frequency rising linearly from
    /// `omega0` at `t = 0` to `omega1` at `t1`, `phi(t) = omega0 t + (omega1 - omega0) t^2 / (2 t1)`.
    Chirp {
        amplitude: f64,
        omega0: f64,
        omega1: f64,
        t1: f64,
    },
    /// Band-limited noise: a sum of `k` sinusoids, frequencies uniform in `(0, bandwidth]`,
    /// uniform phases, each of amplitude `rms sqrt(2/k)` (so the mean square is `rms^2`),
    /// drawn from `seed` by a fixed generator (SplitMix64): the same numbers on every machine
    /// and thread count, and a continuous function of `t` that contains no power above
    /// `bandwidth`.
    Noise {
        rms: f64,
        bandwidth: f64,
        seed: u64,
        components: usize,
    },
    /// Values on the simulation grid (length checked against the grid).
    Samples(Vec<f64>),
    /// `sum_i gain_i w_i(t)`.
    Sum(Vec<(f64, Signal)>),
}

fn check_param(what: &str, v: f64) -> Result<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(Error::InvalidValue(format!(
            "{what} must be finite, got {v}"
        )))
    }
}

fn check_positive(what: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidValue(format!(
            "{what} must be finite and > 0, got {v}"
        )))
    }
}

/// SplitMix64: a 64-bit generator with a fixed, documented output sequence.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in (0, 1].
    fn next_unit(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 / (1u64 << 53) as f64
    }
}

impl Signal {
    /// Validates the parameters (finite; positive where a scale is meant).
    pub fn validate(&self) -> Result<()> {
        // the parameters that need only be finite, per kind
        let finite: &[(&str, f64)] = match self {
            Signal::Step { amplitude, t0 } => &[("step amplitude", *amplitude), ("step t0", *t0)],
            Signal::Ramp { slope, t0 } => &[("ramp slope", *slope), ("ramp t0", *t0)],
            Signal::Sine {
                amplitude,
                omega,
                phase,
            } => &[
                ("sine amplitude", *amplitude),
                ("sine omega", *omega),
                ("sine phase", *phase),
            ],
            Signal::Chirp {
                amplitude,
                omega0,
                omega1,
                ..
            } => &[
                ("chirp amplitude", *amplitude),
                ("chirp omega0", *omega0),
                ("chirp omega1", *omega1),
            ],
            _ => &[],
        };
        for (what, v) in finite {
            check_param(what, *v)?;
        }
        match self {
            Signal::Step { .. } | Signal::Ramp { .. } | Signal::Sine { .. } => Ok(()),
            Signal::Chirp { t1, .. } => check_positive("chirp t1", *t1),
            Signal::Noise {
                rms,
                bandwidth,
                components,
                ..
            } => {
                check_param("noise rms", *rms)?;
                if *rms < 0.0 {
                    return Err(Error::InvalidValue(format!(
                        "noise rms must be >= 0, got {rms}"
                    )));
                }
                check_positive("noise bandwidth", *bandwidth)?;
                if *components == 0 || *components > 100_000 {
                    return Err(Error::InvalidValue(format!(
                        "noise components must be in 1..=100000, got {components}"
                    )));
                }
                Ok(())
            }
            Signal::Samples(v) => check_finite("signal samples", v),
            Signal::Sum(terms) => terms.iter().try_for_each(|(g, s)| {
                check_param("signal gain", *g)?;
                s.validate()
            }),
        }
    }

    /// The signal on the grid `t`.
    pub fn sample(&self, t: &[f64]) -> Result<Vec<f64>> {
        self.validate()?;
        let mut out = Vec::new();
        out.try_reserve_exact(t.len()).map_err(|_| {
            Error::OutOfMemory(format!(
                "not enough memory to sample a signal on {} time points ({:.1} MB)",
                t.len(),
                (t.len() * 8) as f64 / 1e6
            ))
        })?;
        out.resize(t.len(), 0.0);
        self.add_to(1.0, t, &mut out)?;
        if let Some(i) = out.iter().position(|v| !v.is_finite()) {
            return Err(Error::Numerical(format!(
                "the signal overflowed at t[{i}] = {}",
                t[i]
            )));
        }
        Ok(out)
    }

    fn add_to(&self, gain: f64, t: &[f64], out: &mut [f64]) -> Result<()> {
        match self {
            Signal::Step { amplitude, t0 } => {
                for (o, &tk) in out.iter_mut().zip(t) {
                    if tk >= *t0 {
                        *o += gain * amplitude;
                    }
                }
            }
            Signal::Ramp { slope, t0 } => {
                for (o, &tk) in out.iter_mut().zip(t) {
                    if tk >= *t0 {
                        *o += gain * slope * (tk - t0);
                    }
                }
            }
            Signal::Sine {
                amplitude,
                omega,
                phase,
            } => {
                for (o, &tk) in out.iter_mut().zip(t) {
                    *o += gain * amplitude * (omega * tk + phase).sin();
                }
            }
            Signal::Chirp {
                amplitude,
                omega0,
                omega1,
                t1,
            } => {
                let rate = (omega1 - omega0) / t1;
                for (o, &tk) in out.iter_mut().zip(t) {
                    *o += gain * amplitude * (omega0 * tk + 0.5 * rate * tk * tk).sin();
                }
            }
            Signal::Noise {
                rms,
                bandwidth,
                seed,
                components,
            } => {
                let mut rng = SplitMix64(*seed);
                let a = gain * rms * (2.0 / *components as f64).sqrt();
                for _ in 0..*components {
                    let w = bandwidth * rng.next_unit();
                    let phi = std::f64::consts::TAU * rng.next_unit();
                    for (o, &tk) in out.iter_mut().zip(t) {
                        *o += a * (w * tk + phi).sin();
                    }
                }
            }
            Signal::Samples(v) => {
                if v.len() != t.len() {
                    return Err(Error::Dimension(format!(
                        "a sampled signal has {} values for {} time points",
                        v.len(),
                        t.len()
                    )));
                }
                for (o, x) in out.iter_mut().zip(v) {
                    *o += gain * x;
                }
            }
            Signal::Sum(terms) => {
                for (g, s) in terms {
                    s.add_to(gain * g, t, out)?;
                }
            }
        }
        Ok(())
    }
}

/// Friction force on the moving mass as a function of its velocity `v`, opposing the motion:
/// `F = coulomb sgn(v) + viscous v`, with `sgn` the exact sign (0 at rest) or, when
/// `smoothing = Some(v_s)`, `tanh(v / v_s)` (differentiable, slope `coulomb / v_s` at rest).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Friction {
    /// Coulomb level, force units, >= 0.
    pub coulomb: f64,
    /// Viscous coefficient, force per velocity, >= 0.
    pub viscous: f64,
    /// Smoothing velocity `v_s > 0`, or `None` for the exact sign.
    pub smoothing: Option<f64>,
}

impl Friction {
    /// Validates: finite, non-negative levels, positive smoothing velocity.
    pub fn validate(&self) -> Result<()> {
        for (what, v) in [("coulomb", self.coulomb), ("viscous", self.viscous)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::InvalidValue(format!(
                    "friction {what} must be finite and >= 0, got {v}"
                )));
            }
        }
        if let Some(vs) = self.smoothing {
            check_positive("friction smoothing velocity", vs)?;
        }
        Ok(())
    }

    /// The friction force at velocity `v` (it acts as `-F` on the plant).
    #[inline]
    pub fn force(&self, v: f64) -> f64 {
        let sgn = match self.smoothing {
            Some(vs) => (v / vs).tanh(),
            None => crate::poly::sign(v),
        };
        self.coulomb * sgn + self.viscous * v
    }

    /// The largest slope `dF/dv` (at rest): what the RK4 stability check linearises with.
    /// The exact sign has no slope; its jump is not a stiffness and is left out.
    pub fn max_slope(&self) -> f64 {
        self.viscous + self.smoothing.map_or(0.0, |vs| self.coulomb / vs)
    }
}

/// Position-periodic cogging force `amplitude sin(2 pi y / period + phase)` acting on the plant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cogging {
    /// Force amplitude.
    pub amplitude: f64,
    /// Spatial period (pole pitch), position units, > 0.
    pub period: f64,
    /// Phase, rad.
    pub phase: f64,
}

impl Cogging {
    /// Validates: finite amplitude and phase, positive period.
    pub fn validate(&self) -> Result<()> {
        check_param("cogging amplitude", self.amplitude)?;
        check_param("cogging phase", self.phase)?;
        check_positive("cogging period", self.period)
    }

    /// The force at position `y`.
    #[inline]
    pub fn force(&self, y: f64) -> f64 {
        self.amplitude * (std::f64::consts::TAU * y / self.period + self.phase).sin()
    }

    /// The largest `|dF/dy|`.
    pub fn max_stiffness(&self) -> f64 {
        (self.amplitude * std::f64::consts::TAU / self.period).abs()
    }
}

/// The plant-side nonlinear elements of one simulation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Nonlinear {
    /// Friction (at most one law; it already sums Coulomb and viscous parts).
    pub friction: Option<Friction>,
    /// Cogging harmonics, summed.
    pub cogging: Vec<Cogging>,
    /// Actuator saturation `|u| <= limit` on the plant command.
    pub saturation: Option<f64>,
}

impl Nonlinear {
    /// True when there is nothing nonlinear (the loop is LTI).
    pub fn is_linear(&self) -> bool {
        self.friction.is_none() && self.cogging.is_empty() && self.saturation.is_none()
    }

    /// Validates every element.
    pub fn validate(&self) -> Result<()> {
        if let Some(f) = &self.friction {
            f.validate()?;
        }
        for c in &self.cogging {
            c.validate()?;
        }
        if let Some(l) = self.saturation {
            check_positive("saturation limit", l)?;
        }
        Ok(())
    }

    /// Force on the plant from position `y` and velocity `v`: cogging minus friction.
    #[inline]
    pub fn plant_force(&self, y: f64, v: f64) -> f64 {
        let mut f = 0.0;
        if let Some(fr) = &self.friction {
            f -= fr.force(v);
        }
        for c in &self.cogging {
            f += c.force(y);
        }
        f
    }

    /// Whether the velocity is needed (friction present).
    pub fn needs_velocity(&self) -> bool {
        self.friction.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_forms() {
        let t = [0.0, 0.5, 1.0, 2.0];
        let s = Signal::Sum(vec![
            (
                2.0,
                Signal::Step {
                    amplitude: 1.5,
                    t0: 0.5,
                },
            ),
            (
                1.0,
                Signal::Ramp {
                    slope: 3.0,
                    t0: 1.0,
                },
            ),
        ]);
        assert_eq!(s.sample(&t).unwrap(), vec![0.0, 3.0, 3.0, 6.0]);
        let c = Signal::Chirp {
            amplitude: 1.0,
            omega0: 1.0,
            omega1: 5.0,
            t1: 2.0,
        };
        let v = c.sample(&[2.0]).unwrap()[0];
        assert!((v - (2.0f64 + 4.0).sin()).abs() < 1e-15);
    }

    #[test]
    fn noise_is_seeded_and_has_the_stated_rms() {
        let t: Vec<f64> = (0..200_000).map(|k| k as f64 * 1e-3).collect();
        let n = |seed| Signal::Noise {
            rms: 0.3,
            bandwidth: 200.0,
            seed,
            components: 64,
        };
        let a = n(7).sample(&t).unwrap();
        assert_eq!(a, n(7).sample(&t).unwrap());
        assert_ne!(a, n(8).sample(&t).unwrap());
        let rms = (a.iter().map(|x| x * x).sum::<f64>() / a.len() as f64).sqrt();
        // a time average over 200 s of 64 incommensurate sinusoids: exact to a few 1e-3
        assert!((rms - 0.3).abs() < 0.01, "{rms}");
    }

    #[test]
    fn friction_and_bad_parameters() {
        let f = Friction {
            coulomb: 2.0,
            viscous: 0.5,
            smoothing: None,
        };
        assert_eq!(f.force(0.0), 0.0);
        assert_eq!(f.force(-2.0), -3.0);
        let s = Friction {
            smoothing: Some(1e-3),
            ..f
        };
        assert!((s.force(1.0) - 2.5).abs() < 1e-12);
        assert_eq!(s.max_slope(), 0.5 + 2e3);
        assert!(Friction { coulomb: -1.0, ..f }.validate().is_err());
        assert!(Signal::Samples(vec![1.0, f64::NAN]).validate().is_err());
        assert!(matches!(
            Signal::Samples(vec![1.0]).sample(&[0.0, 1.0]),
            Err(Error::Dimension(_))
        ));
    }
}
