"""The DOB loop with a measured plant: frequency-response data (section 2.4).

An engineer's plant model is usually a measured frequency response. ``FrequencyData`` holds one
or more measurements on one frequency grid (from ``control.FrequencyResponseData``, an
``(omega, H)`` pair or arrays). The analysis functions take it in place of the true plant ``P``:
the loop's sensitivities on the data, Nyquist stability, the multiplicative uncertainty against
``P_n`` with the robust check of section 2.4, and a fitted upper-bound weight ``W(s)``.
The models (Q, ``Q P_n^-1``, C) are evaluated exactly; only ``P`` is data.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from dobkit import _core
from dobkit._args import integer, real, real_array
from dobkit._core import TransferFunction
from dobkit.exceptions import DimensionError, InvalidValueError
from dobkit.interop import as_tf

__all__ = [
    "FrdAnalysis",
    "FrdLoop",
    "FrequencyData",
    "NyquistVerdict",
    "as_frd",
    "fit_weight",
    "frd_analysis",
    "frd_loop",
    "multiplicative_uncertainty",
    "nyquist_stability",
]


class FrequencyData:
    """Frequency-response measurements of a plant on one grid.

    Parameters
    ----------
    omega : array_like
        Frequencies in rad/s, at least 2, positive and strictly increasing (measured grids
        need not be uniform).
    H : array_like
        Complex responses, shape ``(len(omega),)`` for one measurement or
        ``(n_measurements, len(omega))`` for a set.

    Examples
    --------
    >>> import numpy as np, dobkit
    >>> w = np.logspace(-1, 2, 50)
    >>> data = dobkit.FrequencyData(w, 1 / (1j * w + 1))
    >>> data.H.shape
    (1, 50)
    """

    def __init__(self, omega: Any, H: Any) -> None:
        w = real_array(omega, "omega").ravel()
        try:
            h = np.asarray(H, dtype=complex)
        except (TypeError, ValueError) as exc:
            raise TypeError(f"H: cannot be read as complex numbers ({exc})") from None
        if h.ndim == 1:
            h = h[None, :]
        if h.ndim != 2:
            raise DimensionError(
                f"H must be 1-D or 2-D (measurements x frequencies), got {h.ndim}-D"
            )
        if h.shape[1] != w.size:
            raise DimensionError(
                f"H has {h.shape[1]} values per measurement for {w.size} frequencies"
            )
        self.omega = np.ascontiguousarray(w, dtype=float)
        self.H = np.ascontiguousarray(h)
        _core._frd_check(self.omega, self.H)

    def __repr__(self) -> str:
        return (
            f"FrequencyData({self.H.shape[0]} measurement(s), {self.omega.size} frequencies, "
            f"{self.omega[0]:.4g}..{self.omega[-1]:.4g} rad/s)"
        )

    def __len__(self) -> int:
        return int(self.H.shape[0])


def as_frd(data: Any) -> FrequencyData:
    """``data`` as :class:`FrequencyData`.

    Accepts itself, a SISO ``control.FrequencyResponseData``, an ``(omega, H)`` pair, or a list
    of those on one grid.

    Examples
    --------
    >>> w = np.logspace(-1, 2, 50)
    >>> dobkit.frd.as_frd((w, 1 / (1j * w + 1)))
    FrequencyData(1 measurement(s), 50 frequencies, 0.1..100 rad/s)
    """
    if isinstance(data, FrequencyData):
        return data
    if hasattr(data, "omega") and (hasattr(data, "frdata") or hasattr(data, "fresp")):
        # python-control >= 0.10.1 names the responses frdata (fresp is deprecated)
        fresp = np.asarray(data.frdata if hasattr(data, "frdata") else data.fresp)
        if fresp.ndim == 3:
            if fresp.shape[:2] != (1, 1):
                raise DimensionError(f"frequency data must be SISO, got {fresp.shape[:2]}")
            fresp = fresp[0, 0]
        return FrequencyData(np.asarray(data.omega), fresp)
    if isinstance(data, tuple) and len(data) == 2:
        return FrequencyData(*data)  # explicit data: the caller said so
    if isinstance(data, list) and data:
        parts = [as_frd(d) for d in data]
        w = parts[0].omega
        for k, p in enumerate(parts[1:], 1):
            if p.omega.shape != w.shape or not np.array_equal(p.omega, w):
                raise InvalidValueError(f"measurement {k} is on another frequency grid")
        return FrequencyData(w, np.vstack([p.H for p in parts]))
    raise TypeError(
        "frequency data: expected FrequencyData, control.FrequencyResponseData, "
        f"(omega, H) or a list of them, got {type(data).__name__}"
    )


def _with_delay(d: FrequencyData, delay: float) -> FrequencyData:
    """The data of ``P e^(-s T)``: an exact delay, on data just a phase (no Pade)."""
    T = real(delay, "delay")
    if not (np.isfinite(T) and T >= 0):
        raise InvalidValueError(f"delay must be finite and >= 0 seconds, got {T}")
    if T == 0:
        return d
    return FrequencyData(d.omega, d.H * np.exp(-1j * d.omega * T)[None, :])


def is_frd(obj: Any) -> bool:
    """True for what :func:`~dobkit.frd.as_frd` reads as data rather than a system.

    A ``(omega, H)`` tuple counts as data only with complex ``H`` of ``omega``'s length: a
    ``(num, den)`` pair of real coefficients is a system. Real-valued data need
    :class:`FrequencyData`.
    """
    if isinstance(obj, FrequencyData):
        return True
    if hasattr(obj, "omega") and (hasattr(obj, "frdata") or hasattr(obj, "fresp")):
        return True
    if isinstance(obj, tuple) and len(obj) == 2:
        try:
            h = np.asarray(obj[1])
            n = np.size(obj[0])
        except (TypeError, ValueError):
            return False
        return bool(np.iscomplexobj(h) and h.ndim >= 1 and h.shape[-1] == n and n >= 2)
    return False


@dataclass(frozen=True)
class FrdLoop:
    """The DOB loop on measured data: per-measurement arrays on ``omega``.

    Attributes
    ----------
    omega : ndarray
        The data frequencies, rad/s.
    Q, one_minus_q : ndarray
        The model's ``Q(j w)`` and ``1 - Q(j w)``.
    S, T, L : ndarray
        ``(n_measurements, n_omega)``: sensitivity, complementary sensitivity and the loop
        gain broken at the plant input, ``L = P (Q P_n^-1 + C) / (1 - Q)``.

    Examples
    --------
    >>> s = dobkit.tf("s")
    >>> q = dobkit.design_q(1 / s, cutoff=10.0)
    >>> w = np.logspace(-2, 3, 400)
    >>> loop = dobkit.frd_loop((w, 1 / (1.3j * w)), q, 2.0)
    >>> loop.S.shape, bool(np.allclose(loop.S + loop.T, 1.0))
    ((1, 400), True)
    """

    omega: npt.NDArray[np.float64]
    Q: npt.NDArray[np.complex128]
    one_minus_q: npt.NDArray[np.complex128]
    S: npt.NDArray[np.complex128]
    T: npt.NDArray[np.complex128]
    L: npt.NDArray[np.complex128]

    def peaks(self) -> dict[str, tuple[float, float]]:
        """The largest ``|.|`` on the data of S, T, Q and 1 - Q, and where (worst measurement).

        A peak on data is the largest sample: between the measured frequencies the data say
        nothing.

        Examples
        --------
        >>> s = dobkit.tf("s")
        >>> q = dobkit.design_q(1 / s, cutoff=10.0)
        >>> w = np.logspace(-2, 3, 400)
        >>> peaks = dobkit.frd_loop((w, 1 / (1.3j * w)), q, 2.0).peaks()
        >>> sorted(peaks), round(peaks["T"][0], 3)
        (['1 - Q', 'Q', 'S', 'T'], 1.118)
        """
        out = {}
        for name, v in (("S", self.S), ("T", self.T), ("Q", self.Q), ("1 - Q", self.one_minus_q)):
            a = np.abs(np.atleast_2d(v))
            i, j = np.unravel_index(int(np.argmax(a)), a.shape)
            out[name] = (float(a[i, j]), float(self.omega[j]))
        return out


def frd_loop(P: Any, Q: Any, C: Any = None, *, nominal: Any = None, delay: float = 0.0) -> FrdLoop:
    """The DOB loop's S, T and L with measured data for the true plant (eqs. 13-17 on data).

    Parameters
    ----------
    P : frequency data
        The measured plant (:func:`~dobkit.frd.as_frd`).
    Q : QFilter or system
        The DOB filter (a system needs ``nominal``); continuous.
    C : system, optional
        The feedback controller of Fig. 2.
    delay : float
        An extra plant-input delay ``e^(-s T)`` in seconds, exact (a phase on the data).

    Examples
    --------
    >>> import numpy as np, dobkit
    >>> s = dobkit.tf("s")
    >>> q = dobkit.design_q(1 / s, cutoff=10.0)
    >>> w = np.logspace(-2, 3, 400)
    >>> loop = dobkit.frd_loop((w, 1 / (1.3j * w)), q, 2.0)
    >>> round(loop.peaks()["T"][0], 2)
    1.12
    """
    d = _with_delay(as_frd(P), delay)
    out = _core._frd_loop(d.omega, d.H, Q, C, nominal)
    return FrdLoop(d.omega, out["Q"], out["1 - Q"], out["S"], out["T"], out["L"])


@dataclass(frozen=True)
class FrdAnalysis:
    """Section 2.4 on measured data, per measurement (one pass over the data).

    Attributes
    ----------
    omega : ndarray
        The data frequencies.
    S_peak, T_peak : ndarray
        ``(n_measurements, 2)``: the largest ``|S|`` / ``|T|`` on the data and its frequency.
    robust : ndarray
        ``(n_measurements, 2)``: ``max |Delta T_n|`` (``Delta = P / P_n - 1``, ``T_n`` the
        nominal loop's complementary sensitivity) and its frequency; below 1 is the small-gain
        check of section 2.4 on the data.
    envelope : ndarray
        ``max_k |Delta_k|`` at each frequency (what :func:`fit_weight` bounds).

    Examples
    --------
    >>> s = dobkit.tf("s")
    >>> q = dobkit.design_q(1 / s, cutoff=10.0)
    >>> w = np.logspace(-2, 3, 400)
    >>> a = dobkit.frd_analysis((w, 1 / (1.3j * w)), q, 2.0)
    >>> a.S_peak.shape, a.passed
    ((1, 2), True)
    """

    omega: npt.NDArray[np.float64]
    S_peak: npt.NDArray[np.float64]
    T_peak: npt.NDArray[np.float64]
    robust: npt.NDArray[np.float64]
    envelope: npt.NDArray[np.float64]

    @property
    def passed(self) -> bool:
        """``max |Delta T_n| < 1`` for every measurement."""
        return bool(np.all(self.robust[:, 0] < 1.0))


def frd_analysis(
    P: Any, Q: Any, C: Any = None, *, nominal: Any = None, delay: float = 0.0
) -> FrdAnalysis:
    """Peaks on the data and the robust check ``|Delta T_n| < 1`` of section 2.4.

    Everything :func:`frd_loop` would give arrays for, reduced to what a design check reads,
    in one pass over the data (nothing per point is stored).

    Parameters
    ----------
    P : frequency data
        The measured plant (one or many measurements).
    Q : QFilter or system
        The DOB filter; ``P_n`` is its nominal (a QFilter's design plant, or ``nominal``).
    C : system, optional
        The feedback controller.
    delay : float
        An extra plant-input delay ``e^(-s T)`` in seconds (exact): it enters the measured
        plant, so ``Delta`` includes it.

    Examples
    --------
    >>> import numpy as np, dobkit
    >>> s = dobkit.tf("s")
    >>> q = dobkit.design_q(1 / s, cutoff=10.0)
    >>> w = np.logspace(-2, 3, 400)
    >>> a = dobkit.frd_analysis((w, 1 / (1.3j * w)), q, 2.0)
    >>> a.passed, round(float(a.robust[0, 0]), 4)
    (True, 0.2525)
    """
    d = _with_delay(as_frd(P), delay)
    pn = nominal if nominal is not None else getattr(Q, "nominal", None)
    if pn is None:
        raise InvalidValueError("frd_analysis needs P_n: pass a QFilter or nominal=")
    out = _core._frd_summary(d.omega, d.H, Q, C, nominal, pn)
    return FrdAnalysis(d.omega, out["S"], out["T"], out["robust"], out["envelope"])


@dataclass(frozen=True)
class NyquistVerdict:
    """Nyquist's verdict for one measurement: ``Z = P - N``.

    Attributes
    ----------
    stable : bool
        No closed-loop pole in the right half plane (``Z = 0``).
    closed_loop_unstable : int
        ``Z``.
    open_loop_unstable : int
        ``P``: the plant's right-half-plane poles (as given) and the model part's (exact).
    integrators : int
        Poles of the loop gain at ``s = 0`` (the contour's indentation).
    encirclements : int
        ``N``: counter-clockwise encirclements of -1 by ``L``.
    pole_at_zero : bool
        A closed-loop pole at ``s = 0``: the plant's integrator cancelled by a zero of the model
        part at ``s = 0`` (e.g. a DOB on an integrating nominal without a controller), which
        no encirclement count can see; ``stable`` is then False.

    Examples
    --------
    >>> s = dobkit.tf("s")
    >>> q = dobkit.design_q(1 / s, cutoff=10.0)
    >>> w = np.logspace(-2, 3, 400)
    >>> (verdict,) = dobkit.nyquist_stability((w, 1 / (1.3j * w)), q, 2.0)
    >>> verdict.stable, verdict.encirclements, verdict.integrators
    (True, 0, 2)
    """

    stable: bool
    closed_loop_unstable: int
    open_loop_unstable: int
    integrators: int
    encirclements: int
    pole_at_zero: bool


def nyquist_stability(
    P: Any,
    Q: Any,
    C: Any = None,
    *,
    nominal: Any = None,
    unstable_poles: int = 0,
    integrators: int | None = None,
    delay: float = 0.0,
) -> list[NyquistVerdict]:
    """Nyquist stability of the DOB loop with a measured plant, one verdict per measurement.

    The loop gain broken at the plant input, ``L = P M`` with the exact model part
    ``M = (Q P_n^-1 + C) / (1 - Q)``, is counted around -1 on the data. Its integrators
    (``1 - Q`` has ``n_i`` zeros at ``s = 0``) are the indentation of the contour at
    ``w -> 0``.

    Parameters
    ----------
    P : frequency data
        The measured plant.
    unstable_poles : int
        The plant's poles in the open right half plane (data cannot tell).
    integrators : int, optional
        The plant's poles at ``s = 0``; by default read off the slope of the lowest
        half-decade of data (least squares; an error when it is not near an integer). Then
        that half-decade must lie below every other pole and zero of the plant, which data
        cannot check: give it when it is known.
    delay : float
        An extra plant-input delay ``e^(-s T)`` in seconds, exact (no Pade).

    Raises
    ------
    InvalidValueError
        Data that cannot decide. They must start on the plant's low-frequency asymptote
        (slope within 0.15 of ``-integrators``, phase within 20 degrees; this fixes the sign of
        its gain), where ``|L| > 2`` if the loop has integrators, and end where ``|L| < 0.5``.
        Two neighbouring points may not turn ``1 + L`` by more than 90 degrees. The message
        names the frequency.

    Examples
    --------
    A mass 30 % heavier than its nominal ``1/s``, measured on 400 frequencies:

    >>> s = dobkit.tf("s")
    >>> q = dobkit.design_q(1 / s, cutoff=10.0)
    >>> w = np.logspace(-2, 3, 400)
    >>> [v.stable for v in dobkit.nyquist_stability((w, 1 / (1.3j * w)), q, 2.0)]
    [True]
    """
    d = _with_delay(as_frd(P), delay)
    n_int = None if integrators is None else _count(integrators, "integrators")
    rows = _core._nyquist(
        d.omega, d.H, Q, C, nominal, _count(unstable_poles, "unstable_poles"), n_int
    )
    return [NyquistVerdict(*r) for r in rows]


def _count(value: Any, name: str) -> int:
    """A count (>= 0) as an int: TypeError for non-integers, InvalidValueError below 0."""
    n = integer(value, name)
    if n < 0:
        raise InvalidValueError(f"{name} must be >= 0, got {n}")
    return n


def multiplicative_uncertainty(P: Any, nominal: Any) -> npt.NDArray[np.float64]:
    """``|P / P_n - 1|`` on the data, one row per measurement (``P = P_n (1 + Delta)``).

    Examples
    --------
    >>> w = np.logspace(-2, 3, 400)
    >>> delta = dobkit.multiplicative_uncertainty((w, 1 / (1.3j * w)), dobkit.tf([1], [1, 0]))
    >>> delta.shape, bool(np.allclose(delta, 1 - 1 / 1.3))  # |1/1.3 - 1| everywhere
    ((1, 400), True)
    """
    d = as_frd(P)
    return np.asarray(_core._uncertainty(d.omega, d.H, as_tf(nominal)))


def fit_weight(P: Any, nominal: Any = None, order: int = 2) -> TransferFunction:
    """A stable, minimum-phase upper bound ``W(s)`` on the measured multiplicative uncertainty.

    ``|W(j w_i)| >= max_k |P_k / P_n - 1|`` at every measured frequency (verified).
    ``W = K prod (s/z_k + 1) / prod (s/p_k + 1)`` with ``order`` real zeros and poles
    ``z_k, p_k > 0`` (stable and minimum-phase by construction), fitted to the envelope in
    log magnitude by Levenberg-Marquardt with points under the fit weighted 100 times (an
    upper envelope), then ``K`` raised until ``W`` bounds every point. Order 0 is the constant
    ``max bound``. ``P`` may also be ``(omega, bound)`` with ``nominal=None``.

    Examples
    --------
    >>> import numpy as np, dobkit
    >>> w = np.logspace(-1, 3, 200)
    >>> Pn = dobkit.tf([1.0], [1.0, 0.0])
    >>> data = (w, 1 / (1j * w) * (1 + 0.2 * (1j * w / 50) / (1j * w / 50 + 1)))
    >>> W = dobkit.fit_weight(data, Pn, order=1)
    >>> bool(np.all(np.abs(W.frequency_response(w)) >= np.abs(data[1] * 1j * w - 1)))
    True
    """
    k = _count(order, "order")
    if nominal is None:
        if not (isinstance(P, tuple) and len(P) == 2):
            raise TypeError("fit_weight: give measured data and the nominal, or (omega, bound)")
        omega = real_array(P[0], "omega").ravel()
        bound = real_array(P[1], "bound").ravel()
    else:
        d = as_frd(P)
        omega = d.omega
        bound = multiplicative_uncertainty(d, nominal).max(axis=0)
    W, _ = _core._fit_weight(np.ascontiguousarray(omega), np.ascontiguousarray(bound), k)
    return W
