//! The Python exception hierarchy and the one mapping from the core's [`Error`].

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::error::Error;

create_exception!(
    dobkit,
    DobkitError,
    PyValueError,
    "Root of dobkit's errors (a ValueError)."
);
create_exception!(
    dobkit,
    InvalidValueError,
    DobkitError,
    "A value outside its admissible set: NaN/inf, empty coefficients, zero denominator, dt <= 0, ..."
);
create_exception!(
    dobkit,
    DimensionError,
    DobkitError,
    "Shapes or counts that do not fit: 2-D coefficients, MIMO systems where SISO is required, ..."
);
create_exception!(
    dobkit,
    ImproperError,
    DobkitError,
    "An improper transfer function where a proper one is required."
);
create_exception!(
    dobkit,
    UnstableError,
    DobkitError,
    "An unstable system where a stable one is required."
);
create_exception!(
    dobkit,
    ObservabilityError,
    DobkitError,
    "An unobservable pair where an observer is requested."
);
create_exception!(
    dobkit,
    NumericalError,
    DobkitError,
    "A computation that could not be carried out to the stated accuracy (overflow, failed verification)."
);
create_exception!(
    dobkit,
    DivisionByZeroError,
    DobkitError,
    "Division by the zero polynomial or the zero transfer function."
);
create_exception!(
    dobkit,
    TimebaseError,
    DobkitError,
    "Mixing continuous and discrete systems, or two different sampling times."
);

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        let msg = e.to_string();
        match e {
            Error::InvalidValue(_) => InvalidValueError::new_err(msg),
            Error::Dimension(_) => DimensionError::new_err(msg),
            Error::Improper(_) => ImproperError::new_err(msg),
            Error::Unstable(_) => UnstableError::new_err(msg),
            Error::Observability(_) => ObservabilityError::new_err(msg),
            Error::Numerical(_) => NumericalError::new_err(msg),
            Error::ZeroDivision(_) => DivisionByZeroError::new_err(msg),
            Error::Timebase(_) => TimebaseError::new_err(msg),
        }
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("DobkitError", py.get_type::<DobkitError>())?;
    m.add("InvalidValueError", py.get_type::<InvalidValueError>())?;
    m.add("DimensionError", py.get_type::<DimensionError>())?;
    m.add("ImproperError", py.get_type::<ImproperError>())?;
    m.add("UnstableError", py.get_type::<UnstableError>())?;
    m.add("ObservabilityError", py.get_type::<ObservabilityError>())?;
    m.add("NumericalError", py.get_type::<NumericalError>())?;
    m.add("DivisionByZeroError", py.get_type::<DivisionByZeroError>())?;
    m.add("TimebaseError", py.get_type::<TimebaseError>())?;
    Ok(())
}
