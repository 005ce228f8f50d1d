"""Robust stability of the DOB loop over plant families (section 2.4, step 6), as proofs.

A :class:`PlantFamily` is a set of true plants: independent interval coefficients, plants whose
coefficients are affine in a few interval parameters, or any function of parameters on a box.
For the first two :func:`robust_stability` is a proof (the edge theorem: zero exclusion of the
value set of the loop's characteristic polynomial, exact at its edges, docs/robust.md); a
function that is not affine in its parameters is sampled, and says so.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from dobkit import _core
from dobkit._args import integer, real
from dobkit._core import AffineFamily, TransferFunction
from dobkit._loop_stability import _stability_degree
from dobkit.exceptions import InvalidValueError
from dobkit.interop import as_tf

__all__ = ["FastPolynomial", "PlantFamily", "RobustVerdict", "fast_polynomial", "robust_stability"]

#: How many points of the box the affine structure of a function family is checked at.
_AFFINE_CHECKS = 64


def _pair(entry: Any, name: str) -> tuple[float, float]:
    """A coefficient entry: a number, or a ``(low, high)`` pair."""
    if isinstance(entry, (tuple, list, np.ndarray)):
        if len(entry) != 2:
            raise InvalidValueError(
                f"{name} must be a number or a (low, high) pair, got {len(entry)} values"
            )
        lo, hi = real(entry[0], f"{name} low"), real(entry[1], f"{name} high")
        if lo > hi:
            raise InvalidValueError(f"the interval of {name} is inverted: low {lo} > high {hi}")
        return lo, hi
    v = real(entry, name)
    return v, v


def _coefficients(plant: Any) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """``(num, den)`` descending of what a family function returns: a system or a pair."""
    if isinstance(plant, tuple) and len(plant) == 2:
        plant = TransferFunction(*plant)
    g = as_tf(plant)
    return np.asarray(g.num, dtype=float), np.asarray(g.den, dtype=float)


def _pad(arrays: Sequence[npt.NDArray[np.float64]]) -> npt.NDArray[np.float64]:
    """Descending coefficient arrays padded with leading zeros to one length, stacked."""
    n = max(a.size for a in arrays)
    return np.array([np.concatenate([np.zeros(n - a.size), a]) for a in arrays])


class PlantFamily:
    """A family of true plants for :func:`robust_stability` (section 2.4, step 6).

    Build one with :meth:`interval`, :meth:`affine` or :meth:`function`. ``certified`` says
    whether verdicts on it are proofs (interval and affine families) or samples.

    Attributes
    ----------
    names : list of str
        The uncertain parameters.
    bounds : dict
        ``name -> (low, high)``.
    certified : bool
        True when the coefficients are affine in the parameters (verdicts are proofs).
    proof : str
        How verdicts are reached: ``"edge theorem"`` or ``"sampled, not proven"``.

    Examples
    --------
    A mass known within 20 %, ``1/(m s^2)`` with ``m`` in ``[1.6, 2.4]``:

    >>> F = dobkit.PlantFamily.interval(num=[1.0], den=[(1.6, 2.4), 0.0, 0.0])
    >>> F.names, F.certified
    (['den[0]'], True)
    """

    def __init__(
        self,
        core: AffineFamily | None,
        bounds: dict[str, tuple[float, float]],
        *,
        function: Callable[..., Any] | None = None,
        grid: int = 9,
        proof: str,
    ) -> None:
        self._core = core
        self._function = function
        self.bounds = bounds
        self.names = list(bounds)
        self.grid = grid
        self.proof = proof
        self.certified = core is not None

    def __repr__(self) -> str:
        box = ", ".join(f"{k} in [{lo:g}, {hi:g}]" for k, (lo, hi) in self.bounds.items())
        return f"PlantFamily({box}; {self.proof})"

    @classmethod
    def interval(cls, num: Sequence[Any], den: Sequence[Any], *, dt: float | None = None) -> Any:
        """Independent interval coefficients, descending (Kharitonov's setting).

        Parameters
        ----------
        num, den : sequence
            Each coefficient a number or a ``(low, high)`` pair, highest power first. The
            uncertain ones are named ``num[k]`` / ``den[k]`` (``k`` counted as given).
        dt : float, optional
            Sampling time of a family of discrete plants (coefficients in ``z``).

        Examples
        --------
        The DO-DAT example: ``P = (s^2 + beta s + 5)/(s + 1)^3``, ``beta`` in ``[-0.2, 2]``.

        >>> import dobkit
        >>> F = dobkit.PlantFamily.interval(num=[1.0, (-0.2, 2.0), 5.0], den=[1, 3, 3, 1])
        >>> F.names, F.certified
        (['num[1]'], True)
        """
        n = [_pair(c, f"num[{k}]") for k, c in enumerate(num)]
        d = [_pair(c, f"den[{k}]") for k, c in enumerate(den)]
        core = AffineFamily.interval(n, d, dt)
        bounds = {
            k: (float(a), float(b)) for k, (a, b) in zip(core.names, core.bounds, strict=True)
        }
        return cls(core, bounds, proof="edge theorem")

    @classmethod
    def affine(cls, f: Callable[..., Any], *, dt: float | None = None, **bounds: Any) -> Any:
        """A family whose coefficients are affine in the parameters of ``f``.

        ``f(**params)`` returns the member plant (a system, or a ``(num, den)`` pair). Its
        affine terms are read at the box centre and one step along each parameter, and checked
        at the vertices and random points of the box; a function that is not affine there is an
        :class:`InvalidValueError` naming the parameter (use :meth:`function`). Write the
        coefficients so that they are affine: ``1/(J s^2)``, not ``(1/J)/s^2``.

        Examples
        --------
        >>> import dobkit
        >>> def plant(J, b):  # 1 / (J s^2 + b s)
        ...     return [1.0], [J, b, 0.0]
        >>> F = dobkit.PlantFamily.affine(plant, J=(0.5, 2.0), b=(0.0, 0.1))
        >>> F.proof
        'edge theorem'
        """
        core, box = _affine_core(f, bounds, dt)
        if isinstance(core, str):
            raise InvalidValueError(f"the family is not affine in its parameters: {core}")
        return cls(core, box, proof="edge theorem")

    @classmethod
    def function(cls, f: Callable[..., Any], *, grid: int = 9, **bounds: Any) -> Any:
        """Any family ``f(**params)`` on a box: certified if it is affine, sampled if not.

        An affine ``f`` (checked at the vertices and random points) gets the proofs of
        :meth:`affine`. Otherwise verdicts sample ``grid`` points per parameter and refine the
        worst by a local search: ``certified`` is False and every verdict says
        "sampled, not proven".

        Examples
        --------
        >>> F = dobkit.PlantFamily.function(lambda m: dobkit.tf([1.0], [m, 0.0, 0.0]), m=(1.6, 2.4))
        >>> F.certified  # affine coefficients: the verdicts are proofs
        True
        >>> stiff = lambda k: dobkit.tf([1.0], [1.0, k * k, 1.0])  # noqa: E731
        >>> G = dobkit.PlantFamily.function(stiff, k=(1.0, 2.0))
        >>> G.certified  # not affine in k: sampled
        False
        """
        if integer(grid, "grid") < 2:
            raise InvalidValueError(
                f"grid must be >= 2 (points per parameter, ends included), got {grid}"
            )
        core, box = _affine_core(f, bounds, None)
        if isinstance(core, str):
            return cls(None, box, function=f, grid=grid, proof="sampled, not proven")
        return cls(core, box, proof="edge theorem (affine structure checked)")

    def member(self, **params: float) -> TransferFunction:
        """The member plant at the given parameter values.

        Examples
        --------
        >>> F = dobkit.PlantFamily.interval(num=[1.0], den=[(1.6, 2.4), 0.0, 0.0])
        >>> F.member(**{"den[0]": 2.0})
        TransferFunction([1.0], [2.0, 0.0, 0.0])
        """
        if set(params) != set(self.names):
            raise InvalidValueError(f"member needs exactly the parameters {self.names}")
        if self._core is not None:
            return self._core.member([real(params[k], k) for k in self.names])
        assert self._function is not None
        return as_tf(self._function(**params))

    def samples(self, grid: int | None = None) -> list[tuple[dict[str, float], TransferFunction]]:
        """Members on a grid of ``grid`` points per parameter (ends included).

        Examples
        --------
        >>> F = dobkit.PlantFamily.interval(num=[1.0], den=[(1.6, 2.4), 0.0, 0.0])
        >>> [params["den[0]"] for params, _ in F.samples(3)]
        [1.6, 2.0, 2.4]
        """
        n = self.grid if grid is None else integer(grid, "grid")
        axes = [np.linspace(lo, hi, n) for lo, hi in self.bounds.values()]
        out = []
        for point in itertools.product(*axes):
            params = dict(zip(self.names, map(float, point), strict=True))
            out.append((params, self.member(**params)))
        return out

    def high_frequency_gain(self) -> tuple[float, float]:
        """``(min, max)`` of the members' high-frequency gain ``lead N / lead D``.

        Exact for certified families (at the vertices); over the samples otherwise.

        Examples
        --------
        >>> F = dobkit.PlantFamily.interval(num=[1.0], den=[(1.6, 2.4), 0.0, 0.0])
        >>> F.high_frequency_gain()  # 1/2.4 .. 1/1.6
        (0.4166666666666667, 0.625)
        """
        if self._core is not None:
            return self._core.high_frequency_gain()
        gains = [_hf_gain(p) for _, p in self.samples()]
        return min(gains), max(gains)

    def relative_degree(self) -> int:
        """The members' relative degree (one for the whole box).

        Examples
        --------
        >>> dobkit.PlantFamily.interval(num=[1.0], den=[(1.6, 2.4), 0.0, 0.0]).relative_degree()
        2
        """
        if self._core is not None:
            return int(self._core.relative_degree)
        degs = {int(p.relative_degree or 0) for _, p in self.samples()}
        if len(degs) != 1:
            raise InvalidValueError(f"the relative degree changes inside the box: {sorted(degs)}")
        return int(degs.pop())


def _hf_gain(p: TransferFunction) -> float:
    num = np.trim_zeros(np.asarray(p.num, dtype=float), "f")
    den = np.trim_zeros(np.asarray(p.den, dtype=float), "f")
    if num.size == 0:
        raise InvalidValueError("a member plant is zero: it has no high-frequency gain")
    return float(num[0] / den[0])


def _box(bounds: dict[str, Any]) -> dict[str, tuple[float, float]]:
    if not bounds:
        raise InvalidValueError("a family needs at least one parameter interval, name=(low, high)")
    out = {}
    for k, v in bounds.items():
        lo, hi = _pair(v, k)
        out[k] = (lo, hi)
    return out


def _affine_core(
    f: Callable[..., Any], bounds: dict[str, Any], dt: float | None
) -> tuple[AffineFamily | str, dict[str, tuple[float, float]]]:
    """The affine family of ``f`` on the box, or a string saying where it is not affine."""
    if not callable(f):
        raise TypeError(f"a family function must be callable, got {type(f).__name__}")
    box = _box(bounds)
    names = list(box)
    lo = np.array([b[0] for b in box.values()])
    hi = np.array([b[1] for b in box.values()])
    c, h = 0.5 * (lo + hi), 0.5 * (hi - lo)

    def coeffs(theta: npt.NDArray[np.float64]) -> tuple[Any, Any]:
        return _coefficients(f(**dict(zip(names, map(float, theta), strict=True))))

    n0, d0 = coeffs(c)
    nt, dt_ = [], []
    for i in range(len(names)):
        step = np.zeros(len(names))
        step[i] = h[i] if h[i] > 0 else 1.0
        ni, di = coeffs(c + step)
        nt.append((_pad([ni, n0])[0] - _pad([n0, ni])[0]) / step[i])
        dt_.append((_pad([di, d0])[0] - _pad([d0, di])[0]) / step[i])
    num_terms = [n0, *nt]
    den_terms = [d0, *dt_]
    num_terms = list(_pad(num_terms))
    den_terms = list(_pad(den_terms))
    # the constant terms at theta = 0: N_0 = N(c) - sum c_i N_i
    num_terms[0] = num_terms[0] - sum(ci * t for ci, t in zip(c, num_terms[1:], strict=True))
    den_terms[0] = den_terms[0] - sum(ci * t for ci, t in zip(c, den_terms[1:], strict=True))
    rng = np.random.default_rng(0)
    m = len(names)
    points = [np.where(np.array(v) == 1, hi, lo) for v in itertools.product((0, 1), repeat=m)][
        :_AFFINE_CHECKS
    ]
    points += [lo + (hi - lo) * rng.random(m) for _ in range(_AFFINE_CHECKS // 4)]
    for theta in points:
        n, d = coeffs(theta)
        want_n = num_terms[0] + sum(t * v for t, v in zip(theta, num_terms[1:], strict=True))
        want_d = den_terms[0] + sum(t * v for t, v in zip(theta, den_terms[1:], strict=True))
        for got, want, what in ((n, want_n, "numerator"), (d, want_d, "denominator")):
            got_p, want_p = _pad([got, want])
            scale = max(np.max(np.abs(want_p)), np.max(np.abs(got_p)), 1e-300)
            if np.max(np.abs(got_p - want_p)) > 1e-9 * scale:
                at = ", ".join(f"{k} = {v:.6g}" for k, v in zip(names, theta, strict=True))
                return f"the {what} at {at} is off its affine interpolation", box
    core = AffineFamily(num_terms, den_terms, list(box.values()), names, dt)
    return core, box


@dataclass(frozen=True)
class RobustVerdict:
    """Robust stability of a DOB loop over a plant family.

    Attributes
    ----------
    stable : bool
        Every member's loop is internally stable.
    certified : bool
        ``stable`` is a proof (edge theorem) rather than a sample.
    margin : float
        The smallest scaling of the parameter box about its centre that contains a member
        on the stability boundary (``> 1`` iff stable; 0 when the centre is unstable; ``inf``
        when none up to 1e6). ``nan`` for sampled families.
    omega : float
        Where that member has its root on the boundary, rad/s (0: DC, ``inf``: a root through
        infinity; ``pi/dt``: ``z = -1``).
    critical : dict
        That member's parameters.
    worst : dict
        The member of the box in the direction of ``critical`` (for sampled families: the
        sample with the smallest loop margin).
    worst_plant : TransferFunction
        The worst member.
    loop_margin : float
        Its loop's stability degree: ``-max Re`` of the characteristic roots (sampled loops:
        ``1 - max |z|``).
    method : str
        ``"edge theorem"`` or ``"sampled, not proven"`` with the number of plants.

    Examples
    --------
    >>> Pn = dobkit.tf([1, 1, 5], [1, 3, 3, 1])
    >>> F = dobkit.PlantFamily.interval(num=[1.0, (-0.2, 2.0), 5.0], den=[1, 3, 3, 1])
    >>> v = dobkit.robust_stability(F, dobkit.tf([1], [0.5, 1]), dobkit.tf([1], [1, 1]), nominal=Pn)
    >>> v.stable, v.certified, v.margin > 1
    (True, True, True)
    >>> v.method
    'edge theorem (1 edges)'
    """

    stable: bool
    certified: bool
    margin: float
    omega: float
    critical: dict[str, float]
    worst: dict[str, float]
    worst_plant: TransferFunction
    loop_margin: float
    method: str
    details: dict[str, Any] = field(default_factory=dict, repr=False)

    def __str__(self) -> str:
        verdict = "stable" if self.stable else "NOT stable"
        worst = ", ".join(f"{k} = {v:.6g}" for k, v in self.worst.items())
        return (
            f"{verdict} ({self.method}): margin {self.margin:.6g}, worst member {worst} "
            f"(loop margin {self.loop_margin:.4g})"
        )


def _loop_margin(P: Any, Q: Any, C: Any, nominal: Any) -> float:
    """The loop's stability degree, as :meth:`dobkit.DefDesign.loop_margin` defines it."""
    return _stability_degree(_core.dob_loop(P, Q, C, nominal=nominal))


def robust_stability(
    plants: PlantFamily,
    Q: Any,
    C: Any = None,
    *,
    nominal: Any = None,
    rtol: float = 1e-6,
) -> RobustVerdict:
    """Robust stability of the DOB loop of ``Q`` (and ``C``) over every plant of a family.

    Section 2.4, step 6 asks for stability against model error. For an interval or affine
    family this is a proof: the loop's characteristic polynomial ``Delta = F_1 D_p + F_2 N_p``
    is linear in the plant's coefficients, so its value set at each frequency is a polygon
    whose edges are the images of the box's edges, and stability of the whole box is the
    centre's plus no edge through 0 at any frequency (zero exclusion, the edge theorem of
    Bartlett, Hollot & Lin; Kharitonov's polytope for interval coefficients). The crossing
    frequencies are roots of polynomials, found exactly; no frequency grid is used.

    Parameters
    ----------
    plants : PlantFamily
        The true plants.
    Q : QFilter or system
        The DOB filter (a system needs ``nominal``).
    C : system, optional
        The feedback controller of Fig. 2.
    nominal : system, optional
        ``P_n`` for a Q that is not a :class:`~dobkit.QFilter`.
    rtol : float
        Relative tolerance of the margin (>= 1e-8).

    Returns
    -------
    RobustVerdict

    Examples
    --------
    The DO-DAT interval example with ``Q = 1/(0.5 s + 1)``, ``C = 1/(s + 1)``:

    >>> import dobkit
    >>> Pn = dobkit.tf([1, 1, 5], [1, 3, 3, 1])
    >>> F = dobkit.PlantFamily.interval(num=[1.0, (-0.2, 2.0), 5.0], den=[1, 3, 3, 1])
    >>> v = dobkit.robust_stability(F, dobkit.tf([1], [0.5, 1]), dobkit.tf([1], [1, 1]), nominal=Pn)
    >>> v.stable, v.certified
    (True, True)
    """
    if not isinstance(plants, PlantFamily):
        raise TypeError(f"plants: expected a PlantFamily, got {type(plants).__name__}")
    if plants._core is not None:
        d = _core._robust_stability(plants._core, Q, C, nominal, real(rtol, "rtol"))
        names = plants.names
        # no critical member when no scaling destabilises (margin inf)
        worst = dict(zip(names, map(float, d["worst"]), strict=True)) if d["worst"].size else {}
        critical = (
            dict(zip(names, map(float, d["critical"]), strict=True)) if d["critical"].size else {}
        )
        member = plants._core.member(d["worst"]) if d["worst"].size else None
        if member is None:
            member = plants._core.member(plants._core.centre)
            worst = dict(zip(names, map(float, plants._core.centre), strict=True))
        return RobustVerdict(
            stable=bool(d["stable"]),
            certified=True,
            margin=float(d["margin"]),
            omega=float(d["omega"]),
            critical=critical,
            worst=worst,
            worst_plant=member,
            loop_margin=_loop_margin(member, Q, C, nominal),
            method=f"edge theorem ({d['edges']} edges)",
            details=d,
        )
    samples = plants.samples()
    scored = [(_loop_margin(p, Q, C, nominal), params) for params, p in samples]
    scored.sort(key=lambda t: t[0])
    best, where = scored[0]
    evaluations = len(scored)
    # a local search from the worst samples: the grid alone is not even a good sample
    for _, start in scored[:3]:
        value, point, n = _refine(plants, start, Q, C, nominal)
        evaluations += n
        if value < best:
            best, where = value, point
    return RobustVerdict(
        stable=best > 0,
        certified=False,
        margin=math.nan,
        omega=math.nan,
        critical={},
        worst=where,
        worst_plant=plants.member(**where),
        loop_margin=best,
        method=f"sampled, not proven ({evaluations} plants)",
    )


def _refine(
    plants: PlantFamily, start: dict[str, float], Q: Any, C: Any, nominal: Any
) -> tuple[float, dict[str, float], int]:
    """Pattern search for the smallest loop margin inside the box, from ``start``."""
    point = dict(start)
    value = _loop_margin(plants.member(**point), Q, C, nominal)
    steps = {k: (hi - lo) / (2 * (plants.grid - 1)) for k, (lo, hi) in plants.bounds.items()}
    n = 1
    for _ in range(60):
        improved = False
        for k, (lo, hi) in plants.bounds.items():
            for sign in (1.0, -1.0):
                trial = dict(point)
                trial[k] = min(hi, max(lo, point[k] + sign * steps[k]))
                if trial[k] == point[k]:
                    continue
                v = _loop_margin(plants.member(**trial), Q, C, nominal)
                n += 1
                if v < value:
                    point, value, improved = trial, v, True
        if not improved:
            steps = {k: s / 2 for k, s in steps.items()}
            if all(
                s <= 1e-9 * max(1.0, abs(hi - lo))
                for s, (lo, hi) in zip(steps.values(), plants.bounds.values(), strict=True)
            ):
                break
    return value, point, n


@dataclass(frozen=True)
class FastPolynomial:
    """Shim & Jo's fast polynomial ``p_f(sigma) = (D_q - N_q)(sigma) + gamma N_q(sigma)``.

    In the time scale of a fast Q (``sigma = s / w0``) a plant of relative degree ``nu`` is
    ``g / s^nu``, so the loop's characteristic equation ``1 - Q + Q P / P_n = 0`` becomes
    ``p_f = 0`` with the high-frequency-gain ratio ``gamma = g / g_n``. At high Q bandwidth the
    loop is stable for every member iff ``p_f`` is Hurwitz for all of the family's ``gamma``
    (with minimum-phase members and a stable nominal outer loop).

    Attributes
    ----------
    base, nq : ndarray
        ``D_q - N_q`` and ``N_q``, descending in ``sigma``.
    w0 : float
        The frequency scale of Q (rad/s).
    stable_ratios : list of (float, float)
        The intervals of ``gamma`` for which ``p_f`` is Hurwitz.
    limits : (float, float) or None
        The interval around the nominal ``gamma = 1``.
    gamma : (float, float) or None
        The family's range of ``gamma`` (exact for certified families).
    hurwitz : bool or None
        ``gamma`` inside ``limits``: the high-bandwidth condition holds for the family.

    Examples
    --------
    >>> s = dobkit.tf("s")
    >>> fp = dobkit.fast_polynomial(dobkit.design_q(1 / s**2, cutoff=1e3, integrators=3))
    >>> fp.base, fp.nq  # (D_q - N_q) and N_q in sigma = s / w0, ascending
    (array([1., 4., 0., 0., 0.]), array([6., 4., 1.]))
    >>> fp.stable_ratios
    [(0.2, inf)]
    """

    base: npt.NDArray[np.float64]
    nq: npt.NDArray[np.float64]
    w0: float
    stable_ratios: list[tuple[float, float]]
    limits: tuple[float, float] | None
    gamma: tuple[float, float] | None
    hurwitz: bool | None

    def coefficients(self, gamma: float) -> npt.NDArray[np.float64]:
        """``p_f`` at ``gamma``, descending in ``sigma = s / w0``.

        Examples
        --------
        >>> s = dobkit.tf("s")
        >>> fp = dobkit.fast_polynomial(dobkit.design_q(1 / s**2, cutoff=1e3, integrators=3))
        >>> fp.coefficients(1.0)  # the nominal gamma = 1: the binomial (sigma + 1)^4
        array([1., 4., 6., 4., 1.])
        """
        g = real(gamma, "gamma")
        n = max(self.base.size, self.nq.size)
        b = np.concatenate([np.zeros(n - self.base.size), self.base])
        q = np.concatenate([np.zeros(n - self.nq.size), self.nq])
        return b + g * q


def fast_polynomial(Q: Any, plants: Any = None) -> FastPolynomial:
    """The high-bandwidth condition of Shim & Jo (Automatica 45, 2009) for Q and a family.

    Parameters
    ----------
    Q : QFilter or system
        A continuous, strictly proper Q. A QFilter's nominal plant gives ``g_n``.
    plants : PlantFamily or list of systems, optional
        The true plants; their high-frequency gains over ``g_n`` give ``gamma``. They must
        have the nominal plant's relative degree.

    Returns
    -------
    FastPolynomial

    Examples
    --------
    Binomial Q with ``rho_q = 2``, ``n_i = 3`` on ``1/(J s^2)`` needs ``J_n / J > 1/5``:

    >>> import dobkit
    >>> s = dobkit.tf("s")
    >>> q = dobkit.design_q(1 / s**2, cutoff=1e3, integrators=3)
    >>> lo, hi = dobkit.fast_polynomial(q).limits
    >>> round(lo, 12), hi
    (0.2, inf)
    """
    base, nq, w0, ratios, limits = _core._fast_polynomial(Q)
    gamma = hurwitz = None
    if plants is not None:
        nominal = getattr(Q, "nominal", None)
        if nominal is None:
            raise InvalidValueError("the ratio gamma needs Q's nominal plant: pass a QFilter")
        gn = _hf_gain(nominal)
        rho_n = nominal.relative_degree
        if isinstance(plants, PlantFamily):
            rho = plants.relative_degree()
            lo, hi = plants.high_frequency_gain()
        else:
            members = [as_tf(p) for p in plants]
            if not members:
                raise InvalidValueError("fast_polynomial: the plant list is empty")
            rhos = {int(p.relative_degree or 0) for p in members}
            if len(rhos) != 1:
                raise InvalidValueError(f"the plants' relative degrees differ: {sorted(rhos)}")
            rho = rhos.pop()
            gains = [_hf_gain(p) for p in members]
            lo, hi = min(gains), max(gains)
        if rho != rho_n:
            raise InvalidValueError(
                f"the family's relative degree {rho} is not the nominal plant's {rho_n}: the "
                "fast dynamics are not p_f"
            )
        a, b = sorted((lo / gn, hi / gn))
        gamma = (a, b)
        hurwitz = limits is not None and limits[0] < a and b < limits[1]
    return FastPolynomial(
        base=np.asarray(base),
        nq=np.asarray(nq),
        w0=float(w0),
        stable_ratios=[(float(a), float(b)) for a, b in ratios],
        limits=None if limits is None else (float(limits[0]), float(limits[1])),
        gamma=gamma,
        hurwitz=hurwitz,
    )
