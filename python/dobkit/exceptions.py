"""dobkit's exception hierarchy (defined in the Rust core, re-exported here).

Every error dobkit raises on bad input is a :class:`DobkitError`, itself a ``ValueError``::

    DobkitError(ValueError)
    ├── InvalidValueError     NaN/inf, empty or complex coefficients, zero denominator, dt <= 0
    ├── DimensionError        2-D coefficients, MIMO systems where SISO is required
    ├── ImproperError         improper transfer function where a proper one is required
    ├── UnstableError         unstable system where a stable one is required
    ├── ObservabilityError    unobservable pair where an observer is requested
    ├── NumericalError        overflow, or a verification that failed
    ├── DivisionByZeroError   division by the zero polynomial / transfer function
    │                         (also a ZeroDivisionError)
    ├── InfeasibleError       design requirements no design meets (named, with the miss)
    └── TimebaseError         mixing continuous and discrete systems, or different dt

Inputs of the wrong *type* (strings, arbitrary objects) raise ``TypeError``.
"""

from dobkit._core import (
    DimensionError,
    DivisionByZeroError,
    DobkitError,
    ImproperError,
    InfeasibleError,
    InvalidValueError,
    NumericalError,
    ObservabilityError,
    TimebaseError,
    UnstableError,
)

__all__ = [
    "DimensionError",
    "DivisionByZeroError",
    "DobkitError",
    "ImproperError",
    "InfeasibleError",
    "InvalidValueError",
    "NumericalError",
    "ObservabilityError",
    "TimebaseError",
    "UnstableError",
]
