"""The adaptive passivity controller of Slotine and Li (section 4.4's extension).

Independent truths: MuJoCo's ``mj_step`` with the law written in numpy (the regressor itself is
checked against MuJoCo in test_regressor.py), the true robot's inverse dynamics for the learnt
torque, and the non-adaptive run for what adaptation buys.
"""

from __future__ import annotations

import copy
import pickle

import mujoco
import numpy as np
import pytest

import dobkit
from dobkit import robots
from dobkit.mujoco import load, run_controller

from helpers import seven_dof

W = np.array([0.9, 1.3, 1.7, 2.2, 2.7, 3.1, 3.6])
TRAJ = robots.Trajectory.sinusoid(c=np.zeros(7), a=0.6 * np.ones(7), w=W, phi=np.linspace(0, 2, 7))
DT = 1e-3


def _truth_and_guess():
    chain = seven_dof(0)
    # every link 30 % heavier or lighter (mass, first moments and inertia alike)
    scale = np.repeat(np.where(np.arange(7) % 2 == 0, 1.3, 0.7), 10)
    return chain, chain.from_parameters(scale * chain.parameters())


def _adaptive(model, gamma=5.0, trajectory=TRAJ):
    return robots.AdaptivePassivityController(
        model=model, lam=10.0, K_d=20.0, Gamma=gamma, trajectory=trajectory, dt=DT
    )


def _torque_error(chain, theta, t0, t1):
    """Max |Y theta - tau_true| along the desired motion on [t0, t1]."""
    worst = 0.0
    for t in np.linspace(t0, t1, 100):
        q, qd, qdd = TRAJ(t)
        y = chain.regressor(q, qd, qd, qdd)
        worst = max(worst, np.abs(y @ theta - chain.inverse_dynamics(q, qd, qdd)).max())
    return worst


def test_seven_dof_with_30_percent_wrong_parameters_learns_and_tracks():
    chain, guess = _truth_and_guess()
    fixed = robots.simulate(chain, _adaptive(guess, 1e-12), t_final=60.0, dt=DT, signals=["e"])
    run = robots.simulate(chain, _adaptive(guess), t_final=60.0, dt=DT, signals=["e"])
    late = slice(-5000, None)
    e_fixed, e_run = np.abs(fixed.e[:, late]).max(), np.abs(run.e[:, late]).max()
    # measured: 1.1e-2 without adaptation, 4.9e-5 with it (the sampled loop's floor with the
    # exact parameters is 3.6e-4: the estimate also absorbs part of the held torque's lag)
    assert e_fixed > 5e-3
    assert e_run < 1e-4
    assert np.abs(run.e[:, :1000]).max() > 5 * e_run  # it converges, it does not start there
    theta_hat = run.controller.theta_hat
    before = _torque_error(chain, guess.parameters(), 60.0, 67.0)
    after = _torque_error(chain, theta_hat, 60.0, 67.0)
    # measured 2.46 -> 0.21 N m (torques up to 55 N m); the slow directions keep converging
    # (0.034 N m after 200 s at dt = 0.1 ms)
    assert after < 0.15 * before
    # the run left the controller given untouched
    np.testing.assert_array_equal(_adaptive(guess).theta_hat, guess.parameters())


def _numpy_law_in_mujoco(chain, guess, steps):
    """The Slotine-Li law and update written here in numpy, in an mj_step RK4 loop."""
    model, data = load(chain)
    theta = guess.parameters().copy()
    lam, kd, gamma = 10.0, 20.0, 5.0
    q0, qd0, _ = TRAJ(0.0)
    data.qpos[:], data.qvel[:] = q0, qd0
    qs = np.empty((7, steps))
    for k in range(steps):
        q, qd = data.qpos.copy(), data.qvel.copy()
        q_d, qd_d, qdd_d = TRAJ(k * DT)
        qd_r = qd_d - lam * (q - q_d)
        qdd_r = qdd_d - lam * (qd - qd_d)
        s = qd - qd_r
        y = guess.regressor(q, qd, qd_r, qdd_r)
        data.ctrl[:] = y @ theta + guess.armature * qdd_r - kd * s
        theta -= DT * gamma * (y.T @ s)
        qs[:, k] = q
        mujoco.mj_step(model, data)
    return qs, theta


def test_the_law_in_mujoco_is_dobkits():
    chain, guess = _truth_and_guess()
    steps = 2000
    qs, theta = _numpy_law_in_mujoco(chain, guess, steps)
    ctl = _adaptive(guess)
    ours = robots.simulate(chain, ctl, t_final=steps * DT, dt=DT)
    assert np.abs(ours.q - qs).max() < 1e-9
    np.testing.assert_allclose(ours.controller.theta_hat, theta, rtol=1e-9, atol=1e-12)
    # mujoco.run_controller steps the controller object itself
    model, data = load(chain)
    data.qpos[:], data.qvel[:] = TRAJ(0.0)[:2]
    mj = run_controller(model, data, ctl, t_final=steps * DT)
    assert mj.controller is ctl
    assert np.abs(mj.q - qs).max() < 1e-12
    np.testing.assert_allclose(ctl.theta_hat, theta, rtol=1e-9, atol=1e-12)


def test_a_load_it_does_not_model_bends_it_unlike_the_dob():
    """Section 4.4 side by side, on the same model error and friction: the DOB's error does not
    depend on a constant load (it estimates it), the adaptive controller's does.
    """
    arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    chain = arm.to_chain()
    guess = chain.from_parameters(0.7 * chain.parameters())
    traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.8, 0.6], w=[2.0, 3.1])
    adaptive = robots.AdaptivePassivityController(
        model=guess, lam=10.0, K_d=5.0, Gamma=2.0, trajectory=traj, dt=DT
    )
    dob = robots.DobTrackingController(
        mbar=[0.1, 0.05], tau=0.01, zeta=1.0, lam=20.0, trajectory=traj, model=guess, dt=DT
    )

    def late_error(ctl, load):
        run = robots.simulate(arm, ctl, t_final=20.0, dt=DT, constant=load, coulomb=[0.3, 0.2])
        return np.abs(run.e[:, -2000:]).max()

    # measured: DOB 1.82e-3 -> 1.83e-3, adaptive 3.68e-3 -> 4.88e-3
    d0, d1 = late_error(dob, [0.0, 0.0]), late_error(dob, [2.0, -1.0])
    a0, a1 = late_error(adaptive, [0.0, 0.0]), late_error(adaptive, [2.0, -1.0])
    assert abs(d1 - d0) < 0.02 * d0
    assert a1 > 1.2 * a0


def test_pickle_batch_and_copies_continue_the_run():
    chain, guess = _truth_and_guess()
    ctl = _adaptive(guess)
    first = robots.simulate(chain, ctl, t_final=0.5, dt=DT)
    later = first.controller
    assert not np.array_equal(later.theta_hat, ctl.theta_hat)
    for clone in (pickle.loads(pickle.dumps(later)), copy.deepcopy(later)):
        assert isinstance(clone, robots.AdaptivePassivityController)
        np.testing.assert_array_equal(clone.theta_hat, later.theta_hat)
    # a batch is the single runs, bit for bit
    ctls = [_adaptive(guess, g) for g in (1.0, 5.0)]
    batch = robots.simulate_batch(chain, ctls, t_final=0.5, dt=DT, threads=2)
    for i, c in enumerate(ctls):
        np.testing.assert_array_equal(
            batch["q"][i], robots.simulate(chain, c, t_final=0.5, dt=DT).q
        )
    # a full Gamma, a diagonal one and the scalar agree
    p = 70
    runs = [
        robots.simulate(chain, _adaptive(guess, g), t_final=0.2, dt=DT).q
        for g in (5.0, np.full(p, 5.0), 5.0 * np.eye(p))
    ]
    np.testing.assert_allclose(runs[1], runs[0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(runs[2], runs[0], rtol=0, atol=1e-12)
    # a two-link arm is accepted as the model (as its chain)
    arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    traj2 = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
    c2 = robots.AdaptivePassivityController(
        model=arm, lam=10.0, K_d=5.0, Gamma=1.0, trajectory=traj2, dt=DT
    )
    assert isinstance(c2.model, robots.SerialChain)
    np.testing.assert_array_equal(c2.theta_hat, arm.to_chain().parameters())


def test_bad_input_is_named():
    _, guess = _truth_and_guess()
    with pytest.raises(dobkit.DimensionError, match="Gamma: expected a scalar, 70 diagonal"):
        _adaptive(guess, np.ones(7))
    with pytest.raises(dobkit.InvalidValueError, match="positive definite"):
        _adaptive(guess, -1.0)
    asym = np.eye(70)
    asym[0, 1] = 0.5
    with pytest.raises(dobkit.InvalidValueError, match="symmetric"):
        _adaptive(guess, asym)
    with pytest.raises(dobkit.InvalidValueError, match="Gamma"):
        _adaptive(guess, np.nan)
    with pytest.raises(dobkit.InvalidValueError, match=r"K_d\[0\] must be > 0"):
        robots.AdaptivePassivityController(
            model=guess, lam=1.0, K_d=0.0, Gamma=1.0, trajectory=TRAJ, dt=DT
        )
    short = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
    with pytest.raises(dobkit.DimensionError, match="trajectory has 2 joints"):
        _adaptive(guess, trajectory=short)
    with pytest.raises(TypeError):
        robots.AdaptivePassivityController(
            model="arm", lam=1.0, K_d=1.0, Gamma=1.0, trajectory=TRAJ, dt=DT
        )


def test_fast_mode_counts_the_laws_own_velocity_gain_and_a_failed_step_changes_nothing():
    """The held torque holds -K_d qd and -M_hat Lambda qd (inside Y theta_hat): with Lambda dt
    above 2 the loop diverges however small K_d is, and fast_mode_gain says so.
    """
    arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])

    def ctl(lam):
        return robots.AdaptivePassivityController(
            model=arm, lam=lam, K_d=1.0, Gamma=1e-9, trajectory=traj, dt=DT
        )

    slow, fast = ctl(1000.0), ctl(2500.0)
    assert slow.fast_mode_gain(arm) < 2.0 < fast.fast_mode_gain(arm)
    robots.simulate(arm, slow, t_final=0.2, dt=DT)
    with pytest.raises(dobkit.NumericalError):
        robots.simulate(arm, fast, t_final=0.2, dt=DT)
    # an overflowing step raises and keeps theta_hat (it stays picklable)
    c = ctl(10.0)
    c.reset([0.0, 0.0], [0.0, 0.0])
    before = c.theta_hat.copy()
    with pytest.raises(dobkit.NumericalError, match="theta_hat is unchanged"):
        c.step(0.0, [0.0, 0.0], [1e200, 1e200])
    np.testing.assert_array_equal(c.theta_hat, before)
    pickle.dumps(c)
