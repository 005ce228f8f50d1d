"""python-control's and scipy.signal's conventions, both ways.

Into dobkit: every system form a python-control or scipy user has (control and scipy.signal
LTI objects, ``[num, den]`` lists), checked against the other library's own frequency
response. Out of dobkit: ``to_control`` with signal names, a Fig. 2 loop assembled by
``control.interconnect`` from named dobkit blocks against dobkit's own closed loop, and the
python-control functions that cannot take a dobkit object saying so.
"""

from __future__ import annotations

import pickle
import warnings

import control as ct
import numpy as np
import pytest
import scipy.signal as sig

import dobkit
from dobkit.simulation import SIGNALS

W = np.logspace(-2, 3, 60)


def _scipy_response(system, w):
    """The frequency response by scipy.signal (the independent truth).

    A state space directly, ``C (jw I - A)^-1 B + D``: scipy's freqresp goes through ss2tf.
    """
    if isinstance(system, sig.StateSpace):
        n = system.A.shape[0]
        return np.array(
            [
                (system.C @ np.linalg.solve(1j * x * np.eye(n) - system.A, system.B) + system.D)[
                    0, 0
                ]
                for x in w
            ]
        )
    if isinstance(system, sig.dlti):
        _, h = sig.dfreqresp(system, w * system.dt)
    else:
        _, h = sig.freqresp(system, w)
    return np.ravel(h)


@pytest.mark.parametrize(
    "system",
    [
        sig.lti([2.0, 1.0], [1.0, 0.4, 4.0]),
        sig.TransferFunction([1.0], [0.01, 1.0]),
        sig.ZerosPolesGain([-3.0], [-1 + 2j, -1 - 2j, -10.0], 5.0),
        sig.StateSpace([[0.0, 1.0], [-4.0, -0.4]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]]),
        sig.dlti([0.1, 0.05], [1.0, -1.2, 0.5], dt=0.01),
        sig.ZerosPolesGain([0.5], [0.9, 0.2], 1.5, dt=0.01),
    ],
    ids=["lti", "TransferFunction", "ZerosPolesGain", "StateSpace", "dlti", "dlti-zpk"],
)
def test_scipy_systems_are_accepted_with_their_response(system):
    g = dobkit.as_tf(system)
    dt = getattr(system, "dt", None)
    assert g.dt == dt
    w = W[W < np.pi / dt] if dt else W
    np.testing.assert_allclose(g.frequency_response(w), _scipy_response(system, w), rtol=1e-12)
    # and every function that takes a system takes it
    assert dobkit.peak_gain(system) == dobkit.peak_gain(g)


def test_scipy_state_space_stays_state_space():
    A = [[0.0, 1.0], [-4.0, -0.4]]
    s = dobkit.as_system(sig.StateSpace(A, [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]]))
    assert isinstance(s, dobkit.StateSpace)
    np.testing.assert_array_equal(s.A, A)


def test_scipy_bad_forms_are_refused_by_name():
    with pytest.raises(TypeError, match=r"dt=True"):
        dobkit.as_tf(sig.dlti([1.0], [1.0, -0.5]))  # discrete, period unspecified
    mimo = sig.TransferFunction([[1.0], [2.0]], [1.0, 1.0])
    with pytest.raises(dobkit.DimensionError, match=r"SISO only"):
        dobkit.as_tf(mimo)
    with pytest.raises(dobkit.InvalidValueError, match=r"conjugate"):
        dobkit.as_tf(sig.ZerosPolesGain([], [-1 + 1j], 1.0))


def test_num_den_lists_and_tuples():
    assert dobkit.as_tf([[1.0], [1.0, 1.0]]).allclose(dobkit.tf([1.0], [1.0, 1.0]))
    assert dobkit.as_tf(([1.0], [1.0, 1.0])).allclose(dobkit.tf([1.0], [1.0, 1.0]))
    pair = [np.array([1.0]), np.array([1.0, 2.0])]
    assert dobkit.peak_gain(pair) == (0.5, 0.0)
    # a list of two numbers is one polynomial's coefficients, not a pair
    with pytest.raises(TypeError, match=r"got list"):
        dobkit.as_tf([1.0, 2.0])


def test_frequency_data_is_not_a_transfer_function():
    data = ct.frd(ct.tf([1.0], [1.0, 1.0]), W)
    with pytest.raises(TypeError, match=r"frd_loop"):
        dobkit.as_tf(data)
    # where measured data belong, it is taken
    assert dobkit.frd.as_frd(data).H.shape == (1, W.size)


def test_tf_positional_dt_as_control_tf():
    g = dobkit.tf([1.0], [1.0, -0.5], 0.1)
    h = ct.tf([1.0], [1.0, -0.5], 0.1)
    assert g.dt == h.dt == 0.1
    np.testing.assert_allclose(
        g.frequency_response(W[:20]), h.frequency_response(W[:20]).complex.ravel(), rtol=1e-13
    )
    with pytest.raises(TypeError, match="not both"):
        dobkit.tf([1.0], [1.0, -0.5], 0.1, dt=0.1)
    s = dobkit.ss(-1.0, 1.0, 1.0, 0.0, 0.1)
    assert s.dt == 0.1


@pytest.mark.parametrize("method", ["tustin", "bilinear"])
def test_c2d_bilinear_and_prewarp_frequency_as_python_control(method):
    g = dobkit.tf([1.0, 3.0], [1.0, 0.6, 9.0])
    ts, w0 = 0.05, 3.0
    ours = dobkit.c2d(g, ts, method, prewarp_frequency=w0)
    theirs = ct.c2d(g.to_control(), ts, method="bilinear", prewarp_frequency=w0)
    w = W[W < np.pi / ts]
    np.testing.assert_allclose(
        ours.frequency_response(w), theirs.frequency_response(w).complex.ravel(), rtol=1e-10
    )
    # prewarping makes the responses equal at w0
    np.testing.assert_allclose(ours.frequency_response([w0]), g.frequency_response([w0]))
    assert ours.allclose(dobkit.c2d(g, ts, "tustin", prewarp=w0), rtol=0.0, atol=0.0)


def test_c2d_bad_method_arguments():
    g = dobkit.tf([1.0], [1.0, 1.0])
    with pytest.raises(TypeError, match="not both"):
        dobkit.c2d(g, 0.1, "tustin", 2.0, prewarp_frequency=2.0)
    with pytest.raises(dobkit.InvalidValueError, match=r"prewarp frequency \(2\).*'zoh'"):
        dobkit.c2d(g, 0.1, "zoh", prewarp_frequency=2.0)
    with pytest.raises(dobkit.InvalidValueError, match=r"'zoh' or 'tustin'.*matched"):
        dobkit.c2d(g, 0.1, "matched")
    # a QFilter keeps its structure under the alias too
    q = dobkit.design_q(dobkit.tf([1.0], [2.0, 0.0, 0.0]), integrators=2, cutoff=100.0)
    qd = dobkit.c2d(q, 1e-3, "bilinear")
    assert (1 - qd).zeros_at_dc == 2
    assert qd.allclose(dobkit.c2d(q, 1e-3, "tustin"), rtol=0.0, atol=0.0)


def test_to_control_names():
    q = dobkit.design_q(dobkit.tf([1.0], [2.0, 0.0, 0.0]), integrators=2, cutoff=100.0)
    c = q.to_control(inputs="d", outputs="d_hat", name="Q")
    assert (c.input_labels, c.output_labels, c.name) == (["d"], ["d_hat"], "Q")
    assert dobkit.to_control(q, name="Q").name == "Q"
    with pytest.raises(dobkit.DimensionError, match="one"):
        q.to_control(inputs=["a", "b"])
    with pytest.raises(TypeError, match="inputs"):
        q.to_control(inputs=3)
    s = dobkit.ss([[-1.0, 0.0], [0.0, -2.0]], [[1.0], [1.0]], [[1.0, 1.0]], [[0.0]], inputs="u")
    assert s.input_labels == ["u"] and s.output_labels == ["y[0]"]
    sc = s.to_control(outputs="y_m", states=["x1", "x2"], name="P")
    assert (sc.input_labels, sc.output_labels, sc.state_labels) == (["u"], ["y_m"], ["x1", "x2"])
    with pytest.raises(dobkit.DimensionError, match="states: 1 names for 2 states"):
        s.to_control(states=["x"])
    with pytest.raises(dobkit.DimensionError, match="inputs: 2 names for 1 inputs"):
        dobkit.ss(-1.0, 1.0, 1.0, 0.0, inputs=["a", "b"])
    # the names travel with pickle, and operations that make new systems drop them
    assert pickle.loads(pickle.dumps(s)).input_labels == ["u"]
    assert dobkit.ss(s.to_tf()).input_labels == ["u[0]"]


def _fig2():
    P = dobkit.tf([1.0], [2.0, 0.0, 0.0])
    Q = dobkit.design_q(P, integrators=2, cutoff=100.0)
    C = dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3)
    return P, Q, C, dobkit.Loop(P, dob=Q, controller=C)


def test_closed_loop_to_control_has_the_paper_signal_names():
    *_, loop = _fig2()
    sys = loop.closed_loop().to_control(name="dob_loop")
    assert sys.input_labels == ["r", "d", "xi"]
    assert sys.output_labels == list(SIGNALS)
    assert sys.name == "dob_loop"
    # named signals index python-control's responses
    resp = ct.step_response(sys, T=np.linspace(0.0, 0.2, 201), input=0, output=0)
    assert resp.outputs.shape == (201,)


def test_interconnect_of_named_blocks_is_dobkits_closed_loop():
    """Fig. 2 assembled by control.interconnect from named dobkit blocks."""
    P, Q, C, loop = _fig2()
    qpn = (Q / P).minreal()
    blocks = [
        P.to_control(inputs="u_p", outputs="y", name="P"),
        C.to_control(inputs="e", outputs="u_a", name="C"),
        qpn.to_control(inputs="y_m", outputs="a", name="Q/P_n"),
        Q.to_control(inputs="u", outputs="b", name="Q"),
        ct.summing_junction(["u", "d"], "u_p"),
        ct.summing_junction(["y", "xi"], "y_m"),
        ct.summing_junction(["r", "-y_m"], "e"),
        ct.summing_junction(["a", "-b"], "d_hat"),
        ct.summing_junction(["u_a", "-d_hat"], "u"),
    ]
    fig2 = ct.interconnect(blocks, inplist=["r", "d", "xi"], outlist=["y", "u", "d_hat"])
    ours = loop.closed_loop()
    w = np.logspace(0, 3, 25)
    for out in ("y", "u", "d_hat"):
        for inp in ("r", "d", "xi"):
            i, o = ["r", "d", "xi"].index(inp), list(SIGNALS).index(out)
            sub = dobkit.ss(ours.A, ours.B[:, [i]], ours.C[[o], :], ours.D[[o]][:, [i]])
            theirs = fig2[["y", "u", "d_hat"].index(out), i]
            np.testing.assert_allclose(
                sub.frequency_response(w),
                theirs.frequency_response(w).complex.ravel(),
                rtol=1e-6,
                atol=1e-9,  # r -> d_hat is 0: both are rounding noise of order 1e-11
                err_msg=f"{inp} -> {out}",
            )


# python-control's functions that read attributes of their argument: the AttributeError a
# dobkit system gives them names the way out.
@pytest.mark.parametrize(
    ("name", "call"),
    [
        ("bode_plot", lambda g: ct.bode_plot(g)),
        ("nyquist_plot", lambda g: ct.nyquist_plot(g)),
        ("frequency_response", lambda g: ct.frequency_response(g)),
        ("c2d", lambda g: ct.c2d(g, 0.01)),
        ("interconnect", lambda g: ct.interconnect([g], inplist=["u[0]"], outlist=["y[0]"])),
        ("series", lambda g: ct.series(g, 2.0 * g)),
    ],
)
@pytest.mark.parametrize("kind", ["tf", "qfilter", "ss"])
def test_python_control_functions_say_to_control(name, call, kind):
    g = dobkit.tf([1.0], [1.0, 1.0])
    g = {"tf": g, "qfilter": dobkit.design_q(g, cutoff=10.0), "ss": g.to_ss()}[kind]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if (name, kind) == ("series", "ss"):
            # dobkit's StateSpace has no arithmetic: series fails on its '*'
            with pytest.raises(TypeError, match=r"unsupported operand"):
                call(g)
        else:
            with pytest.raises(AttributeError, match=r"pass sys\.to_control\(\)"):
                call(g)
        # and the converted system works
        call(g.to_control())


# The functions that check the type first refuse with their own TypeError or ValueError.
@pytest.mark.parametrize(
    ("call", "error"),
    [
        (lambda g: ct.tf(g), TypeError),
        (lambda g: ct.step_response(g), ValueError),
        (lambda g: ct.forced_response(g, np.linspace(0, 1, 5), 1.0), TypeError),
        (lambda g: ct.margin(g), ValueError),
    ],
)
def test_python_control_functions_refuse_by_type(call, error):
    with pytest.raises(error):
        call(dobkit.tf([1.0], [1.0, 1.0]))


def test_control_ss_of_a_dobkit_system_fails_when_used():
    """control.ss(G) takes any callable for a nonlinear update function.

    It warns (FutureWarning); when that system is run, G's call says what happened.
    """
    g = dobkit.tf([1.0], [1.0, 1.0])
    with pytest.warns(FutureWarning):
        nl = ct.ss(g)
    with pytest.raises(TypeError, match=r"nonlinear update function.*to_control"):
        g(0.0, np.zeros(0), np.zeros(1), {})
    assert not isinstance(nl, ct.LTI)


def test_step_response_of_to_control_is_dobkits_simulation():
    g = dobkit.tf([4.0], [1.0, 0.8, 4.0])
    t = np.linspace(0.0, 10.0, 1001)
    theirs = ct.step_response(g.to_control(), T=t).outputs
    ours = dobkit.Loop(g).simulate(t, r=1.0).y  # no controller, no DOB: u = r
    np.testing.assert_allclose(ours, theirs, atol=1e-12)


def test_missing_attributes_stay_ordinary():
    g = dobkit.tf([1.0], [1.0, 1.0])
    assert not hasattr(g, "isctime")
    with pytest.raises(AttributeError) as info:
        _ = g.polse  # a typo gets the usual message, without the python-control hint
    assert "to_control" not in str(info.value)


def test_python_control_functions_that_call_the_systems_own_methods():
    g = dobkit.tf([1.0, 2.0], [1.0, 3.0, 1.0])
    fb = ct.feedback(g, 1)
    assert isinstance(fb, dobkit.TransferFunction)
    assert fb.allclose(g.feedback(1), rtol=0.0, atol=0.0)
    np.testing.assert_array_equal(ct.poles(g), g.poles())
    np.testing.assert_array_equal(ct.zeros(g), g.zeros())
    with pytest.raises(ValueError):
        ct.impulse_response(g)


def test_pairs_with_a_number_and_scipy_operands():
    assert dobkit.as_tf([1.0, [1.0, 1.0]]).allclose(dobkit.tf([1.0], [1.0, 1.0]))
    g = dobkit.tf([1.0], [1.0, 1.0])
    product = g * sig.lti([2.0], [1.0, 3.0])
    assert isinstance(product, dobkit.TransferFunction)
    assert product.allclose(dobkit.tf([2.0], [1.0, 4.0, 3.0]))
    fig = dobkit.bode_plot((g, 2 * g), np.logspace(-1, 1, 20))  # a tuple of systems
    assert [line.get_label() for line in fig.axes[0].lines] == ["sys[0]", "sys[1]"]
    fig = dobkit.bode_plot([[1.0], [1.0, 1.0]], np.logspace(-1, 1, 20))  # one [num, den]
    assert len(fig.axes[0].lines) == 1


def test_names_survive_c2d_and_conversion_from_python_control():
    s = dobkit.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], inputs="u", outputs="y_m")
    sd = dobkit.c2d(s, 0.01)
    assert (sd.input_labels, sd.output_labels) == (["u"], ["y_m"])
    theirs = ct.c2d(s.to_control(), 0.01)  # python-control keeps them too
    assert theirs.input_labels == sd.input_labels
    back = dobkit.as_system(ct.ss(-1.0, 1.0, 1.0, 0.0, inputs=["d"], outputs=["y"]))
    assert (back.input_labels, back.output_labels) == (["d"], ["y"])
    *_, loop = _fig2()
    cl = dobkit.c2d(loop.closed_loop(), 1e-3)
    assert cl.to_control().input_labels == ["r", "d", "xi"]
