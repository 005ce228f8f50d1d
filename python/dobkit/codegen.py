"""Code for the drive: the discrete disturbance observer as C99.

The estimator is ``d_hat[k] = (Q P_n^-1) y[k] - (Q z) u[k-1]`` (the DOB of eqs. 1-17 in
discrete time): the drive samples ``y[k]``, calls ``NAME_step(&s, y, u_prev)`` with the
command it applied in the previous sample, and gets ``d_hat[k]``. Each block runs in the delta
operator ``delta = (z - 1)/Ts`` in frequency-normalised observer form, never as a z polynomial
(docs/digital.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
import numpy.typing as npt

from dobkit._core import QFilter, _dob_c, _dob_estimate, _dob_float_bound, _dob_rust

__all__ = ["CCode", "estimate", "float_error_bound", "to_c", "to_rust"]


@dataclass(frozen=True)
class CCode:
    """Generated C99 code: ``NAME.h`` and ``NAME.c``.

    Attributes
    ----------
    name : str
        The C prefix: ``NAME_state``, ``NAME_init``, ``NAME_step``.
    header, source : str
        The contents of ``NAME.h`` and ``NAME.c``.

    Examples
    --------
    >>> P_d = dobkit.c2d(dobkit.tf([1], [2.0, 0, 0]), 1e-3)  # ZOH image of 1/(2 s^2)
    >>> Q = dobkit.design_q(P_d, integrators=2, cutoff=100.0)
    >>> code = dobkit.codegen.to_c(Q, name="servo_dob", real="float")
    >>> code.name, "float servo_dob_step(" in code.header
    ('servo_dob', True)
    """

    name: str
    header: str
    source: str

    def write(self, directory: str | Path) -> tuple[Path, Path]:
        """Writes ``NAME.h`` and ``NAME.c`` into ``directory`` (created if missing).

        Returns
        -------
        (Path, Path)
            The header and source paths.

        Examples
        --------
        >>> import tempfile
        >>> P_d = dobkit.c2d(dobkit.tf([1], [2.0, 0, 0]), 1e-3)
        >>> code = dobkit.codegen.to_c(dobkit.design_q(P_d, integrators=2, cutoff=100.0))
        >>> header, source = code.write(tempfile.mkdtemp())
        >>> header.name, source.name
        ('dob.h', 'dob.c')
        """
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        h, c = d / f"{self.name}.h", d / f"{self.name}.c"
        h.write_text(self.header)
        c.write_text(self.source)
        return h, c


def to_c(dob: QFilter, *, name: str = "dob", real: Literal["double", "float"] = "double") -> CCode:
    """C99 code of the discrete DOB built on ``dob`` (a discrete :class:`~dobkit.QFilter`).

    The interface is::

        typedef struct { ... } NAME_state;
        void NAME_init(NAME_state *s);
        double NAME_step(NAME_state *s, double y, double u_prev);   /* float with real="float" */

    ``NAME_step`` returns ``d_hat`` for this sample from the sampled measurement ``y`` and the
    command applied in the previous sample. No allocation, no libm.

    Parameters
    ----------
    dob : QFilter
        A discrete Q with ``rho_q >= 1`` in z: ``design_q`` on a discrete nominal, or
        ``c2d(q, Ts, "zoh")``. Its nominal ``P_n`` (eq. 20) is the one it was designed for.
    name : str, default "dob"
        The C identifier prefix.
    real : {"double", "float"}
        The floating type. ``"double"`` runs exactly the arithmetic of :func:`estimate`.

    Returns
    -------
    CCode

    Raises
    ------
    TimebaseError
        A continuous-time Q.
    InvalidValueError
        ``rho_q = 0`` in z (a Tustin image: ``d_hat[k]`` would need ``u[k]``), a name that is
        not a C identifier, or ``real`` not one of the two.

    Examples
    --------
    >>> P_d = dobkit.c2d(dobkit.tf([1], [2.0, 0, 0]), 1e-3)  # ZOH image of 1/(2 s^2)
    >>> Q = dobkit.design_q(P_d, integrators=2, cutoff=100.0)
    >>> code = dobkit.codegen.to_c(Q, name="dob")
    >>> "double dob_step(dob_state *s, double y, double u_prev);" in code.header
    True
    """
    if not isinstance(dob, QFilter):
        raise TypeError(f"to_c: expected a discrete dobkit QFilter, got {type(dob).__name__}")
    header, source = _dob_c(dob, name, real)
    return CCode(name=name, header=header, source=source)


def to_rust(dob: QFilter) -> str:
    """The same estimator as a Rust module: ``no_std``, no allocation, ``f64``.

    ``State::new()`` is the estimator at rest and ``State::step(&mut self, y, u_prev)`` returns
    ``d_hat`` for the sample. The statements are those of the C code and of :func:`estimate`,
    in the same order, so all three give the same numbers. Save it as ``NAME.rs`` and declare
    ``mod NAME;`` in a ``#![no_std]`` crate.

    Parameters
    ----------
    dob : QFilter
        A discrete Q, as for :func:`to_c`.

    Returns
    -------
    str
        The module's source.

    Examples
    --------
    >>> P_d = dobkit.c2d(dobkit.tf([1], [2.0, 0, 0]), 1e-3)  # ZOH image of 1/(2 s^2)
    >>> Q = dobkit.design_q(P_d, integrators=2, cutoff=100.0)
    >>> source = dobkit.codegen.to_rust(Q)
    >>> "#![no_std]" in source or "no_std" in source
    True
    """
    if not isinstance(dob, QFilter):
        raise TypeError(f"to_rust: expected a discrete dobkit QFilter, got {type(dob).__name__}")
    return _dob_rust(dob)


def estimate(dob: QFilter, y: npt.ArrayLike, u_prev: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """``d_hat[k] = (Q P_n^-1) y[k] - (Q z) u_prev[k]`` from zero state, as the C code runs it.

    Parameters
    ----------
    dob : QFilter
        A discrete Q, as for :func:`to_c`.
    y, u_prev : array_like
        The sampled measurement and the command of the previous sample, equal lengths.

    Returns
    -------
    numpy.ndarray
        ``d_hat``, one value per sample.

    Examples
    --------
    A constant force of 1 N on the mass from rest, ``y = (k T)^2 / 4`` exactly under ZOH: the
    estimate settles at the force.

    >>> P_d = dobkit.c2d(dobkit.tf([1], [2.0, 0, 0]), 1e-3)  # ZOH image of 1/(2 s^2)
    >>> Q = dobkit.design_q(P_d, integrators=2, cutoff=100.0)
    >>> k = np.arange(2000)
    >>> d_hat = dobkit.codegen.estimate(Q, (k * 1e-3) ** 2 / 4, np.zeros(k.size))
    >>> bool(abs(d_hat[-1] - 1.0) < 1e-9)
    True
    """
    if not isinstance(dob, QFilter):
        raise TypeError(f"estimate: expected a discrete dobkit QFilter, got {type(dob).__name__}")
    return _dob_estimate(dob, y, u_prev)


def float_error_bound(dob: QFilter, y: npt.ArrayLike, u_prev: npt.ArrayLike) -> float:
    """A bound on ``max |d_hat_float - d_hat_double|`` of the ``real="float"`` code here.

    First-order rounding analysis with the unit roundoff ``u = 2**-24``. Each state update of
    the delta-form blocks ``x_i += h (x_{i-1} - a_i x_{n-1} + b_i u)`` injects an error of at
    most ``u (|x_i'| + 7 h T_i)``, with ``T_i`` the magnitudes of the three terms: ``3u T_i``
    for the two products and two sums, ``u h T_i`` for the product by ``h``, ``u T_i`` and
    ``u h T_i`` for ``a_i``, ``b_i`` and ``h`` rounded to single precision (6, with a margin),
    and ``u |x_i'|`` for the add. The errors propagate by the block's own
    dynamics, so they reach the output through the l1 norms of ``C Phi^j e_i``. The bound adds
    the output's roundings, the input's rounding through the block's l1 norm, and the final
    sum. It is computed from the double-precision run on the same ``y`` and ``u_prev``.

    Parameters
    ----------
    dob : QFilter
        A discrete Q, as for :func:`to_c`.
    y, u_prev : array_like
        The signals, as for :func:`estimate`.

    Returns
    -------
    float
        The bound, in the units of ``d_hat``.

    Raises
    ------
    NumericalError
        The impulse response does not decay within 5e7 samples (poles too close to ``z = 1``
        for this bound).

    Examples
    --------
    >>> P_d = dobkit.c2d(dobkit.tf([1], [2.0, 0, 0]), 1e-3)  # ZOH image of 1/(2 s^2)
    >>> Q = dobkit.design_q(P_d, integrators=2, cutoff=100.0)
    >>> k = np.arange(2000)
    >>> y, u = (k * 1e-3) ** 2 / 4, np.zeros(k.size)
    >>> bound = dobkit.codegen.float_error_bound(Q, y, u)
    >>> round(bound, 2)  # N: the float code may differ from the double code by this much
    0.27
    """
    if not isinstance(dob, QFilter):
        raise TypeError(
            f"float_error_bound: expected a discrete dobkit QFilter, got {type(dob).__name__}"
        )
    return _dob_float_bound(dob, y, u_prev)
