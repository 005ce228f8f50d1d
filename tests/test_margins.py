"""Stability margins of the DOB loop (section 2.4), exact: closed forms and python-control."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest
from mp_reference import coefficients, mp_margins

import dobkit
from dobkit import ImproperError, InvalidValueError


@pytest.mark.parametrize("tau", [1e-5, 1e-3, 1.0, 1e2])
def test_delay_margin_of_the_integrator_dob_is_pi_tau_over_2(tau):
    """P = P_n = 1/s, Q = 1/(tau s + 1), no outer controller: L = 1/(tau s).

    So the phase margin is 90 degrees at 1/tau and the delay margin pi tau / 2.
    """
    p = dobkit.tf([1.0], [1.0, 0.0])
    loop = dobkit.Loop(p, dob=dobkit.design_q(p, cutoff=1 / tau))
    m = loop.margins()
    assert abs(m.phase - 90.0) <= 1e-9
    assert abs(m.phase_omega * tau - 1.0) <= 1e-12
    assert abs(m.delay - np.pi * tau / 2) <= 1e-12 * np.pi * tau / 2
    assert m.gain == np.inf and abs(m.modulus - 1.0) <= 1e-12


def servo():
    m = 0.5
    p = dobkit.tf([1.0], [m, 0.4, 0.0])
    c = dobkit.pid(m * 25.0, 0.0, 2 * 0.7 * m * 5.0, tau_f=1e-2)
    q = dobkit.design_q(dobkit.tf([1.0], [m, 0.0, 0.0]), cutoff=40.0, integrators=2)
    return p, c, q


def test_dob_loop_margins_match_python_control():
    """A well-scaled DOB servo against ``control.stability_margins`` of the same L.

    The true plant has damping the nominal lacks.
    """
    p, c, q = servo()
    loop = dobkit.Loop(p, dob=q, controller=c)
    L = loop.transfer_functions()["L"]
    m = dobkit.margins(L)
    gm, pm, sm, wpc, wgc, wms = ct.stability_margins(ct.tf(L.num, L.den))
    assert m.gain == pytest.approx(gm, rel=1e-6) and m.gain_omega == pytest.approx(wpc, rel=1e-6)
    assert m.phase == pytest.approx(pm, rel=1e-6) and m.phase_omega == pytest.approx(wgc, rel=1e-6)
    assert m.modulus == pytest.approx(sm, rel=1e-6)
    assert m.modulus_omega == pytest.approx(wms, rel=1e-4)
    # 1 + L has the loop's characteristic polynomial as numerator
    one_plus = (1 + L).minreal()
    cp = dobkit.TransferFunction(loop.transfer_functions()["char_poly"], [1.0])
    np.testing.assert_allclose(
        np.sort_complex(one_plus.zeros()), np.sort_complex(cp.zeros()), rtol=1e-6
    )


def test_sampled_loop_margins_and_the_delay_they_predict():
    """A sampled DOB servo: its margins in z, and the delay margin they predict.

    Checked against the sampled loop's own stability with whole-sample delays (its
    characteristic polynomial in z).
    """
    ts = 1e-3
    pc = dobkit.tf([1.0], [0.5, 0.0, 0.0])
    pz = dobkit.c2d(pc, ts)
    c = dobkit.tf([12.5 + 3.5 / ts, -3.5 / ts], [1.0, 0.0], ts)
    q = dobkit.design_q(pz, cutoff=60.0, integrators=2)
    m = dobkit.Loop(pc, dob=q, controller=c).margins()
    assert 0 < m.delay < 1
    steps_ok = int(np.floor(m.delay / ts))
    for k, stable in ((steps_ok, True), (steps_ok + 2, False)):
        loop = dobkit.Loop(pc, dob=q, controller=c, delay=k * ts)
        cp = loop.transfer_functions()["char_poly"]
        char = dobkit.TransferFunction([1.0], cp, ts, var="delta")
        assert char.is_stable() == stable, (k, m.delay / ts)


@pytest.mark.parametrize("delay", [1e-4, 1e-3, 2e-2])
def test_largest_cutoff_for_a_delay(delay):
    """P = P_n = 1/(s + 1), Q = 1/(s/w + 1): L = w/s, so the delay limit is w < pi/(2 T)."""
    w = dobkit.max_cutoff_for_delay(dobkit.tf([1.0], [1.0, 1.0]), delay, rtol=1e-9)
    assert abs(w * 2 * delay / np.pi - 1) <= 2e-9


def test_largest_cutoff_for_a_delay_against_eigenvalues():
    """A servo with a PD controller and n_i = 2: the boundary against the loop's stability.

    That stability is decided independently, by the sampled loop's characteristic roots at a
    fine sampling time (the delay a whole number of samples).
    """
    m, delay = 0.5, 2e-3
    p = dobkit.tf([1.0], [m, 0.0, 0.0])
    c = dobkit.pid(m * 25.0, 0.0, 2 * 0.7 * m * 5.0, tau_f=1e-2)
    w = dobkit.max_cutoff_for_delay(p, delay, controller=c, integrators=2, rtol=1e-6)
    assert w is not None and 5.0 < w < 1e4
    ts = delay / 20

    def radius(cutoff):
        q = dobkit.design_q(p, cutoff=cutoff, integrators=2)
        qd, cd = dobkit.c2d(q, ts, "tustin"), dobkit.c2d(c, ts, "tustin")
        true = dobkit.c2d(p, ts) * dobkit.tf([1.0], [1.0] + [0.0] * 20, ts)
        cp = dobkit.dob_loop(true, qd, cd)["char_poly"]
        return np.max(np.abs(dobkit.TransferFunction([1.0], cp, ts, var="delta").poles()))

    assert radius(0.95 * w) < 1 < radius(1.05 * w)


def test_bad_input():
    with pytest.raises(InvalidValueError):
        dobkit.margins(dobkit.tf([0.0], [1.0]))
    with pytest.raises(ImproperError):
        dobkit.margins(dobkit.tf([1.0, 0.0, 0.0], [1.0, 1.0]))
    p = dobkit.tf([1.0], [1.0, 1.0])
    bad = [
        {"delay": -1.0},
        {"delay": float("nan")},
        {"delay": 1e-3, "cutoffs": (1e3, 1.0)},
        {"delay": 1e-3, "rtol": 0.0},
        {"delay": 1e-3, "prototype": "chebyshev"},
    ]
    for kwargs in bad:
        with pytest.raises(InvalidValueError):
            dobkit.max_cutoff_for_delay(p, **kwargs)


# --- margins only at true crossovers (trust round 3) -----------------------------------------


def random_dob_loop(rng, sampled):
    """A random DOB servo loop gain: a mass with viscous damping (and, half the time, a
    resonance), a detuned nominal mass, a binomial Q with 1-3 integrators, a PD outer loop;
    sampled with a 0-2 sample computation delay when ``sampled``.
    """
    s = dobkit.tf("s")
    J = 10.0 ** rng.uniform(-4, 0)
    P = 1 / (J * s**2 + J * 10.0 ** rng.uniform(-1, 2) * rng.integers(0, 2) * s)
    if rng.random() < 0.5:
        wr, zr = 10.0 ** rng.uniform(2, 4), rng.uniform(0.02, 0.3)
        wz = wr * rng.uniform(0.4, 0.9)
        P = P * (s**2 / wz**2 + 2 * zr * s / wz + 1) / (s**2 / wr**2 + 2 * zr * s / wr + 1)
    Jn = J * 10.0 ** rng.uniform(-0.3, 0.3)
    Pn = dobkit.tf([1.0], [Jn, 0.0, 0.0])
    cutoff = 10.0 ** rng.uniform(1, 4)
    n_i = int(rng.integers(1, 4))
    wc = 10.0 ** rng.uniform(0, 2.5)
    C = dobkit.pid(kp=Jn * wc**2, kd=1.4 * Jn * wc, tau_f=1 / (20 * wc))
    if not sampled:
        return dobkit.dob_loop(P, dobkit.design_q(Pn, cutoff=cutoff, integrators=n_i), C)["L"]
    ts = 10.0 ** rng.uniform(-4, -2.5)
    k = int(rng.integers(0, 3))
    q = dobkit.design_q(dobkit.c2d(Pn, ts), cutoff=min(cutoff, 0.5 / ts), integrators=n_i, delay=k)
    Cd = dobkit.c2d(C, ts, "tustin")
    return dobkit.dob_loop(dobkit.c2d(P, ts), q, Cd, delay=k)["L"]


def assert_margins_match_truth(L, truth):
    m = dobkit.margins(L)
    for kind in ("gain", "phase", "delay"):
        got, want = getattr(m, kind), truth[kind]
        if math.isinf(want):
            assert got == want, (kind, m, truth)
            continue
        assert got == pytest.approx(want, rel=1e-7, abs=1e-9 if kind == "phase" else 0), (
            kind,
            m,
            truth,
        )
        w_got, w_want = getattr(m, kind + "_omega"), truth[kind + "_omega"]
        assert w_got == pytest.approx(w_want, rel=1e-6, abs=1e-12), (kind, m, truth)


@pytest.mark.parametrize("sampled", [False, True], ids=["continuous", "sampled"])
def test_margins_against_a_refined_dense_grid(sampled):
    """300 random DOB loops each (continuous; sampled with delay): every margin at a true
    crossover, none missed, against mpmath bisection of a dense grid's sign changes.
    """
    rng = np.random.default_rng(2812 + sampled)
    for _ in range(300):
        L = random_dob_loop(rng, sampled)
        num, den, delta = coefficients(L)
        assert_margins_match_truth(L, mp_margins(num, den, L.dt, delta))


@pytest.mark.parametrize(
    "num, den, dt, want",
    [
        # a complex root pair of the crossing polynomial at 178.7 rad/s (|L| = 14.12 there)
        # was reported as the crossover: PM -144.56 deg, delay margin 0
        (
            [3.01148e6, 1.63371e10, 1.11215e12, 5.32056e14, 2.92226e16, 1.56553e17],
            [1, 13167.1, 4.23438e7, 4.98958e9, 2.40569e12, 0, 0],
            None,
            {"phase": 90.147, "phase_omega": 3.0115e6, "delay": 5.22e-7},
        ),
        # PM 42.12 deg at 91.28 rad/s where |L| = 0.509
        (
            [-2.45623e6, -2.25936e10, -2.20234e12, -2.91352e13],
            [1, 8729.58, 79909.4, 7.31713e7, -6.14059e7, 0, 0, 0],
            None,
            {"phase": 81.83, "phase_omega": 32.53, "delay": 0.0439},
        ),
        # GM 41.16 at 38.90 rad/s where L = -0.02427 - 0.00099j: the phase never reaches -180
        (
            [72.46666547, 404.3580339, 132579.0738, 207102.7816],
            [1, 25.18646314, 2147.898733, 28096.46128, 0, 0],
            None,
            {"gain": math.inf},
        ),
        # sampled: |L| crosses 1 at 1158.17 rad/s (PM -173.6 deg), reported as no crossover
        (
            [5.57699e8, 2.14741e12, 2.18637e15, 2.30733e17, 8.67215e18, 1.29579e20, 1.27096e20],
            [
                1,
                4115.03,
                5.99569e6,
                4.13241e9,
                1.68952e12,
                4.80566e14,
                4.16678e16,
                1.36126e18,
                0,
                0,
            ],
            0.0010619200534540084,
            {"phase": -173.6, "phase_omega": 1158.17, "delay": 0.0},
        ),
        # sampled: L(-1) = -0.0024671, GM = 405.33 at pi/Ts, reported as inf
        (
            [
                11.38881818171797,
                52127.31686123572,
                19849830.040820625,
                320023678.8349144,
                43232856.81639382,
            ],
            [1, 4167.002204715051, 33749.17791223044, 13709595.200501937, 0, 0],
            0.00048058493109481734,
            {"gain": 405.33, "gain_omega": math.pi / 0.00048058493109481734},
        ),
    ],
    ids=[
        "complex-pair-pm",
        "complex-pair-pm-2",
        "no-phase-crossing",
        "sampled-missed-pm",
        "sampled-nyquist-gm",
    ],
)
def test_audit_cases(num, den, dt, want):
    """The audit's loops: against mpmath's refined grid, and the figures the audit quotes."""
    L = dobkit.tf(num, den) if dt is None else dobkit.TransferFunction(num, den, dt, var="delta")
    n, d, delta = coefficients(L)
    truth = mp_margins(n, d, L.dt, delta)
    assert_margins_match_truth(L, truth)
    m = dobkit.margins(L)
    for key, value in want.items():
        got = getattr(m, key)
        if math.isinf(value):
            assert got == value
        else:
            assert got == pytest.approx(value, rel=2e-3, abs=2e-3), (key, m)


def test_one_modulus_margin_for_one_loop():
    """``margins(dob_loop(P, Q)["L"])`` (not cancelled: ``s / (0.1 s^2)``) and
    ``Loop(P, dob=Q).margins()``: both 1, the closed form of ``1/(1 + L) = 1 - Q = s/(s + 10)``
    (sup 1 as w -> inf).
    """
    s = dobkit.tf("s")
    P = 1 / s
    Q = dobkit.design_q(P, cutoff=10.0)
    for m in (dobkit.margins(dobkit.dob_loop(P, Q)["L"]), dobkit.Loop(P, dob=Q).margins()):
        assert m.modulus == pytest.approx(1.0, rel=1e-12)
