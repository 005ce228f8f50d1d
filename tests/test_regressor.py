"""The joint-torque regressor ``Y(q, qd, qd_r, qdd_r)`` and the inertial parameters of a chain.

Independent truths: MuJoCo's ``mj_inverse``, ``mj_fullM`` and ``qfrc_bias`` on the UR5 and
Panda URDFs, MuJoCo's inverse dynamics of a model *written from other parameters* (linearity in
theta), and the Christoffel symbols of MuJoCo's mass matrix by central differences (the
``qd_r != qd`` part, which no MuJoCo function computes).
"""

from __future__ import annotations

import numpy as np
import pytest
from arms import mujoco_terms, urdf_model

import dobkit
from dobkit import robots
from dobkit.mujoco import from_mujoco, load


@pytest.fixture(scope="module", params=["ur5", "panda"])
def arm(request):
    model = urdf_model(request.param)
    with pytest.warns(UserWarning):
        chain = from_mujoco(model, limits="ignore")
    return model, chain


def _states(model, rng, k=10):
    lo, hi = model.jnt_range[:, 0], model.jnt_range[:, 1]
    for _ in range(k):
        # inside the ranges: at a limit mj_inverse adds the limit's constraint force
        q = lo + (hi - lo) * rng.uniform(0.1, 0.9, model.nv)
        yield q, rng.uniform(-1.5, 1.5, model.nv), rng.uniform(-3.0, 3.0, model.nv)


def test_regressor_times_theta_is_mj_inverse(arm):
    model, chain = arm
    theta = chain.parameters()
    assert theta.shape == (10 * chain.n_joints,)
    for q, qd, qdd in _states(model, np.random.default_rng(11)):
        ref = mujoco_terms(model, q, qd, qdd)
        Y = chain.regressor(q, qd, qd, qdd)
        # the joint attributes are outside theta: MuJoCo's inverse holds the passive torques
        tau = Y @ theta + chain.armature * qdd - ref["passive"]
        scale = 1 + np.abs(ref["inverse"]).max()
        assert np.abs(tau - ref["inverse"]).max() < 1e-12 * scale
        # Y(q, 0, 0, e_k) theta - G is column k of M; Y(q, 0, 0, 0) theta = G = qfrc_bias(qd=0)
        z = np.zeros(model.nv)
        G = chain.regressor(q, z, z, z) @ theta
        np.testing.assert_allclose(G, mujoco_terms(model, q, z)["bias"], rtol=0, atol=1e-12 * scale)
        M = np.column_stack([chain.regressor(q, z, z, e) @ theta - G for e in np.eye(model.nv)])
        M += np.diag(chain.armature)
        assert np.abs(M - ref["M"]).max() < 1e-12 * np.abs(ref["M"]).max()


def test_regressor_is_linear_in_other_parameters(arm):
    """Y of one chain times the parameters of another is the other's MuJoCo inverse dynamics."""
    model, chain = arm
    rng = np.random.default_rng(3)
    theta = chain.parameters()
    # every link heavier or lighter by up to 30 %, its centre of mass moved by up to 2 cm:
    # physically consistent, and a different model for MuJoCo
    other = []
    for i, t in enumerate(theta.reshape(-1, 10)):
        m = t[0] * rng.uniform(0.7, 1.3)
        c = t[1:4] / t[0] + rng.uniform(-0.02, 0.02, 3)
        Ic = chain.inertia[i] * m / t[0]
        Io = Ic + m * (c @ c * np.eye(3) - np.outer(c, c))
        other.append([m, *(m * c), Io[0, 0], Io[0, 1], Io[1, 1], Io[0, 2], Io[1, 2], Io[2, 2]])
    theta2 = np.asarray(other).ravel()
    chain2 = robots.SerialChain.from_parameters(chain, theta2)
    np.testing.assert_allclose(chain2.parameters(), theta2, rtol=1e-14, atol=1e-16)
    model2, _ = load(chain2)
    for q, qd, qdd in _states(model, rng, 5):
        ref = mujoco_terms(model2, q, qd, qdd)
        tau = chain.regressor(q, qd, qd, qdd) @ theta2 + chain.armature * qdd - ref["passive"]
        assert np.abs(tau - ref["inverse"]).max() < 1e-12 * (1 + np.abs(ref["inverse"]).max())


def _christoffel_from_mujoco(model, q, h=1e-5):
    """``c_ijk = (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) / 2`` from MuJoCo's M (central
    differences).
    """
    n = model.nv
    dm = np.empty((n, n, n))  # dm[:, :, k] = dM/dq_k
    for k in range(n):
        e = np.zeros(n)
        e[k] = h
        dm[:, :, k] = (
            mujoco_terms(model, q + e, 0 * q)["M"] - mujoco_terms(model, q - e, 0 * q)["M"]
        ) / (2 * h)
    return 0.5 * (dm + dm.transpose(0, 2, 1) - dm.transpose(2, 0, 1))


def test_reference_velocity_enters_through_the_christoffel_form(arm):
    model, chain = arm
    theta = chain.parameters()
    for q, qd, qdd_r in _states(model, np.random.default_rng(7), 3):
        qd_r = np.random.default_rng(1).uniform(-1.5, 1.5, model.nv)
        c = _christoffel_from_mujoco(model, q)
        want = (
            mujoco_terms(model, q, 0 * q)["M"] @ qdd_r
            + np.einsum("ijk,k,j->i", c, qd, qd_r)
            + mujoco_terms(model, q, 0 * q)["bias"]
            - chain.armature * qdd_r
        )
        got = chain.regressor(q, qd, qd_r, qdd_r) @ theta
        # central differences with h = 1e-5: about 1e-9 of the Coriolis terms
        assert np.abs(got - want).max() < 1e-7 * (1 + np.abs(want).max())
        # the passivity property the adaptive law needs: C qd_r with the C whose Mdot - 2C is skew
        C = chain.coriolis_matrix(q, qd)
        Mdot = chain.mass_matrix_dot(q, qd)
        np.testing.assert_allclose(Mdot - C - C.T, 0, atol=1e-12 * np.abs(Mdot).max())


def test_bad_parameters_and_states_are_named():
    arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    chain = arm.to_chain()
    theta = chain.parameters()
    with pytest.raises(dobkit.DimensionError, match="theta has 19 entries"):
        chain.from_parameters(theta[:19])
    bad = theta.copy()
    bad[10] = -1.0
    with pytest.raises(dobkit.InvalidValueError, match=r"theta\[10\] \(the mass of link 1\)"):
        chain.from_parameters(bad)
    bad = theta.copy()
    bad[9] = -0.5  # I_zz of link 0 about its joint
    with pytest.raises(dobkit.InvalidValueError, match="theta: link 0"):
        chain.from_parameters(bad)
    bad[9] = np.nan
    with pytest.raises(dobkit.InvalidValueError, match="theta"):
        chain.from_parameters(bad)
    with pytest.raises(dobkit.DimensionError, match="qdd_r"):
        chain.regressor([0, 0], [0, 0], [0, 0], [0, 0, 0])
    with pytest.raises(dobkit.InvalidValueError, match="qd_r"):
        chain.regressor([0, 0], [0, 0], [np.inf, 0], [0, 0])
    with pytest.raises(dobkit.NumericalError, match="regressor"):
        chain.regressor([0, 0], [1e200, 1e200], [1e200, 0], [0, 0])
