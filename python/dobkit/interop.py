"""Conversion between dobkit systems and python-control / plain ``(num, den)`` pairs.

The conversions themselves are in the Rust core (``as_tf``, ``as_system``, ``to_control``
methods); this module adds the ``control.tf`` / ``control.ss`` style factories. python-control
objects are read only when the user has imported ``control``: ``import dobkit`` works without
it, and only ``to_control`` imports it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from dobkit._core import StateSpace, TransferFunction, as_system, as_tf

__all__ = ["as_system", "as_tf", "ss", "tf", "to_control"]


def to_control(sys: TransferFunction | StateSpace, **names: Any) -> Any:
    """The python-control system with the same coefficients (matrices) and timebase.

    The same as ``sys.to_control(**names)``; imports ``control`` (a dependency of the
    ``test`` extra, or install ``control``).

    Parameters
    ----------
    sys : TransferFunction or StateSpace
    **names
        ``inputs=``, ``outputs=``, ``name=`` (and ``states=`` for a state space): the
        python-control system's signal names, as :meth:`TransferFunction.to_control` and
        :meth:`StateSpace.to_control` take them.

    Returns
    -------
    control.TransferFunction or control.StateSpace

    Examples
    --------
    >>> G = dobkit.tf([1], [0.01, 1])
    >>> H = dobkit.to_control(G)
    >>> type(H).__module__, H.dt
    ('control.xferfcn', 0.0)
    >>> back = dobkit.as_tf(H)
    >>> bool(np.array_equal(back.num, G.num) and np.array_equal(back.den, G.den))  # exact
    True
    >>> dobkit.to_control(G, inputs="d", outputs="y").output_labels
    ['y']
    """
    if not isinstance(sys, (TransferFunction, StateSpace)):
        raise TypeError(
            f"to_control: expected a dobkit TransferFunction or StateSpace, got "
            f"{type(sys).__name__}"
        )
    return sys.to_control(**names)


def tf(*args: Any, dt: float | None = None, tol: float | None = None) -> TransferFunction:
    """Creates a transfer function, like ``control.tf``.

    It takes the forms of ``control.tf``:

    ``tf(num, den)``
        Descending coefficients, e.g. ``tf([1], [tau, 1])`` for Q of Eq. (24).
    ``tf(num, den, dt)``
        The same with the sampling time positional, as ``control.tf``.
    ``tf(sys)``
        Conversion of a dobkit or SISO python-control transfer function or a ``(num, den)``
        pair. A :class:`~dobkit.QFilter` becomes a plain transfer function without its design data,
        so that ``c2d(tf(q), Ts)`` discretises the block, where ``c2d(q, Ts)`` keeps the
        design's structure.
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

    Examples
    --------
    >>> dobkit.tf([1], [0.01, 1])
    TransferFunction([1.0], [0.01, 1.0])
    >>> dobkit.tf([1], [1, -0.5], 1e-3).dt  # positional dt, as control.tf
    0.001
    >>> s = dobkit.tf("s")
    >>> (1 / (0.01 * s + 1)).den
    array([0.01, 1.  ])
    """
    g = _tf(*args, dt=dt)
    return g if tol is None else g.strip_leading(tol)


def _tf(*args: Any, dt: float | None = None) -> TransferFunction:
    if len(args) == 3:
        if dt is not None:
            raise TypeError("tf(num, den, dt): give dt positionally or by keyword, not both")
        return TransferFunction(args[0], args[1], dt=args[2])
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
        if isinstance(arg, TransferFunction) and type(arg) is not TransferFunction:
            # a QFilter: the plain function, without the design data
            if dt is not None:
                raise TypeError("tf(sys): sys has its own timebase; dt= is for (num, den)")
            if arg.var == "delta":
                return TransferFunction(arg.delta_num, arg.delta_den, arg.dt, var="delta")
            return TransferFunction(arg.num, arg.den, arg.dt)
        return as_tf(arg, dt=dt)
    raise TypeError(f"tf() takes 1 to 3 positional arguments, got {len(args)}")


def ss(
    *args: Any,
    dt: float | None = None,
    inputs: str | Sequence[str] | None = None,
    outputs: str | Sequence[str] | None = None,
) -> StateSpace:
    """Creates a state-space system, like ``control.ss``.

    It takes the forms of ``control.ss``:

    ``ss(A, B, C, D)``, ``ss(A, B, C, D, dt)``
        Matrices (scalars and 1-D sequences as ``numpy.atleast_2d``), the sampling time
        positional or ``dt=``.
    ``ss(sys)``
        A dobkit, python-control or scipy.signal state space, or a transfer function
        (realised in the observer canonical form of eqs. 34-38).

    Parameters
    ----------
    dt : float or None, optional
        Sampling time; ``None`` (or 0) for continuous time.
    inputs, outputs : str or sequence of str, optional
        Signal names, kept for :meth:`StateSpace.to_control` (python-control's keywords).

    Returns
    -------
    StateSpace

    Examples
    --------
    >>> S = dobkit.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0], [0.5]], [[1.0, 0.0]], [[0.0]])
    >>> S.to_tf().allclose(dobkit.tf([1], [2.0, 0.0, 0.0]))  # 1/(2 s^2)
    True
    >>> dobkit.ss(dobkit.tf([1], [1, 1])).A
    array([[-1.]])
    >>> dobkit.ss(-1.0, 1.0, 1.0, 0.0, inputs="u", outputs="y").to_control().input_labels
    ['u']
    """
    if len(args) in (4, 5):
        if len(args) == 5:
            if dt is not None:
                raise TypeError("ss(A, B, C, D, dt): give dt positionally or by keyword, not both")
            dt = args[4]
        A, B, C, D = args[:4]
        return StateSpace(A, B, C, D, dt=dt, inputs=inputs, outputs=outputs)
    if len(args) == 1:
        (arg,) = args
        converted = as_system(arg, dt=dt)
        sys = converted if isinstance(converted, StateSpace) else converted.to_ss()
        if inputs is None and outputs is None:
            return sys
        return StateSpace(sys.A, sys.B, sys.C, sys.D, sys.dt, inputs=inputs, outputs=outputs)
    raise TypeError(f"ss() takes 1, 4 or 5 positional arguments, got {len(args)}")
