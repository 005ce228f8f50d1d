"""peak_gain / hinf_norm against closed forms and mpmath (50 digits) over the whole scale range."""

from __future__ import annotations

import mpmath as mp
import numpy as np
import pytest
from mp_reference import mp_peak
from qfilters import binomial_den, butterworth_den, eq18, one_minus

import dobkit

TAUS = [1e-5, 1e-3, 1e-1, 1.0, 1e2]


def cases():
    for tau in TAUS:
        for order in range(1, 11):
            for rel in sorted({1, max(1, order // 2), order}):
                for proto, den in (
                    ("binomial", binomial_den(tau, order)),
                    ("butterworth", butterworth_den(tau, order)),
                ):
                    if proto == "butterworth" and order > 8:
                        continue
                    yield tau, order, rel, proto, den


CASES = list(cases())


@pytest.mark.parametrize(
    ("tau", "order", "rel", "proto", "den_asc"),
    CASES[::3],
    ids=[f"{c[3]}-n{c[1]}-r{c[2]}-tau{c[0]:g}" for c in CASES[::3]],
)
def test_q_and_one_minus_q_peaks_match_mpmath(tau, order, rel, proto, den_asc):
    num, den = eq18(den_asc, rel)
    for n_, d_ in ((num, den), one_minus(num, den)):
        peak, omega = dobkit.peak_gain((n_, d_))
        want, w_want = mp_peak(n_, d_)
        assert abs(peak - float(want)) <= 1e-12 * float(want), (peak, want)
        if w_want == mp.inf:
            # approached at infinity: dobkit must report inf, or a finite omega with the same value
            assert omega == np.inf or abs(peak - float(want)) <= 1e-13
        elif float(want) > float(abs(mp.mpf(1))) + 1e-9 and float(w_want) > 0:
            # a genuine interior peak: the frequency is located too
            assert abs(omega - float(w_want)) <= 1e-5 * float(w_want)


@pytest.mark.parametrize("zeta", [1e-6, 1e-4, 1e-2, 0.3])
@pytest.mark.parametrize("wn", [1e-3, 1.0, 1e5])
def test_lightly_damped_mode_closed_form(zeta, wn):
    peak, omega = dobkit.peak_gain(([wn**2], [1.0, 2 * zeta * wn, wn**2]))
    want = 1.0 / (2 * zeta * np.sqrt(1 - zeta**2))
    assert abs(peak - want) <= 1e-12 * want
    assert abs(omega - wn * np.sqrt(1 - 2 * zeta**2)) <= 1e-7 * wn
    # a log grid of 1e6 points misses most of it (docs/numerics.md)
    grid = np.logspace(np.log10(wn) - 3, np.log10(wn) + 3, 10**6)
    resonance = dobkit.tf([wn**2], [1.0, 2 * zeta * wn, wn**2])
    grid_peak = np.abs(resonance.frequency_response(grid)).max()
    if zeta <= 1e-6:
        assert grid_peak < 0.5 * want


def test_first_order_closed_forms_across_scale():
    for tau in TAUS:
        assert dobkit.peak_gain(([1.0], [tau, 1.0])) == (1.0, 0.0)
        peak, omega = dobkit.peak_gain(([tau, 0.0], [tau, 1.0]))
        assert peak == pytest.approx(1.0, rel=1e-15) and omega == np.inf


def test_second_order_q_peak_closed_form():
    # eq. (18), n_q = 2, rho_q = 1, binomial: Q = (2 tau s + 1)/(tau s + 1)^2.
    # |Q|^2 = (1 + 4u)/(1 + u)^2 with u = (tau w)^2: maximum at u = 1/2, value 4/3.
    for tau in TAUS:
        peak, omega = dobkit.peak_gain(([2 * tau, 1.0], [tau**2, 2 * tau, 1.0]))
        assert abs(peak - np.sqrt(4.0 / 3.0)) <= 1e-14
        assert abs(omega * tau - np.sqrt(0.5)) <= 1e-8


def test_discrete_peak_matches_dense_evaluation_and_closed_form():
    dt = 1e-3
    # resonant discrete system: poles at r e^{+-j phi}
    r, phi = 0.999, 0.3
    den = [1.0, -2 * r * np.cos(phi), r**2]
    peak, omega = dobkit.peak_gain(dobkit.tf([1.0], den, dt=dt))
    theta = np.linspace(0, np.pi, 2_000_001)
    dense = np.abs(1.0 / np.polyval(den, np.exp(1j * theta)))
    assert peak >= dense.max() * (1 - 1e-12)
    assert peak <= dense.max() * (1 + 1e-6)
    assert abs(omega * dt - theta[dense.argmax()]) <= 1e-5


def test_errors():
    with pytest.raises(dobkit.UnstableError, match="imaginary axis"):
        dobkit.peak_gain(([1.0], [1.0, 0.0]))
    with pytest.raises(dobkit.UnstableError, match="imaginary axis"):
        dobkit.peak_gain(([1.0], [1.0, 0.0, 4.0]))
    with pytest.raises(dobkit.UnstableError, match="unit circle"):
        dobkit.peak_gain(dobkit.tf([1.0], [1.0, -1.0], dt=0.1))
    with pytest.raises(dobkit.ImproperError):
        dobkit.peak_gain(([1.0, 0.0, 0.0], [1.0, 1.0]))
    with pytest.raises(dobkit.UnstableError, match="pole at"):
        dobkit.hinf_norm(([1.0], [1.0, -1.0]))
    assert dobkit.peak_gain(([1.0], [1.0, -1.0]))[0] == pytest.approx(1.0)
    with pytest.raises(TypeError):
        dobkit.peak_gain("not a system")


def test_eq29_peaks_closed_form():
    # Q of eq. (29): |Q|^2 = (1 + 4x)/(1 + x^3), x = (tau w)^2 (Butterworth denominator), and
    # |1 - Q|^2 is the same function of 1/x. Stationary: 8 x^3 + 3 x^2 - 4 = 0 (derived here).
    import sympy as sp

    x = sp.Symbol("x", positive=True)
    f = (1 + 4 * x) / (1 + x**3)
    assert sp.expand(sp.numer(sp.together(sp.diff(f, x))) + (8 * x**3 + 3 * x**2 - 4)) == 0
    (xs,) = [r for r in sp.Poly(8 * x**3 + 3 * x**2 - 4, x).nroots(n=40) if r.is_real and r > 0]
    want = float(sp.sqrt(f.subs(x, xs)).evalf(40))
    for tau in [1e-5, 1e-2, 1.0, 1e2]:
        t = dobkit.tf("s") * tau
        Q = (2 * t + 1) / (t**3 + 2 * t**2 + 2 * t + 1)
        pq, wq = dobkit.peak_gain(Q)
        ps, ws = dobkit.peak_gain(1 - Q)
        assert abs(pq - want) <= 1e-14 * want and abs(ps - want) <= 1e-14 * want
        assert abs(wq * tau - float(sp.sqrt(xs))) <= 1e-9
        assert abs(ws * tau - float(1 / sp.sqrt(xs))) <= 1e-9
