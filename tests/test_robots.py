"""Rigid-robot dynamics (eq. 63) against MuJoCo: M, C qd + G, G and forward dynamics."""

from __future__ import annotations

import pickle

import mujoco
import numpy as np
import pytest

import dobkit
from dobkit.mujoco import load, to_mjcf
from dobkit.robots import TwoLinkArm

from helpers import controllers, dob_shadowed_by_passivity, planar_chain

ARM = TwoLinkArm(m=(1.3, 0.8), l=(0.6, 0.45), lc=(0.3, 0.2), inertia=(0.04, 0.02))


def mujoco_terms(model, data, q, qd, tau=(0.0, 0.0)):
    data.qpos[:] = q
    data.qvel[:] = qd
    data.ctrl[:] = tau
    mujoco.mj_forward(model, data)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)  # MuJoCo 4 signature (model, data, dst)
    return M, data.qfrc_bias.copy(), data.qacc.copy()


@pytest.mark.parametrize("seed", range(20))
def test_two_link_against_mujoco(seed):
    rng = np.random.default_rng(seed)
    q, qd, tau = rng.uniform(-3, 3, 2), rng.uniform(-4, 4, 2), rng.uniform(-5, 5, 2)
    model, data = load(ARM)
    M, bias, qacc = mujoco_terms(model, data, q, qd, tau)
    np.testing.assert_allclose(ARM.mass_matrix(q), M, rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        ARM.coriolis_matrix(q, qd) @ qd + ARM.gravity(q), bias, rtol=0, atol=1e-12
    )
    np.testing.assert_allclose(ARM.forward_dynamics(q, qd, tau), qacc, rtol=1e-11, atol=1e-11)
    _, g_only, _ = mujoco_terms(model, data, q, np.zeros(2))
    np.testing.assert_allclose(ARM.gravity(q), g_only, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ARM.inverse_dynamics(q, qd, qacc), tau, rtol=0, atol=1e-11)


@pytest.mark.parametrize("seed", range(5))
def test_mdot_minus_2c_is_skew_symmetric(seed):
    rng = np.random.default_rng(50 + seed)
    q, qd = rng.uniform(-3, 3, 2), rng.uniform(-4, 4, 2)
    eps = 1e-6
    Mdot = (ARM.mass_matrix(q + eps * qd) - ARM.mass_matrix(q - eps * qd)) / (2 * eps)
    N = Mdot - 2 * ARM.coriolis_matrix(q, qd)
    np.testing.assert_allclose(N + N.T, 0.0, atol=1e-8)


def test_bad_input_and_pickling():
    with pytest.raises(dobkit.InvalidValueError, match=r"m\[0\] must be > 0"):
        TwoLinkArm(m=(0.0, 1.0), l=(1.0, 1.0), lc=(0.5, 0.5), inertia=(0.1, 0.1))
    with pytest.raises(dobkit.InvalidValueError, match="inertia"):
        TwoLinkArm(m=(1.0, 1.0), l=(1.0, 1.0), lc=(0.5, 0.5), inertia=(0.1, -0.1))
    with pytest.raises(dobkit.DimensionError, match="2 joints"):
        ARM.mass_matrix([0.1, 0.2, 0.3])
    with pytest.raises(dobkit.InvalidValueError, match="finite"):
        ARM.gravity([np.nan, 0.0])
    with pytest.raises(TypeError):
        to_mjcf("not a robot")
    back = pickle.loads(pickle.dumps(ARM))
    np.testing.assert_array_equal(back.mass_matrix([0.3, 0.4]), ARM.mass_matrix([0.3, 0.4]))


TRUE = TwoLinkArm(m=(1.3, 0.8), l=(0.6, 0.45), lc=(0.3, 0.2), inertia=(0.04, 0.02))
MODEL = TwoLinkArm(m=(1.1, 0.9), l=(0.6, 0.45), lc=(0.28, 0.22), inertia=(0.05, 0.02))
TRAJ = dobkit.robots.Sinusoid(c=(0.2, -0.4), a=(0.5, 0.3), w=(2.0, 3.0), phi=(0.0, 0.5))


def controller(model=None, dt=1e-3, tau=(0.01, 0.02)):
    return dobkit.robots.DobTrackingController(
        mbar=(0.5, 0.1),
        tau=tau,
        zeta=0.9,
        lam=(20.0, 25.0),
        trajectory=TRAJ,
        model=model,
        dt=dt,
    )


@pytest.mark.parametrize("model", [None, MODEL], ids=["no model", "model error"])
def test_rust_simulation_matches_a_mujoco_loop(model):
    # The same controller stepping in a MuJoCo RK4 loop (torque held per step, time k dt) and in
    # dobkit's Rust simulation: the same trajectories to 1e-9 rad over 3 s.
    dt, steps = 1e-3, 3000
    run = dobkit.robots.simulate(TRUE, controller(model, dt), t_final=steps * dt, dt=dt)
    mj_model, data = load(TRUE, timestep=dt)
    q0, qd0, _ = TRAJ(0.0)
    data.qpos[:], data.qvel[:] = q0, qd0
    ctl = controller(model, dt)
    ctl.reset(q0, qd0)
    q_mj = np.empty((2, steps))
    for k in range(steps):
        q_mj[:, k] = data.qpos
        data.ctrl[:] = ctl.step(k * dt, data.qpos.copy(), data.qvel.copy())
        mujoco.mj_step(mj_model, data)
    np.testing.assert_allclose(run["q"], q_mj, rtol=0, atol=1e-9)
    assert np.sqrt(np.mean(run["e"][:, 500:] ** 2)) < 2e-3  # it tracks


def test_dob_and_passivity_controllers_are_equivalent_in_closed_loop():
    # Section 4.4 in a MuJoCo loop with model error: both controllers see the same states;
    # the DOB drives the robot, the passivity controller of equivalent_passivity shadows it.
    dt = 1e-3
    pas, worst = dob_shadowed_by_passivity(TRUE, TRAJ, controller(MODEL, dt), steps=3000, dt=dt)
    # eq. (69) sampled: K_v = Mbar (1 - e^(-dt/tau)) / dt, -> Mbar / tau as dt -> 0
    want = tuple(m * -np.expm1(-dt / t) / dt for m, t in ((0.5, 0.01), (0.1, 0.02)))
    assert pas.Kv == pytest.approx(want, rel=1e-14)
    assert want == pytest.approx((0.5 / 0.01, 0.1 / 0.02), rel=0.06)
    assert worst <= 1e-9


def test_dob_rejects_friction_and_model_error():
    # With Coulomb + viscous friction and model error, the DOB (tau small) tracks far better
    # than the same tracking law with a slow DOB (tau large: nearly no disturbance rejection).
    dt = 1e-3
    fast = dobkit.robots.simulate(
        TRUE, controller(MODEL, dt), t_final=4.0, dt=dt, coulomb=(0.5, 0.3), viscous=(0.2, 0.1)
    )
    slow_ctl = controller(MODEL, dt, tau=(2.0, 2.0))
    slow = dobkit.robots.simulate(
        TRUE, slow_ctl, t_final=4.0, dt=dt, coulomb=(0.5, 0.3), viscous=(0.2, 0.1)
    )
    rms = lambda r: float(np.sqrt(np.mean(r["e"][:, 1000:] ** 2)))  # noqa: E731
    assert rms(fast) * 10 <= rms(slow), (rms(fast), rms(slow))


def test_controller_bad_input():
    with pytest.raises(dobkit.InvalidValueError, match=r"tau\[0\] must be > 0"):
        dobkit.robots.DobTrackingController(
            mbar=1.0, tau=(0.0, 0.1), zeta=1.0, lam=1.0, trajectory=TRAJ, dt=1e-3
        )
    with pytest.raises(dobkit.InvalidValueError, match="dt must be"):
        dobkit.robots.DobTrackingController(
            mbar=1.0, tau=0.1, zeta=1.0, lam=1.0, trajectory=TRAJ, dt=0.0
        )
    with pytest.raises(dobkit.DimensionError):
        controller().step(0.0, [0.1, 0.2, 0.3], [0.0, 0.0])
    with pytest.raises(dobkit.InvalidValueError, match="samples at dt"):
        dobkit.robots.simulate(TRUE, controller(dt=1e-3), t_final=1.0, dt=2e-3)


def test_two_link_mjcf_keeps_its_names():
    """The arm is exported as its two-joint chain under the arm's names."""
    mj_model, _ = load(TRUE, timestep=1e-3)
    assert [mj_model.joint(i).name for i in range(2)] == ["j1", "j2"]
    assert [mj_model.body(i).name for i in (1, 2)] == ["link1", "link2"]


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
