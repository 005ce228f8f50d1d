"""Section 4 controllers on any robot: a 7-DOF SerialChain in MuJoCo and in Rust, the DOB
against computed torque with model error and friction, trajectories, integrators, torque
limits, batches and bad input.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import dobkit
from dobkit.mujoco import load, run_controller
from dobkit.robots import (
    ComputedTorqueController,
    DobTrackingController,
    PdController,
    SerialChain,
    Trajectory,
    TwoLinkArm,
    simulate,
    simulate_batch,
)

from helpers import dob_shadowed_by_passivity


def rotation(axis, angle):
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx


def arm7(scale=1.0, seed=0):
    """A 7-DOF arm; ``scale`` multiplies masses and inertias (a model with parameter error)."""
    rng = np.random.default_rng(seed)
    axes = np.array([[0, 0, 1], [0, 1, 0]] * 3 + [[0, 0, 1]], float)
    pos = np.column_stack([np.zeros(7), np.zeros(7), np.full(7, 0.2)])
    rot = np.array([rotation(rng.normal(size=3), 0.2) for _ in range(7)])
    mass = np.linspace(3.0, 0.6, 7) * scale
    com = np.column_stack([np.full(7, 0.02), np.zeros(7), np.full(7, 0.1)])
    inertia = np.array([np.diag([0.04, 0.035, 0.02]) * m for m in mass])
    return SerialChain(pos, rot, axes, mass, com, inertia)


TRUE7 = arm7()
MODEL7 = arm7(scale=0.8)  # 20 % mass and inertia error
TRAJ7 = Trajectory.sinusoid(c=np.linspace(-0.3, 0.3, 7), a=0.3, w=np.linspace(1.0, 2.5, 7))
GAINS = dict(zeta=0.9, lam=15.0)


def dob7(model=MODEL7, dt=1e-3, tau=0.01):
    return DobTrackingController(mbar=0.05, tau=tau, trajectory=TRAJ7, model=model, dt=dt, **GAINS)


def test_chain_controller_in_mujoco_and_in_rust():
    """(c) for the 7-DOF chain: the DOB controller with model error stepping in a MuJoCo RK4
    loop (dobkit.mujoco.run_controller) and in dobkit's Rust simulation, 2 s.
    """
    dt = 1e-3
    model, data = load(TRUE7, timestep=dt)
    q0, qd0, _ = TRAJ7(0.0)
    data.qpos[:], data.qvel[:] = q0, qd0
    mj = run_controller(model, data, dob7(), t_final=2.0)
    rust = simulate(TRUE7, dob7(), t_final=2.0, dt=dt)
    assert rust["q"].shape == (7, 2000)
    assert np.max(np.abs(rust["q"] - mj["q"])) < 1e-9
    assert np.max(np.abs(rust["tau"] - mj["tau"])) < 1e-6 * np.max(np.abs(mj["tau"]))
    assert np.sqrt(np.mean(rust["e"][:, 500:] ** 2)) < 1e-3  # it tracks


def test_chain_dob_equals_passivity_in_closed_loop():
    """(d) on the 7-DOF chain with model error, in a MuJoCo loop."""
    dt = 1e-3
    pas, worst = dob_shadowed_by_passivity(TRUE7, TRAJ7, dob7(), steps=1500, dt=dt)
    assert pas.Kv == pytest.approx((0.05 * -np.expm1(-0.1) / dt,) * 7, rel=1e-14)
    assert worst <= 1e-9


@pytest.mark.parametrize("robot", ["two-link", "7-dof"])
def test_dob_beats_computed_torque_tenfold(robot):
    """(e): with model error and Coulomb + viscous friction, the DOB tracking controller's RMS
    error is at least 10x below computed torque with the same model and tracking law.
    """
    dt = 1e-3
    if robot == "two-link":
        true = TwoLinkArm(m=(1.3, 0.8), l=(0.6, 0.45), lc=(0.3, 0.2), inertia=(0.04, 0.02))
        model = TwoLinkArm(m=(1.1, 0.9), l=(0.6, 0.45), lc=(0.28, 0.22), inertia=(0.05, 0.02))
        traj = Trajectory.sinusoid(c=(0.2, -0.4), a=(0.5, 0.3), w=(2.0, 3.0), phi=(0.0, 0.5))
        mbar, fr = (0.5, 0.1), dict(coulomb=(0.5, 0.3), viscous=(0.2, 0.1))
    else:
        true, model, traj, mbar = TRUE7, MODEL7, TRAJ7, 0.05
        fr = dict(coulomb=0.3, viscous=0.1)
    dob = DobTrackingController(mbar=mbar, tau=0.005, trajectory=traj, model=model, dt=dt,
                                **GAINS)  # fmt: skip
    ct = ComputedTorqueController(trajectory=traj, model=model, **GAINS)
    rms = {}
    for name, c in (("dob", dob), ("ct", ct)):
        run = simulate(true, c, t_final=4.0, dt=dt, **fr)
        rms[name] = float(np.sqrt(np.mean(run["e"][:, 1000:] ** 2)))
    print(f"{robot}: RMS error DOB {rms['dob']:.3e} rad, computed torque {rms['ct']:.3e} rad")
    assert rms["dob"] * 10 <= rms["ct"], rms


def test_dob_estimate_is_the_disturbance():
    """A constant load torque d (eq. 63: M qdd + C qd + G + d = u) and an exact model: at rest
    after the move, d_hat is the input disturbance of Fig. 2's sign convention (the plant sees
    u + d_in), d_in = -d, and the tracking error is gone.
    """
    true = TwoLinkArm(m=(1.3, 0.8), l=(0.6, 0.45), lc=(0.3, 0.2), inertia=(0.04, 0.02), g=0.0)
    traj = Trajectory.quintic([0.0, 0.0], [0.5, -0.3], 0.0, 1.0)
    dob = DobTrackingController(mbar=(0.5, 0.1), tau=0.01, trajectory=traj, model=true, dt=1e-3,
                                **GAINS)  # fmt: skip
    run = simulate(true, dob, t_final=3.0, dt=1e-3, constant=(0.4, -0.2))
    np.testing.assert_allclose(run["d_hat"][:, -1], [-0.4, 0.2], rtol=0, atol=1e-6)
    assert np.max(np.abs(run["e"][:, -1])) < 1e-8


def test_sampled_dob_is_exact_on_the_nominal_plant():
    """One joint whose inertia is exactly Mbar (centre of mass on the axis, gravity along it):
    with the sampled design (velocity gain c = Mbar (1 - e^(-dt/tau)) / dt) the estimate stays
    zero along a move; the continuous gain Mbar/tau would read (dt / 2 tau) Mbar u_a.
    """
    izz = 0.2
    one = SerialChain([[0, 0, 0]], [np.eye(3)], [[0, 0, 1]], [2.0], [[0, 0, 0.1]],
                      [np.diag([0.3, 0.3, izz])])  # fmt: skip
    traj = Trajectory.quintic([0.0], [1.0], 0.0, 0.5)
    dob = DobTrackingController(mbar=izz, tau=0.01, zeta=0.9, lam=30.0, trajectory=traj, dt=1e-3)
    run = simulate(one, dob, t_final=1.0, dt=1e-3)
    assert np.max(np.abs(run["tau"])) > 1.0
    assert np.max(np.abs(run["d_hat"])) < 1e-10 * np.max(np.abs(run["tau"]))
    # a constant load d: d_hat is Q(z) = (1 - a)/(z - a) applied to the step -d, exactly
    loaded = simulate(one, dob, t_final=0.1, dt=1e-3, constant=0.5)
    a = np.exp(-1e-3 / 0.01)
    k = np.arange(100)
    np.testing.assert_allclose(loaded["d_hat"][0], -0.5 * (1 - a**k), rtol=0, atol=1e-12)


def test_torque_limit_does_not_wind_the_dob_up():
    """The DOB is fed the applied (clipped) torque: under a tight limit it does not wind up.
    What it still estimates is real: the feedforward assumes qdd = u_a, which the clipped torque
    does not deliver. Fed the computed torque instead, d_hat ran to ~1e4 and overshot 2 rad.
    """
    arm = TwoLinkArm(m=(1.3, 0.8), l=(0.6, 0.45), lc=(0.3, 0.2), inertia=(0.04, 0.02), g=0.0)
    traj = Trajectory.quintic([0.0, 0.0], [1.0, -1.0], 0.0, 0.3)
    dob = DobTrackingController(mbar=(0.5, 0.1), tau=0.01, trajectory=traj, model=arm, dt=1e-3,
                                **GAINS)  # fmt: skip
    ct = ComputedTorqueController(trajectory=traj, model=arm, **GAINS)
    free = simulate(arm, dob, t_final=2.0, dt=1e-3)
    limited = simulate(arm, dob, t_final=2.0, dt=1e-3, torque_limit=3.0)
    ct_limited = simulate(arm, ct, t_final=2.0, dt=1e-3, torque_limit=3.0)
    assert np.max(np.abs(free["tau"])) > 6.0  # the limit is active
    assert np.max(np.abs(limited["tau"])) <= 3.0
    assert np.max(np.abs(limited["d_hat"])) < 100.0
    # no worse than computed torque under the same limit, and it recovers
    assert np.max(np.abs(limited["e"])) < np.max(np.abs(ct_limited["e"]))
    assert np.max(np.abs(limited["e"][:, -200:])) < 1e-4


def test_quintic_trajectory_closed_form_and_sampled_trajectory():
    tr = Trajectory.quintic([0.0, 1.0], [1.0, -1.0], 0.5, 2.5)
    T = 2.0
    for t in (0.5, 1.0, 1.7, 2.5):
        s = (t - 0.5) / T
        q, qd, qdd = tr(t)
        p = 10 * s**3 - 15 * s**4 + 6 * s**5
        dp = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
        ddp = (60 * s - 180 * s**2 + 120 * s**3) / T**2
        np.testing.assert_allclose(q, [p, 1 - 2 * p], atol=1e-15)
        np.testing.assert_allclose(qd, [dp, -2 * dp], atol=1e-14)
        np.testing.assert_allclose(qdd, [ddp, -2 * ddp], atol=1e-13)
    t = np.linspace(0, 2, 2001)
    sampled = Trajectory.sampled(np.vstack([np.sin(t), np.cos(2 * t)]), dt=t[1])
    q, qd, qdd = sampled(1.2345)
    np.testing.assert_allclose(q, [np.sin(1.2345), np.cos(2 * 1.2345)], atol=1e-6)
    np.testing.assert_allclose(qd, [np.cos(1.2345), -2 * np.sin(2 * 1.2345)], atol=1e-5)
    np.testing.assert_allclose(qdd, [-np.sin(1.2345), -4 * np.cos(2 * 1.2345)], atol=1e-4)


def test_semi_implicit_euler_matches_mujoco_euler():
    """MuJoCo's Euler integrator without damping is semi-implicit: qd += dt qdd, q += dt qd."""
    dt = 1e-3
    arm = TwoLinkArm(m=(1.3, 0.8), l=(0.6, 0.45), lc=(0.3, 0.2), inertia=(0.04, 0.02))
    traj = Trajectory.sinusoid(c=(0.2, -0.4), a=(0.5, 0.3), w=(2.0, 3.0))
    pd = PdController(kp=(400.0, 200.0), kd=(40.0, 20.0), trajectory=traj, model=arm)
    xml = dobkit.mujoco.to_mjcf(arm, timestep=dt).replace('integrator="RK4"', 'integrator="Euler"')
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    q0, qd0, _ = traj(0.0)
    data.qpos[:], data.qvel[:] = q0, qd0
    with pytest.warns(UserWarning, match=r"mjINT_EULER.*integrator='semi_implicit_euler'"):
        mj = run_controller(model, data, pd, t_final=1.0)
    rust = simulate(arm, pd, t_final=1.0, dt=dt, integrator="semi_implicit_euler")
    assert np.max(np.abs(rust["q"] - mj["q"])) < 1e-10


def test_torque_limit_and_batches():
    traj = TRAJ7
    ctls = [dob7(tau=t) for t in (0.005, 0.01, 0.02)]
    free = simulate_batch(TRUE7, ctls, t_final=0.5, dt=1e-3, coulomb=0.3)
    limit = 0.5 * float(np.max(np.abs(free["tau"])))  # the limit is active in every run
    opts = dict(t_final=0.5, dt=1e-3, coulomb=0.3, torque_limit=limit)
    b1 = simulate_batch(TRUE7, ctls, threads=1, **opts)
    b2 = simulate_batch(TRUE7, ctls, threads=2, **opts)
    assert b1["q"].shape == (3, 7, 500)
    assert np.array_equal(b1["q"], b2["q"]) and np.array_equal(b1["tau"], b2["tau"])
    assert np.max(np.abs(b1["tau"])) <= limit
    assert all(np.max(np.abs(b1["tau"][i])) == limit for i in range(3))
    single = simulate(TRUE7, ctls[1], **opts)
    assert np.array_equal(single["q"], b1["q"][1])
    # only some signals: the same numbers, the others not returned
    e_only = simulate_batch(TRUE7, ctls, signals=("e",), **opts)
    assert set(e_only) == {"t", "e"} and np.array_equal(e_only["e"], b1["e"])
    two = simulate(TRUE7, ctls[1], signals=["tau", "d_hat"], **opts)
    assert set(two) == {"t", "tau", "d_hat"} and np.array_equal(two["tau"], b1["tau"][1])
    assert set(simulate(TRUE7, ctls[1], signals="e", **opts)) == {"t", "e"}  # one name
    # into caller-owned arrays (an earlier result, overwritten): the same numbers, in place
    reuse = {k: np.full_like(b1[k], np.nan) for k in ("q", "e")}
    got = simulate_batch(TRUE7, ctls, signals=("q", "e"), out=reuse, **opts)
    assert got["q"] is reuse["q"] and np.array_equal(reuse["q"], b1["q"])
    assert np.array_equal(reuse["e"], b1["e"]) and np.array_equal(got["t"], b1["t"])
    with pytest.raises(dobkit.InvalidValueError, match="no array for the recorded signal"):
        simulate_batch(TRUE7, ctls, signals=("q", "tau"), out=reuse, **opts)
    with pytest.raises(dobkit.DimensionError, match="expected"):
        simulate_batch(TRUE7, ctls, signals="q", out={"q": np.zeros((7, 3, 500))}, **opts)
    with pytest.raises(dobkit.DimensionError, match="the output for q has"):
        simulate_batch(TRUE7, ctls, signals="q", out={"q": np.zeros((3, 7, 499))}, **opts)
    with pytest.raises(dobkit.InvalidValueError, match="C-contiguous"):
        simulate_batch(TRUE7, ctls, signals="q",
                       out={"q": np.zeros((3, 7, 1000))[:, :, ::2]}, **opts)  # fmt: skip
    assert traj.n_joints == 7


def test_fast_mode_gain_against_numpy():
    """The fast mode max |lambda(dt M(q)^-1 (K + M_ff 2 Z Lambda))| against numpy's eigenvalues
    (M_ff the model's M_hat, or Mbar without a model); the equivalent passivity controller has
    the same; PD has none.
    """
    dob = dob7(tau=0.004)
    rng = np.random.default_rng(3)
    g = 2 * GAINS["zeta"] * np.broadcast_to(GAINS["lam"], 7)
    for ctl, m_ff in ((dob, MODEL7.mass_matrix), (dob7(model=None, tau=0.004), None)):
        for q in (TRAJ7(0.0)[0], rng.uniform(-1, 1, 7)):
            ff = 0.05 * np.eye(7) if m_ff is None else m_ff(q)  # dob7's Mbar = 0.05
            d = np.diag(np.array(ctl.Kv)) + ff * g
            lam = np.linalg.eigvals(np.linalg.solve(TRUE7.mass_matrix(q), d) * ctl.dt)
            assert ctl.fast_mode_gain(TRUE7, q) == pytest.approx(max(abs(lam)), rel=1e-12)
    q0 = TRAJ7(0.0)[0]
    assert dob.fast_mode_gain(TRUE7) == dob.fast_mode_gain(TRUE7, q0)
    dob.reset(q0, TRAJ7(0.0)[1])
    pas = dobkit.robots.equivalent_passivity(dob)
    assert pas.fast_mode_gain(TRUE7) == pytest.approx(dob.fast_mode_gain(TRUE7), rel=1e-14)
    assert PdController(kp=1.0, kd=1.0, trajectory=TRAJ7).fast_mode_gain(TRUE7) is None
    with pytest.raises(dobkit.DimensionError, match="q has 3 entries"):
        dob.fast_mode_gain(TRUE7, np.zeros(3))


def test_bad_input():
    with pytest.raises(dobkit.InvalidValueError, match=r"exceeds the DOB filter's tau\[3\]"):
        DobTrackingController(mbar=0.05, tau=[0.01, 0.01, 0.01, 1e-4, 0.01, 0.01, 0.01],
                              trajectory=TRAJ7, dt=1e-3, **GAINS)  # fmt: skip
    with pytest.raises(dobkit.DimensionError, match="7"):
        simulate(TwoLinkArm(m=(1, 1), l=(1, 1), lc=(0.5, 0.5), inertia=(0.1, 0.1)), dob7(),
                 t_final=1.0, dt=1e-3)  # fmt: skip
    with pytest.raises(dobkit.DimensionError, match="mbar"):
        DobTrackingController(mbar=[1.0, 2.0], tau=0.01, trajectory=TRAJ7, dt=1e-3, **GAINS)
    with pytest.raises(dobkit.InvalidValueError, match="integrator"):
        simulate(TRUE7, dob7(), t_final=1.0, dt=1e-3, integrator="euler")
    with pytest.raises(dobkit.InvalidValueError, match="coulomb"):
        simulate(TRUE7, dob7(), t_final=1.0, dt=1e-3, coulomb=-1.0)
    with pytest.raises(dobkit.InvalidValueError, match="threads"):
        simulate_batch(TRUE7, [dob7()], t_final=0.1, dt=1e-3, threads=-1)
    # absurd gains and a coarse step: divergence is an error naming the step, not garbage
    wild = PdController(kp=1e9, kd=0.0, trajectory=TRAJ7)
    with pytest.raises(dobkit.NumericalError, match="diverged at step"):
        simulate(TRUE7, wild, t_final=1.0, dt=1e-2)
    calm = PdController(kp=1.0, kd=1.0, trajectory=TRAJ7)
    with pytest.raises(dobkit.NumericalError, match="run 1: the simulation diverged at step"):
        simulate_batch(TRUE7, [calm, wild], t_final=1.0, dt=1e-2)
    with pytest.raises(dobkit.InvalidValueError, match='unknown signal "qdd"'):
        simulate(TRUE7, dob7(), t_final=0.1, dt=1e-3, signals=["q", "qdd"])
    with pytest.raises(dobkit.InvalidValueError, match="choose at least one"):
        simulate(TRUE7, dob7(), t_final=0.1, dt=1e-3, signals=[])
    with pytest.raises(TypeError, match="signal name or a sequence"):
        simulate(TRUE7, dob7(), t_final=0.1, dt=1e-3, signals=3)
    with pytest.raises(dobkit.InvalidValueError, match="shorter than one sample"):
        simulate(TRUE7, dob7(), t_final=4e-4, dt=1e-3)
    with pytest.raises(dobkit.InvalidValueError, match="t0 < t1"):
        Trajectory.quintic([0.0], [1.0], 1.0, 1.0)
    two = TwoLinkArm(m=(1, 1), l=(1, 1), lc=(0.5, 0.5), inertia=(0.1, 0.1))
    with pytest.raises(dobkit.DimensionError, match="model has 2 joints"):
        PdController(kp=1.0, kd=1.0, trajectory=TRAJ7, model=two)
    pas = dobkit.robots.PassivityController(Kv=1.0, zeta=0.9, lam=10.0, trajectory=TRAJ7,
                                            mbar=0.05, dt=1e-3)  # fmt: skip
    with pytest.raises(dobkit.InvalidValueError, match="samples at dt"):
        simulate(TRUE7, pas, t_final=0.1, dt=5e-3)
    with pytest.raises(dobkit.DimensionError, match="model has 2 joints"):
        dobkit.robots.PassivityController(Kv=1.0, zeta=0.9, lam=10.0, trajectory=TRAJ7,
                                          mbar=0.05, dt=1e-3, model=two)  # fmt: skip
