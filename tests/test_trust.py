"""Regressions of the trust issue: each case failed before (a panic, a hang, a silent change of
structure, an abort, a pickle that re-ran a different design) and is checked here against a
closed form or an independent computation.
"""

from __future__ import annotations

import pickle
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import dobkit
from dobkit import signals as sg

from helpers import planar_chain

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
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


@pytest.mark.parametrize("ts", [745.0, 5e-324])
def test_c2d_with_a_subnormal_state_matrix_returns(ts):
    # exp(-745) is subnormal: to_tf looped for ~1e19 iterations in ldexp; now it returns or
    # raises a dobkit error, in a child process so that a hang is a failure, not a dead run
    proc = run_isolated(
        f"""
        import dobkit
        try:
            g = dobkit.c2d(dobkit.tf([1], [1, 2, 1]), {ts!r})
            print("ok", g.dt)
        except dobkit.DobkitError as e:
            print("error", type(e).__name__)
    """,
        timeout=30.0,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split()[0] in ("ok", "error")


def test_rounding_level_leading_coefficient_is_refused_naming_it():
    # 1/(2 s^2) after a state-space round trip with slycot: (5.6e-17 s + 0.5)/s^2
    P = dobkit.tf([5.6e-17, 0.5], [1.0, 0.0, 0.0])
    with pytest.raises(dobkit.InvalidValueError, match=r"5\.6e-17.*tol="):
        dobkit.design_q(P, cutoff=1e3, integrators=2)
    with pytest.raises(dobkit.InvalidValueError, match=r"5\.6e-17"):
        dobkit.Uido(P, cutoff=1e3)
    stripped = dobkit.tf(P, tol=1e-12)
    assert list(stripped.num) == [0.5] and stripped.relative_degree == 2
    q = dobkit.design_q(stripped, cutoff=1e3, integrators=2)
    assert q.relative_degree == 2
    # a genuine small coefficient is not rounding: a zero at 1e5 rad/s stays
    g = dobkit.tf([1e-5, 1.0], [1.0, 0.0, 0.0])
    assert dobkit.tf(g, tol=1e-12).num.size == 2
    assert dobkit.design_q(g, cutoff=10.0).relative_degree == 1
    with pytest.raises(dobkit.InvalidValueError, match="tol"):
        dobkit.tf(P, tol=0.5)


@pytest.mark.parametrize("bad", [10**12, 2**62, 2**64, 6 * 10**6, -1])
def test_unbounded_orders_are_refused_before_any_allocation(bad):
    P = dobkit.tf([1.0], [2.0, 0.0, 0.0])
    with pytest.raises(dobkit.InvalidValueError, match="integrators"):
        dobkit.design_q(P, cutoff=1.0, integrators=bad)
    with pytest.raises(dobkit.InvalidValueError, match="relative_degree"):
        dobkit.design_q(P, cutoff=1.0, relative_degree=bad)
    with pytest.raises(dobkit.InvalidValueError, match="integrators"):
        dobkit.Uido(P, integrators=bad, cutoff=1.0)


def test_orders_up_to_the_limit_work():
    P = dobkit.tf([1.0], [1.0, 0.0])
    q = dobkit.design_q(P, cutoff=1.0, integrators=30, relative_degree=30)
    assert q.den.size - 1 == 59
    with pytest.raises(dobkit.InvalidValueError, match="n_q"):
        dobkit.design_q(P, cutoff=1.0, integrators=40, relative_degree=40)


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
        U = dobkit.Uido(P, integrators=k, cutoff=300.0)
        back = dobkit.equivalent_uido(U.to_def(), P)
        np.testing.assert_allclose(back.L, U.L, rtol=1e-9)


# -- Python-side defects --------------------------------------------------------------------


def two_link():
    return dobkit.robots.TwoLinkArm(
        m=(1.0, 0.8), l=(0.5, 0.4), lc=(0.25, 0.2), inertia=(0.02, 0.01)
    )


def controllers(traj):
    R = dobkit.robots
    arm = two_link()
    return [
        R.DobTrackingController(
            mbar=(0.3, 0.1), tau=0.01, zeta=0.9, lam=20.0, trajectory=traj, model=arm, dt=1e-3
        ),
        R.PassivityController(
            Kv=(5.0, 2.0), zeta=0.9, lam=20.0, trajectory=traj, mbar=(0.3, 0.1), dt=1e-3
        ),
        R.ComputedTorqueController(zeta=0.9, lam=20.0, trajectory=traj, model=arm),
        R.PdController(kp=(50.0, 20.0), kd=(5.0, 2.0), trajectory=traj, model=arm),
    ]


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


def test_reset_while_a_run_is_going_is_fine():
    import threading

    traj = dobkit.robots.Trajectory.sinusoid(c=(0.1, -0.2), a=0.3, w=(1.0, 2.0))
    ctl = controllers(traj)[0]
    errors = []

    def run():
        try:
            dobkit.robots.simulate(two_link(), ctl, t_final=100.0, dt=1e-3)
        except BaseException as exc:
            errors.append(exc)

    th = threading.Thread(target=run)
    th.start()
    resets = 0
    while th.is_alive() or resets == 0:
        ctl.reset([0.0, 0.0], [0.0, 0.0])  # raised RuntimeError("Already borrowed") before
        resets += 1
    th.join()
    assert not errors


def test_division_by_zero_is_also_a_zero_division_error():
    assert issubclass(dobkit.DivisionByZeroError, ZeroDivisionError)
    assert issubclass(dobkit.DivisionByZeroError, dobkit.DobkitError)
    with pytest.raises(ZeroDivisionError):
        dobkit.tf([1.0], [1.0, 1.0]) / dobkit.tf([0.0], [1.0])
    assert pickle.loads(pickle.dumps(dobkit.DivisionByZeroError("x"))).args == ("x",)


def test_signal_and_arrays_do_not_mix_silently():
    sig = sg.step(1.0)
    with pytest.raises(TypeError):
        sig + np.zeros(3)
    with pytest.raises(TypeError):
        np.zeros(3) + sig
    assert sum([sig, sg.ramp(1.0)])(np.array([1.0]))[0] == 2.0


def test_plot_draws_what_was_recorded():
    import matplotlib

    matplotlib.use("Agg")
    P = dobkit.tf([1.0], [1.0, 0.0])
    loop = dobkit.Loop(P, dob=dobkit.design_q(P, cutoff=50.0), controller=dobkit.tf([20.0], [1.0]))
    res = loop.simulate(np.linspace(0, 0.1, 101), r=1.0, signals=("e",))
    fig = res.plot()
    assert [a.get_ylabel() for a in fig.axes] == ["e"]
    with pytest.raises(dobkit.InvalidValueError, match="not recorded"):
        res.plot(signals=("y",))


def test_report_leaves_the_callers_backend_and_figures_alone(tmp_path):
    proc = run_isolated(
        f"""
        import matplotlib
        matplotlib.use("svg")
        import matplotlib.pyplot as plt
        mine = plt.figure()
        from dobkit import report
        report.feedback_form_section(__import__("pathlib").Path({str(tmp_path)!r}))
        report.time_domain_section(__import__("pathlib").Path({str(tmp_path)!r}))
        assert matplotlib.get_backend().lower() == "svg", matplotlib.get_backend()
        assert plt.fignum_exists(mine.number)
        assert plt.get_fignums() == [mine.number], plt.get_fignums()
        print("ok")
    """,
        timeout=300.0,
    )
    assert proc.returncode == 0 and "ok" in proc.stdout, proc.stderr[-2000:]


def test_discrete_bode_grid_ends_at_nyquist():
    from dobkit.plotting import default_omega

    Ts = 1e-3
    q = dobkit.design_q(dobkit.tf([1.0], [1.0, 0.0]), cutoff=200.0)
    qz = dobkit.c2d(dobkit.tf(q), Ts, "tustin")
    for systems in ([qz], [qz, q]):
        w = default_omega(systems)
        assert w[-1] == pytest.approx(np.pi / Ts, rel=1e-12)
        assert w[0] < 200.0 / 100


def test_nonfinite_robot_inputs_and_results_are_refused():
    R = dobkit.robots
    with pytest.raises(dobkit.InvalidValueError, match="overflow"):
        R.Trajectory.sinusoid(c=0.0, a=1.0, w=1e200)
    traj = R.Trajectory.sinusoid(c=(0.1, -0.2), a=0.3, w=(1.0, 2.0))
    ctl = controllers(traj)[0]
    with pytest.raises(dobkit.InvalidValueError):
        ctl.step(np.inf, [0.0, 0.0], [0.0, 0.0])
    with pytest.raises(dobkit.InvalidValueError):
        ctl.step(0.0, [np.nan, 0.0], [0.0, 0.0])
    chain = planar_chain()
    with pytest.raises(dobkit.NumericalError, match="overflow"):
        chain.bias([0.0, 0.0], [1e300, 0.0])


# -- long runs: Ctrl-C and memory ----------------------------------------------------------

CTRL_C = """
import os, signal, threading, time
import numpy as np
import dobkit
P = dobkit.tf([1.0], [0.5, 0.0, 0.0])
loop = dobkit.Loop(P, dob=dobkit.design_q(P, cutoff=200.0),
                   controller=dobkit.pid(400.0, 0.0, 40.0, tau_f=1e-3))
arm = dobkit.robots.TwoLinkArm(m=(1.0, 0.8), l=(0.5, 0.4), lc=(0.25, 0.2), inertia=(0.02, 0.01))
traj = dobkit.robots.Trajectory.sinusoid(c=(0.1, -0.2), a=0.3, w=(1.0, 2.0))
ctl = dobkit.robots.DobTrackingController(mbar=(0.3, 0.1), tau=0.01, zeta=0.9, lam=20.0,
                                          trajectory=traj, dt=1e-3)
t = np.arange(0, 3e7) * 1e-5
sent = []
def fire():
    sent.append(time.perf_counter())
    os.kill(os.getpid(), signal.SIGINT)
timer = threading.Timer(0.5, fire)
timer.start()
try:
    {call}
    print("finished")
except KeyboardInterrupt:
    latency = time.perf_counter() - sent[0]
    timer.join()  # the timer thread may still be returning from os.kill
    print("interrupted", latency, threading.active_count())
"""

CALLS = {
    "Loop.simulate": 'loop.simulate(t, r=1.0, signals=("y",), method="rk4")',
    "simulate_batch": 'dobkit.simulate_batch([loop] * 8, t[:5_000_000], r=1.0, signals=("y",))',
    "robots.simulate": 'dobkit.robots.simulate(arm, ctl, t_final=3e4, dt=1e-3, signals=("e",))',
    "robots.simulate_batch": "dobkit.robots.simulate_batch([arm] * 8, [ctl] * 8, t_final=3e3, "
    'dt=1e-3, signals=("e",))',
}


@pytest.mark.parametrize("name", CALLS)
def test_ctrl_c_stops_a_long_run_promptly(name):
    # each of these runs for 10-60 s; Ctrl-C after 0.5 s must end it within 0.5 s, with no
    # worker thread left (the Timer thread has ended by then: one thread)
    proc = run_isolated(CTRL_C.replace("{call}", CALLS[name]), timeout=120.0)
    assert proc.returncode == 0, proc.stderr[-2000:]
    words = proc.stdout.split()
    assert words[0] == "interrupted", proc.stdout
    assert float(words[1]) < 0.5, proc.stdout
    assert words[2] == "1", proc.stdout


def test_outputs_beyond_memory_are_a_memory_error_not_an_abort():
    # 5e7 points under a 3 GB address-space limit aborted the process (SIGABRT) before
    proc = run_isolated(
        """
        import resource
        resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))
        import numpy as np
        import dobkit
        P = dobkit.tf([1.0], [0.5, 0.0, 0.0])
        loop = dobkit.Loop(P, dob=dobkit.design_q(P, cutoff=200.0),
                           controller=dobkit.pid(400.0, 0.0, 40.0, tau_f=1e-3))
        try:
            t = np.arange(0, 5e7) * 1e-5
            loop.simulate(t, r=1.0)
            print("finished")
        except MemoryError as e:
            print("MemoryError", e)
    """,
        timeout=120.0,
    )
    assert proc.returncode == 0, (proc.returncode, proc.stderr[-2000:])
    assert proc.stdout.startswith("MemoryError"), proc.stdout


# -- wrong types are TypeError, wrong values dobkit errors, never ValueError/AttributeError ---


def _wrong_calls():
    import math

    import dobkit.mujoco as dm

    P = dobkit.tf([1.0], [0.5, 0.0, 0.0])
    loop = dobkit.Loop(
        P, dob=dobkit.design_q(P, cutoff=200.0), controller=dobkit.pid(400.0, 0.0, 40.0, tau_f=1e-3)
    )
    t = np.linspace(0.0, 0.01, 11)
    traj = dobkit.robots.Trajectory.sinusoid(c=(0.1, -0.2), a=0.3, w=(1.0, 2.0))
    ctl = controllers(traj)[0]
    D = dobkit.design_def(P, cutoff=100.0, controller=dobkit.pid(400.0, 0.0, 40.0, tau_f=1e-3))
    family = {"plants": lambda k: dobkit.tf([1.0], [k, 0.0, 0.0]), "parameters": {"k": (0.4, 0.6)}}
    return {
        "saturation=''": (lambda: loop.simulate(t, saturation=""), TypeError),
        "d=['a']": (lambda: loop.simulate(t, d=["a"]), TypeError),
        "signals.step('s')": (lambda: sg.step("s"), TypeError),
        "stable_cutoffs(cutoffs='x')": (lambda: dobkit.stable_cutoffs(P, [P], "x"), TypeError),
        "equivalent_uido([1.0], P)": (lambda: dobkit.equivalent_uido([1.0], P), TypeError),
        "from_mujoco(42)": (lambda: dm.from_mujoco(42), TypeError),
        "run_controller(controller=None)": (
            lambda: dm.run_controller(*dm.load(two_link()), None, t_final=1.0),
            TypeError,
        ),
        "simulate_batch([None], t)": (lambda: dobkit.simulate_batch([None], t), TypeError),
        "run_controller(t_final=nan)": (
            lambda: dm.run_controller(*dm.load(two_link()), ctl, t_final=math.nan),
            dobkit.InvalidValueError,
        ),
        "run_controller(t_final=inf)": (
            lambda: dm.run_controller(*dm.load(two_link()), ctl, t_final=math.inf),
            dobkit.InvalidValueError,
        ),
        "run_controller(t_final=-1)": (
            lambda: dm.run_controller(*dm.load(two_link()), ctl, t_final=-1.0),
            dobkit.InvalidValueError,
        ),
        "robust_stability(grid=0)": (
            lambda: D.robust_stability(**family, grid=0),
            dobkit.InvalidValueError,
        ),
        "mujoco.load(timestep=-1)": (
            lambda: dm.load(two_link(), timestep=-1),
            dobkit.InvalidValueError,
        ),
        "threads=2**64": (
            lambda: dobkit.simulate_batch([loop], t, threads=2**64),
            dobkit.InvalidValueError,
        ),
        "relative_degree=2**63": (
            lambda: dobkit.design_q(P, cutoff=1.0, relative_degree=2**63),
            dobkit.InvalidValueError,
        ),
        "allclose(rtol=nan)": (lambda: P.allclose(P, rtol=math.nan), dobkit.InvalidValueError),
        "poles of 1/(1e-320 s + 1)": (
            lambda: dobkit.tf([1.0], [1e-320, 1.0]).poles(),
            dobkit.NumericalError,
        ),
    }


WRONG = _wrong_calls()


@pytest.mark.parametrize("name", WRONG)
def test_wrong_input_gets_the_right_error(name):
    call, exc = WRONG[name]
    with pytest.raises(exc) as info:
        call()
    assert type(info.value) is not ValueError  # a dobkit error or TypeError, never bare


class Plant(dobkit.TransferFunction):
    """A user's subclass (module level, so that pickle can find it)."""


def test_transfer_function_subclass_unpickles_as_itself():
    g = Plant([1.0], [1.0, 1.0])
    back = pickle.loads(pickle.dumps(g))
    assert type(back) is Plant and back.allclose(g, rtol=0.0)
