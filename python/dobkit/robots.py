"""Rigid robots of section 4 and their DOB tracking control.

Models with the dynamics of eq. (63) (the closed-form :class:`~dobkit.robots.TwoLinkArm` and a
:class:`~dobkit.robots.SerialChain` of any length), desired trajectories, the DOB tracking controller and its
passivity-based equivalent (section 4.4), computed-torque and PD baselines, and the
closed-loop simulation in Rust (one run or a parallel batch).
"""

from __future__ import annotations

from typing import Any

from dobkit._core import (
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
    simulate,
)
from dobkit._core import simulate_robots as _simulate_robots

__all__ = [
    "ComputedTorqueController",
    "DobTrackingController",
    "PassivityController",
    "PdController",
    "RobotModel",
    "SerialChain",
    "Sinusoid",
    "TrackingController",
    "Trajectory",
    "TwoLinkArm",
    "equivalent_passivity",
    "simulate",
    "simulate_batch",
]


def Sinusoid(c: Any, a: Any, w: Any, phi: Any = None) -> Trajectory:
    """``q_d(t) = c + a sin(w t + phi)`` per joint: :meth:`Trajectory.sinusoid`."""
    return Trajectory.sinusoid(c, a, w, phi)


def simulate_batch(robots: Any, controllers: Any, **options: Any) -> dict[str, Any]:
    """Many closed-loop runs in parallel in Rust (rayon, GIL released).

    ``robots`` and ``controllers`` are sequences of equal length, or one of them a single
    object used for every run; ``options`` as :func:`simulate` plus ``threads``. Returns
    ``t`` and ``q``, ``qd``, ``tau``, ``e``, ``d_hat`` as ``(n_runs, n_joints, N)`` arrays, or
    those of ``signals=`` (``signals=("e",)`` for a Monte Carlo of tracking errors keeps a
    fifth of the memory). ``out=`` (a dict of such arrays, e.g. an earlier result) is written
    in place: repeated batches then reuse their memory.
    """
    single_r = isinstance(robots, RobotModel)
    single_c = isinstance(controllers, TrackingController)
    if single_r and single_c:
        robots, controllers = [robots], [controllers]
    elif single_r:
        robots = [robots] * len(controllers)
    elif single_c:
        controllers = [controllers] * len(robots)
    return _simulate_robots(list(robots), list(controllers), **options)
