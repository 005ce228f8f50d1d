"""The general linear tracking law of eq. (73), ``u_a = F1^-1(s) e + F2^-1(s) q_d``.

Independent truths: the law written here in numpy (its filter discretised by scipy's
``cont2discrete``) inside a MuJoCo ``mj_step`` loop; eq. (71) as the special case; the ideal
error dynamics ``(s^2 - F1^-1) e = (F2^-1 - s^2) q_d`` for what the stability check refuses.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import scipy.signal

import dobkit
from dobkit import robots
from dobkit.mujoco import load, run_controller

ARM = robots.TwoLinkArm(m=(1.3, 0.8), l=(0.6, 0.45), lc=(0.3, 0.2), inertia=(0.04, 0.02))
TRAJ = robots.Trajectory.sinusoid(c=[0.2, -0.4], a=[0.5, 0.3], w=[2.0, 3.0], phi=[0.0, 0.5])
DT = 1e-3
MBAR, TAU = [0.5, 0.1], [0.01, 0.02]
# PID on e with a filtered derivative: F1^-1 = -(kp + ki/s + kd s wf/(s + wf))
KP, KI, KD, WF = np.array([400.0, 600.0]), np.array([2000.0, 4000.0]), np.array([40.0, 50.0]), 300.0


def _f1(i):
    """F1 = 1 / F1^-1 for joint i, as a dobkit transfer function."""
    s = dobkit.tf([1.0, 0.0], [1.0])
    inv = -(KP[i] + KI[i] / s + KD[i] * s * WF / (s + WF))
    return (1 / inv).minreal()


def _numpy_law_in_mujoco(steps):
    """The DOB of sections 4.1-4.2 (ZOH-sampled, as in bench_robots) with the PID law above,
    written here: the integral and the filtered derivative discretised by scipy.
    """
    model, data = load(ARM)
    q0, qd0, _ = TRAJ(0.0)
    data.qpos[:], data.qvel[:] = q0, qd0
    mbar, tau = np.array(MBAR), np.array(TAU)
    gain = -np.expm1(-DT / tau)
    kv = mbar * gain / DT
    x_f = kv * qd0
    # the strictly proper part of F1^-1 on e: -ki/s + (kd wf^2)/(s + wf), with the direct
    # term -kd wf (kd s wf/(s + wf) = kd wf - kd wf^2/(s + wf))
    filters = []
    for i in range(2):
        # -ki/s + kd wf^2/(s + wf) = ((kd wf^2 - ki) s - ki wf) / (s (s + wf))
        num = [KD[i] * WF**2 - KI[i], -KI[i] * WF]
        a, b, c, _, _ = scipy.signal.cont2discrete(
            scipy.signal.tf2ss(num, [1.0, WF, 0.0]), DT, method="zoh"
        )
        filters.append([a, b[:, 0], c[0], np.zeros(a.shape[0])])
    q_out = np.empty((2, steps))
    for k in range(steps):
        q, qd = data.qpos.copy(), data.qvel.copy()
        q_d, _, qdd_d = TRAJ(k * DT)
        e = q - q_d
        u_a = np.empty(2)
        for i, (a, b, c, x) in enumerate(filters):
            u_a[i] = -KP[i] * e[i] - KD[i] * WF * e[i] + c @ x + qdd_d[i]
            filters[i][3] = a @ x + b * e[i]
        d_hat = kv * qd - x_f
        data.ctrl[:] = mbar * u_a - d_hat
        x_f = x_f + gain * mbar * u_a
        q_out[:, k] = q
        mujoco.mj_step(model, data)
    return q_out


def test_the_law_in_mujoco_is_dobkits():
    steps = 3000
    q_np = _numpy_law_in_mujoco(steps)
    dob = robots.DobTrackingController(
        mbar=MBAR, tau=TAU, F1=[_f1(0), _f1(1)], trajectory=TRAJ, dt=DT
    )
    ours = robots.simulate(ARM, dob, t_final=steps * DT, dt=DT)
    assert np.abs(ours.q - q_np).max() < 1e-9
    model, data = load(ARM)
    data.qpos[:], data.qvel[:] = TRAJ(0.0)[:2]
    mj = run_controller(model, data, dob, t_final=steps * DT)
    assert np.abs(mj.q - q_np).max() < 1e-9


def test_integral_action_removes_the_steady_error_eq_71_leaves():
    """Computed torque (no DOB) holding a point against a load ``d``: eq. (71) settles at
    ``e = -Lambda^-2 M(q)^-1 d`` (from ``M u_a = d``, ``u_a = -Lambda^2 e``); the PID law of
    eq. (73) at ``e = 0``.
    """
    hold = robots.Trajectory.sinusoid(c=[0.2, -0.4], a=[0.0, 0.0], w=[1.0, 1.0])
    d, lam = np.array([1.0, -0.5]), np.array([20.0, 25.0])
    eq71 = robots.ComputedTorqueController(1.0, lam, hold, model=ARM)
    eq73 = robots.ComputedTorqueController(F1=[_f1(0), _f1(1)], trajectory=hold, model=ARM, dt=DT)
    e71 = robots.simulate(ARM, eq71, t_final=8.0, dt=DT, constant=d).e[:, -1]
    e73 = robots.simulate(ARM, eq73, t_final=8.0, dt=DT, constant=d).e[:, -1]
    want = np.zeros(2)
    for _ in range(60):  # M is taken where the arm settles, q_d + e: a fixed point
        want = -np.linalg.solve(ARM.mass_matrix(np.array([0.2, -0.4]) + want), d) / lam**2
    np.testing.assert_allclose(e71, want, rtol=1e-9)
    assert np.abs(e73).max() < 1e-9 * np.abs(want).max()


def test_eq_71_is_the_special_case_for_every_controller():
    zeta, lam = 0.9, np.array([20.0, 25.0])
    f1 = [dobkit.tf([-1.0], [2 * zeta * lam[i], lam[i] ** 2]) for i in range(2)]
    f2 = dobkit.tf([1.0], [1.0, 0.0, 0.0])
    model = ARM
    pairs = [
        (
            robots.DobTrackingController(MBAR, TAU, zeta, lam, TRAJ, model=model, dt=DT),
            robots.DobTrackingController(
                MBAR, TAU, F1=f1, F2=f2, trajectory=TRAJ, model=model, dt=DT
            ),
        ),
        (
            robots.PassivityController([5.0, 1.0], zeta, lam, TRAJ, mbar=MBAR, dt=DT),
            robots.PassivityController([5.0, 1.0], F1=f1, trajectory=TRAJ, mbar=MBAR, dt=DT),
        ),
        (
            robots.ComputedTorqueController(zeta, lam, TRAJ, model=model),
            robots.ComputedTorqueController(F1=f1, trajectory=TRAJ, model=model, dt=DT),
        ),
    ]
    for a, b in pairs:
        ra = robots.simulate(ARM, a, t_final=1.0, dt=DT, coulomb=[0.3, 0.1])
        rb = robots.simulate(ARM, b, t_final=1.0, dt=DT, coulomb=[0.3, 0.1])
        assert np.abs(ra.q - rb.q).max() < 1e-13, type(a).__name__
    # section 4.4's equivalence holds for the general law too
    dob = pairs[0][1]
    passivity = robots.equivalent_passivity(dob)
    ra = robots.simulate(ARM, dob, t_final=1.0, dt=DT)
    rb = robots.simulate(ARM, passivity, t_final=1.0, dt=DT)
    assert np.abs(ra.tau - rb.tau).max() < 1e-10


def test_a_law_without_a_stability_guarantee_is_refused():
    # F1^-1 = -k: (s^2 + k) e = 0, poles on the imaginary axis
    with pytest.raises(dobkit.InvalidValueError, match=r"joint 1: .* pole at .*\+20\.0+j"):
        robots.DobTrackingController(
            MBAR, TAU, F1=[_f1(0), dobkit.tf([-1.0], [400.0])], trajectory=TRAJ, dt=DT
        )
    # the ideal loop of a law that is accepted is stable: the roots of s^2 d1 - n1
    g = (1 / _f1(0)).minreal()
    char = np.polysub(np.polymul([1.0, 0.0, 0.0], g.den), g.num)
    assert np.roots(char).real.max() < 0
    with pytest.raises(dobkit.InvalidValueError, match="relative degree 2"):
        robots.DobTrackingController(
            MBAR, TAU, F1=dobkit.tf([-1.0], [1.0, 40.0, 400.0]), trajectory=TRAJ, dt=DT
        )
    with pytest.raises(dobkit.InvalidValueError, match="continuous-time"):
        robots.DobTrackingController(
            MBAR, TAU, F1=dobkit.tf([-1.0], [1.0, 40.0], dt=DT), trajectory=TRAJ, dt=DT
        )
    with pytest.raises(dobkit.InvalidValueError, match="not both"):
        robots.DobTrackingController(MBAR, TAU, 1.0, 20.0, TRAJ, F1=_f1(0), dt=DT)
    with pytest.raises(dobkit.InvalidValueError, match="missing lam"):
        robots.DobTrackingController(MBAR, TAU, 1.0, trajectory=TRAJ, dt=DT)
    with pytest.raises(dobkit.InvalidValueError, match="F2 without F1"):
        robots.DobTrackingController(MBAR, TAU, F2=_f1(0), trajectory=TRAJ, dt=DT)
    with pytest.raises(dobkit.DimensionError, match="F1: expected one transfer function or 2"):
        robots.DobTrackingController(MBAR, TAU, F1=[_f1(0)] * 3, trajectory=TRAJ, dt=DT)
    with pytest.raises(dobkit.InvalidValueError, match="need the sampling time dt"):
        robots.ComputedTorqueController(F1=_f1(0), trajectory=TRAJ, model=ARM)
    with pytest.raises(TypeError, match="trajectory"):
        robots.DobTrackingController(MBAR, TAU, 1.0, 20.0, dt=DT)
    with pytest.raises(dobkit.InvalidValueError, match=r"dt is the sampling time of eq\. \(73\)"):
        robots.ComputedTorqueController(1.0, 20.0, TRAJ, model=ARM, dt=DT)
    with pytest.raises(TypeError, match="got a str"):
        robots.DobTrackingController(MBAR, TAU, F1="abc", trajectory=TRAJ, dt=DT)


def test_the_filter_states_travel_with_a_pickle():
    """Stepped by hand (a run would reset them): a pickled copy goes on exactly, a fresh
    controller does not (the integral state matters).
    """
    import copy
    import pickle

    ctl = robots.ComputedTorqueController(F1=_f1(0), trajectory=TRAJ, model=ARM, dt=DT)
    ctl.reset(*TRAJ(0.0)[:2])
    q, qd = np.array([0.3, -0.2]), np.array([0.1, 0.0])
    for k in range(50):
        ctl.step(k * DT, q + 0.01 * k, qd)
    clones = [pickle.loads(pickle.dumps(ctl)), copy.deepcopy(ctl)]
    fresh = robots.ComputedTorqueController(F1=_f1(0), trajectory=TRAJ, model=ARM, dt=DT)
    fresh.reset(*TRAJ(0.0)[:2])
    want = ctl.step(50 * DT, q, qd)
    for c in clones:
        np.testing.assert_array_equal(c.step(50 * DT, q, qd), want)
    assert np.abs(fresh.step(50 * DT, q, qd) - want).max() > 1e-3
