//! The time-domain engine: the DOB loop of Fig. 2 in continuous and sampled time, with the
//! plant-side nonlinear elements of mechanical systems, and batch runs in parallel.

mod dob_loop;
mod exact;
pub mod signal;

pub use dob_loop::{
    Grid, Hold, Integrator, LoopDob, LoopSystem, SimOutput, SimSpec, OUTPUTS, RK4_BOUND,
};
pub use signal::{Cogging, Friction, Nonlinear, Signal};

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use rayon::prelude::*;

use crate::error::{Error, Result};

/// Cooperative cancellation of long runs: a flag that another thread may set (the binding
/// layer does on Ctrl-C), checked every [`Stop::EVERY`] steps of a run and so between the runs
/// of a batch. It is not part of a spec's value (all `Stop`s compare equal).
#[derive(Clone, Debug, Default)]
pub struct Stop(Option<Arc<AtomicBool>>);

impl PartialEq for Stop {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl Stop {
    /// Steps between two looks at the flag (a relaxed load: free next to a step).
    pub const EVERY: usize = 4096;

    /// A stop watching `flag`.
    pub fn new(flag: Arc<AtomicBool>) -> Self {
        Self(Some(flag))
    }

    /// `Interrupted` when the flag is set and `k` is a multiple of [`Stop::EVERY`].
    #[inline(always)]
    pub fn check(&self, k: usize) -> Result<()> {
        if k % Self::EVERY == 0 {
            if let Some(f) = &self.0 {
                if f.load(Ordering::Relaxed) {
                    return Err(Error::Interrupted(format!("interrupted at step {k}")));
                }
            }
        }
        Ok(())
    }
}

/// One output buffer per signal with room for `len` samples (none for the signals not kept),
/// reserved fallibly: outputs too large for memory are an `OutOfMemory` error naming the size,
/// not an abort of the process.
pub(crate) fn output_buffers<const K: usize>(
    keep: &[bool; K],
    len: usize,
) -> Result<[Vec<f64>; K]> {
    let mut out: [Vec<f64>; K] = std::array::from_fn(|_| Vec::new());
    for (v, &k) in out.iter_mut().zip(keep) {
        if k {
            v.try_reserve_exact(len).map_err(|_| {
                let kept = keep.iter().filter(|k| **k).count();
                Error::OutOfMemory(format!(
                    "not enough memory for {kept} output signal(s) of {len} samples ({:.1} MB); \
                     record fewer signals (signals=) or shorten t",
                    kept as f64 * len as f64 * 8.0 / 1e6
                ))
            })?;
        }
    }
    Ok(out)
}

/// Runs `jobs` in parallel on `threads` threads (all cores when `None`). Each run is sequential
/// and independent, so the results are the same numbers on any number of threads.
pub fn simulate_batch(
    jobs: &[(&LoopSystem, &SimSpec)],
    threads: Option<usize>,
) -> Result<Vec<Result<SimOutput>>> {
    simulate_batch_until(jobs, threads, &Stop::default())
}

/// [`simulate_batch`], each run ended early with `Interrupted` when `stop` is set.
pub fn simulate_batch_until(
    jobs: &[(&LoopSystem, &SimSpec)],
    threads: Option<usize>,
    stop: &Stop,
) -> Result<Vec<Result<SimOutput>>> {
    let pool = thread_pool(threads)?;
    Ok(pool.install(|| {
        jobs.par_iter()
            .map(|(l, s)| l.simulate_until(s, stop))
            .collect()
    }))
}

/// The pool of a batch (of loops or of robot runs): `threads` threads, all cores when `None`.
pub(crate) fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        if n == 0 || n > 4096 {
            return Err(Error::InvalidValue(format!(
                "threads must be in 1..=4096, got {n}"
            )));
        }
        builder = builder.num_threads(n);
    }
    builder
        .build()
        .map_err(|e| Error::Numerical(format!("could not start the thread pool: {e}")))
}

/// The PID controller `kp + ki/s + kd s/(tf s + 1)` as one proper transfer function
/// (`tf` is the derivative filter's time constant; required when `kd != 0`).
pub fn pid(kp: f64, ki: f64, kd: f64, tf: Option<f64>) -> Result<crate::tf::TransferFunction> {
    use crate::poly::Poly;
    for (what, v) in [("kp", kp), ("ki", ki), ("kd", kd)] {
        if !v.is_finite() {
            return Err(Error::InvalidValue(format!(
                "pid: {what} must be finite, got {v}"
            )));
        }
    }
    let tf = match (kd != 0.0, tf) {
        (_, Some(t)) if !(t.is_finite() && t > 0.0) => {
            return Err(Error::InvalidValue(format!(
                "pid: the derivative filter time constant tf must be finite and > 0, got {t}"
            )))
        }
        (true, None) => {
            return Err(Error::Improper(format!(
            "pid: kd = {kd} without a derivative filter is improper; give tf > 0 (kd s/(tf s + 1))"
        )))
        }
        (_, t) => t.unwrap_or(0.0),
    };
    // [(kp tf + kd) s^2 + (kp + ki tf) s + ki] / [s (tf s + 1)], ascending coefficients; the
    // factor s cancels exactly when ki = 0, (tf s + 1) when there is no derivative part.
    let (num, den) = match (ki != 0.0, tf != 0.0) {
        (true, true) => (vec![ki, kp + ki * tf, kp * tf + kd], vec![0.0, 1.0, tf]),
        (true, false) => (vec![ki, kp], vec![0.0, 1.0]),
        (false, true) => (vec![kp, kp * tf + kd], vec![1.0, tf]),
        (false, false) => (vec![kp], vec![1.0]),
    };
    crate::tf::TransferFunction::new(Poly::new(num)?, Poly::new(den)?, None)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pid_forms() {
        let c = pid(2.0, 0.0, 0.0, None).unwrap();
        assert_eq!(
            (c.num().coeffs(), c.den().coeffs()),
            (&[2.0][..], &[1.0][..])
        );
        let c = pid(2.0, 3.0, 0.0, None).unwrap(); // (2 s + 3)/s
        assert_eq!(
            (c.num().coeffs(), c.den().coeffs()),
            (&[3.0, 2.0][..], &[0.0, 1.0][..])
        );
        let c = pid(2.0, 0.0, 0.5, Some(0.01)).unwrap(); // (0.52 s + 2)/(0.01 s + 1)
        let w = c.eval(num_complex::Complex64::new(0.0, 7.0));
        let s = num_complex::Complex64::new(0.0, 7.0);
        let want = 2.0 + 0.5 * s / (0.01 * s + 1.0);
        assert!((w - want).norm() < 1e-13 * want.norm());
        assert!(matches!(pid(1.0, 0.0, 1.0, None), Err(Error::Improper(_))));
        assert!(matches!(
            pid(1.0, 0.0, 1.0, Some(-1.0)),
            Err(Error::InvalidValue(_))
        ));
    }
}
