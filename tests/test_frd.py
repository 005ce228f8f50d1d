"""The DOB loop with measured frequency-response data (section 2.4): sensitivities on data,
Nyquist stability with a measured plant against characteristic roots, the multiplicative
uncertainty and a fitted weight that bounds it. The data are models sampled on non-uniform,
noisy grids, as real measurements are.
"""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

import dobkit
from dobkit import DimensionError, InvalidValueError

RNG = np.random.default_rng(3)


def measured_grid(lo: float, hi: float, n: int) -> np.ndarray:
    """Sorted random log-spaced frequencies (a swept-sine grid is not log-uniform)."""
    return np.sort(10 ** RNG.uniform(lo, hi, n))


def noisy(h: np.ndarray, rel: float = 0.01, deg: float = 0.5) -> np.ndarray:
    mag = 1 + rel * RNG.standard_normal(h.shape)
    ph = np.deg2rad(deg) * RNG.standard_normal(h.shape)
    return h * mag * np.exp(1j * ph)


def two_mass(m1: float, m2: float, k: float, c: float) -> ct.TransferFunction:
    """Motor-side position over force of a two-mass stage."""
    s = ct.tf("s")
    return (m2 * s**2 + c * s + k) / (s**2 * (m1 * m2 * s**2 + (m1 + m2) * (c * s + k)))


def test_sensitivities_on_data_match_the_model_loop():
    s = dobkit.tf("s")
    P = two_mass(0.8, 0.3, 4e4, 2.0)
    Pn = 1 / (1.1 * s**2)
    C = (400 + 40 * s) / (0.002 * s + 1)
    q = dobkit.design_q(Pn, cutoff=60.0, integrators=2)
    w = measured_grid(-1, 3.5, 700)
    loop = dobkit.frd_loop((w, P(1j * w)), q, C)
    # the same loop from the exact model's transfer functions, evaluated at w
    model = dobkit.dob_loop(dobkit.as_tf(P), q, C)
    for name in ("S", "T"):
        want = model[name].frequency_response(w)
        assert np.allclose(loop.__getattribute__(name)[0], want, rtol=1e-9, atol=1e-12)
    # and L against python-control's own algebra
    K = ct.tf(*[np.asarray(v) for v in (q.QPn_inv(Pn).num, q.QPn_inv(Pn).den)])
    Qc = ct.tf(q.num, q.den)
    Cc = ct.tf(C.num, C.den)
    L = P * (K + Cc) / (1 - Qc)
    assert np.allclose(loop.L[0], L(1j * w), rtol=1e-8)
    peaks = loop.peaks()
    i = int(np.argmax(np.abs(loop.S[0])))
    assert peaks["S"] == (pytest.approx(abs(loop.S[0, i])), pytest.approx(w[i]))


@pytest.mark.parametrize("cutoff", [5.0, 30.0, 80.0, 200.0, 600.0, 2000.0])
def test_nyquist_on_noisy_data_against_characteristic_roots(cutoff):
    # the two-mass stage under a rigid-body DOB: stable or not depending on the cutoff
    s = dobkit.tf("s")
    P = two_mass(0.8, 0.3, 4e4, 2.0)
    Pn = 1 / (1.1 * s**2)
    C = (400 + 40 * s) / (0.002 * s + 1)
    q = dobkit.design_q(Pn, cutoff=cutoff, integrators=2)
    roots = np.roots(dobkit.dob_loop(dobkit.as_tf(P), q, C)["char_poly"])
    margin = -np.max(roots.real)
    w = measured_grid(-3, 5, 6000)
    data = [(w, noisy(P(1j * w))) for _ in range(3)]
    verdicts = dobkit.nyquist_stability(data, q, C, integrators=2)
    assert len(verdicts) == 3
    for v in verdicts:
        assert v.stable == (margin > 0), (cutoff, v, margin)
        assert v.integrators == 2 + 2  # the plant's two and 1 - Q's n_i = 2


def test_nyquist_counts_an_unstable_plant():
    # P = 1/(s - 1) stabilised by the DOB and C = 3: one RHP pole, one counter-clockwise turn
    s = dobkit.tf("s")
    P = 1 / (s - 1)
    q = dobkit.design_q(1 / (s + 1), cutoff=20.0, integrators=1)
    margin = -np.max(np.roots(dobkit.dob_loop(P, q, 3.0)["char_poly"]).real)
    w = measured_grid(-4, 4, 4000)
    h = P.frequency_response(w)
    (v,) = dobkit.nyquist_stability((w, h), q, 3.0, unstable_poles=1, integrators=0)
    assert v.stable == (margin > 0)
    (wrong,) = dobkit.nyquist_stability((w, h), q, 3.0, unstable_poles=0, integrators=0)
    assert wrong.stable != v.stable


def test_coarse_or_short_data_cannot_decide():
    s = dobkit.tf("s")
    q = dobkit.design_q(1 / s, cutoff=10.0)
    w = np.logspace(-2, 0.5, 30)  # ends before the crossover
    with pytest.raises(InvalidValueError, match="extend past the loop's crossover"):
        dobkit.nyquist_stability((w, 1 / (1j * w)), q, 50.0)
    w = np.array([1e-3, 1e-2, 10.0, 1e5])  # jumps across the crossover
    with pytest.raises(InvalidValueError, match="too coarse"):
        dobkit.nyquist_stability((w, (1 / (1j * w)) * np.exp(-1j * w * 0.05)), q, 50.0)


def test_uncertainty_and_the_robust_check_on_data():
    s = dobkit.tf("s")
    Pn = 1 / (1.1 * s**2)
    C = (40 + 12 * s) / (0.002 * s + 1)
    w = measured_grid(-1, 3.5, 4000)
    sets = [two_mass(0.8, m2, 4e4 * kf, 2.0) for m2, kf in ((0.3, 1.0), (0.25, 0.8), (0.35, 1.2))]
    data = [(w, noisy(P(1j * w))) for P in sets]
    delta = dobkit.multiplicative_uncertainty(data, Pn)
    want = np.abs(np.array([h for _, h in data]) / Pn.frequency_response(w) - 1)
    assert np.allclose(delta, want, rtol=1e-12)
    passed = []
    for cutoff in (5.0, 400.0):
        D = dobkit.design_def(Pn, cutoff=cutoff, integrators=2, controller=C)
        nyq, small_gain = D.robust_stability(plants=data)
        T = np.abs(D.closed_loop()["T"].frequency_response(w))
        assert small_gain.value == pytest.approx(np.max(delta * T), rel=1e-9)
        assert small_gain.passed == (np.max(delta * T) < 1)
        passed.append(small_gain.passed)
        # small gain is sufficient: where it passes, Nyquist must agree
        if small_gain.passed:
            assert nyq.passed
    assert passed == [True, False]


def test_fitted_weight_bounds_every_measurement_and_is_minimum_phase():
    s = dobkit.tf("s")
    Pn = 1 / (1.1 * s**2)
    w = measured_grid(-1, 3, 500)
    data = [
        (w, noisy(two_mass(0.8, m2, 4e4, 5.0)(1j * w), rel=0.03, deg=2)) for m2 in (0.2, 0.3, 0.4)
    ]
    bound = dobkit.multiplicative_uncertainty(data, Pn).max(axis=0)
    for order in (1, 2, 3):
        W = dobkit.fit_weight(data, Pn, order=order)
        mag = np.abs(W.frequency_response(w))
        assert np.all(mag >= bound)
        assert W.is_stable() and np.all(np.real(W.zeros()) < 0)
        # a real fit, not a constant: it follows the data within a decade on average
        assert np.median(mag / bound) < 10
    # a constant bound is what order 0 gives
    W0 = dobkit.fit_weight((w, bound), order=0)
    assert np.allclose(np.abs(W0.frequency_response(w)), bound.max())


def test_python_control_frequency_response_data_is_accepted():
    s = dobkit.tf("s")
    q = dobkit.design_q(1 / s, cutoff=10.0)
    w = np.logspace(-3, 4, 500)
    frd = ct.frd(ct.tf([1.0], [1.3, 0.0]), w)
    a = dobkit.frd_loop(frd, q, 2.0)
    b = dobkit.frd_loop((w, 1 / (1.3j * w)), q, 2.0)
    assert np.allclose(a.S, b.S, rtol=1e-12)
    (v,) = dobkit.nyquist_stability(frd, q, 2.0)
    assert v.stable


@pytest.mark.parametrize(
    "omega, H, err, match",
    [
        ([1.0], [1.0], InvalidValueError, "at least 2"),
        ([1.0, 1.0, 2.0], [1, 1, 1], InvalidValueError, "strictly increasing"),
        ([2.0, 1.0], [1, 1], InvalidValueError, "strictly increasing"),
        ([1.0, 2.0], [1.0, np.nan], InvalidValueError, "omega\\[1\\] = 2"),
        ([0.0, 2.0], [1.0, 1.0], InvalidValueError, "omega\\[0\\] = 0"),
        ([1.0, 2.0], [1.0, 2.0, 3.0], DimensionError, "3 values"),
        ([1.0, 2.0], "ab", TypeError, "complex"),
    ],
)
def test_bad_frequency_data_is_named(omega, H, err, match):
    with pytest.raises(err, match=match):
        dobkit.FrequencyData(omega, H)


def test_analysis_pass_against_the_arrays_and_numpy():
    s = dobkit.tf("s")
    Pn = 1 / (1.1 * s**2)
    C = (400 + 40 * s) / (0.002 * s + 1)
    q = dobkit.design_q(Pn, cutoff=60.0, integrators=2)
    w = measured_grid(-1, 3.5, 3000)
    data = [(w, noisy(two_mass(0.8, m2, 4e4, 2.0)(1j * w))) for m2 in (0.2, 0.3, 0.4, 0.5)]
    a = dobkit.frd_analysis(data, q, C)
    loop = dobkit.frd_loop(data, q, C)
    for peak, arr in ((a.S_peak, loop.S), (a.T_peak, loop.T)):
        mag = np.abs(arr)
        assert np.allclose(peak[:, 0], mag.max(axis=1), rtol=1e-12)
        assert np.array_equal(peak[:, 1], w[np.argmax(mag, axis=1)])
    # the robust check with numpy: |P/P_n - 1| |T_n|, T_n of the nominal loop
    H = np.array([h for _, h in data])
    delta = np.abs(H / Pn.frequency_response(w) - 1)
    tn = np.abs(dobkit.DefDesign(Pn, q, C).closed_loop()["T"].frequency_response(w))
    assert np.allclose(a.robust[:, 0], (delta * tn).max(axis=1), rtol=1e-9)
    assert np.allclose(a.envelope, delta.max(axis=0), rtol=1e-12)
    assert a.passed == bool(np.all((delta * tn).max(axis=1) < 1))


def test_data_margins_of_a_measured_loop_against_the_exact_and_python_control():
    s = dobkit.tf("s")
    Pn = 1 / (1.1 * s**2)
    C = (400 + 40 * s) / (0.002 * s + 1)
    q = dobkit.design_q(Pn, cutoff=60.0, integrators=2)
    P = 1 / (1.3 * s**2)
    w = np.sort(np.concatenate([measured_grid(-1, 4, 20000), [1e-1, 1e4]]))
    (got,) = dobkit.frd_margins((w, P.frequency_response(w)), q, C)
    exact = dobkit.Loop(P, nominal=Pn, dob=q, controller=C).margins()
    assert got.phase == pytest.approx(exact.phase, abs=0.05)
    assert got.phase_omega == pytest.approx(exact.phase_omega, rel=1e-3)
    assert got.delay == pytest.approx(exact.delay, rel=2e-3)
    assert got.modulus == pytest.approx(exact.modulus, rel=1e-3)
    # python-control's margins of the same loop gain, from its own algebra
    L = dobkit.dob_loop(P, q, C)["L"].minreal()
    gm, pm = ct.stability_margins(ct.tf(L.num, L.den))[:2]
    assert got.phase == pytest.approx(pm, abs=0.05)
    if np.isfinite(gm):
        assert got.gain == pytest.approx(gm, rel=1e-3)


def test_an_exact_delay_on_data_matches_the_delay_margin():
    # P = P_n = 1/s, Q = 1/(tau s + 1): delay margin pi tau / 2; Nyquist with the delay on the
    # data flips exactly there
    s = dobkit.tf("s")
    tau = 0.01
    q = dobkit.design_q(1 / s, cutoff=1 / tau)
    w = np.logspace(-3, 5, 40000)
    data = (w, 1 / (1j * w))
    T = np.pi * tau / 2
    # (the loop keeps the plant's pole at s = 0: u_a -> y is P_n = 1/s; the count is of the
    # right-half-plane poles)
    (below,) = dobkit.nyquist_stability(data, q, delay=0.98 * T)
    assert below.closed_loop_unstable == 0 and below.pole_at_zero
    with pytest.raises(InvalidValueError, match="extend past"):
        # |L| = 1/(tau w) only falls below 0.5 above 2/tau: the data go far enough; the count
        # above the margin is refused only if the data end too early
        dobkit.nyquist_stability((w[w < 150], 1 / (1j * w[w < 150])), q, delay=1.02 * T)
    (above,) = dobkit.nyquist_stability(data, q, delay=1.02 * T)
    assert above.closed_loop_unstable == 2
    (m,) = dobkit.frd_margins(data, q)
    assert m.delay == pytest.approx(T, rel=1e-4)


def test_the_design_object_takes_measured_data():
    s = dobkit.tf("s")
    Pn = 1 / (1.1 * s**2)
    C = (40 + 12 * s) / (0.002 * s + 1)
    P = two_mass(0.8, 0.3, 4e4, 2.0)
    w = measured_grid(-2, 4.5, 8000)
    data = (w, P(1j * w))
    for cutoff in (20.0, 3000.0):
        D = dobkit.design_def(Pn, cutoff=cutoff, integrators=2, controller=C)
        roots = np.roots(dobkit.dob_loop(dobkit.as_tf(P), D.Q, C)["char_poly"])
        assert D.is_internally_stable(data) == bool(np.max(roots.real) < 0)
        cl = D.closed_loop(data)
        assert np.allclose(cl["S"][0] + cl["T"][0], 1.0, atol=1e-9)


def test_data_starting_above_the_asymptote_are_refused_not_miscounted():
    s = dobkit.tf("s")
    Pn = 1 / (s + 1) ** 2
    q = dobkit.design_q(Pn, cutoff=10.0, integrators=2)
    P = 2 / (s + 1) ** 2
    C = dobkit.tf([1.0], [1.0])
    high = np.logspace(1.5, 4, 3000)
    with pytest.raises(InvalidValueError, match="must start where"):
        dobkit.nyquist_stability((high, P.frequency_response(high)), q, C)
    low = np.logspace(-3, 4, 6000)
    (v,) = dobkit.nyquist_stability((low, P.frequency_response(low)), q, C)
    roots = np.roots(dobkit.dob_loop(P, q, C)["char_poly"])
    assert v.stable == bool(np.max(roots.real) < 0)


def test_the_design_object_counts_the_nominal_unstable_poles():
    s = dobkit.tf("s")
    D = dobkit.design_def(1 / (s - 1), cutoff=20.0, controller=dobkit.tf([2.0], [1.0]))
    P = 1.2 / (s - 1)
    w = np.logspace(-4, 4, 3000)
    assert D.is_internally_stable(P) == D.is_internally_stable((w, P.frequency_response(w)))


def test_coefficient_pairs_are_systems_not_data():
    s = dobkit.tf("s")
    D = dobkit.design_def(1 / (s + 1), cutoff=10.0, controller=2.0)
    cl = D.closed_loop(([1.0], [1.0, 1.0]))
    assert "H_ry" in cl
    (check,) = D.robust_stability(plants=[([1.0], [1.0, 2.0])])
    assert check.passed


@pytest.mark.parametrize(
    "call",
    [
        lambda d, q: dobkit.nyquist_stability(d, q, unstable_poles=-1),
        lambda d, q: dobkit.nyquist_stability(d, q, integrators=-1),
        lambda d, q: dobkit.fit_weight(d, dobkit.tf([1.0], [1.0, 0.0]), order=-1),
    ],
)
def test_negative_counts_are_invalid_values(call):
    s = dobkit.tf("s")
    q = dobkit.design_q(1 / s, cutoff=10.0)
    w = np.logspace(-2, 3, 100)
    with pytest.raises(InvalidValueError, match=">= 0"):
        call((w, 1 / (1j * w)), q)


def test_a_nominal_pole_at_a_data_frequency_is_named():
    w = np.array([0.5, 1.0, 2.0])
    with pytest.raises(InvalidValueError, match="omega = 1"):
        dobkit.multiplicative_uncertainty(
            (w, np.ones(3, complex)), dobkit.tf([1.0], [1.0, 0.0, 1.0])
        )


@pytest.mark.parametrize(
    "case",
    ["sign flip, no integrators", "PI above the plant poles", "DOB on an unstable plant"],
)
def test_data_starting_half_a_turn_past_the_asymptote_are_refused(case):
    # the reviewer's cases: each start is within 30 degrees of arg L's asymptote mod pi, but a
    # half turn away from its true direction; they must raise, never miscount
    s = dobkit.tf("s")
    if case == "sign flip, no integrators":
        P, q, C, kw = -2 / (s + 1), None, dobkit.tf([1.0], [1.0]), {"integrators": 0}
        w = np.logspace(1, 3, 500)
    elif case == "PI above the plant poles":
        P, q, C, kw = 40 / (s + 1) ** 4, None, (s + 0.1) / s, {"integrators": 0}
        w = np.logspace(np.log10(1.787), 3, 800)
    else:
        Pn = 1 / (s - 1)
        P, q, C = 1.2 / (s - 1), dobkit.design_q(Pn, cutoff=10.0), 2.0
        kw = {"unstable_poles": 1, "integrators": 0}
        w = np.logspace(np.log10(3.586), 4, 2000)
    with pytest.raises(InvalidValueError, match="asymptote"):
        dobkit.nyquist_stability((w, P.frequency_response(w)), q, C, **kw)
    # from low enough, the count is the roots'
    w = np.logspace(-4, 4, 8000)
    (v,) = dobkit.nyquist_stability((w, P.frequency_response(w)), q, C, **kw)
    roots = np.roots(
        dobkit.dob_loop(P, q, C)["char_poly"]
        if q
        else np.polyadd(np.polymul(P.den, C.den), np.polymul(P.num, C.num))
    )
    assert v.closed_loop_unstable == int(np.sum(roots.real > 0))


def test_a_pole_at_zero_hidden_by_a_cancellation_is_reported():
    # DOB on an integrating nominal, no controller: P (Q P_n^-1) cancels the plant's pole at 0,
    # so the closed loop keeps one there; the design object and Nyquist must both say so
    Pn = dobkit.tf([1.0], [1.0, 1.0, 0.0])
    q = dobkit.design_q(Pn, cutoff=10.0, integrators=2)
    P = dobkit.tf([1.1], [1.0, 1.0, 0.0])
    w = np.logspace(-4, 4, 6000)
    (v,) = dobkit.nyquist_stability((w, P.frequency_response(w)), q, None, integrators=1)
    assert v.pole_at_zero and not v.stable
    D = dobkit.DefDesign(Pn, q)
    assert not D.is_internally_stable(P)
    assert not D.is_internally_stable((w, P.frequency_response(w)))
