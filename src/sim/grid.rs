//! The uniform time grid of a simulation.

use crate::error::{Error, Result};

/// A uniform time grid `t_k = t0 + k h`, `k = 0 .. len - 1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    /// First time point.
    pub t0: f64,
    /// Step, > 0.
    pub h: f64,
    /// Number of time points, >= 2.
    pub len: usize,
}

impl Grid {
    /// The grid of the time points `t`, or an error naming the first offending index: `t`
    /// must be finite, strictly increasing and uniformly spaced (to 1e-6 of the step).
    pub fn from_times(t: &[f64]) -> Result<Self> {
        if t.len() < 2 {
            return Err(Error::InvalidValue(format!(
                "t needs at least 2 time points, got {}",
                t.len()
            )));
        }
        crate::error::check_finite("t", t)?;
        let n = t.len();
        let h = (t[n - 1] - t[0]) / (n - 1) as f64;
        // One vectorisable pass for the common case (four independent maxima): uniform within
        // 1e-6 h (plus the rounding of the times themselves) implies strictly increasing.
        let mut dev = [0.0f64; 4];
        let (a, b) = (&t[1..], &t[..n - 1]);
        for (ca, cb) in a.chunks(4).zip(b.chunks(4)) {
            for j in 0..ca.len() {
                let d = ((ca[j] - cb[j]) - h).abs();
                dev[j] = if d > dev[j] { d } else { dev[j] };
            }
        }
        let grid = Self {
            t0: t[0],
            h,
            len: n,
        };
        let tol = 1e-6 * h + 8.0 * f64::EPSILON * t[0].abs().max(t[n - 1].abs());
        if h > 0.0 && tol < 0.5 * h && dev.iter().all(|d| *d <= tol) {
            return Ok(grid);
        }
        if let Some(k) = (0..n - 1).find(|&k| t[k + 1] <= t[k]) {
            return Err(Error::InvalidValue(format!(
                "t must be strictly increasing, but t[{}] = {} <= t[{k}] = {}",
                k + 1,
                t[k + 1],
                t[k]
            )));
        }
        let k = (0..n - 1)
            .find(|&k| ((t[k + 1] - t[k]) - h).abs() > tol)
            .unwrap_or(0);
        Err(Error::InvalidValue(format!(
            "t must be uniformly spaced (step {h:e}), but t[{}] - t[{k}] = {:e}",
            k + 1,
            t[k + 1] - t[k]
        )))
    }

    /// Checks the fields of a grid built by hand.
    pub fn validate(&self) -> Result<()> {
        if !(self.t0.is_finite() && self.h.is_finite() && self.h > 0.0 && self.len >= 2) {
            return Err(Error::InvalidValue(format!(
                "a time grid needs finite t0, a finite step h > 0 and at least 2 points, got t0 = {}, h = {}, {} points",
                self.t0, self.h, self.len
            )));
        }
        Ok(())
    }

    /// `t_k`.
    #[inline]
    pub fn time(&self, k: usize) -> f64 {
        self.t0 + k as f64 * self.h
    }

    /// All time points.
    pub fn times(&self) -> Vec<f64> {
        (0..self.len).map(|k| self.time(k)).collect()
    }
}
