//! The Python exception hierarchy and the one mapping from the core's [`Error`].

use pyo3::create_exception;
use pyo3::exceptions::{PyValueError, PyZeroDivisionError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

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
    InfeasibleError,
    DobkitError,
    "Design requirements that no design found meets (or provably none can); the message names the requirement and by how much it is missed."
);
create_exception!(
    dobkit,
    TimebaseError,
    DobkitError,
    "Mixing continuous and discrete systems, or two different sampling times."
);

static DIVISION_BY_ZERO: PyOnceLock<Py<PyType>> = PyOnceLock::new();

/// `DivisionByZeroError(DobkitError, ZeroDivisionError)`: users write `except
/// ZeroDivisionError`, and `create_exception!` allows one base only, so the class is made
/// once with both bases.
pub(crate) fn division_by_zero_type(py: Python<'_>) -> PyResult<&Bound<'_, PyType>> {
    DIVISION_BY_ZERO
        .get_or_try_init(py, || {
            let ns = PyDict::new(py);
            ns.set_item("__module__", "dobkit")?;
            ns.set_item(
                "__doc__",
                "Division by the zero polynomial or the zero transfer function (also a ZeroDivisionError).",
            )?;
            let bases = PyTuple::new(
                py,
                [
                    py.get_type::<DobkitError>().into_any(),
                    py.get_type::<PyZeroDivisionError>().into_any(),
                ],
            )?;
            let cls = py
                .get_type::<PyType>()
                .call1(("DivisionByZeroError", bases, ns))?;
            Ok(cls.cast_into::<PyType>()?.unbind())
        })
        .map(|t| t.bind(py))
}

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
            Error::ZeroDivision(_) => Python::attach(|py| match division_by_zero_type(py) {
                Ok(t) => PyErr::from_type(t.clone(), msg),
                Err(e) => e,
            }),
            Error::Infeasible(_) => InfeasibleError::new_err(msg),
            Error::Timebase(_) => TimebaseError::new_err(msg),
            Error::OutOfMemory(_) => pyo3::exceptions::PyMemoryError::new_err(msg),
            Error::Interrupted(_) => pyo3::exceptions::PyKeyboardInterrupt::new_err(msg),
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
    m.add("DivisionByZeroError", division_by_zero_type(py)?)?;
    m.add("InfeasibleError", py.get_type::<InfeasibleError>())?;
    m.add("TimebaseError", py.get_type::<TimebaseError>())?;
    Ok(())
}
