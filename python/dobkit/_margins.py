"""Stability margins of the DOB loop: gain, phase, delay and modulus, exact (section 2.4).

The DOB loop of Fig. 2 broken at the plant input has the loop gain
``L = P (C + Q P_n^-1) / (1 - Q)`` (``"L"`` of :func:`dobkit.dob_loop`): ``1 + L`` has the loop's
characteristic polynomial as numerator. Its crossovers are the sign changes of the evaluated
``|L| - 1`` and ``Im L`` (with ``Re L < 0``), bisected to rounding between marks placed at the
roots of the crossing polynomials (``|L| = 1`` and ``Im L = 0`` as polynomials in ``w^2``, roots
at every scale): a complex root pair near the axis is never taken for a crossover, and a
crossover is not missed for a root computed off the axis. The modulus margin is the exact peak
of ``1/(1 + L)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from dobkit._core import _data_margins, _margins, _max_cutoff_for_delay
from dobkit.frd import as_frd, frd_loop, is_frd

__all__ = ["Margins", "frd_margins", "margins", "max_cutoff_for_delay"]


@dataclass(frozen=True)
class Margins:
    """Stability margins of a loop gain, each with its angular frequency (rad/s).

    A margin without a crossover of its kind is ``inf`` with frequency ``nan``.

    Attributes
    ----------
    gain : float
        ``1 / |L|`` at the phase crossover (``L`` real negative) where it is smallest; ``L(0)``
        and, in discrete time, ``L(-1)`` (at ``pi / Ts``) count when real negative.
    phase : float
        ``180 + arg L`` in degrees at the gain crossover (``|L| = 1``) where it is smallest.
    delay : float
        Seconds: the smallest ``PM / w`` over the gain crossovers, the largest extra delay
        ``e^(-s T)`` the loop tolerates (0 when a phase margin is not positive).
    modulus : float
        ``min |1 + L|``, the distance of the Nyquist curve from -1.
    gain_omega, phase_omega, delay_omega, modulus_omega : float
        Where each occurs.

    Examples
    --------
    >>> m = dobkit.margins(dobkit.tf([1.0], [1e-3, 0.0]))  # L = 1/(tau s)
    >>> m.phase, m.gain  # no phase crossover: an infinite gain margin
    (90.0, inf)
    """

    gain: float
    gain_omega: float
    phase: float
    phase_omega: float
    delay: float
    delay_omega: float
    modulus: float
    modulus_omega: float


def margins(L: Any) -> Any:
    """Stability margins of the loop gain ``L``, exact (no frequency grid).

    Parameters
    ----------
    L : system or frequency data
        Proper loop gain, continuous or discrete. For the DOB loop use ``dob_loop(...)["L"]``
        or :meth:`dobkit.Loop.margins` (broken at the plant input). Measured data of ``L``
        (:class:`dobkit.FrequencyData`, ``(omega, L)``, ``control.FrequencyResponseData``)
        give the data's margins: crossovers interpolated between samples, the modulus margin
        the smallest sampled ``|1 + L|`` (not exact; :func:`frd_margins` for a DOB loop with a
        measured plant).

    Returns
    -------
    Margins
        One per measurement (a list) for data with several measurements.

    Examples
    --------
    ``P = P_n = 1/s`` with ``Q = 1/(tau s + 1)`` and no outer controller gives
    ``L = 1/(tau s)``, whose delay margin is ``pi tau / 2``:

    >>> import dobkit
    >>> tau = 1e-3
    >>> m = dobkit.margins(dobkit.tf([1.0], [tau, 0.0]))
    >>> round(m.phase, 9), round(m.delay / tau, 12)
    (90.0, 1.570796326795)
    """
    if is_frd(L):
        d = as_frd(L)
        out = [Margins(*_data_margins(d.omega, row)) for row in d.H]
        return out[0] if len(out) == 1 else out
    return Margins(*_margins(L))


def frd_margins(
    P: Any, Q: Any, C: Any = None, *, nominal: Any = None, delay: float = 0.0
) -> list[Margins]:
    """Margins of the DOB loop with a measured plant, broken at the plant input, per measurement.

    ``L = P (Q P_n^-1 + C) / (1 - Q)`` on the data (:func:`dobkit.frd_loop`), its crossovers
    interpolated between samples (data margins, not exact).

    Examples
    --------
    >>> import numpy as np, dobkit
    >>> s = dobkit.tf("s")
    >>> q = dobkit.design_q(1 / s, cutoff=10.0)
    >>> w = np.logspace(-2, 4, 3000)
    >>> (m,) = dobkit.frd_margins((w, 1 / (1j * w)), q)
    >>> round(m.delay * 10.0, 3)  # pi / 2 / cutoff for P = P_n = 1/s
    1.571
    """
    loop = frd_loop(P, Q, C, nominal=nominal, delay=delay)
    return [Margins(*_data_margins(loop.omega, np.ascontiguousarray(row))) for row in loop.L]


def max_cutoff_for_delay(
    plant: Any,
    delay: float,
    *,
    controller: Any = None,
    integrators: int = 1,
    prototype: str = "binomial",
    cutoffs: tuple[float, float] = (1e-2, 1e8),
    rtol: float = 1e-6,
) -> float | None:
    """The largest Q cutoff for which the DOB loop tolerates a plant-input delay (section 2.4).

    Q is designed by :func:`dobkit.design_q` on the nominal ``plant`` at each cutoff; the loop
    (with ``controller``, true plant = nominal) is stable with the delay ``e^(-s T)`` when it
    is internally stable without it and its delay margin (:func:`margins`, exact) exceeds
    ``T``. The first stability boundary above ``cutoffs[0]`` is located on a log grid of 16
    points per decade and bisected to ``rtol``.

    Parameters
    ----------
    plant : system
        The nominal plant ``P_n`` (continuous).
    delay : float
        ``T`` in seconds, >= 0.
    controller : system, optional
        The outer controller ``C`` of Fig. 2.
    integrators : int, default 1
        ``n_i`` of Q (eq. 19).
    prototype : {"binomial", "butterworth"}
        Q's pole prototype.
    cutoffs : (float, float)
        The cutoff range searched, rad/s.
    rtol : float
        Relative tolerance of the boundary.

    Returns
    -------
    float or None
        The boundary in rad/s; ``cutoffs[1]`` when the loop is stable on the whole range;
        None when it is not stable at ``cutoffs[0]``.

    Examples
    --------
    ``P = P_n = 1/(s + 1)`` with ``Q = 1/(s/w + 1)`` has ``L = w/s`` and the delay margin
    ``pi/(2 w)``, so a 1 ms delay allows ``w < pi/2 * 1000``:

    >>> import dobkit
    >>> w = dobkit.max_cutoff_for_delay(dobkit.tf([1.0], [1.0, 1.0]), 1e-3, rtol=1e-9)
    >>> round(w / 1570.7963267948965, 6)
    1.0
    """
    low, high = cutoffs
    return _max_cutoff_for_delay(plant, delay, controller, integrators, prototype, low, high, rtol)
