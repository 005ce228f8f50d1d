//! Long runs that Ctrl-C can stop.
//!
//! Python runs signal handlers only on the main thread and only between bytecodes, so a run
//! with the GIL released never sees Ctrl-C by itself. Here the run goes to a worker thread;
//! the calling thread waits for it in slices of [`POLL`], and between slices re-takes the GIL to
//! run the signal handlers. When one raises (KeyboardInterrupt), the run's [`Stop`] flag is
//! set, the worker ends at its next check (every few thousand steps), is joined, and the
//! handler's exception is returned: no worker is left running.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::sync::Arc;
use std::time::Duration;

use pyo3::prelude::*;

use crate::exec::Stop;

/// How often the waiting thread looks at Python's signals.
const POLL: Duration = Duration::from_millis(20);

/// Runs below this many steps finish within a few milliseconds: run them in place.
const SMALL: usize = 200_000;

/// Runs `work(stop)` with the GIL released, interruptible by Ctrl-C. `steps` is the total
/// number of steps (a size estimate): small runs skip the worker thread.
pub(crate) fn interruptible<T: Send>(
    py: Python<'_>,
    steps: usize,
    work: impl FnOnce(&Stop) -> T + Send,
) -> PyResult<T> {
    if steps < SMALL {
        return Ok(py.detach(|| work(&Stop::default())));
    }
    let flag = Arc::new(AtomicBool::new(false));
    let stop = Stop::new(flag.clone());
    let (value, interrupt) = py.detach(|| {
        std::thread::scope(|scope| {
            let (tx, rx) = mpsc::channel();
            let worker = scope.spawn(move || {
                let out = work(&stop);
                // The receiver outlives the scope's join; a send error cannot happen.
                let _ = tx.send(());
                out
            });
            let mut interrupt = None;
            loop {
                match rx.recv_timeout(POLL) {
                    Ok(()) | Err(mpsc::RecvTimeoutError::Disconnected) => break,
                    Err(mpsc::RecvTimeoutError::Timeout) => {
                        if interrupt.is_none() {
                            if let Err(e) = Python::attach(|py| py.check_signals()) {
                                flag.store(true, Ordering::Relaxed);
                                interrupt = Some(e);
                            }
                        }
                    }
                }
            }
            let value = worker
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
            (value, interrupt)
        })
    });
    match interrupt {
        Some(e) => Err(e),
        None => Ok(value),
    }
}
