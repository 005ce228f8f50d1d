"""Pickles: designs, systems, batch results, trajectories and controllers (with their state)
round-trip as what they were, and a corrupt pickle is a dobkit error.
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import dobkit

from helpers import controllers


def test_pickles_hold_what_was_designed_not_the_callers_arrays():
    num, den = np.array([1.0]), np.array([2.0, 0.0, 0.0])
    poles = np.array([-10.0, -20.0, -30.0])
    q = dobkit.design_q((num, den), cutoff=10.0, integrators=2)
    qp = dobkit.design_q((num, den), prototype=poles, integrators=2)
    u = dobkit.Uido((num, den), poles=poles)
    den[0], poles[0] = 5.0, -99.0  # the caller reuses the arrays
    for obj in (q, qp, u):
        back = pickle.loads(pickle.dumps(obj))
        a, b = (obj, back) if not isinstance(obj, dobkit.Uido) else (obj.Q, back.Q)
        assert a.allclose(b, rtol=1e-15), type(obj)


def test_batch_result_copies_pickles_and_empty_len():
    import copy

    P = dobkit.tf([1.0], [0.5, 0.0, 0.0])
    C = dobkit.pid(400.0, 0.0, 40.0, tau_f=1e-3)
    loops = [dobkit.Loop(P, dob=dobkit.design_q(P, cutoff=c), controller=C) for c in (100.0, 200.0)]
    t = np.linspace(0.0, 0.1, 101)
    b = dobkit.simulate_batch(loops, t, d=1.0)
    for other in (copy.copy(b), copy.deepcopy(b), pickle.loads(pickle.dumps(b))):
        assert type(other) is type(b) and len(other) == 2
        np.testing.assert_array_equal(other.y, b.y)
    empty = dobkit.simulation.BatchResult(t=t)
    assert len(empty) == 0
    with pytest.raises(AttributeError):
        empty.y  # noqa: B018


@pytest.mark.parametrize("kind", range(4))
def test_trajectories_and_controllers_pickle_with_their_state(kind):
    traj = dobkit.robots.Trajectory.sinusoid(c=(0.1, -0.2), a=0.3, w=(1.0, 2.0))
    back = pickle.loads(pickle.dumps(traj))
    for t in (0.0, 0.37, 2.0):
        for x, y in zip(traj(t), back(t), strict=True):
            np.testing.assert_array_equal(x, y)
    ctl = controllers(traj)[kind]
    ctl.reset([0.1, -0.2], [0.0, 0.0])
    q, qd = np.array([0.12, -0.18]), np.array([0.1, -0.05])
    for k in range(5):  # build up filter state
        ctl.step(k * 1e-3, q, qd)
    clone = pickle.loads(pickle.dumps(ctl))
    assert type(clone) is type(ctl)
    # the clone continues from the same state: the next torques are bit-identical
    for k in range(5, 9):
        np.testing.assert_array_equal(ctl.step(k * 1e-3, q, qd), clone.step(k * 1e-3, q, qd))
    np.testing.assert_array_equal(ctl.d_hat, clone.d_hat)


def test_controller_pickle_garbage_is_a_dobkit_error():
    with pytest.raises(dobkit.DobkitError):
        dobkit._core._controller_from_bytes(b"\x00\x01garbage")
    with pytest.raises(dobkit.DobkitError):
        dobkit._core._trajectory_from_bytes(b"")


class Plant(dobkit.TransferFunction):
    """A user's subclass (module level, so that pickle can find it)."""


def test_transfer_function_subclass_unpickles_as_itself():
    g = Plant([1.0], [1.0, 1.0])
    back = pickle.loads(pickle.dumps(g))
    assert type(back) is Plant and back.allclose(g, rtol=0.0)
