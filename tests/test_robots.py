"""Rigid-robot dynamics (eq. 63) against MuJoCo: M, C qd + G, G and forward dynamics."""

from __future__ import annotations

import pickle

import mujoco
import numpy as np
import pytest

import dobkit
from dobkit.mujoco import load, to_mjcf
from dobkit.robots import TwoLinkArm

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
    np.testing.assert_allclose(ARM.coriolis_matrix(q, qd) @ qd + ARM.gravity(q), bias,
                               rtol=0, atol=1e-12)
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
