"""The DOB loop of Fig. 2 in the time domain.

:class:`Loop`, :class:`SimResult`, :func:`simulate_batch`.

The loop is realised and stepped in Rust (``dobkit._core.LoopSystem``); this module accepts
dobkit / python-control / ``(num, den)`` systems, signals in every form, and returns results
with plots.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from dobkit import _batch, _core
from dobkit._args import real, real_array, require
from dobkit._core import QFilter, TransferFunction, Uido, c2d
from dobkit._margins import Margins, margins
from dobkit._response import TimeResponse
from dobkit.def_design import DefDesign
from dobkit.exceptions import DimensionError, DobkitError, InvalidValueError
from dobkit.interop import as_tf
from dobkit.signals import Saturation, sample, split_disturbance

__all__ = ["SIGNALS", "BatchResult", "Loop", "SimResult", "simulate_batch"]

#: The keywords of :meth:`Loop.simulate` the core's spec takes as they are.
_SIM_OPTIONS = {"dt", "Ts", "method", "hold", "discretization", "prewarp", "substeps", "x0"}

#: The recorded signals, in the order of ``SimResult.outputs``.
SIGNALS: tuple[str, ...] = _core.LOOP_SIGNALS


@dataclass(frozen=True, repr=False)
class SimResult(TimeResponse):
    """One simulation of a :class:`Loop`: 1-D arrays on ``t``.

    Signals not recorded (``signals=`` of :meth:`Loop.simulate`) are None. ``y`` plant output,
    ``y_m = y + xi`` measurement, ``e = r - y_m``, ``u_a`` controller output
    (the reference itself without a controller), ``d_hat`` the DOB's estimate, ``u = u_a - d_hat``
    the command, ``u_p`` what reaches the plant (``sat(u) + d`` plus friction and cogging).
    ``r``, ``d`` and ``xi`` are the inputs on ``t`` (``d`` its time-signal part: friction and
    cogging depend on the state and are in ``u_p``).

    Like python-control's ``TimeResponseData`` it has ``time``, ``inputs`` and ``outputs``
    (``(n_signals, len(t))``, rows named by ``input_labels`` and ``output_labels``),
    :meth:`to_pandas` and :meth:`to_control` (to a ``TimeResponseData``).

    Examples
    --------
    >>> P = dobkit.tf([1], [2.0, 0, 0])
    >>> Q = dobkit.design_q(P, integrators=2, cutoff=100.0)
    >>> loop = dobkit.Loop(P, dob=Q, controller=dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3))
    >>> run = loop.simulate(np.linspace(0.0, 0.5, 501), r=dobkit.signals.step(1.0))
    >>> run.t.shape, run.y.shape
    ((501,), (501,))
    >>> run.signal("e") is run.e
    True
    >>> run.input_labels, run.inputs.shape
    (('r', 'd', 'xi'), (3, 501))
    >>> list(run.to_pandas().columns[:5])
    ['time', 'r', 'd', 'xi', 'y']
    """

    _title = "DOB loop (Fig. 2)"

    t: npt.NDArray[np.float64]
    y: npt.NDArray[np.float64] | None
    y_m: npt.NDArray[np.float64] | None
    e: npt.NDArray[np.float64] | None
    u_a: npt.NDArray[np.float64] | None
    d_hat: npt.NDArray[np.float64] | None
    u: npt.NDArray[np.float64] | None
    u_p: npt.NDArray[np.float64] | None
    r: npt.NDArray[np.float64] | None = None
    d: npt.NDArray[np.float64] | None = None
    xi: npt.NDArray[np.float64] | None = None

    def signal(self, name: str) -> npt.NDArray[np.float64]:
        """The recorded signal ``name`` (one of :data:`~dobkit.simulation.SIGNALS`).

        Raises
        ------
        InvalidValueError
            For a name that is not a signal, or a signal that was not recorded.

        Examples
        --------
        >>> P = dobkit.tf([1.0], [2.0, 0.0, 0.0])
        >>> Q = dobkit.design_q(P, integrators=2, cutoff=100.0)
        >>> loop = dobkit.Loop(P, dob=Q, controller=dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3))
        >>> run = loop.simulate(np.linspace(0.0, 0.1, 101), r=1.0, signals=("y",))
        >>> run.signal("y").shape
        (101,)
        >>> run.signal("u")
        Traceback (most recent call last):
            ...
        dobkit.InvalidValueError: signal: 'u' was not recorded (signals= of simulate)
        """
        require(name, str, "signal name")
        if name not in SIGNALS:
            raise InvalidValueError(f"signal: {name!r} is not one of {SIGNALS}")
        value = getattr(self, name)
        if value is None:
            raise InvalidValueError(f"signal: {name!r} was not recorded (signals= of simulate)")
        return value

    @property
    def output_labels(self) -> tuple[str, ...]:
        """The recorded signals, in the order of :data:`~dobkit.simulation.SIGNALS`."""
        return tuple(name for name in SIGNALS if getattr(self, name) is not None)

    @property
    def outputs(self) -> npt.NDArray[np.float64]:
        """The recorded signals as one ``(n_signals, len(t))`` array.

        python-control's (signal, time) layout, rows named by :attr:`output_labels`.
        """
        return np.vstack([getattr(self, name) for name in self.output_labels])

    @property
    def input_labels(self) -> tuple[str, ...]:
        """The inputs kept with the run: ``("r", "d", "xi")`` from :meth:`Loop.simulate`."""
        return tuple(name for name in ("r", "d", "xi") if getattr(self, name) is not None)

    @property
    def inputs(self) -> npt.NDArray[np.float64]:
        """The inputs as one ``(n_inputs, len(t))`` array, rows named by :attr:`input_labels`."""
        rows = [getattr(self, name) for name in self.input_labels]
        return np.vstack(rows) if rows else np.empty((0, self.t.size))

    def plot(self, signals: Sequence[str] | None = None, ax: Any = None) -> Any:
        """One axis per signal against time; returns the figure.

        Parameters
        ----------
        signals : sequence of str, optional
            Names among :data:`~dobkit.simulation.SIGNALS`. By default ``y``, ``u`` and
            ``d_hat`` as far as they were recorded, else every recorded signal. Asking for
            one that was not recorded (``signals=`` of :meth:`Loop.simulate`) is an
            :class:`InvalidValueError`.
        ax : matplotlib axes or array of axes, optional
            Axes to draw into, one per signal; by default a new figure.

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> P = dobkit.tf([1.0], [2.0, 0.0, 0.0])
        >>> Q = dobkit.design_q(P, integrators=2, cutoff=100.0)
        >>> loop = dobkit.Loop(P, dob=Q, controller=dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3))
        >>> fig = loop.simulate(np.linspace(0.0, 0.2, 201), r=1.0).plot()
        >>> [a.get_ylabel() for a in fig.axes], fig.axes[-1].get_xlabel()
        (['y', 'u', 'd_hat'], 't [s]')
        """
        import matplotlib.pyplot as plt

        recorded = self.output_labels
        if signals is None:
            signals = [n for n in ("y", "u", "d_hat") if n in recorded] or list(recorded)
        else:
            if not isinstance(signals, (str, Sequence)):
                raise TypeError(f"plot: signals must be names, got {type(signals).__name__}")
            signals = [signals] if isinstance(signals, str) else list(signals)
            if not signals:
                raise InvalidValueError("plot: signals is empty")
            missing = [n for n in signals if n not in recorded]
            if missing:
                raise InvalidValueError(
                    f"plot: {missing} not recorded; this run recorded {list(recorded)}"
                )
        if ax is None:
            fig, axes = plt.subplots(len(signals), 1, sharex=True, squeeze=False)
            axes = axes[:, 0]
        else:
            from matplotlib.axes import Axes

            axes = np.atleast_1d(np.asarray(ax, dtype=object))
            if not all(isinstance(a, Axes) for a in axes.ravel()):
                raise TypeError("plot: ax must be a matplotlib Axes or an array of them")
            if axes.size < len(signals):
                raise DimensionError(f"plot: {axes.size} axes for {len(signals)} signals")
            axes = axes.ravel()
            fig = axes[0].figure
        for a, name in zip(axes, signals, strict=False):
            a.plot(self.t, getattr(self, name))
            a.set_ylabel(name)
            a.grid(True, alpha=0.3)
        axes[-1].set_xlabel("t [s]")
        return fig


@dataclass(frozen=True, repr=False)
class BatchResult:
    """Many simulations: ``t`` (N,) and each recorded signal as ``(n_runs, N)``.

    ``status[i]`` is ``"ok"``, or with ``on_error="nan"`` the error of run ``i`` (whose
    signals are then NaN); :attr:`failed` lists the failed runs.

    Examples
    --------
    >>> P = dobkit.tf([1], [2.0, 0, 0])
    >>> Q = dobkit.design_q(P, integrators=2, cutoff=100.0)
    >>> loop = dobkit.Loop(P, dob=Q, controller=dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3))
    >>> t = np.linspace(0.0, 0.5, 501)
    >>> batch = dobkit.simulate_batch(loop, t, per_run={"d": [0.5, 1.0, 2.0]})
    >>> batch.signals["y"].shape  # (runs, samples)
    (3, 501)
    """

    t: npt.NDArray[np.float64]
    signals: dict[str, npt.NDArray[np.float64]] = field(default_factory=dict)
    status: npt.NDArray[np.str_] = field(default_factory=lambda: np.empty(0, dtype=str))

    @property
    def time(self) -> npt.NDArray[np.float64]:
        """The time points, s (python-control's name for ``t``)."""
        return self.t

    @property
    def failed(self) -> list[int]:
        """The runs that failed (``on_error="nan"``), in order."""
        return [i for i, s in enumerate(self.status) if s != "ok"]

    def __getattr__(self, name: str) -> npt.NDArray[np.float64]:
        # Only recorded signal names; dunder and private lookups (copy, pickle, before
        # ``signals`` exists on a half-built instance) must fail normally, not recurse.
        if name.startswith("_") or name == "signals":
            raise AttributeError(name)
        try:
            return self.__dict__["signals"][name]
        except KeyError:
            raise AttributeError(name) from None

    def __len__(self) -> int:
        """The number of runs (0 for a batch that recorded no signal)."""
        first = next(iter(self.signals.values()), None)
        return 0 if first is None else int(first.shape[0])

    def __repr__(self) -> str:
        failed = f", {len(self.failed)} failed" if self.failed else ""
        return (
            f"BatchResult({len(self)} runs, {self.t.size} samples{failed}; "
            f"signals: {', '.join(self.signals) or 'none'})"
        )


def _sampling_time(dt: float | None, Ts: float | None) -> float | None:
    """``dt``, or the deprecated ``Ts`` (with a warning); both at once is a TypeError."""
    if Ts is None:
        return dt
    if dt is not None:
        raise TypeError("simulate() got both dt= and its former name Ts=; give dt= only")
    warnings.warn(
        "simulate(Ts=) is now simulate(dt=), the sampling time's name everywhere in dobkit "
        "and python-control; Ts= will be removed",
        DeprecationWarning,
        stacklevel=4,
    )
    return Ts


class Loop:
    """The DOB loop of Fig. 2: true plant ``P``, nominal ``P_n``, DOB and controller ``C``.

    Signals (the same names everywhere in dobkit): ``y_m = y + xi``, ``u_a = C (r - y_m)``
    (``u_a = r`` without a controller: Fig. 1), ``d_hat = Q P_n^-1 y_m - Q u``,
    ``u = u_a - d_hat``, and the plant sees ``u + d``.

    Parameters
    ----------
    plant : system
        The true plant P (a dobkit or python-control system, or ``(num, den)``).
    nominal : system, optional
        ``P_n``. A :class:`~dobkit.QFilter`, :class:`~dobkit.DefDesign` or
        :class:`~dobkit.Uido` carries the nominal it was designed for; a different one here
        is an error. For a plain transfer function Q the default is ``plant``.
    dob : QFilter, DefDesign, Uido, system or None
        The DOB: a designed Q (eqs. 18, 21), a design of section 2.4 (its controller is used
        when ``controller`` is not given), Johnson's UIDO (run as its observer state space,
        eqs. 41-47), or any proper Q with ``nominal``. None: the loop without DOB.
    controller : system, optional
        ``C``, e.g. :func:`dobkit.pid`. Proper (give a derivative filter).
    delay : float, default 0
        Computation / transport delay at the plant input, in seconds: the plant receives the
        command applied ``delay`` earlier (zero before). A multiple of the simulation step: a
        delay line on the grid. In a sampled loop that is exact (a fraction of a sample is the
        exact ZOH split when the step divides it). In a continuous loop the delayed command
        is held over each step (``hold="zoh"``, first order in the step) or interpolated
        (``"foh"``, second order), and the loop is stepped exactly for that input.

    Notes
    -----
    A discrete DOB (a :class:`~dobkit.QFilter` designed on the ZOH nominal, or ``c2d(q, Ts)``) and a
    discrete controller run as designed, in the delta operator, and make the loop sampled at
    their ``dt``: this is the digital DOB on a drive (docs/digital.md). The plant stays
    continuous between samples.

    Examples
    --------
    A unit step of the load force on a 2 kg mass: the DOB rejects it (``n_i = 2``: no error
    left at rest).

    >>> P = dobkit.tf([1], [2.0, 0, 0])
    >>> Q = dobkit.design_q(P, integrators=2, cutoff=100.0)
    >>> loop = dobkit.Loop(P, dob=Q, controller=dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3))
    >>> t = np.linspace(0.0, 1.0, 1001)
    >>> run = loop.simulate(t, d=dobkit.signals.step(1.0))
    >>> bool(abs(run.y[-1]) < 1e-4), bool(abs(run.d_hat[-1] - 1.0) < 1e-3)
    (True, True)
    """

    def __init__(
        self,
        plant: Any,
        *,
        nominal: Any = None,
        dob: Any = None,
        controller: Any = None,
        delay: float = 0.0,
    ) -> None:
        self.delay = real(delay, "delay")
        if not (np.isfinite(self.delay) and self.delay >= 0):
            raise InvalidValueError(f"delay must be finite and >= 0 seconds, got {delay}")
        self.plant = as_tf(plant)
        if isinstance(dob, DefDesign):
            if controller is None:
                controller = dob.controller
            dob = dob.Q
        self.controller = None if controller is None else as_tf(controller)
        self.dob = dob
        if dob is None:
            if nominal is not None:
                raise InvalidValueError("nominal without a dob: P_n only enters through the DOB")
            self.nominal = None
        elif isinstance(dob, (QFilter, Uido)):
            own = dob.nominal
            if nominal is not None and not as_tf(nominal).allclose(own, rtol=1e-9, atol=0.0):
                raise InvalidValueError(
                    f"the dob was designed for P_n = {own!r}, not the given nominal {nominal!r}"
                )
            self.nominal = own
        else:
            self.dob = as_tf(dob)
            self.nominal = self.plant if nominal is None else as_tf(nominal)
        self._system = self._realise()

    def _realise(self) -> _core.LoopSystem:
        dob: Any = self.dob
        if isinstance(dob, TransferFunction) and not isinstance(dob, QFilter):
            dob = (dob, self.nominal)
        return _core.LoopSystem(self.plant, dob, self.controller)

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        del state["_system"]
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._system = self._realise()

    def __repr__(self) -> str:
        kind = type(self.dob).__name__ if self.dob is not None else "None"
        delay = f", delay={self.delay!r}" if self.delay else ""
        return (
            f"Loop(plant={self.plant!r}, dob={kind}, "
            f"controller={'None' if self.controller is None else repr(self.controller)}{delay})"
        )

    @property
    def dt(self) -> float | None:
        """Sampling time of the loop's discrete blocks (``None``: continuous blocks)."""
        for block in (self.dob, self.controller):
            if isinstance(block, TransferFunction) and block.dt is not None:
                return block.dt
        return None

    @property
    def nstates(self) -> int:
        """States of the realised loop (plant, controller, DOB)."""
        return self._system.nstates

    def transfer_functions(self) -> dict[str, Any]:
        """Eqs. (1)-(3) / (13)-(17) of this loop, made minimal.

        ``H_ry``, ``H_dy``, ``H_xiy`` (``= -T`` for ``y_m = y + xi``), ``S``, ``T`` and
        ``char_poly``.

        The same code as :func:`dobkit.dob_loop`; a UIDO enters through its equivalent DEF
        (``to_def()``, eqs. 60-62). A loop with discrete blocks gives the sampled loop in z at
        the sampling instants: the plant's ZOH image, with a whole-sample ``delay`` as
        ``z^-k`` on the command (``d`` enters after it).

        Examples
        --------
        >>> P = dobkit.tf([1.0], [2.0, 0.0, 0.0])
        >>> Q = dobkit.design_q(P, integrators=2, cutoff=100.0)
        >>> loop = dobkit.Loop(P, dob=Q, controller=dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3))
        >>> tfs = loop.transfer_functions()
        >>> tfs["H_dy"].dcgain()  # n_i = 2: no static error under a constant load
        0.0
        """
        dob: Any = self.dob
        if isinstance(dob, Uido):
            dob = dob.to_def()
        plant, dt, delay = self.plant, self.dt, 0
        if dt is not None:
            # the sampled loop at the sampling instants: the plant's ZOH image, delayed
            steps = self.delay / dt
            if abs(steps - round(steps)) > 1e-9 * max(1.0, steps):
                raise InvalidValueError(
                    f"transfer_functions: delay = {self.delay} s is not a whole number of "
                    f"samples (dt = {dt}); only whole-sample delays have a z transfer function here"
                )
            plant, delay = c2d(plant, dt), round(steps)
        elif self.delay:
            raise InvalidValueError(
                "transfer_functions: a delay in a continuous-time loop has no rational transfer "
                "function; give a discrete DOB"
            )
        loop = _core.dob_loop(plant, dob, self.controller, nominal=self.nominal, delay=delay)
        return {k: (v.minreal() if isinstance(v, TransferFunction) else v) for k, v in loop.items()}

    def margins(self) -> Margins:
        """Gain, phase, delay and modulus margins of this loop broken at the plant input.

        The loop gain is ``L = P (C + Q P_n^-1) / (1 - Q)`` (``"L"`` of
        :meth:`transfer_functions`; a sampled loop's in z with its delay), and the margins are
        exact (:func:`dobkit.margins`).

        Examples
        --------
        >>> P = dobkit.tf([1.0], [2.0, 0.0, 0.0])
        >>> Q = dobkit.design_q(P, integrators=2, cutoff=100.0)
        >>> loop = dobkit.Loop(P, dob=Q, controller=dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3))
        >>> m = loop.margins()
        >>> round(m.phase, 2), round(m.delay * 1e3, 3)  # degrees, ms
        (46.83, 6.864)
        """
        return margins(self.transfer_functions()["L"])

    def closed_loop(self) -> _core.StateSpace:
        """The LTI loop as one state space: inputs ``(r, d, xi)``, outputs the signals.

        The outputs are :data:`~dobkit.simulation.SIGNALS`, in that order.

        Examples
        --------
        >>> P = dobkit.tf([1.0], [2.0, 0.0, 0.0])
        >>> Q = dobkit.design_q(P, integrators=2, cutoff=100.0)
        >>> loop = dobkit.Loop(P, dob=Q, controller=dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3))
        >>> sys = loop.closed_loop()
        >>> sys.input_labels, sys.output_labels[:2], sys.is_stable()
        (['r', 'd', 'xi'], ['y', 'y_m'], True)
        """
        return self._system.closed_loop()

    def _spec(
        self, t: npt.ArrayLike, r: Any, d: Any, xi: Any, **options: Any
    ) -> tuple[_core.SimSpec, tuple[npt.NDArray[np.float64], ...]]:
        """The core's spec of a run and its inputs ``(r, d, xi)`` on ``t`` (zeros where absent).

        ``options`` are :meth:`simulate`'s other keywords.
        """
        saturation = options.pop("saturation", None)
        record = options.pop("record", None)
        options["dt"] = _sampling_time(options.pop("dt", None), options.pop("Ts", None))
        unknown = sorted(set(options) - _SIM_OPTIONS)
        if unknown:
            raise TypeError(f"simulate() got an unexpected keyword argument {unknown[0]!r}")
        t = real_array(t, "t")
        if t.ndim != 1:
            raise DimensionError(f"t must be 1-D, got shape {t.shape}")
        d_signal, friction, cogging = split_disturbance(d, t)
        limit = saturation.limit if isinstance(saturation, Saturation) else saturation
        if limit is not None:
            Saturation(real(limit, "saturation"))  # validates, naming the value
        r, xi = sample(r, t, "r"), sample(xi, t, "xi")
        spec = _core.SimSpec(
            t,
            r,
            d_signal,
            xi,
            friction=None if friction is None else friction._args(),
            cogging=[c._args() for c in cogging],
            saturation=None if limit is None else real(limit, "saturation"),
            record=None if record is None else list(record),
            delay=self.delay,
            **options,
        )
        zeros = np.zeros(t.shape)
        inputs = tuple(
            zeros if v is None else np.asarray(v, dtype=float) for v in (r, d_signal, xi)
        )
        return spec, inputs

    def simulate(
        self,
        t: npt.ArrayLike,
        r: Any = None,
        d: Any = None,
        xi: Any = None,
        *,
        saturation: Any = None,
        dt: float | None = None,
        method: str | None = None,
        hold: str = "zoh",
        discretization: str = "zoh",
        prewarp: float | None = None,
        substeps: int = 1,
        x0: npt.ArrayLike | None = None,
        signals: Sequence[str] = SIGNALS,
        Ts: float | None = None,
    ) -> SimResult:
        """Simulates the loop on the uniform grid ``t``.

        Parameters
        ----------
        t : array
            Uniformly spaced, strictly increasing time points.
        r, d, xi : signal, optional
            Reference, input disturbance, measurement noise: arrays on ``t``, scalars,
            callables ``f(t)``, or :mod:`dobkit.signals` values. ``d`` also takes
            :class:`~dobkit.signals.Friction` and :class:`~dobkit.signals.Cogging` (alone or in a
            list with time signals): forces on the plant that depend on its velocity / position.
        saturation : float or Saturation, optional
            Limit on the command ``u``; the DOB is fed the applied (saturated) command.
        dt : float, optional
            Sampled data: controller and DOB discretised (``discretization`` = ``"zoh"`` or
            ``"tustin"``, with ``prewarp`` in rad/s) and updated every ``dt`` seconds (a
            multiple of the step of ``t``), outputs held; the plant stays continuous. The
            sampling time's name everywhere in dobkit and python-control.
        method : {"exact", "rk4"}, optional
            ``"exact"`` (default for LTI loops): the exact discretisation of the whole loop for
            the held inputs. ``"rk4"`` (default with friction, cogging or saturation): fixed-step
            RK4 with ``substeps`` per step; refused when ``h max|lambda|`` of the linearised loop
            exceeds 2.5.
        hold : {"zoh", "foh"}
            Inputs between grid points: constant, or linear (python-control's
            ``forced_response`` interpretation).
        x0 : array, optional
            Initial plant output and its derivatives ``(y(0), y'(0), ...)``; controller and DOB
            start at rest.
        signals : sequence of str
            Which of :data:`~dobkit.simulation.SIGNALS` to record (the others are None):
            long runs save memory.
        Ts : float, optional
            Deprecated: the former name of ``dt`` (a ``DeprecationWarning``).

        Returns
        -------
        SimResult

        Examples
        --------
        >>> P = dobkit.tf([1.0], [2.0, 0.0, 0.0])
        >>> Q = dobkit.design_q(P, integrators=2, cutoff=100.0)
        >>> loop = dobkit.Loop(P, dob=Q, controller=dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3))
        >>> t = np.linspace(0.0, 1.0, 1001)
        >>> run = loop.simulate(t, r=1e-3, d=dobkit.signals.step(0.5, t0=0.5))
        >>> bool(abs(run.y[-1] - 1e-3) < 1e-6)  # the load is rejected
        True
        """
        spec, inputs = self._spec(
            t, r, d, xi, saturation=saturation, dt=dt, Ts=Ts, method=method, hold=hold,
            discretization=discretization, prewarp=prewarp, substeps=substeps, x0=x0,
            record=signals,
        )  # fmt: skip
        out = self._system.simulate(spec)
        t = np.asarray(t, dtype=float)
        return SimResult(t, *(out.get(name) for name in SIGNALS), *inputs)


def simulate_batch(
    loops: Loop | Sequence[Loop],
    t: npt.ArrayLike,
    *,
    r: Any = None,
    d: Any = None,
    xi: Any = None,
    per_run: dict[str, Any] | None = None,
    signals: Sequence[str] = SIGNALS,
    threads: int | None = None,
    on_error: str = "raise",
    client: Any = None,
    chunk_size: int | None = None,
    progress: Any = None,
    gather: bool = True,
    **options: Any,
) -> BatchResult:
    """Runs many loop simulations in parallel in Rust (rayon, GIL released), or on Dask.

    Parameters
    ----------
    loops : Loop or sequence of Loop
        One loop per run, or one loop for every run.
    t : array
        The common time grid.
    r, d, xi : signal, optional
        The same for every run, in any form :meth:`Loop.simulate` takes (a list in ``d`` is a
        list of disturbance components, as there).
    per_run : dict, optional
        Inputs that differ between runs: ``{"d": [d_0, d_1, ...]}`` (a sequence, or a 2-D
        array with one row per run) for any of ``"r"``, ``"d"``, ``"xi"``; they replace the
        shared value of the same name.
    signals : sequence of str
        Which of :data:`~dobkit.simulation.SIGNALS` to keep (memory: ``8 n_runs len(t)``
        bytes each).
    threads : int, optional
        Worker threads (default: all cores; on a cluster, each worker's). The numbers do not
        depend on it: every run is sequential and independent, noise is seeded.
    on_error : {"raise", "nan"}
        ``"raise"``: a failing run fails the batch, naming it. ``"nan"``: the other runs are
        kept, the failed run's signals are NaN and ``status[i]`` names its error.
    client : dask.distributed.Client, optional
        Run on a Dask cluster: the runs are cut into chunks of consecutive runs, each chunk
        one Rust batch on a worker, and gathered in run order. The results are bit-identical
        to the local batch.
    chunk_size : int, optional
        Runs per chunk (default: all runs locally, four chunks per worker on a cluster).
    progress : bool or callable, optional
        ``True`` shows a tqdm bar (tqdm must be installed); a callable is called as
        ``progress(done, total)`` after each chunk.
    gather : bool
        With ``client``: False keeps the signals on the cluster as dask arrays (``status`` is
        gathered).
    **options
        As :meth:`Loop.simulate` (``saturation``, ``dt``, ``method``, ``substeps``, ...).

    Returns
    -------
    BatchResult
        ``t``, each kept signal as an ``(n_runs, len(t))`` array and ``status``.

    Examples
    --------
    Three load steps, one per run, in one call (Rust threads, bit-identical to three
    ``Loop.simulate`` runs):

    >>> P = dobkit.tf([1], [2.0, 0, 0])
    >>> Q = dobkit.design_q(P, integrators=2, cutoff=100.0)
    >>> loop = dobkit.Loop(P, dob=Q, controller=dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3))
    >>> t = np.linspace(0.0, 0.5, 501)
    >>> batch = dobkit.simulate_batch(loop, t, per_run={"d": [0.5, 1.0, 2.0]})
    >>> one = loop.simulate(t, d=2.0)
    >>> bool(np.array_equal(batch.signals["y"][2], one.y))
    True
    """
    t = real_array(t, "t")
    per_run = dict(per_run or {})
    unknown = set(per_run) - {"r", "d", "xi"}
    if unknown:
        raise InvalidValueError(f"per_run: unknown inputs {sorted(unknown)}; use r, d, xi")
    try:
        varying = {k: list(v) for k, v in per_run.items()}
    except TypeError:
        raise TypeError("per_run: each value must be a sequence with one entry per run") from None
    sizes = {f"per_run[{k!r}]": len(v) for k, v in varying.items()}
    if not isinstance(loops, Loop):
        try:
            loops = list(loops)
        except TypeError:
            raise TypeError(
                f"loops: expected a Loop or a sequence of Loops, got {type(loops).__name__}"
            ) from None
        sizes["loops"] = len(loops)
    if len(set(sizes.values())) > 1:
        raise DimensionError(f"simulate_batch: inconsistent numbers of runs {sizes}")
    n = next(iter(sizes.values()), 1)
    if n < 1:
        raise DimensionError("simulate_batch: no runs")
    if not isinstance(loops, Loop):
        for i, lp in enumerate(loops):
            require(lp, Loop, f"loops[{i}]")
    shared = {"r": r, "d": d, "xi": xi}
    _batch.check_on_error(on_error)  # here, not first on a worker

    def chunk_args(c: _batch.Chunk) -> tuple[Any, ...]:
        part = loops if isinstance(loops, Loop) else loops[c.start : c.stop]
        rows = {k: v[c.start : c.stop] for k, v in varying.items()}
        return (part, c.stop - c.start, t, shared, rows, list(signals), threads, on_error, options)

    t_out, out, status = _batch.run(
        _run_chunk, chunk_args, n, client=client, chunk_size=chunk_size, progress=progress,
        gather=gather,
    )  # fmt: skip
    return BatchResult(t_out, out, np.asarray(status))


def _run_chunk(
    loops: Loop | list[Loop],
    n: int,
    t: npt.NDArray[np.float64],
    shared: dict[str, Any],
    varying: dict[str, list[Any]],
    signals: list[str],
    threads: int | None,
    on_error: str,
    options: dict[str, Any],
) -> dict[str, Any]:
    """``n`` runs of a batch as one Rust batch (here or on a Dask worker)."""
    systems, specs = [], []
    # one spec serves consecutive runs when no input varies per run and the loops share the
    # computation delay (the one loop property the spec holds)
    spec, spec_delay = None, None
    for i in range(n):
        lp = loops if isinstance(loops, Loop) else loops[i]
        systems.append(lp._system)
        if spec is None or varying or lp.delay != spec_delay:
            inputs = {k: (varying[k][i] if k in varying else v) for k, v in shared.items()}
            try:
                spec, _ = lp._spec(
                    t, inputs["r"], inputs["d"], inputs["xi"], record=signals, **options
                )
            except (DobkitError, TypeError) as e:
                # name the run, as the core does (_batch renumbers it within the batch)
                raise type(e)(f"run {i}: {e}") from e
            spec_delay = lp.delay
        specs.append(spec)
    out: dict[str, Any] = _core.simulate_batch(systems, specs, threads, on_error)
    out["t"] = t
    return out
