"""Real arms from a package: example-robot-data's UR5 and Panda URDFs, loaded by MuJoCo.

MuJoCo is the independent truth for the rigid-body dynamics (``mj_fullM``, ``qfrc_bias``,
``qfrc_passive``, ``mj_inverse``) and for a closed-loop run of the DOB controller of section 4.
The URDFs are read as shipped, without their meshes (MuJoCo cannot read every mesh format
they use, and meshes do not enter the dynamics); the Panda's finger joints are welded.
Also here: armature, damping and springs of a chain against MuJoCo, and what from_mujoco and
run_controller say about joint limits, friction loss and integrators.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from arms import mujoco_terms, urdf_model

import dobkit
from dobkit import robots
from dobkit.mujoco import from_mujoco, run_controller, to_mjcf, to_spec


@pytest.mark.parametrize("arm", ["ur5", "panda"])
def test_real_arm_dynamics_are_mujocos(arm):
    model = urdf_model(arm)
    assert model.jnt_limited.all()  # the shipped ranges: refused unless ignored, by name
    with pytest.raises(dobkit.InvalidValueError, match=r"limited joints .* limits='ignore'"):
        from_mujoco(model)
    with pytest.warns(UserWarning, match="MuJoCo enforces their range"):
        chain = from_mujoco(model, limits="ignore")
    assert chain.n_joints == {"ur5": 6, "panda": 7}[arm]
    np.testing.assert_array_equal(chain.damping, model.dof_damping)  # the Panda's 0.003
    rng = np.random.default_rng(5)
    lo, hi = model.jnt_range[:, 0], model.jnt_range[:, 1]
    for _ in range(10):
        # inside the ranges: at a limit mj_inverse adds the limit's constraint force
        q = lo + (hi - lo) * rng.uniform(0.1, 0.9, chain.n_joints)
        qd, qdd = (rng.uniform(-1.5, 1.5, chain.n_joints) for _ in range(2))
        ref = mujoco_terms(model, q, qd, qdd)
        scale = np.abs(ref["M"]).max()
        assert np.abs(chain.mass_matrix(q) - ref["M"]).max() < 1e-12 * scale
        assert np.abs(chain.bias(q, qd) - ref["bias"]).max() < 1e-11 * (
            1 + np.abs(ref["bias"]).max()
        )
        np.testing.assert_allclose(chain.passive(q, qd), ref["passive"], rtol=1e-14, atol=1e-15)
        tau = chain.inverse_dynamics(q, qd, qdd)
        assert np.abs(tau - ref["inverse"]).max() < 1e-11 * (1 + np.abs(ref["inverse"]).max())


def test_panda_dob_run_in_mujoco_is_dobkits():
    """The DOB controller of section 4 on the Panda, in MuJoCo and in dobkit's engine."""
    model = urdf_model("panda")
    with pytest.warns(UserWarning):
        chain = from_mujoco(model, limits="ignore")
    lo, hi = model.jnt_range[:, 0], model.jnt_range[:, 1]
    traj = robots.Trajectory.sinusoid(c=(lo + hi) / 2, a=0.1, w=np.linspace(1.0, 2.0, 7))
    # Mbar = diag(M) would make the coupled arm's loop unstable (M^-1 Mbar has eigenvalues up
    # to 77 here); a fifth of it, with the model's feedforward (eq. 66), tracks
    mbar = 0.2 * np.diag(chain.mass_matrix((lo + hi) / 2))

    def dob():
        return robots.DobTrackingController(
            mbar=mbar, tau=0.01, zeta=1.0, lam=20.0, trajectory=traj, dt=1e-3, model=chain
        )

    model.opt.timestep = 1e-3
    with pytest.warns(
        UserWarning, match=r"mjINT_EULER; dobkit.robots.simulate integrates with RK4"
    ):
        run_controller(model, mujoco.MjData(model), dob(), t_final=0.01)
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    data = mujoco.MjData(model)
    q0, qd0, _ = traj(0.0)
    data.qpos[:], data.qvel[:] = q0, qd0
    mj = run_controller(model, data, dob(), t_final=1.0)
    ours = robots.simulate(chain, dob(), t_final=1.0, dt=1e-3)
    assert np.abs(mj.q - ours.q).max() < 1e-9
    assert np.abs(ours.e).max() < 1e-4  # and it tracks


def test_panda_payload_batch_in_lanes_is_its_single_runs_and_mujocos():
    """A Monte Carlo over the Panda's payload: the batch runs eight chains per group of SIMD
    lanes, bit for bit its single runs; a heavy-payload run against MuJoCo's RK4.
    """
    model = urdf_model("panda")
    with pytest.warns(UserWarning):
        chain = from_mujoco(model, limits="ignore")
    lo, hi = model.jnt_range[:, 0], model.jnt_range[:, 1]
    traj = robots.Trajectory.sinusoid(c=(lo + hi) / 2, a=0.1, w=np.linspace(1.0, 2.0, 7))
    mbar = 0.2 * np.diag(chain.mass_matrix((lo + hi) / 2))
    dob = robots.DobTrackingController(
        mbar=mbar, tau=0.01, zeta=1.0, lam=20.0, trajectory=traj, dt=1e-3, model=chain
    )
    theta = chain.parameters()
    # the hand's mass, first moment and inertia scaled together: a consistent heavier body
    arms = [
        chain.from_parameters(np.concatenate([theta[:60], s * theta[60:]]))
        for s in np.linspace(1.0, 3.0, 11)
    ]
    batch = robots.simulate_batch(arms, dob, t_final=0.3, dt=1e-3)
    for i in (0, 5, 10):
        one = robots.simulate(arms[i], dob, t_final=0.3, dt=1e-3)
        for k in ("q", "tau", "d_hat"):
            np.testing.assert_array_equal(batch[k][i], one[k])
    # the payload moves the runs apart (the lanes hold different arms)
    assert np.abs(batch.e[10] - batch.e[0]).max() > 1e-3
    heavy = mujoco.MjModel.from_xml_string(to_mjcf(arms[10]))
    data = mujoco.MjData(heavy)
    q0, qd0, _ = traj(0.0)
    data.qpos[:], data.qvel[:] = q0, qd0
    mj = run_controller(heavy, data, dob, t_final=0.3)
    assert np.abs(mj.q - batch.q[10]).max() < 1e-9


def _chain_with_joint_attributes():
    rng = np.random.default_rng(2)
    n = 5
    rot = [np.linalg.qr(rng.normal(size=(3, 3)))[0] for _ in range(n)]
    rot = [r * np.sign(np.linalg.det(r)) for r in rot]
    return robots.SerialChain(
        pos=rng.uniform(-0.2, 0.2, (n, 3)), rot=rot, axis=rng.normal(size=(n, 3)),
        mass=rng.uniform(0.5, 2.0, n), com=rng.uniform(-0.1, 0.1, (n, 3)),
        inertia=[np.diag(rng.uniform(0.01, 0.02, 3)) for _ in range(n)],
        armature=rng.uniform(0.0, 0.1, n), damping=rng.uniform(0.0, 0.5, n),
        stiffness=rng.uniform(0.0, 3.0, n), spring_ref=rng.uniform(-0.5, 0.5, n),
    )  # fmt: skip


def test_armature_damping_and_springs_are_mujocos():
    chain = _chain_with_joint_attributes()
    model = mujoco.MjModel.from_xml_string(to_mjcf(chain))
    spec_model = to_spec(chain).compile()
    for field in ("dof_armature", "dof_damping", "jnt_stiffness", "qpos_spring", "body_inertia"):
        np.testing.assert_array_equal(getattr(spec_model, field), getattr(model, field))
    np.testing.assert_array_equal(model.dof_armature, chain.armature)
    rng = np.random.default_rng(3)
    for _ in range(10):
        q, qd, qdd = (rng.uniform(-1.0, 1.0, chain.n_joints) for _ in range(3))
        ref = mujoco_terms(model, q, qd, qdd)
        assert np.abs(chain.mass_matrix(q) - ref["M"]).max() < 1e-13
        np.testing.assert_allclose(chain.passive(q, qd), ref["passive"], rtol=1e-13, atol=1e-14)
        np.testing.assert_allclose(chain.inverse_dynamics(q, qd, qdd), ref["inverse"], atol=1e-12)
        qdd_back = chain.forward_dynamics(q, qd, chain.inverse_dynamics(q, qd, qdd))
        np.testing.assert_allclose(qdd_back, qdd, atol=1e-11)
    back = from_mujoco(model)
    for name in ("armature", "damping", "stiffness", "spring_ref"):
        np.testing.assert_array_equal(getattr(back, name), getattr(chain, name))
    # an open-loop rollout against MuJoCo's RK4 with the same held torques
    tau = rng.uniform(-0.5, 0.5, (chain.n_joints, 300))
    data = mujoco.MjData(model)
    q_mj = np.zeros((chain.n_joints, 301))
    for k in range(300):
        q_mj[:, k] = data.qpos
        data.ctrl[:] = tau[:, k]
        mujoco.mj_step(model, data)
    q_mj[:, 300] = data.qpos
    q_ours, _ = chain.rollout(np.zeros(chain.n_joints), np.zeros(chain.n_joints), tau, 1e-3)
    assert np.abs(q_ours - q_mj).max() < 1e-12


def test_joint_attribute_inputs_are_checked():
    good = _chain_with_joint_attributes()
    args = dict(pos=good.pos, rot=good.rot, axis=good.axis, mass=good.mass, com=good.com,
                inertia=good.inertia)  # fmt: skip
    with pytest.raises(dobkit.InvalidValueError, match="joint 2: armature must be finite and >= 0"):
        robots.SerialChain(**args, armature=[0, 0, -1.0, 0, 0])
    with pytest.raises(dobkit.DimensionError):
        robots.SerialChain(**args, damping=[0.1, 0.2])
    import pickle

    again = pickle.loads(pickle.dumps(good))
    np.testing.assert_array_equal(again.stiffness, good.stiffness)
    # the link table is re-normalised on the way back (axes): equal to rounding
    np.testing.assert_allclose(
        again.mass_matrix(np.ones(5)), good.mass_matrix(np.ones(5)), rtol=0, atol=1e-15
    )


def test_from_mujoco_names_friction_loss_and_its_policies():
    xml = """<mujoco><worldbody><body name="b"><joint name="jj" frictionloss="0.2"/>
      <inertial pos="0 0 0.1" mass="1" diaginertia="1 1 1"/></body></worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    with pytest.raises(dobkit.InvalidValueError, match=r"friction loss 'jj' 0.2 N m.*coulomb="):
        from_mujoco(model)
    with pytest.warns(UserWarning, match="friction loss"):
        assert from_mujoco(model, frictionloss="ignore").n_joints == 1
    with pytest.raises(dobkit.InvalidValueError, match="limits must be 'refuse' or 'ignore'"):
        from_mujoco(model, limits="warn")


_ONE_LINK = """<mujoco><compiler angle="radian"/>{option}<worldbody>
  <body name="a" {body}><joint name="ja" damping="0.3" stiffness="2" {joint}/>
  <inertial pos="0 0 -0.2" mass="1" diaginertia="0.01 0.01 0.01"/></body></worldbody>{extra}
</mujoco>"""


@pytest.mark.parametrize(
    ("parts", "match"),
    [
        ({"body": 'gravcomp="1"'}, "gravity compensation"),
        ({"option": '<option density="1.2"/>'}, "fluid forces"),
        (
            {"extra": '<tendon><fixed name="t" stiffness="1"><joint joint="ja" coef="1"/>'
             "</fixed></tendon>"},
            "tendon",
        ),
        ({"extra": '<equality><joint joint1="ja" polycoef="0.1 0 0 0 0"/></equality>'},
         "equality constraint"),
    ],
)  # fmt: skip
def test_from_mujoco_refuses_forces_a_chain_does_not_have(parts, match):
    xml = _ONE_LINK.format(**{"option": "", "body": "", "joint": "", "extra": "", **parts})
    with pytest.raises(dobkit.InvalidValueError, match=match):
        from_mujoco(mujoco.MjModel.from_xml_string(xml))


def test_from_mujoco_follows_the_models_flags():
    flags = '<option><flag damper="disable" spring="disable" limit="disable"/></option>'
    xml = _ONE_LINK.format(option=flags, body="", joint='range="-1 1" limited="true"', extra="")
    model = mujoco.MjModel.from_xml_string(xml)
    chain = from_mujoco(model)  # the limit does not act: not refused
    assert (chain.damping[0], chain.stiffness[0]) == (0.0, 0.0)
    q, qd = np.array([0.4]), np.array([1.5])
    ref = mujoco_terms(model, q, qd)
    np.testing.assert_array_equal(chain.passive(q, qd), ref["passive"])  # both zero
