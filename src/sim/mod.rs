//! The time-domain engine: the DOB loop of Fig. 2 in continuous and sampled time, with the
//! plant-side nonlinear elements of mechanical systems, and batch runs in parallel.

mod dob_loop;
mod exact;
pub mod signal;

pub use dob_loop::{
    Grid, Hold, Integrator, LoopDob, LoopSystem, SimOutput, SimSpec, OUTPUTS, RK4_BOUND,
};
pub use signal::{Cogging, Friction, Nonlinear, Signal};

use rayon::prelude::*;

use crate::error::{Error, Result};

/// Runs `jobs` in parallel on `threads` threads (all cores when `None`). Each run is sequential
/// and independent, so the results are the same numbers on any number of threads.
pub fn simulate_batch(
    jobs: &[(&LoopSystem, &SimSpec)],
    threads: Option<usize>,
) -> Result<Vec<Result<SimOutput>>> {
    let pool = thread_pool(threads)?;
    Ok(pool.install(|| jobs.par_iter().map(|(l, s)| l.simulate(s)).collect()))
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
