"""Signals for the time-domain engine: time signals and plant-side nonlinear elements.

Time signals (:func:`step`, :func:`ramp`, :func:`sine`, :func:`chirp`, :func:`noise`) are small
immutable values, evaluated in Rust on a time grid (``signal(t)``); they add and scale
(``0.5 * step() + sine(omega=10)``). Anywhere a loop takes a signal it also takes an array
sampled on ``t``, a scalar, or a Python callable ``f(t) -> array``.

The plant-side elements of real mechanical systems, which the paper names as the reason DOBs
exist, act on the plant input ``u_p`` of :class:`dobkit.Loop`: :class:`Friction` (Coulomb +
viscous, exact sign or smoothed) opposes the velocity, :class:`Cogging` is periodic in the
position, :class:`Saturation` limits the command. Give friction and cogging in the ``d``
argument of :meth:`dobkit.Loop.simulate` (alone or in a list with time signals), saturation as
``saturation=``. Frequencies are angular (rad/s) throughout.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from dobkit import _core
from dobkit._args import integer, real, real_array
from dobkit.exceptions import DimensionError, InvalidValueError

__all__ = [
    "Cogging",
    "Friction",
    "Saturation",
    "Signal",
    "chirp",
    "noise",
    "ramp",
    "sample",
    "sine",
    "step",
]


class Signal:
    """A time signal evaluated in Rust; ``signal(t)`` gives its values on ``t``.

    Examples
    --------
    >>> from dobkit import signals
    >>> d = signals.step(1.0, t0=0.1) + signals.sine(0.2, omega=10 * np.pi)
    >>> bool(np.allclose(d(np.array([0.0, 0.1, 0.15])), [0.0, 1.0, 0.8]))
    True
    """

    def _spec(self) -> tuple[Any, ...]:
        raise NotImplementedError

    def __post_init__(self) -> None:
        _core.check_signal(self._spec())

    def __call__(self, t: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """The signal sampled at the time points ``t``."""
        return _core.sample_signal(self._spec(), real_array(t, "t"))

    # numpy defers to Signal's operators, which refuse arrays (TypeError): a Signal is a
    # function of t, an array is samples on some grid, and their sum is not defined.
    __array_ufunc__ = None

    def __add__(self, other: object) -> Signal:
        if isinstance(other, Signal):
            return _Sum(((1.0, self), (1.0, other)))
        if isinstance(other, numbers.Number) and not isinstance(other, bool) and other == 0:
            return self  # sum() starts from 0
        return NotImplemented

    __radd__ = __add__

    def __sub__(self, other: object) -> Signal:
        if isinstance(other, Signal):
            return _Sum(((1.0, self), (-1.0, other)))
        return NotImplemented

    def __mul__(self, k: object) -> Signal:
        if isinstance(k, (int, float)) and not isinstance(k, bool):
            return _Sum(((float(k), self),))
        return NotImplemented

    __rmul__ = __mul__

    def __neg__(self) -> Signal:
        return _Sum(((-1.0, self),))


@dataclass(frozen=True)
class _Step(Signal):
    amplitude: float
    t0: float

    def _spec(self) -> tuple[Any, ...]:
        return ("step", self.amplitude, self.t0)


@dataclass(frozen=True)
class _Ramp(Signal):
    slope: float
    t0: float

    def _spec(self) -> tuple[Any, ...]:
        return ("ramp", self.slope, self.t0)


@dataclass(frozen=True)
class _Sine(Signal):
    amplitude: float
    omega: float
    phase: float

    def _spec(self) -> tuple[Any, ...]:
        return ("sine", self.amplitude, self.omega, self.phase)


@dataclass(frozen=True)
class _Chirp(Signal):
    amplitude: float
    omega0: float
    omega1: float
    t1: float

    def _spec(self) -> tuple[Any, ...]:
        return ("chirp", self.amplitude, self.omega0, self.omega1, self.t1)


@dataclass(frozen=True)
class _Noise(Signal):
    rms: float
    bandwidth: float
    seed: int
    components: int

    def _spec(self) -> tuple[Any, ...]:
        return ("noise", self.rms, self.bandwidth, self.seed, self.components)


@dataclass(frozen=True)
class _Sum(Signal):
    terms: tuple[tuple[float, Signal], ...]

    def _spec(self) -> tuple[Any, ...]:
        return ("sum", [(g, s._spec()) for g, s in self.terms])


def step(amplitude: float = 1.0, t0: float = 0.0) -> Signal:
    """``amplitude`` for ``t >= t0``, 0 before.

    Examples
    --------
    >>> dobkit.signals.step(2.0, t0=0.5)(np.array([0.0, 0.5, 1.0]))
    array([0., 2., 2.])
    """
    return _Step(real(amplitude, "amplitude"), real(t0, "t0"))


def ramp(slope: float = 1.0, t0: float = 0.0) -> Signal:
    """``slope (t - t0)`` for ``t >= t0``, 0 before.

    Examples
    --------
    >>> dobkit.signals.ramp(2.0, t0=1.0)(np.array([0.0, 1.0, 2.5]))
    array([0., 0., 3.])
    """
    return _Ramp(real(slope, "slope"), real(t0, "t0"))


def sine(amplitude: float = 1.0, omega: float = 1.0, phase: float = 0.0) -> Signal:
    """``amplitude sin(omega t + phase)``, ``omega`` in rad/s.

    Examples
    --------
    >>> x = dobkit.signals.sine(2.0, omega=np.pi)(np.array([0.0, 0.5]))
    >>> bool(np.allclose(x, [0.0, 2.0]))
    True
    """
    return _Sine(real(amplitude, "amplitude"), real(omega, "omega"), real(phase, "phase"))


def chirp(amplitude: float = 1.0, *, omega0: float, omega1: float, t1: float) -> Signal:
    """Linear chirp: instantaneous frequency from ``omega0`` at ``t = 0`` to ``omega1`` at ``t1``.

    ``amplitude sin(omega0 t + (omega1 - omega0) t^2 / (2 t1))``, rad/s.

    Examples
    --------
    >>> c = dobkit.signals.chirp(omega0=1.0, omega1=10.0, t1=1.0)
    >>> t = np.array([0.0, 0.5])
    >>> bool(np.allclose(c(t), np.sin(1.0 * t + 9.0 * t**2 / 2)))
    True
    """
    return _Chirp(
        real(amplitude, "amplitude"), real(omega0, "omega0"), real(omega1, "omega1"), real(t1, "t1")
    )


def noise(rms: float, *, bandwidth: float, seed: int = 0, components: int = 64) -> Signal:
    """Band-limited noise with a seed: reproducible on every machine and thread count.

    A sum of ``components`` sinusoids with frequencies uniform in ``(0, bandwidth]`` rad/s and
    uniform phases, drawn from ``seed`` (SplitMix64), each of amplitude ``rms sqrt(2/k)``: mean
    square ``rms**2``, no power above ``bandwidth``, and a continuous function of ``t``.

    Examples
    --------
    >>> n = dobkit.signals.noise(0.1, bandwidth=100.0, seed=7)
    >>> t = np.linspace(0.0, 10.0, 100001)
    >>> x = n(t)
    >>> bool(np.array_equal(x, n(t)))  # reproducible
    True
    >>> bool(abs(np.sqrt(np.mean(x**2)) - 0.1) < 0.02)  # rms, from 64 components
    True
    """
    return _Noise(
        real(rms, "rms"),
        real(bandwidth, "bandwidth"),
        integer(seed, "seed"),
        integer(components, "components"),
    )


@dataclass(frozen=True)
class Friction:
    """Friction opposing the plant velocity ``v``: ``F = coulomb sgn(v) + viscous v``.

    ``smoothing=None`` uses the exact sign (0 at rest); ``smoothing=v_s`` uses
    ``tanh(v / v_s)``. There is no stiction state: with the exact sign a mass pushed by less
    than ``coulomb`` chatters about zero velocity and creeps by O(h) per step instead of
    sticking (first-order accurate there; RK4's fourth order holds between reversals), so use
    a fine step or the smoothed law when the rest phases matter. The plant sees
    ``u_p = sat(u) + d - F(v) + cogging(y)``; the velocity is the plant state ``y'`` (relative
    degree >= 2, as for ``1/(m s^2)``).

    Examples
    --------
    A 2 kg mass pushed by 1 N against 0.5 N of Coulomb friction (no controller, no DOB)
    accelerates at 0.25 m/s^2, ``y = t^2 / 8``:

    >>> from dobkit import signals
    >>> signals.Friction(coulomb=0.5, viscous=0.1)
    Friction(coulomb=0.5, viscous=0.1, smoothing=None)
    >>> t = np.linspace(0.0, 1.0, 1001)
    >>> run = dobkit.Loop(dobkit.tf([1], [2.0, 0, 0])).simulate(
    ...     t, r=1.0, d=[signals.Friction(coulomb=0.5)]
    ... )
    >>> bool(abs(run.y[-1] - 1 / 8) < 1e-4)  # the first step starts at rest, where sgn(0) = 0
    True
    """

    coulomb: float = 0.0
    viscous: float = 0.0
    smoothing: float | None = None

    def __post_init__(self) -> None:
        _core.check_nonlinear(friction=self._args())

    def _args(self) -> tuple[float, float, float | None]:
        smoothing = None if self.smoothing is None else real(self.smoothing, "smoothing")
        return (real(self.coulomb, "coulomb"), real(self.viscous, "viscous"), smoothing)


@dataclass(frozen=True)
class Cogging:
    """Position-periodic cogging force ``amplitude sin(2 pi y / period + phase)`` on the plant.

    Examples
    --------
    >>> dobkit.signals.Cogging(amplitude=0.2, period=0.01)
    Cogging(amplitude=0.2, period=0.01, phase=0.0)
    """

    amplitude: float
    period: float
    phase: float = 0.0

    def __post_init__(self) -> None:
        _core.check_nonlinear(cogging=self._args())

    def _args(self) -> tuple[float, float, float]:
        return (
            real(self.amplitude, "amplitude"),
            real(self.period, "period"),
            real(self.phase, "phase"),
        )


@dataclass(frozen=True)
class Saturation:
    """Actuator saturation ``|u| <= limit`` on the plant command.

    The DOB is fed the applied (saturated) command, as a drive that knows its current limit
    does; fed the unsaturated one it would take the deficit for a disturbance and wind up.

    Examples
    --------
    >>> P = dobkit.tf([1], [2.0, 0, 0])
    >>> Q = dobkit.design_q(P, integrators=2, cutoff=100.0)
    >>> loop = dobkit.Loop(P, dob=Q, controller=dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3))
    >>> t = np.linspace(0.0, 0.5, 501)
    >>> run = loop.simulate(t, r=1.0, saturation=dobkit.signals.Saturation(50.0))
    >>> float(np.abs(run.u).max()) > 50.0, float(np.abs(run.u_p).max())
    (True, 50.0)
    """

    limit: float

    def __post_init__(self) -> None:
        _core.check_nonlinear(saturation=real(self.limit, "saturation limit"))


SignalLike = Signal | npt.ArrayLike | Callable[[npt.NDArray[np.float64]], Any] | None


def sample(signal: SignalLike, t: npt.NDArray[np.float64], what: str = "signal") -> Any:
    """``signal`` on the grid ``t``: a Signal, a callable, a scalar or an array of len(t).

    Examples
    --------
    >>> t = np.array([0.0, 0.5, 1.0])
    >>> dobkit.signals.sample(2.0, t), dobkit.signals.sample(lambda t: t**2, t)
    (array([2., 2., 2.]), array([0.  , 0.25, 1.  ]))
    """
    t = real_array(t, "t")
    if signal is None:
        return None
    if isinstance(signal, Signal):
        return signal(t)
    if callable(signal):
        v = real_array(signal(t), f"{what} (the callable's values)")
        if v.ndim == 0:
            return np.full(t.shape, float(v))
        if v.shape != t.shape:
            raise DimensionError(f"{what}: the callable gave shape {v.shape} for t of {t.shape}")
        return v
    v = real_array(signal, what)
    if v.ndim == 0:
        return np.full(t.shape, float(v))
    return v


def split_disturbance(
    d: Any, t: npt.NDArray[np.float64]
) -> tuple[Any, Friction | None, list[Cogging]]:
    """Separates the plant-side elements from the time signals in ``d`` (one item or a list)."""
    items: Sequence[Any]
    is_list = isinstance(d, (list, tuple)) and any(
        isinstance(x, (Friction, Cogging, Signal)) or callable(x) for x in d
    )
    items = list(d) if is_list else [d]
    friction: Friction | None = None
    cogging: list[Cogging] = []
    parts: list[Any] = []
    for x in items:
        if isinstance(x, Friction):
            if friction is not None:
                raise InvalidValueError(
                    "d: give at most one Friction (it already sums Coulomb and viscous parts)"
                )
            friction = x
        elif isinstance(x, Cogging):
            cogging.append(x)
        elif isinstance(x, Saturation):
            raise InvalidValueError("d: saturation acts on the command; pass saturation=...")
        elif x is not None:
            parts.append(np.asarray(sample(x, t, "d"), dtype=float))
    for v in parts:
        if v.shape != t.shape:
            raise DimensionError(f"d: a part has shape {v.shape}, the time grid {t.shape}")
    signal = None
    if parts:
        signal = parts[0] if len(parts) == 1 else np.sum(parts, axis=0)
    return signal, friction, cogging
