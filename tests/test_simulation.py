"""The time-domain engine (dobkit.Loop) against independent truths: sympy block algebra with
mpmath residues, python-control's interconnect + forced_response, scipy's lsim, the internal
model principle of section 2.3, and the UIDO / DEF equivalence of section 3.3.
"""

from __future__ import annotations

import multiprocessing
import pickle

import control as ct
import mpmath
import numpy as np
import pytest
import scipy.signal
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

import dobkit
from dobkit import signals as sg

from helpers import s_sym, to_sympy

M = 0.5
P = dobkit.tf([1.0], [M, 0.0, 0.0])  # a direct-drive moving mass
C = dobkit.pid(400.0, 0.0, 40.0, tau_f=1e-3)


def q_filter(cutoff=200.0, n_i=1, relative_degree=None):
    return dobkit.design_q(P, cutoff=cutoff, integrators=n_i, relative_degree=relative_degree)


def scaled_companion(g, name, i, o):
    """A well-conditioned realisation of g built here, not by python-control's tf -> ss (whose
    route depends on whether slycot is installed): the controllable canonical form of g in the
    time-scaled variable s' = s / w0, with w0 the geometric mean of the pole magnitudes, scaled
    back (A = w0 A', B = w0 B'), so that its entries are of order w0 instead of w0^n.
    """
    num, den = np.asarray(g.num, float), np.asarray(g.den, float)
    n = len(den) - 1
    if n == 0:
        return ct.ss([], [], [], [[num[-1] / den[-1]]], inputs=i, outputs=o, name=name)
    w0 = abs(den[-1] / den[0]) ** (1.0 / n) if den[-1] != 0 else 1.0
    # coefficients of g(w0 s'), monic denominator
    k = np.arange(n, -1, -1)
    dn = den * w0**k
    nn = np.concatenate([np.zeros(n + 1 - len(num)), num]) * w0**k
    nn, dn = nn / dn[0], dn / dn[0]
    d = nn[0]
    nr = nn[1:] - d * dn[1:]  # strictly proper part, descending s'^(n-1) .. 1
    A = np.zeros((n, n))
    A[0, :] = -dn[1:]
    A[1:, :-1] = np.eye(n - 1)
    B = np.zeros((n, 1))
    B[0, 0] = 1.0
    return ct.ss(w0 * A, w0 * B, nr[None, :], [[d]], inputs=i, outputs=o, name=name)


def control_loop(plant, controller, q, qpn):
    """Fig. 2 built by python-control from the four blocks: inputs (r, d, xi), outputs (y, u)."""
    names = iter(("P", "C", "Q", "QPn"))

    def block(g, i, o):
        return scaled_companion(g, next(names), i, o)

    parts = [
        block(plant, "up", "y"),
        block(controller, "e", "ua"),
        block(q, "u", "qu"),
        block(qpn, "ym", "qpy"),
        ct.summing_junction(["y", "xi"], "ym"),
        ct.summing_junction(["r", "-ym"], "e"),
        ct.summing_junction(["ua", "-qpy", "qu"], "u"),
        ct.summing_junction(["u", "d"], "up"),
    ]
    return ct.interconnect(parts, inputs=["r", "d", "xi"], outputs=["y", "u"])


def residue_response(num, den, t, dps=40):
    """Inverse Laplace transform of N(s)/(D(s) s) (a unit step through N/D) by residues at
    mpmath precision: y(t) = N(0)/D(0) + sum_i N(p_i) e^(p_i t) / (p_i D'(p_i)).
    """
    mpmath.mp.dps = dps
    n = [mpmath.mpf(c) for c in num]
    d = [mpmath.mpf(c) for c in den]
    roots = mpmath.polyroots(d, maxsteps=500, extraprec=200)
    dd = [c * (len(d) - 1 - k) for k, c in enumerate(d[:-1])]
    out = []
    for tk in t:
        acc = mpmath.polyval(n, 0) / mpmath.polyval(d, 0)
        for p in roots:
            acc += mpmath.polyval(n, p) * mpmath.exp(p * tk) / (p * mpmath.polyval(dd, p))
        out.append(float(mpmath.re(acc)))
    return np.array(out)


def sympy_h_dy(plant, controller, q, qpn):
    """y/d of Fig. 2 by solving the block equations in sympy (no dobkit formula involved)."""
    Y, U = sp.symbols("Y U")
    Pn, Cs, Qs, QPs = (to_sympy(g) for g in (plant, controller, q, qpn))
    d = 1
    eqs = [
        sp.Eq(Y, Pn * (U + d)),
        sp.Eq(U, Cs * (0 - Y) - (QPs * Y - Qs * U)),
    ]
    sol = sp.solve(eqs, [Y, U], dict=True)[0]
    num, den = sp.fraction(sp.cancel(sp.together(sol[Y])))
    to_list = lambda e: [float(c) for c in sp.Poly(e, s_sym).all_coeffs()]  # noqa: E731
    return to_list(num), to_list(den)


def test_step_disturbance_matches_sympy_and_residues():
    q = q_filter()
    qpn = q.QPn_inv(P)
    loop = dobkit.Loop(P, dob=q, controller=C)
    t = np.linspace(0.0, 0.1, 2001)
    res = loop.simulate(t, d=1.0)
    num, den = sympy_h_dy(P, C, q, qpn)
    want = residue_response(num, den, t[::50])
    scale = np.max(np.abs(want))
    assert np.max(np.abs(res.y[::50] - want)) < 1e-11 * scale
    # the DOB signals by definition
    np.testing.assert_allclose(res.u, res.u_a - res.d_hat, atol=1e-12)
    np.testing.assert_allclose(res.u_p, res.u + 1.0, atol=1e-12)


def test_foh_matches_forced_response_on_interconnect():
    q = q_filter(n_i=2, relative_degree=3)
    loop = dobkit.Loop(P, dob=q, controller=C)
    sys = control_loop(P, C, q, q.QPn_inv(P))
    t = np.linspace(0.0, 0.5, 5001)
    r = np.sin(20 * t) + 0.3 * sg.chirp(omega0=1.0, omega1=300.0, t1=0.5)(t)
    d = 0.2 * sg.step(t0=0.1)(t)
    xi = 1e-4 * sg.noise(1.0, bandwidth=2000.0, seed=3)(t)
    ref = ct.forced_response(sys, t, np.vstack([r, d, xi]))
    res = loop.simulate(t, r, d, xi, hold="foh")
    for name, row in (("y", 0), ("u", 1)):
        got, want = getattr(res, name), ref.outputs[row]
        err = np.max(np.abs(got - want)) / np.max(np.abs(want))
        assert err < 1e-9, (name, err)


def test_zoh_matches_scipy_lsim_without_interpolation():
    q = q_filter(cutoff=500.0)
    loop = dobkit.Loop(P, dob=q, controller=C)
    sys = control_loop(P, C, q, q.QPn_inv(P))
    t = np.linspace(0.0, 0.2, 2001)
    r = np.sign(np.sin(40 * t))
    y = scipy.signal.lsim((sys.A, sys.B[:, :1], sys.C[:1], sys.D[:1, :1]), r, t, interp=False)[1]
    res = loop.simulate(t, r)
    assert np.max(np.abs(res.y - y)) < 1e-9 * np.max(np.abs(y))


@pytest.mark.parametrize("n_i", [1, 2])
def test_internal_model_principle(n_i):
    """Section 2.3: with n_i integrators, a disturbance polynomial of degree < n_i is rejected
    exactly in steady state; a ramp with n_i = 1 leaves the offset of the final value theorem.
    """
    q = q_filter(n_i=n_i)
    loop = dobkit.Loop(P, dob=q, controller=C)
    t = np.linspace(0.0, 3.0, 30001)
    const = loop.simulate(t, d=2.0).y[-1]
    ramp = loop.simulate(t, d=sg.ramp(1.0)).y[-1]
    assert abs(const) < 1e-12
    if n_i == 2:
        assert abs(ramp) < 1e-12
    else:
        # lim s->0 s H_dy(s) / s^2 = H_dy'(0) from the sympy block algebra
        num, den = sympy_h_dy(P, C, q, q.QPn_inv(P))
        offset = num[-2] / den[-1]
        assert abs(offset) > 1e-6 and abs(ramp - offset) < 1e-9 * abs(offset)


def test_uido_loop_equals_its_def_loop():
    uido = dobkit.Uido(P, integrators=1, cutoff=300.0)
    a = dobkit.Loop(P, dob=uido, controller=C)
    b = dobkit.Loop(P, dob=uido.to_def(), controller=C)
    t = np.linspace(0.0, 0.3, 3001)
    r, d = sg.step(), sg.step(0.4, t0=0.1) + sg.sine(0.1, omega=30.0)
    ya, yb = a.simulate(t, r, d).y, b.simulate(t, r, d).y
    assert np.max(np.abs(ya - yb)) < 1e-9 * np.max(np.abs(ya))
    # and sampled, where the UIDO runs its discretised observer state space
    ya, yb = a.simulate(t, r, d, dt=1e-3).y, b.simulate(t, r, d, dt=1e-3).y
    assert np.max(np.abs(ya - yb)) < 1e-7 * np.max(np.abs(ya))


def test_sampled_converges_to_continuous():
    loop = dobkit.Loop(P, dob=q_filter(), controller=C)
    t = np.linspace(0.0, 0.2, 20001)
    r, d = sg.sine(1.0, omega=5.0), sg.step(1.0)
    exact = loop.simulate(t, r, d).y
    errs = [np.max(np.abs(loop.simulate(t, r, d, dt=ts).y - exact)) for ts in (1e-3, 1e-4, 1e-5)]
    # zero-order hold of controller and DOB: first order in dt
    assert 7 < errs[0] / errs[1] < 13 and 7 < errs[1] / errs[2] < 13, errs
    tustin = np.max(np.abs(loop.simulate(t, r, d, dt=1e-4, discretization="tustin").y - exact))
    assert tustin < errs[1]


def test_rk4_agrees_with_exact_and_converges():
    loop = dobkit.Loop(P, dob=q_filter(), controller=C)
    t = np.linspace(0.0, 0.2, 201)
    r = sg.sine(1.0, omega=20.0)
    exact = loop.simulate(t, r).y
    e1 = np.max(np.abs(loop.simulate(t, r, method="rk4", substeps=2).y - exact))
    e2 = np.max(np.abs(loop.simulate(t, r, method="rk4", substeps=4).y - exact))
    assert e1 < 1e-5 and 12 < e1 / e2 < 24, (e1, e2)  # fourth order: 16


def test_friction_reduction_matches_the_sensitivity_prediction():
    """Coulomb friction on the moving mass, PD alone vs PD + DOB (eq. 16: H_dy = P S_c (1 - Q)).
    The friction force is a square wave at the reference frequency (the mass tracks), so the
    linear prediction of the error ratio sums |H_dy| over its odd harmonics.
    """
    q = q_filter(cutoff=300.0)
    w_r, fc = 2 * np.pi, 0.5
    t = np.linspace(0.0, 4.0, 40001)
    r = sg.sine(0.05, omega=w_r)
    fr = sg.Friction(coulomb=fc)
    out = {}
    for name, dob in (("pd", None), ("dob", q)):
        loop = dobkit.Loop(P, dob=dob, controller=C)
        with_f = loop.simulate(t, r, fr, method="rk4")
        without = loop.simulate(t, r, method="rk4")
        e = (with_f.e - without.e)[t >= 1.0]  # the friction part, after the start-up
        out[name] = (np.sqrt(np.mean(e**2)), loop.transfer_functions()["H_dy"])
    measured = out["dob"][0] / out["pd"][0]
    k = np.arange(1, 4000, 2)
    wk = k * w_r
    amp = 4 * fc / (np.pi * k) / np.sqrt(2)  # RMS of the harmonics of fc sign(sin)
    pred = [np.sqrt(np.sum(np.abs(h.frequency_response(wk) * amp) ** 2)) for _, h in out.values()]
    predicted = pred[1] / pred[0]
    assert measured < 0.1  # the DOB cuts the friction error more than tenfold here
    # measured 0.0518667 vs predicted 0.0518676: the friction force differs from the ideal
    # square wave only around the velocity reversals
    assert abs(measured / predicted - 1) < 1e-3, (measured, predicted)


def test_saturation_limits_the_applied_command_and_the_dob_does_not_wind_up():
    loop = dobkit.Loop(P, dob=q_filter(), controller=C)
    t = np.linspace(0.0, 1.0, 10001)
    res = loop.simulate(t, r=sg.step(0.2), d=0.5, saturation=5.0)
    applied = res.u_p - 0.5
    assert np.max(np.abs(applied)) <= 5.0 + 1e-12
    assert np.max(np.abs(applied)) > 4.99  # it does saturate
    # after the transient the estimate is the disturbance, the output the reference
    assert abs(res.d_hat[-1] - 0.5) < 1e-9 and abs(res.y[-1] - 0.2) < 1e-4


def test_cogging_is_rejected_by_the_dob():
    t = np.linspace(0.0, 2.0, 20001)
    r = sg.ramp(0.02)  # constant velocity through the cogging pitch
    cog = sg.Cogging(amplitude=0.3, period=2e-3)
    errs = {}
    for name, dob in (("pd", None), ("dob", q_filter(cutoff=500.0))):
        res = dobkit.Loop(P, dob=dob, controller=C).simulate(t, r, cog, method="rk4")
        errs[name] = np.max(np.abs(res.e[t > 0.5]))
    assert errs["dob"] < errs["pd"] / 5, errs


def test_noise_reaches_u_through_the_dob():
    """Eq. (17): y = -T xi; the DOB loop's noise path to u is larger than the PD loop's."""
    t = np.linspace(0.0, 1.0, 10001)
    xi = sg.noise(1e-5, bandwidth=5000.0, seed=1)
    stds = {}
    for name, dob in (("pd", None), ("dob", q_filter(cutoff=500.0))):
        stds[name] = np.std(dobkit.Loop(P, dob=dob, controller=C).simulate(t, xi=xi).u[t > 0.2])
    assert stds["dob"] > stds["pd"]


def test_transfer_functions_are_the_def_loop():
    q = q_filter()
    loop = dobkit.Loop(P, dob=q, controller=C)
    tfs = loop.transfer_functions()
    # against the block equations solved in sympy, evaluated on the imaginary axis
    num, den = sympy_h_dy(P, C, q, q.QPn_inv(P))
    w = 1j * np.logspace(-1, 4, 25)
    want = np.polyval(num, w) / np.polyval(den, w)
    assert np.max(np.abs(tfs["H_dy"](w) - want) / np.abs(want)) < 1e-10
    # a generic Q with its nominal: the same loop
    generic = dobkit.Loop(P, dob=dobkit.tf(q), nominal=P, controller=C).transfer_functions()
    assert generic["S"].allclose(tfs["S"], rtol=1e-8, atol=1e-12)
    plain = dobkit.Loop(P, controller=C).transfer_functions()
    Ps, Cs = to_sympy(P), to_sympy(C)
    want = sp.cancel(1 / (1 + Ps * Cs))
    got = to_sympy(plain["S"])
    assert sp.simplify(got - want).equals(0) or abs(complex((got - want).subs(s_sym, 3j))) < 1e-12


def test_closed_loop_state_space_is_the_interconnect():
    q = q_filter()
    cl = dobkit.Loop(P, dob=q, controller=C).closed_loop()
    ref = control_loop(P, C, q, q.QPn_inv(P))
    w = np.logspace(-1, 4, 30)
    got = ct.ss(cl.A, cl.B, cl.C[[0, 5]], cl.D[[0, 5]])
    a = np.asarray(ct.frequency_response(got, w).complex)
    b = np.asarray(ct.frequency_response(ref, w).complex)
    # relative to each channel's largest gain over the band
    scale = np.max(np.abs(b), axis=-1, keepdims=True)
    assert np.max(np.abs(a - b) / scale) < 1e-10


def test_initial_state_free_response():
    """x0 = (y(0), y'(0)) for the bare mass without input: y = y0 + v0 t."""
    loop = dobkit.Loop(P)
    t = np.linspace(0.0, 1.0, 11)
    res = loop.simulate(t, x0=[0.3, -2.0])
    np.testing.assert_allclose(res.y, 0.3 - 2.0 * t, rtol=0, atol=1e-14)


def test_initial_position_with_a_dob_does_not_kick():
    """The DOB starts at rest for the initial position (a zero state would see a step in y_m
    through Q P_n^-1 = m s^2 Q and kick the plant).
    """
    loop = dobkit.Loop(P, dob=q_filter(), controller=C)
    t = np.linspace(0.0, 0.5, 501)
    for ts in (None, 1e-3):
        res = loop.simulate(t, r=0.3, x0=[0.3], dt=ts)
        assert np.max(np.abs(res.y - 0.3)) < 1e-12 and np.max(np.abs(res.d_hat)) < 1e-9


def test_absolute_time_grids_are_uniform():
    loop = dobkit.Loop(P, controller=C)
    t = 1e9 + np.linspace(0.0, 1.0, 1001)
    res = loop.simulate(t, r=1.0)
    assert np.isfinite(res.y).all()


def test_batch_is_deterministic_and_matches_single_runs():
    loops = [dobkit.Loop(P, dob=q_filter(cutoff=w), controller=C) for w in (100.0, 200.0, 400.0)]
    t = np.linspace(0.0, 0.5, 501)
    d = [sg.step(0.1 * (i + 1)) + sg.noise(0.01, bandwidth=100.0, seed=i) for i in range(3)]
    fr = sg.Friction(coulomb=0.1, smoothing=1e-3)
    ds = [[fr, di] for di in d]
    b1 = dobkit.simulate_batch(loops, t, r=1.0, per_run={"d": ds}, threads=1, method="rk4")
    b2 = dobkit.simulate_batch(loops, t, r=1.0, per_run={"d": ds}, threads=2, method="rk4")
    assert b1.y.shape == (3, 501)
    assert np.array_equal(b1.y, b2.y) and np.array_equal(b1.d_hat, b2.d_hat)
    for i, lp in enumerate(loops):
        single = lp.simulate(t, 1.0, ds[i], method="rk4")
        assert np.array_equal(single.y, b1.y[i])
    # a list in d is one disturbance made of components, for every run, as in Loop.simulate
    xi = np.zeros((2, 501))
    shared = dobkit.simulate_batch(
        loops[0], t, r=1.0, d=[fr, d[0]], per_run={"xi": xi}, method="rk4"
    )
    assert shared.y.shape == (2, 501) and np.array_equal(shared.y[0], b1.y[0])
    with pytest.raises(dobkit.DimensionError, match="inconsistent"):
        dobkit.simulate_batch(loops, t, per_run={"d": [1.0, 2.0]})


def _run_pickled(blob):
    loop, t = pickle.loads(blob)
    return loop.simulate(t, r=1.0, d=sg.step(0.3)).y


def test_loops_pickle_to_worker_processes():
    loops = [
        dobkit.Loop(P, dob=q_filter(), controller=C),
        dobkit.Loop(P, dob=dobkit.Uido(P, integrators=1, cutoff=300.0), controller=C),
    ]
    t = np.linspace(0.0, 0.2, 201)
    blobs = [pickle.dumps((lp, t)) for lp in loops]
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        remote = pool.map(_run_pickled, blobs)
    for lp, y in zip(loops, remote, strict=True):
        assert np.array_equal(lp.simulate(t, r=1.0, d=sg.step(0.3)).y, y)


def test_signals_closed_forms():
    t = np.linspace(0.0, 2.0, 201)
    np.testing.assert_array_equal(sg.step(2.0, t0=0.5)(t), np.where(t >= 0.5, 2.0, 0.0))
    np.testing.assert_allclose(sg.ramp(3.0, t0=1.0)(t), np.where(t >= 1.0, 3 * (t - 1), 0.0))
    np.testing.assert_allclose(sg.sine(2.0, omega=3.0, phase=0.1)(t), 2 * np.sin(3 * t + 0.1))
    ch = sg.chirp(1.0, omega0=2.0, omega1=10.0, t1=2.0)(t)
    np.testing.assert_allclose(ch, np.sin(2 * t + 2 * t**2), atol=1e-14)
    combo = 2 * sg.step() - sg.sine(omega=1.0)
    np.testing.assert_allclose(combo(t), 2 - np.sin(t), atol=1e-15)
    n1, n2 = sg.noise(0.2, bandwidth=50.0, seed=5), sg.noise(0.2, bandwidth=50.0, seed=5)
    tt = np.linspace(0, 200, 200001)
    a = n1(tt)
    assert np.array_equal(a, n2(tt)) and abs(np.sqrt(np.mean(a**2)) - 0.2) < 0.01
    # no power above the bandwidth
    spec = np.abs(np.fft.rfft(a)) ** 2
    f = np.fft.rfftfreq(len(tt), tt[1]) * 2 * np.pi
    assert np.sum(spec[f > 55.0]) < 1e-3 * np.sum(spec)
    # a callable and an array are the same input
    loop = dobkit.Loop(P, dob=q_filter(), controller=C)
    t = np.linspace(0, 0.1, 101)
    ya = loop.simulate(t, r=lambda tt: np.sin(10 * tt)).y
    yb = loop.simulate(t, r=np.sin(10 * t)).y
    assert np.array_equal(ya, yb)


def test_pid_against_its_definition():
    c = dobkit.pid(2.0, 3.0, 0.5, tau_f=0.01)
    s = 1j * np.array([0.1, 7.0, 300.0])
    np.testing.assert_allclose(c(s), 2 + 3 / s + 0.5 * s / (0.01 * s + 1), rtol=1e-13)


@pytest.mark.parametrize(
    ("call", "exc", "text"),
    [
        (lambda lp: lp.simulate([0.0, 1.0, 1.0]), dobkit.InvalidValueError, "strictly increasing"),
        (lambda lp: lp.simulate([0.0, 1.0, 3.0]), dobkit.InvalidValueError, "uniformly"),
        (lambda lp: lp.simulate(np.arange(5.0), r=np.ones(4)), dobkit.DimensionError, "r has 4"),
        (
            lambda lp: lp.simulate(np.arange(5.0), d=[0, 1, np.nan, 0, 0]),
            dobkit.InvalidValueError,
            "index 2",
        ),
        (
            lambda lp: lp.simulate(np.linspace(0, 1, 101), dt=0.015),
            dobkit.InvalidValueError,
            "multiple",
        ),
        (
            lambda lp: lp.simulate(np.linspace(0, 1, 11), method="rk4"),
            dobkit.NumericalError,
            "stability bound 2.5",
        ),
        (
            lambda lp: lp.simulate(np.linspace(0, 1, 11), method="euler"),
            dobkit.InvalidValueError,
            "method",
        ),
        (
            lambda lp: lp.simulate(np.linspace(0, 1, 11), d=sg.Friction(1.0), method="exact"),
            dobkit.InvalidValueError,
            "exact",
        ),
        (
            lambda lp: lp.simulate(np.linspace(0, 1, 11), saturation=-1.0),
            dobkit.InvalidValueError,
            "saturation",
        ),
        (
            lambda lp: lp.simulate(np.linspace(0, 1, 11), x0=[1, 2, 3, 4, 5, 6, 7]),
            dobkit.DimensionError,
            "x0",
        ),
    ],
)
def test_bad_input(call, exc, text):
    loop = dobkit.Loop(P, dob=q_filter(), controller=C)
    with pytest.raises(exc, match=text):
        call(loop)


def test_bad_loops():
    with pytest.raises(dobkit.ImproperError, match="algebraic loop"):
        dobkit.Loop(dobkit.tf([1.0], [1.0]), controller=dobkit.tf([-1.0], [1.0]))
    with pytest.raises(dobkit.ImproperError, match="improper"):
        dobkit.Loop(P, controller=dobkit.tf([1.0, 1.0], [1.0]))
    with pytest.raises(dobkit.ImproperError, match="derivative filter"):
        dobkit.pid(1.0, 0.0, 1.0)
    with pytest.raises(dobkit.InvalidValueError, match="designed for"):
        dobkit.Loop(P, nominal=dobkit.tf([1.0], [2.0, 0.0, 0.0]), dob=q_filter())
    with pytest.raises(dobkit.InvalidValueError, match="relative degree"):
        dobkit.Loop(dobkit.tf([1.0], [1.0, 1.0])).simulate(
            np.linspace(0, 1, 11), d=sg.Friction(coulomb=1.0)
        )
    with pytest.raises(dobkit.InvalidValueError, match="coulomb"):
        sg.Friction(coulomb=-1.0)
    with pytest.raises(dobkit.InvalidValueError, match="period"):
        sg.Cogging(amplitude=1.0, period=0.0)
    with pytest.raises(dobkit.InvalidValueError, match="bandwidth"):
        sg.noise(1.0, bandwidth=-1.0)
    # an unstable nominal zero with a plain Q: Q P_n^-1 unstable -> refused, not simulated
    pn = dobkit.tf([-1.0, 1.0], [1.0, 2.0, 1.0])
    with pytest.raises(dobkit.UnstableError, match="design_q"):
        dobkit.Loop(pn, dob=dobkit.tf([1.0], [0.01, 1.0]), controller=C)
    # divergence names the step
    unstable = dobkit.Loop(dobkit.tf([1.0], [1.0, -50.0]))
    with pytest.raises(dobkit.NumericalError, match="diverged at step"):
        unstable.simulate(np.linspace(0, 100, 1001), x0=[1.0])


finite_or_not = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-1e300, max_value=1e300),
    st.sampled_from([0.0, -1.0, 1e-300, 1e300, np.nan, np.inf]),
)


@settings(max_examples=60, deadline=None)
@given(
    h=finite_or_not,
    n=st.integers(min_value=0, max_value=50),
    level=finite_or_not,
    ts=st.one_of(st.none(), finite_or_not),
    sat=st.one_of(st.none(), finite_or_not),
    coulomb=st.one_of(st.none(), finite_or_not),
    smoothing=st.one_of(st.none(), finite_or_not),
    method=st.sampled_from([None, "exact", "rk4"]),
    substeps=st.integers(min_value=-2, max_value=3),
)
def test_simulate_with_garbage(h, n, level, ts, sat, coulomb, smoothing, method, substeps):
    """Whatever comes in: a result or a typed error, never a panic or a hang."""
    loop = dobkit.Loop(P, dob=q_filter(), controller=C)
    try:
        with np.errstate(all="ignore"):
            t = np.arange(n) * h
        d = (
            [level]
            if coulomb is None
            else [sg.Friction(coulomb=coulomb, smoothing=smoothing), level]
        )
        res = loop.simulate(t, r=level, d=d, dt=ts, saturation=sat, method=method,
                            substeps=substeps)  # fmt: skip
    except (dobkit.DobkitError, TypeError):
        pass  # refused with a typed error: the answer to this input
    else:
        assert np.all(np.isfinite(res.y))


def test_signal_returns_recorded_and_refuses_the_rest():
    loop = dobkit.Loop(P, dob=q_filter(), controller=C)
    t = np.linspace(0.0, 0.01, 11)
    res = loop.simulate(t, r=1.0, signals=("y", "u"))
    assert np.array_equal(res.signal("y"), res.y)
    with pytest.raises(dobkit.InvalidValueError, match="not recorded"):
        res.signal("e")
    with pytest.raises(dobkit.InvalidValueError, match="not one of"):
        res.signal("q")


def test_internal_spec_keywords_are_refused():
    with pytest.raises(TypeError, match="friction"):
        dobkit.Loop(P, dob=q_filter(), controller=C).simulate(
            np.linspace(0.0, 0.01, 11), friction=(1.0, 0.0, None)
        )


def test_signal_and_arrays_do_not_mix_silently():
    sig = sg.step(1.0)
    with pytest.raises(TypeError):
        sig + np.zeros(3)
    with pytest.raises(TypeError):
        np.zeros(3) + sig
    assert sum([sig, sg.ramp(1.0)])(np.array([1.0]))[0] == 2.0


def test_plot_draws_what_was_recorded():
    import matplotlib

    matplotlib.use("Agg")
    P = dobkit.tf([1.0], [1.0, 0.0])
    loop = dobkit.Loop(P, dob=dobkit.design_q(P, cutoff=50.0), controller=dobkit.tf([20.0], [1.0]))
    res = loop.simulate(np.linspace(0, 0.1, 101), r=1.0, signals=("e",))
    fig = res.plot()
    assert [a.get_ylabel() for a in fig.axes] == ["e"]
    with pytest.raises(dobkit.InvalidValueError, match="not recorded"):
        res.plot(signals=("y",))


def test_ts_is_the_deprecated_name_of_dt():
    loop = dobkit.Loop(P, dob=q_filter(), controller=C)
    t = np.linspace(0.0, 0.05, 501)
    want = loop.simulate(t, r=1.0, dt=1e-3).y
    with pytest.warns(DeprecationWarning, match=r"simulate\(dt=\)"):
        got = loop.simulate(t, r=1.0, Ts=1e-3).y
    assert np.array_equal(got, want)
    # a sampled run differs from the continuous one: dt= is not ignored
    assert not np.array_equal(want, loop.simulate(t, r=1.0).y)
    with pytest.raises(TypeError, match="both dt= and"):
        loop.simulate(t, dt=1e-3, Ts=1e-3)
    with pytest.warns(DeprecationWarning):
        batch = dobkit.simulate_batch([loop], t, r=1.0, Ts=1e-3)
    assert np.array_equal(batch.signals["y"][0], want)
