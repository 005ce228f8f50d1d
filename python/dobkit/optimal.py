"""Optimal Q filters: the paper's open step 5 (section 2.4) answered by optimisation.

The structure of eqs. (18)-(22) fixes ``n_i``, ``rho_q`` and ``N_u``; what is left free is the
denominator of Q. :func:`optimal_q` chooses it to minimise the peaks ``max(||Q||, ||1 - Q||)``
or the low-frequency ``|1 - Q|``, under bounds on rejection, roll-off, peaks, a robust-stability
weight and noise amplification. Each step is a second-order cone program (the convex-concave
procedure on the gridded requirements, solved by clarabel); the result is verified with exact
peak gains, never with the grid (docs/optimal.md).
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from dobkit import _core
from dobkit._args import integer, real
from dobkit._core import QFilter
from dobkit.exceptions import InvalidValueError

__all__ = ["OptimalQ", "OptimalReport", "RequirementCheck", "optimal_q"]

_DESCRIBE = {
    "rejection": "|1 - Q(j{w})| <= {b}",
    "roll_off": "|Q(j{w})| <= {b}",
    "q_peak": "||Q|| <= {b}",
    "one_minus_peak": "||1 - Q|| <= {b}",
    "weight": "||W Q|| < 1",
    "noise": "|Q/P_n| <= {b} above {w} rad/s",
    "slowest_pole": "min |pole| >= {b} rad/s",
}


@dataclass(frozen=True)
class RequirementCheck:
    """One requirement of :func:`optimal_q`, checked exactly on the result.

    Attributes
    ----------
    kind : str
        ``"rejection"``, ``"roll_off"``, ``"q_peak"``, ``"one_minus_peak"``, ``"weight"``,
        ``"noise"`` or ``"slowest_pole"``.
    omega : float
        The requirement's frequency (rad/s), or where the exact peak is (``inf`` at infinity).
    bound : float
        The bound (1 for the weight, which must stay strictly below it).
    value : float
        The exact value on the result: ``|1 - Q(j omega)|``, ``|Q(j omega)|``, or a peak gain
        by :func:`dobkit.peak_gain` (over ``w >= omega`` for the noise bound).
    holds : bool
        ``value <= bound`` (``< 1`` for the weight; ``>=`` for the slowest pole, whose value
        is the smallest pole magnitude).
    active : bool
        The requirement limits the design (``value`` within 1e-4 of the bound).

    Examples
    --------
    >>> s = dobkit.tf("s")
    >>> q, report = dobkit.optimal_q(
    ...     1 / (2 * s**2), integrators=2, rejection=(1.0, 0.03), roll_off=(100.0, 0.01)
    ... )
    >>> check = report.checks[0]
    >>> check.kind, check.holds, check.active
    ('rejection', True, True)
    >>> bool(abs(abs(1 - q.frequency_response([1.0])[0]) - check.value) < 1e-15)
    True
    """

    kind: str
    omega: float
    bound: float
    value: float
    holds: bool
    active: bool

    def __str__(self) -> str:
        what = _DESCRIBE[self.kind].format(w=f"{self.omega:.6g}", b=f"{self.bound:.6g}")
        flag = ("holds" if self.holds else "VIOLATED") + (", active" if self.active else "")
        return f"{self.kind:15s} {what:32s} value {self.value:.6g} ({flag})"


@dataclass(frozen=True)
class OptimalReport:
    """What :func:`optimal_q` did, and the result's exact figures.

    Attributes
    ----------
    objective : float
        The objective on the result, exact: ``max(||Q||, ||1 - Q||)`` (peak gains) or
        ``max_k |1 - Q(j w_k)|``.
    grid_objective : float
        The objective on the final frequency grid (at most ``objective``).
    initial_objective : float
        The exact objective of the prototype the iteration started from.
    initial_feasible : bool
        Whether that prototype meets every requirement exactly.
    initial_prototype, initial_cutoff : str, float
        That prototype (binomial, Butterworth, or real poles a decade apart) and its cutoff
        in rad/s: the best by the gridded requirements first and the objective second, over
        61 cutoffs.
    q_peak, one_minus_peak : tuple of float
        ``(||Q||, omega)`` and ``(||1 - Q||, omega)``, exact.
    checks : list of RequirementCheck
        Every requirement, checked exactly.
    iterations : int
        Convex steps (cone programs) solved.
    refinements : int
        Times the grid was refined from the exact check.
    grid_points : int
        Frequencies on the final grid.
    converged : bool
        The iteration stopped at a stationary point (not at ``max_iter``).
    certified : bool
        Every requirement holds exactly and the iteration converged to a stationary point:
        the certificate of the result (a run cut off by ``max_iter`` is not certified).

    Examples
    --------
    >>> s = dobkit.tf("s")
    >>> q, report = dobkit.optimal_q(
    ...     1 / (2 * s**2), integrators=2, rejection=(1.0, 0.03), roll_off=(100.0, 0.01)
    ... )
    >>> report.converged, report.initial_prototype
    (True, 'butterworth')
    >>> abs(report.q_peak[0] - dobkit.peak_gain(q)[0]) < 1e-12  # exact, not the grid's
    True
    """

    objective: float
    grid_objective: float
    initial_objective: float
    initial_feasible: bool
    initial_prototype: str
    initial_cutoff: float
    q_peak: tuple[float, float]
    one_minus_peak: tuple[float, float]
    checks: list[RequirementCheck] = field(default_factory=list)
    iterations: int = 0
    refinements: int = 0
    grid_points: int = 0
    converged: bool = False
    certified: bool = False

    @property
    def active(self) -> list[RequirementCheck]:
        """The requirements that limit the design."""
        return [c for c in self.checks if c.active]

    def __str__(self) -> str:
        lines = [
            f"objective {self.objective:.6g} (exact; {self.grid_objective:.6g} on the grid); "
            f"started from the {self.initial_prototype} Q at {self.initial_cutoff:.4g} rad/s: "
            f"{self.initial_objective:.6g}, "
            + ("feasible" if self.initial_feasible else "violating a requirement"),
            f"||Q|| = {self.q_peak[0]:.6g} at {self.q_peak[1]:.4g} rad/s, "
            f"||1 - Q|| = {self.one_minus_peak[0]:.6g} at {self.one_minus_peak[1]:.4g} rad/s",
            *(f"  {c}" for c in self.checks),
            f"{self.iterations} convex steps, {self.refinements} grid refinements, "
            f"{self.grid_points} frequencies; "
            + ("converged" if self.converged else "stopped at max_iter")
            + (
                "; certified (every requirement holds exactly, at a stationary point)"
                if self.certified
                else ""
            ),
        ]
        return "\n".join(lines)


class OptimalQ(NamedTuple):
    """The result of :func:`optimal_q`: ``q, report = dobkit.optimal_q(...)``.

    Examples
    --------
    >>> s = dobkit.tf("s")
    >>> q, report = dobkit.optimal_q(
    ...     1 / (2 * s**2), integrators=2, rejection=(1.0, 0.03), roll_off=(100.0, 0.01)
    ... )
    >>> q.order, report.certified
    (3, True)
    """

    q: QFilter
    report: OptimalReport


def _pairs(value: Any, name: str) -> list[tuple[float, float]]:
    """``None``, one ``(omega, bound)`` pair, or an iterable of them."""
    if value is None:
        return []
    arr = value
    if isinstance(arr, np.ndarray) and arr.ndim in (1, 2) and arr.shape[-1] == 2:
        arr = arr.reshape(-1, 2).tolist()
    if isinstance(arr, (tuple, list)) and len(arr) == 2 and not isinstance(arr[0], Iterable):
        arr = [arr]
    if not isinstance(arr, Iterable) or isinstance(arr, (str, bytes)):
        raise TypeError(f"{name}: expected (omega, bound) pairs, got {type(value).__name__}")
    out = []
    for k, pair in enumerate(arr):
        if not isinstance(pair, (tuple, list, np.ndarray)) or len(pair) != 2:
            raise TypeError(f"{name}[{k}]: expected an (omega, bound) pair, got {pair!r}")
        out.append(
            (
                real(pair[0], f"{name}[{k}] omega", finite=False),
                real(pair[1], f"{name}[{k}] bound", finite=False),
            )
        )
    return out


def _bound(value: Any, name: str) -> float | None:
    return None if value is None else real(value, name, finite=False)


def _frequencies(value: Any) -> list[float]:
    if value is None:
        return []
    if isinstance(value, (int, float, np.number)) and not isinstance(value, bool):
        return [real(value, "at", finite=False)]
    return [real(v, f"at[{k}]", finite=False) for k, v in enumerate(value)]


def optimal_q(
    plant: Any,
    *,
    integrators: int = 1,
    relative_degree: int | None = None,
    order: int | None = None,
    unstable_zeros: Any = "auto",
    delay: int = 0,
    objective: str = "min_peaks",
    at: Any = None,
    rejection: Any = None,
    roll_off: Any = None,
    q_peak: float | None = None,
    one_minus_peak: float | None = None,
    weight: Any = None,
    noise: Any = None,
    slowest_pole: float | None = None,
    grid: int = 200,
    max_iter: int = 300,
) -> OptimalQ:
    """Chooses the poles of Q (section 2.4, step 5) by optimisation, with an exact certificate.

    The structure of eqs. (18)-(22) is fixed by ``integrators`` (``n_i``), ``relative_degree``
    (``rho_q``) and the plant's unstable zeros (``N_u``); the denominator
    ``F = 1 + f_1 s + ... + f_nq s^nq`` is chosen, and the numerator follows from eq. (21),
    so ``1 - Q`` keeps ``s^n_i`` (``(z - 1)^n_i``) exactly and ``Q P_n^-1`` stays proper and
    stable. On a frequency grid each requirement is ``|A| <= b |F|`` with ``A`` and ``F``
    linear in the coefficients; replacing ``|F|`` by its tangent at the current ``F`` makes
    each step a second-order cone program whose solution meets every gridded requirement and
    improves the objective (solved by clarabel). Exact peak gains then decide where the grid
    must be refined, and the report states the exact value of every requirement.

    Parameters
    ----------
    plant : system
        The nominal plant ``P_n`` (eq. 20): continuous, or discrete (its ZOH image, from
        :func:`dobkit.c2d`) for a digital DOB designed in ``delta = (z - 1)/dt``.
    integrators : int, default 1
        ``n_i``: integrators of ``1/(1 - Q)`` (eq. 19).
    relative_degree : int, optional
        ``rho_q >= rho_p``; default ``rho_p``.
    order : int, optional
        ``n_q``; must be eq. (22)'s ``n_i + rho_q + n_u - 1`` (the structure whose poles are
        optimised; given only as a check).
    unstable_zeros, delay
        As in :func:`dobkit.design_q`.
    objective : {"min_peaks", "max_rejection"}
        ``"min_peaks"`` minimises ``max(||Q||_inf, ||1 - Q||_inf)``, the paper's question;
        ``"max_rejection"`` minimises ``max_k |1 - Q(j w_k)|`` over the frequencies ``at``.
    at : float or sequence of float
        The frequencies (rad/s) of ``"max_rejection"``.
    rejection : (omega, bound) or sequence of them
        ``|1 - Q(j omega)| <= bound``: the disturbance is rejected by ``bound`` at ``omega``.
    roll_off : (omega, bound) or sequence of them
        ``|Q(j omega)| <= bound``: noise and unmodelled dynamics are filtered at ``omega``.
    q_peak : float, optional
        ``||Q||_inf <= q_peak`` (``>= 1``: ``Q(0) = 1``).
    one_minus_peak : float, optional
        ``||1 - Q||_inf <= one_minus_peak`` (``>= 1`` in continuous time: ``Q(j inf) = 0``).
    weight : system, optional
        A proper stable ``W`` with ``||W Q||_inf < 1``: robust stability for multiplicative
        plant uncertainty ``|Delta| <= |W|`` (section 2.4; :func:`dobkit.fit_weight` gives
        one from measured data). In the plant's timebase.
    noise : (omega, bound) or sequence of them
        ``|Q P_n^-1(j w)| <= bound`` for every ``w >= omega``: how much measurement noise
        above ``omega`` reaches the estimate (for ``P_n = 1/(m s^2)`` it grows as ``m w^2``
        until Q rolls off).
    slowest_pole : float, optional
        Every pole of Q at least this fast (rad/s; its magnitude in ``s``, or in ``delta``):
        how quickly the disturbance estimate settles. ``"max_rejection"`` without it can run
        into a slow pole-zero pair, which lowers ``|1 - Q|`` at every frequency above it while
        the estimate settles ever slower.
    grid : int, default 200
        Log-spaced grid frequencies (the requirement frequencies are added); the result does
        not depend on the grid for its certificate.
    max_iter : int, default 300
        Convex steps at most.

    Returns
    -------
    OptimalQ
        ``(q, report)``: the :class:`~dobkit.QFilter` (every check, plot and simulation
        applies; it pickles by its denominator) and an :class:`OptimalReport` with the exact
        objective, every requirement's exact value, and whether all hold (``certified``).

    Warns
    -----
    RuntimeWarning
        When the result is not certified: a requirement fails its exact check after the grid
        refinements (the report says which), or the iteration stopped at ``max_iter``.

    Raises
    ------
    InfeasibleError
        A requirement that cannot hold (by a closed form: ``q_peak < 1``, ``|W(0)| >= 1``,
        ``one_minus_peak < 1``), or that no Q of this structure meeting it was found; the
        message names the requirement and by how much the closest design misses it.
    InvalidValueError
        Bad frequencies or bounds (NaN, ``<= 0``, above ``pi/dt``); a problem without an
        optimum: no frequency requirement at all (every peak is invariant under
        ``s -> a s``), or one that lets a pole of Q run away (the peaks fall towards 1 as a
        pole goes to infinity: bound the roll-off; or towards 0: bound ``slowest_pole``),
        found when the pole leaves the requirements' range 300x, or when the iteration ends at
        ``max_iter`` with it still moving steadily away;
        ``order`` other than eq. (22)'s.
    TimebaseError
        A weight in another timebase than the plant.

    Notes
    -----
    ``min_peaks`` needs a bound on each side of the bandwidth: without a roll-off (or noise)
    bound the infimum of the peaks is 1, approached as a pole of Q goes to infinity (for
    ``n_i = 1``: ``Q = 1/(tau^2 s^2 + 2 zeta tau s + 1)`` has peaks falling to 1 as
    ``zeta -> inf``), and a ``-3 dB`` bandwidth does not prevent it. The design is a local
    optimum of a non-convex problem, started from the best of up to four prototypes (binomial,
    Butterworth, real poles a decade apart); each step is convex and the objective never
    increases.

    Examples
    --------
    The mass ``1/(2 s^2)`` with ``n_i = 2`` (an order-3 Q), rejecting 97 % at 1 rad/s and
    attenuating 99 % at 100 rad/s, with the smallest peaks:

    >>> import dobkit
    >>> s = dobkit.tf("s")
    >>> q, report = dobkit.optimal_q(
    ...     1 / (2 * s**2), integrators=2, rejection=(1.0, 0.03), roll_off=(100.0, 0.01)
    ... )
    >>> round(report.objective, 4), report.certified
    (2.0217, True)
    >>> [c.kind for c in report.active]
    ['rejection', 'roll_off']
    """
    if not isinstance(objective, str):
        raise TypeError(f"objective: expected a str, got {type(objective).__name__}")
    counts = {"grid": grid, "max_iter": max_iter}
    if order is not None:
        counts["order"] = order
    for name, v in counts.items():
        if integer(v, name) < 1:
            raise InvalidValueError(f"{name} must be >= 1, got {v}")
    q, r = _core._optimal_q(
        plant,
        integer(integrators, "integrators"),
        None if relative_degree is None else integer(relative_degree, "relative_degree"),
        order,
        unstable_zeros,
        integer(delay, "delay"),
        objective,
        _frequencies(at),
        _pairs(rejection, "rejection"),
        _pairs(roll_off, "roll_off"),
        _bound(q_peak, "q_peak"),
        _bound(one_minus_peak, "one_minus_peak"),
        weight,
        _pairs(noise, "noise"),
        _bound(slowest_pole, "slowest_pole"),
        grid,
        max_iter,
    )
    checks = [RequirementCheck(**c) for c in r.pop("checks")]
    report = OptimalReport(**r, checks=checks)
    failed = "; ".join(str(c) for c in report.checks if not c.holds)
    if failed:
        warnings.warn(
            f"optimal_q: the result is not certified, a requirement does not hold exactly: "
            f"{failed}. Relax it, or raise max_iter",
            RuntimeWarning,
            stacklevel=2,
        )
    elif not report.converged:
        warnings.warn(
            "optimal_q: the iteration stopped before converging (max_iter, or the solver gave "
            "no step): every requirement holds exactly, but the result is not certified as "
            "an optimum; raise max_iter",
            RuntimeWarning,
            stacklevel=2,
        )
    return OptimalQ(q, report)
