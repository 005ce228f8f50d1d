"""Conversion between dobkit systems and python-control / plain ``(num, den)`` pairs.

``control`` is imported lazily: ``import dobkit`` works without python-control installed, and
only the functions that return or read python-control objects need it.
"""

from __future__ import annotations

import numbers
from typing import Any

from dobkit._core import DimensionError, StateSpace, TransferFunction

__all__ = ["tf", "ss", "as_tf", "as_system", "to_control"]


def _control_module() -> Any | None:
    """The ``control`` module if it has been imported by the user (never imports it)."""
    import sys

    return sys.modules.get("control")


def _dt_from_control(dt: Any) -> float | None:
    if dt is None or dt is True:
        raise TypeError(
            "python-control system with unspecified sampling time (dt=True or None); "
            "give dobkit the sampling time in seconds"
        )
    return None if dt == 0 else float(dt)


def _from_control(sys: Any) -> TransferFunction | None:
    """Converts a SISO ``control.TransferFunction`` (None for other types)."""
    ct = _control_module()
    if ct is None or not isinstance(sys, ct.TransferFunction):
        return None
    if sys.ninputs != 1 or sys.noutputs != 1:
        raise DimensionError(
            f"SISO only: got a python-control system with {sys.noutputs} outputs and "
            f"{sys.ninputs} inputs"
        )
    return TransferFunction(sys.num[0][0], sys.den[0][0], dt=_dt_from_control(sys.dt))


def _ss_from_control(sys: Any) -> StateSpace | None:
    """Converts a ``control.StateSpace`` (None for other types)."""
    ct = _control_module()
    if ct is None or not isinstance(sys, ct.StateSpace):
        return None
    return StateSpace(sys.A, sys.B, sys.C, sys.D, dt=_dt_from_control(sys.dt))


def as_system(sys: Any, dt: float | None = None) -> StateSpace | TransferFunction:
    """Like :func:`as_tf`, but state-space inputs (dobkit or python-control) stay state space."""
    if isinstance(sys, StateSpace):
        return sys
    converted = _ss_from_control(sys)
    if converted is not None:
        return converted
    return as_tf(sys, dt=dt)


def as_tf(sys: Any, dt: float | None = None) -> TransferFunction:
    """Coerces a system description to a :class:`dobkit.TransferFunction`.

    Parameters
    ----------
    sys : TransferFunction, StateSpace, control.TransferFunction, control.StateSpace,
          (num, den) or real number
        A dobkit transfer function is returned as is. A SISO python-control transfer function
        is converted with its coefficients and timebase; state-space systems through
        dobkit's order-preserving ``StateSpace.to_tf``. A ``(num, den)`` pair holds
        descending coefficients. A real number is a static gain.
    dt : float or None, optional
        Timebase for ``(num, den)`` pairs and gains.

    Raises
    ------
    DimensionError
        For MIMO python-control systems ("SISO only").
    TypeError
        For anything else.
    """
    if isinstance(sys, TransferFunction):
        return sys
    if isinstance(sys, StateSpace):
        return sys.to_tf()
    state_space = _ss_from_control(sys)
    if state_space is not None:
        if state_space.ninputs != 1 or state_space.noutputs != 1:
            raise DimensionError(
                f"SISO only: got a python-control system with {state_space.noutputs} outputs "
                f"and {state_space.ninputs} inputs"
            )
        return state_space.to_tf()  # dobkit's order-preserving conversion, not slycot's
    converted = _from_control(sys)
    if converted is not None:
        return converted
    if isinstance(sys, tuple) and len(sys) == 2:
        return TransferFunction(sys[0], sys[1], dt=dt)
    if isinstance(sys, numbers.Real) and not isinstance(sys, bool):
        return TransferFunction([float(sys)], [1.0], dt=dt)
    raise TypeError(
        "expected a dobkit.TransferFunction, a SISO control.TransferFunction, a (num, den) pair "
        f"or a real number, got {type(sys).__name__}"
    )


def tf(*args: Any, dt: float | None = None, tol: float | None = None) -> TransferFunction:
    """Creates a transfer function, like ``control.tf``.

    Forms
    -----
    ``tf(num, den)``
        Descending coefficients, e.g. ``tf([1], [tau, 1])`` for Q of Eq. (24).
    ``tf(sys)``
        Conversion of a dobkit or SISO python-control transfer function or a ``(num, den)``
        pair.
    ``tf("s")`` / ``tf("z", dt=Ts)``
        The Laplace variable / the shift operator, to write ``1 / (tau * s + 1)``.

    Parameters
    ----------
    dt : float or None, optional
        Sampling time for discrete systems; ``None`` (or 0) for continuous time.
    tol : float or None, optional
        Strip leading numerator coefficients whose relative size (in the frequency scale of
        the denominator) is at most ``tol``, e.g. ``1e-12`` for what ``control.ss2tf`` leaves
        where an exact zero belongs (see :meth:`TransferFunction.strip_leading`). By default
        nothing is stripped: dobkit never drops a coefficient silently, and
        :func:`design_q` refuses a plant whose relative degree such a coefficient makes
        ambiguous, naming it.

    Returns
    -------
    TransferFunction
    """
    g = _tf(*args, dt=dt)
    return g if tol is None else g.strip_leading(tol)


def _tf(*args: Any, dt: float | None = None) -> TransferFunction:
    if len(args) == 2:
        return TransferFunction(args[0], args[1], dt=dt)
    if len(args) == 1:
        (arg,) = args
        if isinstance(arg, str):
            if arg == "s":
                if dt:
                    raise TypeError("tf('s') is continuous; use tf('z', dt=...) for discrete")
                return TransferFunction([1.0, 0.0], [1.0])
            if arg == "z":
                if not dt:
                    raise TypeError("tf('z') needs the sampling time: tf('z', dt=Ts)")
                return TransferFunction([1.0, 0.0], [1.0], dt=dt)
            raise TypeError(f"tf() takes 's' or 'z' as a string, got {arg!r}")
        return as_tf(arg, dt=dt)
    raise TypeError(f"tf() takes 1 or 2 positional arguments, got {len(args)}")


def ss(*args: Any, dt: float | None = None) -> StateSpace:
    """Creates a state-space system, like ``control.ss``.

    Forms
    -----
    ``ss(A, B, C, D)``
        Matrices (scalars and 1-D sequences as ``numpy.atleast_2d``).
    ``ss(sys)``
        A dobkit or python-control state space, or a transfer function (realised in the
        observer canonical form of eqs. 34-38).
    """
    if len(args) == 4:
        return StateSpace(*args, dt=dt)
    if len(args) == 1:
        (arg,) = args
        if isinstance(arg, StateSpace):
            return arg
        converted = _ss_from_control(arg)
        if converted is not None:
            return converted
        return as_tf(arg, dt=dt).to_ss()
    raise TypeError(f"ss() takes 1 or 4 positional arguments, got {len(args)}")


def to_control(sys: TransferFunction | StateSpace) -> Any:
    """The python-control system with the same coefficients (matrices) and timebase.

    Imports ``control`` (a dependency of the ``test`` extra, or install ``control``).
    """
    import control as ct

    if not isinstance(sys, (TransferFunction, StateSpace)):
        raise TypeError(
            f"to_control: expected a dobkit TransferFunction or StateSpace, got "
            f"{type(sys).__name__}"
        )
    dt = 0 if sys.dt is None else sys.dt
    if isinstance(sys, StateSpace):
        return ct.ss(sys.A, sys.B, sys.C, sys.D, dt=dt)
    return ct.tf(sys.num, sys.den, dt=dt)


def _coerce_operand(other: Any, dt: float | None) -> TransferFunction | None:
    """Right-hand operand of TransferFunction arithmetic, or None for NotImplemented.

    Called from the Rust operators for types they do not know natively: numpy real scalars
    and python-control transfer functions.
    """
    if isinstance(other, numbers.Real) and not isinstance(other, bool):
        return TransferFunction([float(other)], [1.0], dt=dt)
    return _from_control(other)
