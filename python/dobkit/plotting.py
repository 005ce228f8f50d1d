"""matplotlib figures for dobkit systems (matplotlib is imported lazily)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from dobkit._args import integer, real_array
from dobkit._core import peak_gain
from dobkit.exceptions import InvalidValueError
from dobkit.interop import as_tf

__all__ = ["bode_plot", "default_omega"]


def default_omega(systems: Sequence[Any], points: int = 600) -> np.ndarray:
    """A log-spaced frequency grid (rad/s) for the Bode plot of ``systems``.

    It reaches two decades beyond the smallest and largest nonzero pole and zero, and ends at
    the Nyquist frequency ``pi/dt`` when a discrete system is among them.

    The poles and zeros of a discrete system count at their continuous equivalents
    ``|ln z| / dt`` (``|z|`` is not a frequency); the grid of discrete systems ends at the
    smallest ``pi/dt``, where their responses end.

    Examples
    --------
    >>> from dobkit import plotting
    >>> w = plotting.default_omega([dobkit.tf([1], [0.01, 1])], points=5)
    >>> w  # two decades either side of the pole at 100 rad/s
    array([1.e+00, 1.e+01, 1.e+02, 1.e+03, 1.e+04])
    """
    if integer(points, "points") < 2:
        raise InvalidValueError(f"default_omega: points must be >= 2, got {points}")
    if isinstance(systems, (str, bytes)) or not isinstance(systems, Sequence):
        raise TypeError(f"default_omega: systems must be a sequence, got {type(systems).__name__}")
    mags: list[float] = []
    nyquist = np.inf
    for sys in systems:
        g = as_tf(sys)
        roots = np.asarray([*g.poles(), *g.zeros()], dtype=complex)
        if g.dt is not None:
            nyquist = min(nyquist, np.pi / g.dt)
            roots = roots[roots != 0]
            roots = np.log(roots) / g.dt
        mags.extend(float(abs(r)) for r in roots if abs(r) > 0 and np.isfinite(abs(r)))
    lo, hi = (min(mags), max(mags)) if mags else (1.0, 1.0)
    lo, hi = lo / 100.0, hi * 100.0
    if np.isfinite(nyquist):
        hi = nyquist
        lo = min(lo, hi / 1e4)
    return np.logspace(np.log10(lo), np.log10(hi), points)


def bode_plot(
    systems: Any,
    omega: Sequence[float] | np.ndarray | None = None,
    *,
    title: str | None = None,
    phase: bool = True,
    mark_peaks: bool = False,
    hz: bool = False,
) -> Any:
    """Bode magnitude (dB) and phase (deg) of SISO systems on one figure.

    Parameters
    ----------
    systems : system, list or tuple of systems, or mapping of label -> system
        Anything :func:`dobkit.as_tf` accepts (a ``(num, den)`` pair is one system); a
        mapping's keys label the curves, others are labelled ``sys[i]``.
    omega : array_like, optional
        Angular frequencies in rad/s (also with ``hz=True``); by default
        :func:`~dobkit.plotting.default_omega` of all systems.
    title : str, optional
    phase : bool
        Draw the phase panel.
    mark_peaks : bool
        Mark each system's exact peak (:func:`dobkit.peak_gain`) when it is at a finite,
        nonzero frequency inside the plotted range.
    hz : bool
        Frequency axis in Hz (``omega / 2 pi``) instead of rad/s.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> Q = dobkit.design_q(dobkit.tf([1], [2.0, 0, 0]), integrators=2, cutoff=100.0)
    >>> fig = dobkit.bode_plot({"Q": Q, "1 - Q": 1 - Q}, mark_peaks=True, hz=True)
    >>> len(fig.axes), fig.axes[1].get_xlabel()
    (2, 'frequency [Hz]')
    >>> fig = dobkit.bode_plot(Q, phase=False)  # one system, labelled sys[0]
    """
    import matplotlib.pyplot as plt

    if isinstance(systems, Mapping):
        tfs = {str(label): as_tf(sys) for label, sys in systems.items()}
    else:
        try:  # one system: a (num, den) tuple or [num, den] list included
            tfs = {"sys[0]": as_tf(systems)}
        except TypeError:
            if not isinstance(systems, (list, tuple)):
                raise
            tfs = {f"sys[{i}]": as_tf(sys) for i, sys in enumerate(systems)}
    if not isinstance(hz, bool):
        raise TypeError(f"bode_plot: hz must be True or False, got {hz!r}")
    scale = 1 / (2 * np.pi) if hz else 1.0
    if not tfs:
        raise InvalidValueError("bode_plot: no systems to plot")
    w = default_omega(list(tfs.values())) if omega is None else real_array(omega, "omega")
    if w.ndim != 1 or w.size < 2 or not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise InvalidValueError(
            "bode_plot: omega must be a 1-D grid of at least 2 finite frequencies > 0 rad/s"
        )
    nrows = 2 if phase else 1
    fig, axes = plt.subplots(nrows, 1, sharex=True, figsize=(7, 5 if phase else 3.2), squeeze=False)
    for label, g in tfs.items():
        resp = g.frequency_response(w)
        mag = 20 * np.log10(np.maximum(np.abs(resp), 1e-300))
        (line,) = axes[0, 0].semilogx(w * scale, mag, label=label)
        if mark_peaks:
            try:
                peak, w_pk = peak_gain(g)
            except ValueError:  # DobkitError: infinite peak (axis pole) or improper
                peak, w_pk = np.inf, np.nan
            if np.isfinite(peak) and w[0] <= w_pk <= w[-1]:
                axes[0, 0].plot(
                    w_pk * scale, 20 * np.log10(peak), "o", color=line.get_color(), ms=5
                )
        if phase:
            axes[1, 0].semilogx(w * scale, np.degrees(np.unwrap(np.angle(resp))), label=label)
    axes[0, 0].set_ylabel("magnitude [dB]")
    axes[0, 0].grid(True, which="both", alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    if phase:
        axes[1, 0].set_ylabel("phase [deg]")
        axes[1, 0].grid(True, which="both", alpha=0.3)
    axes[-1, 0].set_xlabel("frequency [Hz]" if hz else "angular frequency [rad/s]")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig
