"""SerialChain (RNEA, composite rigid bodies, Christoffel C) against MuJoCo, and MJCF round
trips. MuJoCo runs with explicit inertials, contacts off, RK4 (armature, damping and springs:
tests/test_real_arms.py).
"""

from __future__ import annotations

import pickle

import mujoco
import numpy as np
import pytest

import dobkit
from dobkit.mujoco import from_mujoco, load, to_mjcf
from dobkit.robots import SerialChain, TwoLinkArm

from helpers import seven_dof


def mujoco_terms(model, data, q, qd):
    data.qpos[:], data.qvel[:] = q, qd
    mujoco.mj_forward(model, data)
    m = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, m)  # MuJoCo 4 signature (model, data, dst)
    return m, data.qfrc_bias.copy()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_dynamics_against_mujoco(seed):
    chain = seven_dof(seed)
    model, data = load(chain)
    rng = np.random.default_rng(10 + seed)
    for _ in range(5):
        q, qd = rng.uniform(-np.pi, np.pi, 7), rng.uniform(-2, 2, 7)
        m_ref, bias_ref = mujoco_terms(model, data, q, qd)
        m = chain.mass_matrix(q)
        assert np.max(np.abs(m - m_ref)) < 1e-12 * np.max(np.abs(m_ref))
        c_qd_g = chain.coriolis_matrix(q, qd) @ qd + chain.gravity(q)
        assert np.max(np.abs(c_qd_g - bias_ref)) < 1e-12 * max(1.0, np.max(np.abs(bias_ref)))
        assert np.max(np.abs(chain.bias(q, qd) - bias_ref)) < 1e-12 * np.max(np.abs(bias_ref))
        _, g_ref = mujoco_terms(model, data, q, np.zeros(7))
        assert np.max(np.abs(chain.gravity(q) - g_ref)) < 1e-12 * np.max(np.abs(g_ref))
        # forward dynamics: MuJoCo's qacc for the same torque
        tau = rng.normal(size=7)
        data.qpos[:], data.qvel[:], data.ctrl[:] = q, qd, tau
        mujoco.mj_forward(model, data)
        qdd = chain.forward_dynamics(q, qd, tau)
        assert np.max(np.abs(qdd - data.qacc)) < 1e-10 * max(1.0, np.max(np.abs(data.qacc)))


def test_two_link_arm_as_a_chain_in_mujoco():
    """The same arm two ways: dobkit's closed form and the chain, both against MuJoCo."""
    arm = TwoLinkArm(m=(1.3, 0.8), l=(0.6, 0.45), lc=(0.3, 0.2), inertia=(0.04, 0.02))
    i3 = [np.diag([v, v, v]) for v in arm.inertia]
    chain = SerialChain([[0, 0, 0], [arm.l[0], 0, 0]], [np.eye(3)] * 2, [[0, 0, 1]] * 2,
                        arm.m, [[arm.lc[0], 0, 0], [arm.lc[1], 0, 0]], i3,
                        gravity=(0.0, -arm.g, 0.0))  # fmt: skip
    model, data = load(arm)
    q, qd = np.array([0.4, -1.1]), np.array([0.7, 2.0])
    m_ref, bias_ref = mujoco_terms(model, data, q, qd)
    assert np.max(np.abs(chain.mass_matrix(q) - m_ref)) < 1e-13
    assert np.max(np.abs(chain.bias(q, qd) - bias_ref)) < 1e-12


def test_christoffel_form_skew_symmetry():
    """(f): Mdot - 2C is skew, with Mdot checked independently by central differences of M."""
    chain = seven_dof(3)
    rng = np.random.default_rng(4)
    for _ in range(5):
        q, qd = rng.uniform(-np.pi, np.pi, 7), rng.uniform(-2, 2, 7)
        c = chain.coriolis_matrix(q, qd)
        md = chain.mass_matrix_dot(q, qd)
        n = md - 2 * c
        assert np.max(np.abs(n + n.T)) < 1e-13 * np.max(np.abs(md))
        h = 1e-6
        fd = (chain.mass_matrix(q + h * qd) - chain.mass_matrix(q - h * qd)) / (2 * h)
        assert np.max(np.abs(fd - md)) < 1e-7 * np.max(np.abs(md))
        x = rng.normal(size=7)
        assert abs(x @ n @ x) < 1e-12 * np.max(np.abs(md)) * (x @ x)


def test_open_loop_rollout_against_mujoco_rk4():
    """(b): a low-energy open-loop run, dobkit RK4 against MuJoCo RK4 with the same
    zero-order-hold torques, over 5 s. Without gravity (an arm in orbit) the motion has no
    unstable equilibria to amplify rounding exponentially, so the two can agree to 1e-9.
    """
    chain = seven_dof(5, gravity=(0.0, 0.0, 0.0))
    dt, steps = 1e-3, 5000
    model, data = load(chain, timestep=dt)
    q0 = np.array([0.1, 0.3, -0.2, 0.5, 0.0, -0.4, 0.2])
    t = dt * np.arange(steps)
    tau = 0.02 * np.sin(np.outer(np.arange(1, 8), t) + np.arange(7)[:, None])
    q, _qd = chain.rollout(q0, np.zeros(7), tau, dt)
    data.qpos[:], data.qvel[:] = q0, 0.0
    ref = [data.qpos.copy()]
    for k in range(steps):
        data.ctrl[:] = tau[:, k]
        mujoco.mj_step(model, data)
        ref.append(data.qpos.copy())
    ref = np.array(ref).T
    assert np.max(np.abs(q - ref)) < 1e-9, np.max(np.abs(q - ref))
    assert np.max(np.abs(q - q0[:, None])) > 1e-2  # it moved


def test_mjcf_round_trip_reproduces_the_dynamics():
    chain = seven_dof(6)
    model, _ = load(chain)
    back = from_mujoco(model)
    assert back.n_joints == 7
    rng = np.random.default_rng(7)
    for _ in range(3):
        q, qd = rng.uniform(-np.pi, np.pi, 7), rng.uniform(-2, 2, 7)
        m, m2 = chain.mass_matrix(q), back.mass_matrix(q)
        assert np.max(np.abs(m - m2)) < 1e-12 * np.max(np.abs(m))
        b, b2 = chain.bias(q, qd), back.bias(q, qd)
        assert np.max(np.abs(b - b2)) < 1e-12 * np.max(np.abs(b))
    again = pickle.loads(pickle.dumps(chain))
    assert np.array_equal(again.mass_matrix(q), chain.mass_matrix(q))


def test_from_mujoco_user_model_with_welded_base_and_offsets():
    """An MJCF written by hand: a heavy base welded to the world, quaternion frames, joint
    positions off the body origin, diagonal inertias in a rotated inertial frame.
    """
    xml = """<mujoco>
      <option gravity="0 0 -9.81" integrator="RK4"><flag contact="disable"/></option>
      <worldbody>
        <body name="base" pos="0 0 0.1"><inertial pos="0 0 0" mass="10" diaginertia="1 1 1"/>
          <body name="a" pos="0 0 0.2" quat="0.9 0.1 0.3 0.2">
            <joint name="ja" type="hinge" axis="0 1 1" pos="0.01 0 0.02"/>
            <inertial pos="0.05 0 0.1" quat="0.7 0.7 0 0" mass="1.5" diaginertia="0.03 0.02 0.015"/>
            <body name="b" pos="0.1 0 0.3">
              <joint name="jb" type="hinge" axis="1 0 0"/>
              <inertial pos="0 0.02 0.1" mass="0.7" diaginertia="0.01 0.008 0.006"/>
            </body>
          </body>
        </body>
      </worldbody>
    </mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    chain = from_mujoco(model)
    q, qd = np.array([0.3, -0.8]), np.array([1.2, -0.5])
    m_ref, bias_ref = mujoco_terms(model, data, q, qd)
    assert np.max(np.abs(chain.mass_matrix(q) - m_ref)) < 1e-12 * np.max(np.abs(m_ref))
    assert np.max(np.abs(chain.bias(q, qd) - bias_ref)) < 1e-12 * np.max(np.abs(bias_ref))


@pytest.mark.parametrize(
    ("joint", "kind"),
    [('type="slide" axis="1 0 0"', "SLIDE"), ('type="ball"', "BALL"), ('type="free"', "FREE")],
)
def test_from_mujoco_rejects_other_joints(joint, kind):
    xml = f"""<mujoco><worldbody><body name="b"><joint name="jj" {joint}/>
      <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body></worldbody></mujoco>"""
    with pytest.raises(dobkit.InvalidValueError, match=f"'jj' is a mjJNT_{kind}"):
        from_mujoco(mujoco.MjModel.from_xml_string(xml))


def test_from_mujoco_rejects_trees():
    inertial = '<inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>'
    xml = f"""<mujoco><worldbody>
      <body name="a"><joint type="hinge"/>{inertial}
        <body name="b"><joint type="hinge"/>{inertial}</body>
        <body name="c"><joint type="hinge"/>{inertial}</body>
      </body></worldbody></mujoco>"""
    with pytest.raises(dobkit.InvalidValueError, match="'c' does not continue the chain"):
        from_mujoco(mujoco.MjModel.from_xml_string(xml))


def test_bad_tables():
    good = seven_dof()
    args = [good.pos, good.rot, good.axis, good.mass, good.com, good.inertia]
    bad_mass = list(args)
    bad_mass[3] = np.where(np.arange(7) == 4, -1.0, good.mass)
    with pytest.raises(dobkit.InvalidValueError, match="link 4: mass"):
        SerialChain(*bad_mass)
    bad_inertia = list(args)
    bad_inertia[5] = good.inertia.copy()
    bad_inertia[5][2] = np.diag([1.0, 1.0, -1.0])
    with pytest.raises(dobkit.InvalidValueError, match="link 2: the inertia tensor must be"):
        SerialChain(*bad_inertia)
    short = list(args)
    short[0] = good.pos[:6]
    with pytest.raises(dobkit.DimensionError, match="pos"):
        SerialChain(*short)
    with pytest.raises(dobkit.DimensionError, match="7 joints"):
        good.mass_matrix(np.zeros(6))
    with pytest.raises(dobkit.InvalidValueError, match="finite"):
        good.gravity(np.full(7, np.nan))


def _compare(model, chain, q, qd):
    data = mujoco.MjData(model)
    m_ref, bias_ref = mujoco_terms(model, data, q, qd)
    assert np.max(np.abs(chain.mass_matrix(q) - m_ref)) < 1e-12 * np.max(np.abs(m_ref))
    assert np.max(np.abs(chain.bias(q, qd) - bias_ref)) < 1e-12 * max(1.0, np.max(np.abs(bias_ref)))


def test_from_mujoco_merges_welded_payloads_and_folds_massless_frames():
    xml = """<mujoco><option gravity="1.5 -3 -9"/><worldbody>
      <body name="w1" pos="0 0 0.1"><inertial pos="0 0 0" mass="5" diaginertia="1 1 1"/>
       <body name="w2" pos="0.1 0 0" euler="0.1 0.2 0.3">
        <inertial pos="0 0 0" mass="3" diaginertia="1 1 1"/>
        <body name="a" pos="0 0 0.2"><joint name="ja" axis="0 1 0" pos="0 0.01 0"/>
          <inertial pos="0.05 0 0.1" mass="1.5" diaginertia="0.03 0.02 0.015"/>
          <body name="frame" pos="0.05 0 0.3" quat="0.8 0.6 0 0">
            <body name="b" pos="0.1 0 0"><joint name="jb" axis="1 0 0" pos="0 0 0.02"/>
              <inertial pos="0 0.02 0.1" quat="0.5 0.5 0.5 0.5" mass="0.7"
                        diaginertia="0.01 0.008 0.006"/>
              <body name="tool" pos="0 0.05 0.2" euler="0.3 0 0">
                <inertial pos="0.01 0 0.03" quat="0.9 0 0.3 0.1" mass="0.4"
                          diaginertia="0.004 0.003 0.002"/>
              </body>
            </body>
          </body>
        </body>
       </body>
      </body></worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    chain = from_mujoco(model)
    assert chain.n_joints == 2 and chain.mass[1] == pytest.approx(1.1)
    _compare(model, chain, np.array([0.4, -0.9]), np.array([1.0, 2.0]))
    flagged = mujoco.MjModel.from_xml_string(
        xml.replace("<option gravity", '<option><flag gravity="disable"/></option><option gravity')
    )
    assert from_mujoco(flagged).gravity_vector == (0.0, 0.0, 0.0)


def test_from_mujoco_refuses_a_joint_reference():
    xml = """<mujoco><worldbody><body name="b"><joint name="jj" ref="0.4"/>
      <inertial pos="0 0 0.1" mass="1" diaginertia="1 1 1"/></body></worldbody></mujoco>"""
    with pytest.raises(dobkit.InvalidValueError, match="has ref = "):
        from_mujoco(mujoco.MjModel.from_xml_string(xml))


def test_from_mujoco_reads_armature_damping_and_springs():
    xml = """<mujoco><compiler angle="radian"/><worldbody><body name="b">
      <joint name="jj" armature="0.1" damping="0.3" stiffness="2" springref="0.2"/>
      <inertial pos="0 0 0.1" mass="1" diaginertia="1 1 1"/></body></worldbody></mujoco>"""
    chain = from_mujoco(mujoco.MjModel.from_xml_string(xml))
    got = (chain.armature[0], chain.damping[0], chain.stiffness[0], chain.spring_ref[0])
    assert got == (0.1, 0.3, 2.0, 0.2)


def test_run_controller_checks_actuators_and_works_without_them():
    from dobkit.mujoco import run_controller
    from dobkit.robots import DobTrackingController, Trajectory, simulate

    chain = seven_dof(8)
    traj = Trajectory.sinusoid(c=0.0, a=0.2, w=np.linspace(1.0, 2.0, 7))
    dob = lambda: DobTrackingController(mbar=0.05, tau=0.01, zeta=0.9, lam=10.0,  # noqa: E731
                                        trajectory=traj, dt=1e-3)  # fmt: skip
    xml = to_mjcf(chain, timestep=1e-3)
    bare = xml[: xml.index("<actuator>")] + "</mujoco>\n"
    model = mujoco.MjModel.from_xml_string(bare)
    data = mujoco.MjData(model)
    q0, qd0, _ = traj(0.0)
    data.qpos[:], data.qvel[:] = q0, qd0
    mj = run_controller(model, data, dob(), t_final=0.5)  # torques into qfrc_applied
    rust = simulate(chain, dob(), t_final=0.5, dt=1e-3)
    assert np.max(np.abs(mj["q"] - rust["q"])) < 1e-9
    servo = xml.replace('<motor joint="j0" gear="1" ctrllimited="false"/>',
                        '<position joint="j0" kp="100"/>')  # fmt: skip
    model = mujoco.MjModel.from_xml_string(servo)
    with pytest.raises(dobkit.InvalidValueError, match="gear-1 motor"):
        run_controller(model, mujoco.MjData(model), dob(), t_final=0.1)
    model = mujoco.MjModel.from_xml_string(xml.replace('timestep="0.001"', 'timestep="0.002"'))
    with pytest.raises(dobkit.InvalidValueError, match="controller samples"):
        run_controller(model, mujoco.MjData(model), dob(), t_final=0.1)


def test_two_link_arm_to_chain_has_its_dynamics():
    """TwoLinkArm.to_chain (the MJCF export path): RNEA and composite rigid bodies of the chain
    against the arm's closed form at random states.
    """
    arm = dobkit.robots.TwoLinkArm([1.3, 0.8], [0.6, 0.45], [0.3, 0.2], [0.04, 0.02], g=9.81)
    chain = arm.to_chain()
    assert isinstance(chain, dobkit.robots.RobotModel) and chain.n_joints == 2
    rng = np.random.default_rng(3)
    for _ in range(20):
        q, qd, qdd = rng.uniform(-2, 2, (3, 2))
        assert np.allclose(chain.mass_matrix(q), arm.mass_matrix(q), rtol=0, atol=1e-14)
        assert np.allclose(
            chain.inverse_dynamics(q, qd, qdd), arm.inverse_dynamics(q, qd, qdd), rtol=0, atol=1e-13
        )
