//! Problems without an optimum: the requirements let a pole of Q run away, towards infinity
//! when nothing bounds the roll-off (the peaks fall towards 1 as Q tends to a lower relative
//! degree: `n_i = 1`, `1/(tau^2 s^2 + 2 zeta tau s + 1)` as `zeta -> inf`), or towards 0 when a
//! slow pole-zero pair keeps lowering `|1 - Q|` (the estimate then settles ever slower). Both
//! are refused with the bound that fixes them, either when a pole leaves the window around
//! the requirements' frequencies ([`check_span`]) or when the iteration ends at `max_iter` with
//! a pole still moving steadily out ([`check_trend`]).

use num_complex::Complex64;

use crate::error::{Error, Result};

/// The window beyond the requirements' frequencies (each way) where a pole has run away: the
/// problem's `span` is the requirements' band widened by this factor (sigma units).
const WINDOW: f64 = 300.0;

/// The requirements' band in sigma from the run-away `span`.
fn band(span: (f64, f64)) -> (f64, f64) {
    (span.0 * WINDOW, span.1 / WINDOW)
}

/// Which way a pole runs, with why that has no optimum and the bound that gives one.
#[derive(Clone, Copy)]
enum Way {
    Slow,
    Fast,
}

impl Way {
    fn why(self) -> &'static str {
        match self {
            Way::Fast => "the peaks fall towards 1 as a pole goes to infinity",
            Way::Slow => {
                "a slow pole-zero pair lowers |1 - Q| at every frequency above it while the \
                 estimate settles ever slower"
            }
        }
    }
    fn fix(self) -> &'static str {
        match self {
            Way::Fast => {
                "bound the roll-off above the bandwidth (roll_off=, noise=), or bound it harder"
            }
            Way::Slow => "bound the settling with slowest_pole=",
        }
    }
}

/// `(min |pole|, max |pole|)` of F's roots (sigma), recorded after each phase II step.
pub(super) fn extremes(poles: &[Complex64]) -> (f64, f64) {
    let mags = poles.iter().map(|r| r.norm());
    (
        mags.clone().fold(f64::INFINITY, f64::min),
        mags.fold(0.0, f64::max),
    )
}

/// A pole of F (sigma) outside `span`: refused as a run-away.
pub(super) fn check_span(poles: &[Complex64], span: (f64, f64), w0: f64) -> Result<()> {
    let Some(r) = poles
        .iter()
        .find(|r| r.norm() < span.0 || r.norm() > span.1)
    else {
        return Ok(());
    };
    let way = if r.norm() > span.1 {
        Way::Fast
    } else {
        Way::Slow
    };
    let (lo, hi) = band(span);
    let (lo, hi) = (lo * w0, hi * w0);
    let range = if hi <= lo * (1.0 + 1e-12) {
        format!("{lo:.4e} rad/s")
    } else {
        format!("{lo:.4e} to {hi:.4e} rad/s")
    };
    Err(Error::InvalidValue(format!(
        "the design runs away: a pole of Q reaches {:.3e} rad/s (its magnitude in s, or in \
         delta = (z - 1)/dt), far from the requirements' frequencies ({range}). The \
         requirements do not bound the problem ({}); {}",
        r.norm() * w0,
        way.why(),
        way.fix(),
    )))
}

/// An iteration that ran out of steps with Q's slowest pole still falling (below the
/// requirements' frequencies) or its fastest still rising (above them), steadily over the
/// second half of phase II (`extremes`, one entry a step), is approaching an infimum no Q
/// attains: the run-away of [`check_span`], caught before it leaves the window. (A
/// `slowest_pole` bound pins the slow pole and the trend stops.)
pub(super) fn check_trend(extremes: &[(f64, f64)], span: (f64, f64), w0: f64) -> Result<()> {
    if extremes.len() < 40 {
        return Ok(());
    }
    let half = &extremes[extremes.len() / 2..];
    let (first, last) = (half[0], half[half.len() - 1]);
    let monotone =
        |f: &dyn Fn((f64, f64)) -> f64| half.windows(2).all(|w| f(w[1]) <= f(w[0]) * (1.0 + 1e-9));
    let (req_lo, req_hi) = band(span);
    let slow = last.0 < 0.7 * first.0 && last.0 < req_lo && monotone(&|e| e.0);
    let fast = last.1 > first.1 / 0.7 && last.1 > req_hi && monotone(&|e| 1.0 / e.1);
    let (way, what, from, to) = match (slow, fast) {
        (true, _) => (Way::Slow, "slowest pole is still falling", first.0, last.0),
        (_, true) => (Way::Fast, "fastest pole is still rising", first.1, last.1),
        _ => return Ok(()),
    };
    Err(Error::InvalidValue(format!(
        "the design runs away: after {} convex steps Q's {what} ({:.4e} rad/s, from {:.4e} \
         {} steps earlier), so the requirements have an infimum no Q attains ({}); {}",
        extremes.len(),
        to * w0,
        from * w0,
        half.len() - 1,
        way.why(),
        way.fix(),
    )))
}
