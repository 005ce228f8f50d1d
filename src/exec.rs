//! What the time-domain engines ([`crate::sim`], [`crate::robot::run`]) share to run:
//! cooperative cancellation and the thread pool of batch runs.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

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

/// What a batch does with a run that fails (an error of the run itself: a cancellation
/// stops the whole batch either way).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum OnError {
    /// The batch fails with the first failing run's error, naming it.
    #[default]
    Raise,
    /// The failing runs' outputs are NaN; the others are kept, and the failures are listed.
    Nan,
}

/// The failed runs of a batch with [`OnError::Nan`]: `(run index, its error)`, in run order.
pub type Failures = Vec<(usize, Error)>;

/// Applies `on_error` to a batch's per-run results: `Ok` with the failures (empty for
/// [`OnError::Raise`], which returns the first error instead, with its run named).
/// A cancelled run stops the batch under either policy.
pub fn sort_failures<T>(
    results: Vec<Result<T>>,
    on_error: OnError,
) -> Result<(Vec<Option<T>>, Failures)> {
    let mut out = Vec::with_capacity(results.len());
    let mut failures = Vec::new();
    for (i, r) in results.into_iter().enumerate() {
        match r {
            Ok(v) => out.push(Some(v)),
            Err(e @ Error::Interrupted(_)) => return Err(e),
            Err(e) if on_error == OnError::Raise => return Err(e.context(&format!("run {i}"))),
            Err(e) => {
                failures.push((i, e));
                out.push(None);
            }
        }
    }
    Ok((out, failures))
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
