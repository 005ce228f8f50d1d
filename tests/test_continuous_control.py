"""Controllers in continuous time (``control="continuous"``): the paper's analysis, and the
sampled controllers converging to it at O(dt).

Independent truths: with the exact model and the DOB working, ``qdd = u_a`` exactly, so the
error obeys the linear ODE of the tracking law, eq. (72) for eq. (71) and ``(s^2 - F1^-1) e
= 0`` for eq. (73): its solution by ``scipy.linalg.expm`` of the companion matrix.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

import dobkit
from dobkit import robots

ARM = robots.TwoLinkArm(m=(1.3, 0.8), l=(0.6, 0.45), lc=(0.3, 0.2), inertia=(0.04, 0.02))
TRAJ = robots.Trajectory.sinusoid(c=[0.2, -0.4], a=[0.5, 0.3], w=[2.0, 3.0], phi=[0.0, 0.5])
E0 = np.array([0.05, -0.03])
KP, KD, KI = 400.0, 40.0, 2000.0


def _start():
    q, qd, _ = TRAJ(0.0)
    return q + E0, qd


def _expected(a, t):
    """The first state of ``x' = a x`` from ``x(0) = (e0, 0, ...)``, per joint, at ``t``."""
    out = np.empty((2, t.size))
    for i in range(2):
        x0 = np.zeros(a.shape[0])
        x0[0] = E0[i]
        out[i] = [(scipy.linalg.expm(a * tk) @ x0)[0] for tk in t]
    return out


def _run(controller, dt, control):
    q0, qd0 = _start()
    return robots.simulate(
        ARM, controller, t_final=0.4, dt=dt, q0=q0, qd0=qd0, signals=["e"], control=control
    )


def _dob(dt, **law):
    return robots.DobTrackingController(
        mbar=[0.5, 0.1], tau=[0.01, 0.02], trajectory=TRAJ, model=ARM, dt=dt, **law
    )


def test_eq_71_in_continuous_time_is_eq_72_and_sampling_is_first_order():
    zeta, lam = 0.7, 20.0
    companion = np.array(
        [[0.0, 1.0], [-(lam**2), -2 * zeta * lam]]
    )  # e'' = -2 zeta lam e' - lam^2 e
    run = _run(_dob(1e-3, zeta=zeta, lam=lam), 1e-3, "continuous")
    want = _expected(companion, run.t)
    assert np.abs(run.e - want).max() < 1e-9  # the RK4 error of the 1 ms step
    # the sampled controller (its torque held) converges at O(dt): halving dt halves the error
    errors = []
    for dt in (4e-3, 2e-3, 1e-3):
        r = _run(_dob(dt, zeta=zeta, lam=lam), dt, "sampled")
        errors.append(np.abs(r.e - _expected(companion, r.t)).max())
    assert errors[0] > 1e-5
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 1.8) & (ratios < 2.2)), (errors, ratios)


def test_eq_73_in_continuous_time_follows_its_own_error_ode():
    # F1^-1 = -(kp + kd s + ki/s): e'' = -kp e - kd e' - ki w, w' = e
    f1 = dobkit.tf([-1.0, 0.0], [KD, KP, KI])
    run = _run(_dob(1e-3, F1=f1), 1e-3, "continuous")
    companion = np.array([[0.0, 1.0, 0.0], [-KP, -KD, -KI], [1.0, 0.0, 0.0]])
    assert np.abs(run.e - _expected(companion, run.t)).max() < 1e-9
    sampled = _run(_dob(1e-3, F1=f1), 1e-3, "sampled")
    assert np.abs(sampled.e - run.e).max() > 1e-6  # sampled, the law departs from it


def test_every_controller_runs_in_continuous_time_and_returns_its_state():
    dt = 1e-3
    chain = ARM.to_chain()
    guess = chain.from_parameters(0.7 * chain.parameters())
    ctls = [
        _dob(dt, zeta=0.9, lam=20.0),
        robots.PassivityController([5.0, 1.0], 0.9, 20.0, TRAJ, mbar=[0.5, 0.1], dt=dt),
        robots.ComputedTorqueController(0.9, 20.0, TRAJ, model=ARM),
        robots.PdController([100.0, 50.0], [20.0, 10.0], TRAJ, model=ARM),
        robots.AdaptivePassivityController(
            model=guess, lam=10.0, K_d=5.0, Gamma=2.0, trajectory=TRAJ, dt=dt
        ),
    ]
    for c in ctls:
        cont = robots.simulate(ARM, c, t_final=1.0, dt=dt, control="continuous")
        samp = robots.simulate(ARM, c, t_final=1.0, dt=dt)
        gap = np.abs(cont.q - samp.q).max()
        assert 0 < gap < 5e-3, (type(c).__name__, gap)
    # the adaptive controller's final estimate comes back from a continuous run too
    adaptive = robots.simulate(ARM, ctls[-1], t_final=1.0, dt=dt, control="continuous")
    assert not np.allclose(adaptive.controller.theta_hat, guess.parameters())
    # a continuous batch is its single runs
    batch = robots.simulate_batch(ARM, ctls[:2], t_final=0.3, dt=dt, control="continuous")
    for i, c in enumerate(ctls[:2]):
        one = robots.simulate(ARM, c, t_final=0.3, dt=dt, control="continuous")
        np.testing.assert_array_equal(batch["q"][i], one.q)


def test_continuous_control_options_are_checked():
    c = _dob(1e-3, zeta=0.9, lam=20.0)
    with pytest.raises(dobkit.InvalidValueError, match="control must be 'sampled' or 'continuous'"):
        robots.simulate(ARM, c, t_final=0.1, dt=1e-3, control="held")
    with pytest.raises(dobkit.InvalidValueError, match="torque limit"):
        robots.simulate(ARM, c, t_final=0.1, dt=1e-3, control="continuous", torque_limit=5.0)
    with pytest.raises(dobkit.InvalidValueError, match="rk4"):
        robots.simulate(
            ARM, c, t_final=0.1, dt=1e-3, control="continuous", integrator="semi_implicit_euler"
        )
    # the controller's own dt does not enter a continuous run: a finer step is allowed
    fine = robots.simulate(ARM, c, t_final=0.1, dt=1e-4, control="continuous")
    assert fine.t.size == 1000


def test_a_continuous_dob_run_hands_over_its_estimate_to_the_sampled_controller():
    """After a continuous run of N steps the controller holds x_f in the sampled DOB's
    coordinates (c qd - x_f_sampled = K qd - x_f_continuous at the final velocity): stepped at
    the final state, its estimate is the continuous one there, which a run one step longer
    records.
    """
    c = _dob(1e-3, zeta=0.9, lam=20.0)
    opts = dict(dt=1e-3, coulomb=[0.5, 0.2], control="continuous")
    short = robots.simulate(ARM, c, t_final=0.5, **opts)
    longer = robots.simulate(ARM, c, t_final=0.501, **opts)
    q_n, qd_n, d_hat_n = longer.q[:, -1], longer.qd[:, -1], longer.d_hat[:, -1]
    last = short.controller
    np.testing.assert_allclose(last.d_hat, d_hat_n, rtol=0, atol=1e-12)
    last.step(0.5, q_n, qd_n)
    np.testing.assert_allclose(last.d_hat, d_hat_n, rtol=0, atol=1e-12)
