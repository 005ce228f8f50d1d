"""Regressions of the trust issue: each case failed before (a panic, a hang, a silent change of
structure, an abort, a pickle that re-ran a different design) and is checked here against a
closed form or an independent computation."""

from __future__ import annotations

import pickle
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import dobkit
from dobkit import signals as sg

s = dobkit.tf("s")


@pytest.mark.parametrize("method", ["zoh", "tustin"])
def test_c2d_of_a_static_gain_is_the_gain(method):
    # eq. (26): K = m / tau is a static gain; c2d used to panic on it with tustin
    K = dobkit.tf([2e4], [1.0])
    Kd = dobkit.c2d(K, 1e-3, method)
    assert Kd.dt == 1e-3
    assert list(Kd.num) == [2e4] and list(Kd.den) == [1.0]


def test_sampled_loop_with_a_proportional_controller_and_tustin():
    P = dobkit.tf([1.0], [1.0, 0.0])
    loop = dobkit.Loop(P, dob=dobkit.design_q(P, cutoff=50.0), controller=dobkit.tf([20.0], [1.0]))
    t = np.linspace(0.0, 0.5, 501)
    res = loop.simulate(t, r=sg.step(1.0), Ts=1e-3, discretization="tustin")
    # a type-1 loop with the DOB's integrator: the step is tracked
    assert abs(res.y[-1] - 1.0) < 1e-3


def run_isolated(code: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                          text=True, timeout=timeout)


@pytest.mark.parametrize("ts", [745.0, 5e-324])
def test_c2d_with_a_subnormal_state_matrix_returns(ts):
    # exp(-745) is subnormal: to_tf looped for ~1e19 iterations in ldexp; now it returns or
    # raises a dobkit error, in a child process so that a hang is a failure, not a dead run
    proc = run_isolated(f"""
        import dobkit
        try:
            g = dobkit.c2d(dobkit.tf([1], [1, 2, 1]), {ts!r})
            print("ok", g.dt)
        except dobkit.DobkitError as e:
            print("error", type(e).__name__)
    """, timeout=30.0)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split()[0] in ("ok", "error")


def test_rounding_level_leading_coefficient_is_refused_naming_it():
    # 1/(2 s^2) after a state-space round trip with slycot: (5.6e-17 s + 0.5)/s^2
    P = dobkit.tf([5.6e-17, 0.5], [1.0, 0.0, 0.0])
    with pytest.raises(dobkit.InvalidValueError, match=r"5\.6e-17.*tol="):
        dobkit.design_q(P, cutoff=1e3, integrators=2)
    with pytest.raises(dobkit.InvalidValueError, match=r"5\.6e-17"):
        dobkit.Uido(P, bandwidth=1e3)
    stripped = dobkit.tf(P, tol=1e-12)
    assert list(stripped.num) == [0.5] and stripped.relative_degree == 2
    q = dobkit.design_q(stripped, cutoff=1e3, integrators=2)
    assert q.rel_degree == 2
    # a genuine small coefficient is not rounding: a zero at 1e5 rad/s stays
    g = dobkit.tf([1e-5, 1.0], [1.0, 0.0, 0.0])
    assert dobkit.tf(g, tol=1e-12).num.size == 2
    assert dobkit.design_q(g, cutoff=10.0).rel_degree == 1
    with pytest.raises(dobkit.InvalidValueError, match="tol"):
        dobkit.tf(P, tol=0.5)


@pytest.mark.parametrize("bad", [10**12, 2**62, 2**64, 6 * 10**6, -1])
def test_unbounded_orders_are_refused_before_any_allocation(bad):
    P = dobkit.tf([1.0], [2.0, 0.0, 0.0])
    with pytest.raises(dobkit.InvalidValueError, match="integrators"):
        dobkit.design_q(P, cutoff=1.0, integrators=bad)
    with pytest.raises(dobkit.InvalidValueError, match="rel_degree"):
        dobkit.design_q(P, cutoff=1.0, rel_degree=bad)
    with pytest.raises(dobkit.InvalidValueError, match="disturbance"):
        dobkit.Uido(P, disturbance=bad, bandwidth=1.0)


def test_orders_up_to_the_limit_work():
    P = dobkit.tf([1.0], [1.0, 0.0])
    q = dobkit.design_q(P, cutoff=1.0, integrators=30, rel_degree=30)
    assert q.den.size - 1 == 59
    with pytest.raises(dobkit.InvalidValueError, match="n_q"):
        dobkit.design_q(P, cutoff=1.0, integrators=40, rel_degree=40)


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


def test_equivalent_uido_of_a_binomial_uido_round_trips():
    P = dobkit.tf([1.0], [2.0, 0.0, 0.0])
    for k in (1, 2, 3):
        U = dobkit.Uido(P, disturbance=k, bandwidth=300.0)
        back = dobkit.equivalent_uido(U.to_def(), P)
        np.testing.assert_allclose(back.L, U.L, rtol=1e-9)
