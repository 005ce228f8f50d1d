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
    "Root of dobkit's errors (a ValueError).

Examples
--------
Every dobkit error is one, and a ``ValueError``:

>>> try:
...     dobkit.tf([1], [0.0])
... except dobkit.DobkitError as e:
...     print(type(e).__name__, isinstance(e, ValueError))
InvalidValueError True
"
);
create_exception!(
    dobkit,
    InvalidValueError,
    DobkitError,
    "A value outside its admissible set: NaN/inf, empty coefficients, zero denominator, dt <= 0, ...

Examples
--------
>>> dobkit.tf([np.nan], [1.0, 1.0])
Traceback (most recent call last):
    ...
dobkit.InvalidValueError: numerator must be finite, got NaN at index 0
"
);
create_exception!(
    dobkit,
    DimensionError,
    DobkitError,
    "Shapes or counts that do not fit: 2-D coefficients, MIMO systems where SISO is required, ...

Examples
--------
>>> dobkit.tf([[1.0, 2.0]], [1.0, 1.0])
Traceback (most recent call last):
    ...
dobkit.DimensionError: numerator: expected a 1-D array, got shape [1, 2] (SISO only: ...)
"
);
create_exception!(
    dobkit,
    ImproperError,
    DobkitError,
    "An improper transfer function where a proper one is required.

Examples
--------
>>> dobkit.design_q(dobkit.tf([1.0, 0.0, 0.0], [1.0, 1.0]))
Traceback (most recent call last):
    ...
dobkit.ImproperError: the nominal plant must be proper (eq. 20), ...
"
);
create_exception!(
    dobkit,
    UnstableError,
    DobkitError,
    "An unstable system where a stable one is required.

Examples
--------
>>> dobkit.hinf_norm(dobkit.tf([1.0], [1.0, -1.0]))
Traceback (most recent call last):
    ...
dobkit.UnstableError: the H-infinity norm needs a stable system; pole at 1+0i
"
);
create_exception!(
    dobkit,
    ObservabilityError,
    DobkitError,
    "An unobservable pair where an observer is requested.

Examples
--------
>>> dobkit.place_observer([[0.0, 1.0], [0.0, 0.0]], [[0.0, 1.0]], poles=[-1.0, -1.0])
Traceback (most recent call last):
    ...
dobkit.ObservabilityError: the pair (A, C) is not observable: ...
"
);
create_exception!(
    dobkit,
    NumericalError,
    DobkitError,
    "A computation that could not be carried out to the stated accuracy (overflow, failed verification).

Examples
--------
>>> dobkit.tf([1.0], [1e-300, 1e300]) * dobkit.tf([1.0], [1e-300, 1e300])
Traceback (most recent call last):
    ...
dobkit.NumericalError: ...
"
);
create_exception!(
    dobkit,
    InfeasibleError,
    DobkitError,
    "Design requirements that no design found meets (or provably none can); the message names the requirement and by how much it is missed.

Examples
--------
``|1 - Q(j)| <= 0.01`` and ``|Q(100 j)| <= 0.01`` need ``tau^2 <= 0.0099`` and
``tau^2 >= 0.0101`` for an order-1 Q:

>>> s = dobkit.tf(\"s\")
>>> dobkit.optimal_q(
...     1 / s, integrators=1, rejection=(1.0, 0.01), roll_off=(100.0, 0.01)
... )
Traceback (most recent call last):
    ...
dobkit.InfeasibleError: roll_off |Q(j 100)| <= 0.01 is not met by any order-1 Q ...
"
);
create_exception!(
    dobkit,
    TimebaseError,
    DobkitError,
    "Mixing continuous and discrete systems, or two different sampling times.

Examples
--------
>>> dobkit.tf([1.0], [1.0, 1.0]) * dobkit.tf([1.0], [1.0, 1.0], 0.1)
Traceback (most recent call last):
    ...
dobkit.TimebaseError: cannot combine systems with different timebases: continuous and dt=0.1
"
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
                concat!(
                    "Division by the zero polynomial or the zero transfer function ",
                    "(also a ZeroDivisionError).\n\n",
                    "Examples\n--------\n",
                    ">>> try:\n",
                    "...     dobkit.tf([1.0], [1.0, 1.0]) / dobkit.tf([0.0], [1.0])\n",
                    "... except ZeroDivisionError as e:\n",
                    "...     print(type(e).__name__, e)\n",
                    "DivisionByZeroError division by the zero transfer function\n",
                ),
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

/// The Python exception of a core error: one class per variant (the match is exhaustive, so
/// a new variant must be mapped here). A function, not `From<Error> for PyErr`: both types are
/// foreign to this crate, so calls convert with `.map_err(to_py)?`.
pub(crate) fn to_py(e: Error) -> PyErr {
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
