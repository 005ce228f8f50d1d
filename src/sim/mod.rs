//! The time-domain engine: the DOB loop of Fig. 2 in continuous and sampled time, with the
//! plant-side nonlinear elements of mechanical systems, and batch runs in parallel.

mod continuous;
mod exact;
mod grid;
mod loop_system;
mod sampled;
pub mod signal;
#[cfg(test)]
mod tests;

pub use crate::ode::Integrator;
pub use grid::Grid;
pub use loop_system::{Hold, LoopSystem, SimOutput, SimSpec, OUTPUTS, RK4_BOUND};
pub use signal::{Cogging, Friction, Nonlinear, Signal};

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::exec::thread_pool;
pub use crate::exec::Stop;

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
