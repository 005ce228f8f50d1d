"""Rigid robots of section 4 and their DOB tracking control.

Models with the dynamics of eq. (63) (the closed-form :class:`~dobkit.robots.TwoLinkArm`
and a :class:`~dobkit.robots.SerialChain` of any length), desired trajectories, the DOB
tracking controller and its passivity-based equivalent (section 4.4), the adaptive
passivity controller of Slotine and Li with the joint-torque regressor, computed-torque and PD
baselines, and the closed-loop simulation in Rust (one run or a parallel batch).
"""

from __future__ import annotations

import functools
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from dobkit import _batch
from dobkit._core import (
    AdaptivePassivityController,
    ComputedTorqueController,
    DobTrackingController,
    PassivityController,
    PdController,
    RobotModel,
    SerialChain,
    TrackingController,
    Trajectory,
    TwoLinkArm,
    equivalent_passivity,
)
from dobkit._core import simulate as _simulate
from dobkit._core import simulate_robots as _simulate_robots
from dobkit._response import TimeResponse
from dobkit.exceptions import InvalidValueError

__all__ = [
    "AdaptivePassivityController",
    "ComputedTorqueController",
    "DobTrackingController",
    "PassivityController",
    "PdController",
    "RobotBatchResult",
    "RobotModel",
    "RobotResult",
    "SerialChain",
    "Sinusoid",
    "TrackingController",
    "Trajectory",
    "TwoLinkArm",
    "equivalent_passivity",
    "simulate",
    "simulate_batch",
]


#: Each recorded signal's unit, for axes and tables.
UNITS = {"q": "rad", "qd": "rad/s", "tau": "N m", "e": "rad", "d_hat": "N m"}
_ORDER = ("q", "qd", "tau", "e", "d_hat")


@dataclass(frozen=True, repr=False)
class RobotResult(TimeResponse, Mapping[str, npt.NDArray[np.float64]]):
    """One closed-loop robot run: each recorded signal as an ``(n_joints, len(t))`` array.

    Returned by :func:`simulate` and :func:`dobkit.mujoco.run_controller`. The signals are
    ``q``, ``qd``, ``tau`` (joint torque), ``e = q - q_d`` and ``d_hat`` (the DOB's estimate),
    as far as the run recorded them, as attributes (``run.e``) or by name (``run["e"]``, so
    that the result also reads as the mapping earlier versions returned).

    Like python-control's ``TimeResponseData`` it has ``time`` and ``outputs``
    (``(n_signals n_joints, len(t))``, rows ``q[0], q[1], ..., tau[0], ...``),
    :meth:`to_pandas`, :meth:`to_control`, and :meth:`plot`.

    Examples
    --------
    >>> from dobkit import robots
    >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
    >>> dob = robots.DobTrackingController(
    ...     mbar=[0.1, 0.05], tau=0.01, zeta=1.0, lam=20.0, trajectory=traj, dt=1e-3
    ... )
    >>> run = robots.simulate(arm, dob, t_final=0.5, dt=1e-3)
    >>> run
    RobotResult(500 samples, t = 0 .. 0.499 s, step 0.001 s; outputs: q[0], q[1], ...)
    >>> run.e.shape, run["e"] is run.e
    ((2, 500), True)
    >>> run.to_pandas().shape  # time and 5 signals of 2 joints
    (500, 11)
    """

    t: npt.NDArray[np.float64]
    signals: dict[str, npt.NDArray[np.float64]] = field(default_factory=dict)
    #: The controller as the run left it (e.g. an adaptive controller's ``theta_hat``): a
    #: copy for :func:`simulate`, the controller itself for
    #: :func:`dobkit.mujoco.run_controller`. A run resets the controller it is given (an
    #: adaptive one to its model's parameters); to go on from this state, ``step`` it.
    controller: Any = None

    _title = "robot run"

    @classmethod
    def _from(cls, out: Mapping[str, Any]) -> RobotResult:
        """The result of the core's mapping ``{"t": ..., "q": ..., ...}``."""
        signals = {k: np.asarray(out[k]) for k in _ORDER if out.get(k) is not None}
        return cls(np.asarray(out["t"], dtype=float), signals, out.get("controller"))

    def __getattr__(self, name: str) -> npt.NDArray[np.float64]:
        # the recorded signals; private and dunder lookups (copy, pickle) fail normally
        if name.startswith("_") or name in ("signals", "controller"):
            raise AttributeError(name)
        try:
            return self.__dict__["signals"][name]
        except KeyError:
            if hasattr(dict, name):  # a dict method of the mapping these results replace
                raise AttributeError(
                    f"{type(self).__name__} is read-only and has no {name!r}: dict(result) "
                    "is a dict of its arrays"
                ) from None
            raise AttributeError(
                f"{type(self).__name__} has no signal {name!r}; it recorded "
                f"{list(self.__dict__.get('signals', {}))}"
            ) from None

    def __setitem__(self, name: str, value: Any) -> None:
        raise TypeError(
            f"{type(self).__name__} is read-only: dict(result) is a dict of its arrays to add "
            f"{name!r} to"
        )

    def copy(self) -> dict[str, npt.NDArray[np.float64]]:
        """A dict of the arrays (``t`` and the signals), as the mapping this result replaces.

        Examples
        --------
        >>> from dobkit import robots
        >>> arm = robots.TwoLinkArm(
        ...     m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02)
        ... )
        >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
        >>> pd = robots.PdController(kp=[100.0, 50.0], kd=[20.0, 10.0], trajectory=traj)
        >>> run = robots.simulate(arm, pd, t_final=0.1, dt=1e-3).copy()
        >>> run["e_deg"] = np.degrees(run["e"])  # a derived signal, in the dict
        >>> sorted(run)
        ['d_hat', 'e', 'e_deg', 'q', 'qd', 't', 'tau']
        """
        return dict(self)

    def __getitem__(self, name: str) -> npt.NDArray[np.float64]:
        if name == "t":
            return self.t
        try:
            return self.signals[name]
        except KeyError:
            raise KeyError(name) from None

    def __iter__(self) -> Iterator[str]:
        return iter(("t", *self.signals))

    def __len__(self) -> int:
        return 1 + len(self.signals)

    @property
    def n_joints(self) -> int:
        """The number of joints (0 when no signal was recorded)."""
        first = next(iter(self.signals.values()), None)
        return 0 if first is None else int(first.shape[-2])

    @property
    def output_labels(self) -> tuple[str, ...]:
        """``q[0], q[1], ..., qd[0], ...``: one per row of :attr:`outputs`."""
        return tuple(f"{k}[{j}]" for k in self.signals for j in range(self.n_joints))

    @property
    def outputs(self) -> npt.NDArray[np.float64]:
        """The recorded signals stacked joint by joint, ``(n_signals n_joints, len(t))``."""
        if not self.signals:
            return np.empty((0, self.t.size))
        return np.vstack(list(self.signals.values()))

    def plot(self, signals: str | Sequence[str] | None = None, ax: Any = None) -> Any:
        """One axis per signal against time, a line per joint; returns the figure.

        Parameters
        ----------
        signals : str or sequence of str, optional
            Among the recorded ``q``, ``qd``, ``tau``, ``e``, ``d_hat``; by default ``e``
            and ``tau`` as far as they were recorded.
        ax : matplotlib axes or array of axes, optional
            One per signal; by default a new figure.

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> from dobkit import robots
        >>> arm = robots.TwoLinkArm(
        ...     m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02)
        ... )
        >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
        >>> dob = robots.DobTrackingController(
        ...     mbar=[0.1, 0.05], tau=0.01, zeta=1.0, lam=20.0, trajectory=traj, dt=1e-3
        ... )
        >>> fig = robots.simulate(arm, dob, t_final=0.2, dt=1e-3).plot()
        >>> [a.get_ylabel() for a in fig.axes]
        ['e [rad]', 'tau [N m]']
        """
        import matplotlib.pyplot as plt

        chosen: list[str]
        if signals is None:
            chosen = [k for k in ("e", "tau") if k in self.signals] or list(self.signals)
        else:
            chosen = [signals] if isinstance(signals, str) else list(signals)
        missing = [k for k in chosen if k not in self.signals]
        if missing or not chosen:
            raise InvalidValueError(
                f"plot: {missing or 'no signals'} not recorded; this run recorded "
                f"{list(self.signals)}"
            )
        if ax is None:
            fig, axes = plt.subplots(len(chosen), 1, sharex=True, squeeze=False)
            axes = axes[:, 0]
        else:
            axes = np.atleast_1d(np.asarray(ax, dtype=object)).ravel()
            if axes.size < len(chosen):
                raise InvalidValueError(f"plot: {axes.size} axes for {len(chosen)} signals")
            fig = axes[0].figure
        for a, name in zip(axes, chosen, strict=False):
            for j, row in enumerate(self.signals[name]):
                a.plot(self.t, row, label=f"joint {j}")
            a.set_ylabel(f"{name} [{UNITS[name]}]")
            a.grid(True, alpha=0.3)
        axes[0].legend(loc="best", fontsize="small")
        axes[len(chosen) - 1].set_xlabel("t [s]")
        return fig


@dataclass(frozen=True, repr=False)
class RobotBatchResult(Mapping[str, npt.NDArray[np.float64]]):
    """Many closed-loop runs: ``t`` and each recorded signal as ``(n_runs, n_joints, N)``.

    Returned by :func:`simulate_batch`. Signals by attribute (``batch.e``) or name
    (``batch["e"]``); ``batch.run(i)`` is run ``i`` as a :class:`RobotResult`.

    Examples
    --------
    >>> from dobkit import robots
    >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
    >>> dob = robots.DobTrackingController(
    ...     mbar=[0.1, 0.05], tau=0.01, zeta=1.0, lam=20.0, trajectory=traj, dt=1e-3
    ... )
    >>> batch = robots.simulate_batch([arm, arm], dob, t_final=0.2, dt=1e-3, signals=("e",))
    >>> batch.n_runs, batch.e.shape, batch.run(1).e.shape
    (2, (2, 2, 200), (2, 200))
    """

    t: npt.NDArray[np.float64]
    signals: dict[str, npt.NDArray[np.float64]] = field(default_factory=dict)
    status: npt.NDArray[np.str_] = field(default_factory=lambda: np.empty(0, dtype=str))

    __getattr__ = RobotResult.__getattr__
    __setitem__ = RobotResult.__setitem__
    copy = RobotResult.copy
    __getitem__ = RobotResult.__getitem__
    __iter__ = RobotResult.__iter__
    __len__ = RobotResult.__len__

    @property
    def n_runs(self) -> int:
        """The number of runs (0 when no signal was recorded)."""
        first = next(iter(self.signals.values()), None)
        return 0 if first is None else int(first.shape[0])

    @property
    def failed(self) -> list[int]:
        """The runs that failed (``on_error="nan"``), in order."""
        return [i for i, s in enumerate(self.status) if s != "ok"]

    def run(self, i: int) -> RobotResult:
        """Run ``i`` of the batch.

        Examples
        --------
        >>> from dobkit import robots
        >>> arm = robots.TwoLinkArm(
        ...     m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02)
        ... )
        >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
        >>> dob = robots.DobTrackingController(
        ...     mbar=[0.1, 0.05], tau=0.01, zeta=1.0, lam=20.0, trajectory=traj, dt=1e-3
        ... )
        >>> batch = robots.simulate_batch([arm, arm], dob, t_final=0.1, dt=1e-3)
        >>> one = batch.run(1)
        >>> bool(np.array_equal(one.q, robots.simulate(arm, dob, t_final=0.1, dt=1e-3).q))
        True
        """
        return RobotResult(self.t, {k: v[i] for k, v in self.signals.items()})

    def __repr__(self) -> str:
        return (
            f"RobotBatchResult({self.n_runs} runs, {self.t.size} samples; "
            f"signals: {', '.join(self.signals) or 'none'})"
        )


def Sinusoid(c: Any, a: Any, w: Any, phi: Any = None) -> Trajectory:
    """``q_d(t) = c + a sin(w t + phi)`` per joint: :meth:`Trajectory.sinusoid`.

    Examples
    --------
    >>> from dobkit import robots
    >>> traj = robots.Sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
    >>> traj(0.0)[1]  # qd_d(0) = a w
    array([0.4, 0.3])
    """
    return Trajectory.sinusoid(c, a, w, phi)


@functools.wraps(_simulate)
def simulate(*args: Any, **kwargs: Any) -> RobotResult:  # noqa: D103 - the extension's docstring
    return RobotResult._from(_simulate(*args, **kwargs))


def simulate_batch(
    robots: Any,
    controllers: Any,
    *,
    on_error: str = "raise",
    client: Any = None,
    chunk_size: int | None = None,
    progress: Any = None,
    gather: bool = True,
    **options: Any,
) -> RobotBatchResult:
    """Many closed-loop runs in parallel in Rust (rayon, GIL released), or on Dask.

    ``robots`` and ``controllers`` are sequences of equal length, or one of them a single
    object used for every run; ``options`` as :func:`simulate` plus ``threads``. Returns a
    :class:`RobotBatchResult`: ``t`` and ``q``, ``qd``, ``tau``, ``e``, ``d_hat`` as
    ``(n_runs, n_joints, N)`` arrays, or those of ``signals=`` (``signals=("e",)`` for a
    Monte Carlo of tracking errors keeps a fifth of the memory). ``out=`` (an earlier result,
    or a dict of such arrays) is written in place: repeated batches then reuse their memory.

    ``on_error="nan"`` keeps the other runs when one fails (its arrays NaN, ``status[i]`` its
    error). With ``on_error="raise"`` and ``out=``, a failed batch leaves ``out`` partly
    written. ``client=`` (a ``dask.distributed.Client``), ``chunk_size``, ``progress`` and
    ``gather`` are those of :func:`dobkit.simulate_batch`: chunks of consecutive runs, each a
    Rust batch on a worker, gathered in run order and bit-identical to the local batch.

    Examples
    --------
    A payload study: the same controller on three arms whose second link is heavier.

    >>> from dobkit import robots
    >>> arms = [
    ...     robots.TwoLinkArm(m=(1.0, m2), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    ...     for m2 in (1.0, 1.5, 2.0)
    ... ]
    >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
    >>> dob = robots.DobTrackingController(
    ...     mbar=[0.1, 0.05], tau=0.01, zeta=1.0, lam=20.0, trajectory=traj, dt=1e-3
    ... )
    >>> batch = robots.simulate_batch(arms, dob, t_final=0.2, dt=1e-3)
    >>> batch["e"].shape  # (runs, joints, samples)
    (3, 2, 200)
    """
    single_r = isinstance(robots, RobotModel)
    single_c = isinstance(controllers, TrackingController)
    if single_r and single_c:
        robots, controllers = [robots], [controllers]
    elif single_r:
        robots = [robots] * len(controllers)
    elif single_c:
        controllers = [controllers] * len(robots)
    robots, controllers = list(robots), list(controllers)
    _batch.check_on_error(on_error)
    if len(robots) != len(controllers) or not robots:
        # the core names the mismatch (or the empty batch); chunks must not hide it
        _simulate_robots(robots, controllers, on_error=on_error, **options)
    out = options.pop("out", None)
    if out is not None:
        if client is not None:
            raise InvalidValueError("out= is this process's memory: it cannot take client=")
        if isinstance(out, RobotBatchResult):  # an earlier result's memory, reused in place
            out = dict(out.signals)
        out = {k: v for k, v in out.items() if k != "t"}

    def chunk_args(c: _batch.Chunk) -> tuple[Any, ...]:
        chunk_options = dict(options)
        if out is not None:  # each chunk writes its rows of the caller's arrays (views)
            chunk_options["out"] = {k: v[c.start : c.stop] for k, v in out.items()}
        return (robots[c.start : c.stop], controllers[c.start : c.stop], on_error, chunk_options)

    t, signals, status = _batch.run(
        _run_chunk,
        chunk_args,
        len(robots),
        client=client,
        chunk_size=chunk_size,
        progress=progress,
        gather=gather,
    )
    if out is not None:
        signals = {k: out[k] for k in signals}  # the caller's arrays, written in place
    return RobotBatchResult(t, signals, np.asarray(status))


def _run_chunk(
    robots: list[Any], controllers: list[Any], on_error: str, options: dict[str, Any]
) -> dict[str, Any]:
    """A chunk of a robot batch as one Rust batch (here or on a Dask worker)."""
    out: dict[str, Any] = _simulate_robots(robots, controllers, on_error=on_error, **options)
    return out
