//! The one error type of the dobkit core.
//!
//! Every fallible core function returns [`Result`]. The binding layer maps each variant to one
//! Python exception class (`src/py/errors.rs`), so a variant added here needs exactly one line
//! there. Messages name the offending value: they are what the user reads.

/// Errors of the dobkit numerical core.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A value outside its admissible set: NaN/inf, an empty coefficient list, an all-zero
    /// denominator, a non-positive sampling time, ...
    #[error("{0}")]
    InvalidValue(String),
    /// Array shapes or counts that do not fit together.
    #[error("{0}")]
    Dimension(String),
    /// An improper transfer function where a proper one is required.
    #[error("{0}")]
    Improper(String),
    /// An unstable system where a stable one is required.
    #[error("{0}")]
    Unstable(String),
    /// An unobservable pair where an observer is requested.
    #[error("{0}")]
    Observability(String),
    /// A computation that could not be carried out to the stated accuracy (overflow, a
    /// verification that failed, an iteration that did not converge).
    #[error("{0}")]
    Numerical(String),
    /// Design requirements that no design found meets (or that provably none can): the message
    /// names the requirement and by how much it is missed.
    #[error("{0}")]
    Infeasible(String),
    /// Division by the zero polynomial or the zero transfer function.
    #[error("{0}")]
    ZeroDivision(String),
    /// Mixing continuous and discrete systems, or two different sampling times.
    #[error("{0}")]
    Timebase(String),
    /// Outputs that do not fit in memory (raised as `MemoryError`), naming the size.
    #[error("{0}")]
    OutOfMemory(String),
    /// A run stopped by its stop flag (`exec::Stop` of the layers above; Ctrl-C in Python).
    #[error("{0}")]
    Interrupted(String),
}

impl Error {
    /// The same error with `prefix: ` in front of its message (e.g. which run of a batch).
    pub fn context(self, prefix: &str) -> Self {
        let p = |m: String| format!("{prefix}: {m}");
        match self {
            Error::InvalidValue(m) => Error::InvalidValue(p(m)),
            Error::Dimension(m) => Error::Dimension(p(m)),
            Error::Improper(m) => Error::Improper(p(m)),
            Error::Unstable(m) => Error::Unstable(p(m)),
            Error::Observability(m) => Error::Observability(p(m)),
            Error::Numerical(m) => Error::Numerical(p(m)),
            Error::Infeasible(m) => Error::Infeasible(p(m)),
            Error::ZeroDivision(m) => Error::ZeroDivision(p(m)),
            Error::Timebase(m) => Error::Timebase(p(m)),
            Error::OutOfMemory(m) => Error::OutOfMemory(p(m)),
            Error::Interrupted(m) => Error::Interrupted(p(m)),
        }
    }
}

/// Result alias used throughout the core.
pub type Result<T> = std::result::Result<T, Error>;

/// The largest filter, observer or generator order dobkit builds. Orders beyond it are not
/// filters anyone runs (a binomial of order 64 has coefficients up to 1.8e18 in its own scale)
/// and an unbounded order would exhaust memory before any error could be raised.
pub const MAX_ORDER: usize = 64;

/// `value` as an order, or an `InvalidValue` naming `what` when it is negative or above
/// [`MAX_ORDER`].
pub fn check_order(what: &str, value: i64) -> Result<usize> {
    match usize::try_from(value) {
        Ok(v) if v <= MAX_ORDER => Ok(v),
        _ => Err(Error::InvalidValue(format!(
            "{what} = {value} is outside 0..={MAX_ORDER}, the orders dobkit supports"
        ))),
    }
}

/// Checks that every entry of `values` is finite; the error names `what`, the index and the value.
pub fn check_finite(what: &str, values: &[f64]) -> Result<()> {
    // Fast path for long signals: `x * 0` is NaN exactly for inf / NaN, and eight independent
    // lanes vectorise.
    let mut acc = [0.0f64; 8];
    let chunks = values.chunks_exact(8);
    let tail = chunks.remainder();
    for c in chunks {
        for j in 0..8 {
            acc[j] += c[j] * 0.0;
        }
    }
    if acc.iter().chain(tail).all(|v| v.is_finite()) {
        return Ok(());
    }
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(Error::InvalidValue(format!(
            "{what} must be finite, got {} at index {i}",
            values[i]
        ))),
    }
}
