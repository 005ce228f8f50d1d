"""Result objects and notebook displays, as python-control users handle them.

SimResult and the robots' results against python-control's TimeResponseData and pandas;
the robots' results read as the mappings earlier versions returned; the notebook displays
summarise, and do not print arrays.
"""

from __future__ import annotations

import pickle

import control as ct
import matplotlib
import numpy as np
import pytest

import dobkit
from dobkit import mujoco, robots
from dobkit.simulation import SIGNALS

matplotlib.use("Agg")

T = np.linspace(0.0, 0.5, 501)


def _loop():
    P = dobkit.tf([1.0], [2.0, 0.0, 0.0])
    Q = dobkit.design_q(P, integrators=2, cutoff=100.0)
    return dobkit.Loop(P, dob=Q, controller=dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3))


def test_sim_result_inputs_and_outputs_as_time_response_data():
    r, xi = np.sin(7.0 * T), 1e-3 * np.cos(50.0 * T)
    run = _loop().simulate(T, r=r, d=dobkit.signals.step(0.5, t0=0.1), xi=xi)
    assert run.time is run.t
    assert run.input_labels == ("r", "d", "xi")
    np.testing.assert_array_equal(run.inputs[0], r)
    np.testing.assert_array_equal(run.inputs[1], np.where(T >= 0.1, 0.5, 0.0))
    np.testing.assert_array_equal(run.inputs[2], xi)
    assert run.output_labels == SIGNALS and run.outputs.shape == (len(SIGNALS), T.size)
    # absent inputs are zeros on the grid
    quiet = _loop().simulate(T, r=1.0)
    np.testing.assert_array_equal(quiet.d, np.zeros(T.size))
    data = run.to_control()
    assert isinstance(data, ct.TimeResponseData)
    assert list(data.output_labels) == list(SIGNALS)
    assert list(data.input_labels) == ["r", "d", "xi"]
    np.testing.assert_array_equal(data.time, T)
    np.testing.assert_array_equal(data.outputs, run.outputs)
    np.testing.assert_array_equal(data.inputs, run.inputs)


def test_sim_result_to_pandas_has_python_controls_columns():
    run = _loop().simulate(T, r=1.0, signals=("y", "e"))
    frame = run.to_pandas()
    assert list(frame.columns) == ["time", "r", "d", "xi", "y", "e"]
    np.testing.assert_array_equal(frame["y"].to_numpy(), run.y)
    # python-control's own frame of the same response has the same columns and values
    theirs = run.to_control().to_pandas()
    assert list(theirs.columns) == list(frame.columns)
    np.testing.assert_array_equal(theirs["e"].to_numpy(), frame["e"].to_numpy())


def test_sim_result_displays_a_summary():
    run = _loop().simulate(T, r=1.0)
    text = repr(run)
    assert text.startswith("SimResult(501 samples, t = 0 .. 0.5 s")
    assert "array" not in text
    page = run._repr_html_()
    assert page.count("<tr>") == 1 + 3 + len(SIGNALS)  # header, inputs, outputs
    assert f"<td>y</td><td>0</td><td>{run.y.max():.4g}</td>" in page


def _arm():
    return robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))


def _dob():
    traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
    return robots.DobTrackingController(
        mbar=[0.1, 0.05], tau=0.01, zeta=1.0, lam=20.0, trajectory=traj, dt=1e-3
    )


def test_robot_result_is_an_object_that_reads_as_the_old_mapping():
    run = robots.simulate(_arm(), _dob(), t_final=0.3, dt=1e-3)
    assert isinstance(run, robots.RobotResult)
    assert sorted(run) == ["d_hat", "e", "q", "qd", "t", "tau"]
    assert run["e"] is run.e and run["t"] is run.t is run.time
    assert dict(run).keys() == set(run)
    assert run.n_joints == 2
    assert run.output_labels[:3] == ("q[0]", "q[1]", "qd[0]")
    np.testing.assert_array_equal(run.outputs[1], run.q[1])
    with pytest.raises(AttributeError, match=r"no signal 'x'"):
        _ = run.x
    with pytest.raises(KeyError):
        run["x"]
    frame = run.to_pandas()
    assert frame.shape == (300, 1 + 5 * 2)
    np.testing.assert_array_equal(frame["tau[1]"].to_numpy(), run.tau[1])
    assert pickle.loads(pickle.dumps(run)).e.tolist() == run.e.tolist()
    only_e = robots.simulate(_arm(), _dob(), t_final=0.3, dt=1e-3, signals="e")
    assert sorted(only_e) == ["e", "t"]


def test_robot_result_plot_has_units():
    run = robots.simulate(_arm(), _dob(), t_final=0.3, dt=1e-3)
    fig = run.plot()
    labels = [a.get_ylabel() for a in fig.axes]
    assert labels == ["e [rad]", "tau [N m]"]
    assert fig.axes[-1].get_xlabel() == "t [s]"
    assert len(fig.axes[0].lines) == 2  # one per joint
    fig = run.plot("qd")
    assert fig.axes[0].get_ylabel() == "qd [rad/s]"
    with pytest.raises(dobkit.InvalidValueError, match="not recorded"):
        robots.simulate(_arm(), _dob(), t_final=0.1, dt=1e-3, signals="e").plot("tau")


def test_robot_batch_result_runs_are_the_single_runs():
    arms = [
        robots.TwoLinkArm(m=(1.0, m2), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
        for m2 in (1.0, 2.0)
    ]
    batch = robots.simulate_batch(arms, _dob(), t_final=0.2, dt=1e-3)
    assert isinstance(batch, robots.RobotBatchResult)
    assert batch.n_runs == 2 and sorted(batch) == ["d_hat", "e", "q", "qd", "t", "tau"]
    single = robots.simulate(arms[1], _dob(), t_final=0.2, dt=1e-3)
    for k in ("q", "tau", "e"):
        np.testing.assert_array_equal(batch.run(1)[k], single[k])
    # an earlier result's memory is reused in place
    again = robots.simulate_batch(arms, _dob(), t_final=0.2, dt=1e-3, out=batch)
    assert again.e is batch.e or np.shares_memory(again.e, batch.e)
    assert repr(batch) == "RobotBatchResult(2 runs, 200 samples; signals: q, qd, tau, e, d_hat)"


def test_mujoco_run_returns_a_robot_result():
    model, data = mujoco.load(_arm())
    run = mujoco.run_controller(model, data, _dob(), t_final=0.1)
    assert isinstance(run, robots.RobotResult)
    assert sorted(run) == ["q", "qd", "t", "tau"]
    assert run.to_control().outputs.shape == (6, 100)


def test_def_design_html_is_its_checks():
    P = dobkit.tf([1.0], [2.0, 0.0, 0.0])
    C = dobkit.pid(kp=8e4, kd=8e2, tau_f=1e-4)
    design = dobkit.design_def(P, cutoff=400.0, integrators=2, controller=C)
    page = design._repr_html_()
    checks = design.checks()
    assert page.count("<tr>") == 1 + len(checks)
    assert page.count("<b>FAIL</b>") == sum(not c.passed for c in checks) >= 1
    assert "peak separation Q vs T_c" in page


def test_state_space_and_uido_latex():
    s = dobkit.ss([[0.0, 1.0], [-4.0, -0.4]], [[0.0], [1.0]], [[1.5e-7, 0.0]], [[0.0]])
    tex = s._repr_latex_()
    assert tex.startswith("$$\\dot x = \\begin{bmatrix} 0 & 1 \\\\ -4 & -0.4 \\end{bmatrix} x")
    assert "1.5 \\times 10^{-7} & 0" in tex
    assert "dt = 0.1" in dobkit.c2d(s, 0.1)._repr_latex_()
    u = dobkit.Uido(dobkit.tf([1.0], [2.0, 0.0, 0.0]), integrators=2, cutoff=100.0)
    tex = u._repr_latex_()
    assert (
        "(n_p = 2, k = 2)" in tex
        and "\\begin{bmatrix} 60000 \\\\ 400 \\\\ 2 \\times 10^{8}" in tex
        and "\\frac{" in tex
    )


def test_bode_plot_in_hz_and_of_one_or_many_systems():
    q = dobkit.design_q(dobkit.tf([1.0], [2.0, 0.0, 0.0]), integrators=2, cutoff=100.0)
    w = np.logspace(0, 4, 50)
    fig = dobkit.bode_plot({"Q": q}, w, hz=True)
    np.testing.assert_allclose(fig.axes[0].lines[0].get_xdata(), w / (2 * np.pi))
    assert fig.axes[-1].get_xlabel() == "frequency [Hz]"
    np.testing.assert_allclose(
        fig.axes[0].lines[0].get_ydata(), 20 * np.log10(np.abs(q.frequency_response(w)))
    )
    fig = dobkit.bode_plot([q, 1 - q], w)
    assert [line.get_label() for line in fig.axes[0].lines] == ["sys[0]", "sys[1]"]
    assert fig.axes[-1].get_xlabel() == "angular frequency [rad/s]"
    with pytest.raises(TypeError, match="hz"):
        dobkit.bode_plot(q, w, hz="yes")
