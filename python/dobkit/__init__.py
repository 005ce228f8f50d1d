"""dobkit: disturbance observers for rigid mechanical systems.

Design, analyse and simulate disturbance observers after Schrijver & van Dijk, "Disturbance
Observers for Rigid Mechanical Systems: Equivalence, Stability, and Design" (ASME JDSMC, 2002).
The numerics live in a Rust core (``dobkit._core``); this package adds python-control interop,
plotting and the ``python -m dobkit report`` main job.
"""

from dobkit import exceptions
from dobkit._core import TransferFunction, __version__, hinf_norm, peak_gain
from dobkit.exceptions import (
    DimensionError,
    DivisionByZeroError,
    DobkitError,
    ImproperError,
    InvalidValueError,
    NumericalError,
    ObservabilityError,
    TimebaseError,
    UnstableError,
)
from dobkit.interop import as_tf, tf, to_control

__all__ = [
    "__version__",
    "TransferFunction",
    "tf",
    "as_tf",
    "to_control",
    "peak_gain",
    "hinf_norm",
    "exceptions",
    "DobkitError",
    "InvalidValueError",
    "DimensionError",
    "ImproperError",
    "UnstableError",
    "ObservabilityError",
    "NumericalError",
    "DivisionByZeroError",
    "TimebaseError",
]
