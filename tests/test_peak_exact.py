"""peak_gain is the supremum on the inputs users produce: discretised Q and 1 - Q filters (ZOH and
Tustin, whose numerators carry (z + 1)^k factors and whose poles cluster near z = 1), and
numerators with rounding-level leading coefficients (what control.ss2tf returns).

The reference is independent of dobkit's method: |G| evaluated in mpmath (40 digits) from the
exact binary coefficients, directly at z = e^(j theta) or s = j w, on a log grid, every local
maximum refined by golden-section search, plus the values at DC and at infinity / z = -1.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from mp_reference import coefficients, mp_gain, mp_sup
from qfilters import designed_images

import dobkit

IMAGES = designed_images()


@pytest.mark.parametrize("chunk", range(6))
def test_discretised_q_and_one_minus_q_peaks_match_mpmath(chunk):
    # got must be at least every value the reference evaluated, and itself a value of |G|
    # (so neither low nor high); where the reference's grid is too coarse for a narrow peak
    # (a rounded z-polynomial with a pole near the circle), got may exceed it, but only by
    # being |G| at the frequency it names.
    bad = []
    for label, g in IMAGES[chunk::6]:
        num, den, delta = coefficients(g)
        want, _ = mp_sup(num, den, g.dt, delta=delta)
        if want == math.inf:  # the rounded coefficients put a pole exactly on z = 1 or -1
            with pytest.raises(dobkit.UnstableError):
                dobkit.peak_gain(g)
            continue
        try:
            got, omega = dobkit.peak_gain(g)
        except dobkit.DobkitError as exc:
            bad.append((label, "raised", str(exc)))
            continue
        assert 0.0 <= omega <= math.pi / g.dt * (1 + 1e-15)
        at = mp_gain(num, den, omega, g.dt, delta=delta)
        if not (got >= want * (1 - 1e-9) and abs(got - at) <= 1e-9 * at):
            bad.append((label, got, want, at))
    assert not bad, bad[:5]


def test_there_are_enough_images():
    assert len(IMAGES) >= 500
    kinds = {label.split(" ")[0] for label, _ in IMAGES}
    assert kinds == {"Q", "1-Q"}


@pytest.mark.parametrize("lead", [1e-18, 1e-16, 1e-14, 1e-12, 1e-10, 1e-8])
@pytest.mark.parametrize(
    "den", [[1.0, 2.0, 2.0, 1.0], [1.0, 0.4, 1.2, 0.3], [1e-6, 3e-4, 3e-2, 1.0]]
)
def test_rounding_level_leading_coefficients(lead, den):
    # the numerator's first coefficient is what ss2tf leaves where an exact zero belongs
    num = [lead, 0.0, 2.0, 1.0]
    want, _ = mp_sup(num, den)
    got, _ = dobkit.peak_gain((num, den))
    assert abs(got - want) <= 1e-11 * want, (got, want)


def test_issue_cases():
    # (1e-16 s^3 + 2 s + 1)/(s^3 + 2 s^2 + 2 s + 1): true peak 1.6823...
    got, _ = dobkit.peak_gain(([1e-16, 0.0, 2.0, 1.0], [1.0, 2.0, 2.0, 1.0]))
    want, _ = mp_sup([1e-16, 0.0, 2.0, 1.0], [1.0, 2.0, 2.0, 1.0])
    assert want > 1.68
    assert abs(got - want) <= 1e-12 * want
    # the eq. (29) Q of a control.ss2tf round trip: numerator [1.3e-15, 2, 1]
    s = dobkit.tf("s")
    q = dobkit.design_q(1 / (2 * s**2), cutoff=1.0, integrators=2, relative_degree=2)
    num = [1.3e-15, *q.num[-2:]]
    got, _ = dobkit.peak_gain((num, q.den))
    want, _ = mp_sup(num, q.den)
    assert abs(got - want) <= 1e-12 * want
    # Tustin 1 - Q with n_i = 2, rho_q = 4 at Ts = 1 / cutoff
    q = dobkit.design_q(1 / (2 * s**2), cutoff=1e3, integrators=2, relative_degree=4)
    g = 1 - dobkit.c2d(dobkit.tf(q), 1e-3, "tustin")
    got, _ = dobkit.peak_gain(g)
    num, den, delta = coefficients(g)
    want, _ = mp_sup(num, den, g.dt, delta=delta)
    assert abs(got - want) <= 1e-10 * want


@pytest.mark.parametrize("zeta", [1e-7, 1e-8, 1e-9, 1e-10])
def test_stable_resonances_are_not_called_unstable(zeta):
    # 1/(s^2 + 2 zeta s + 1): peak 1/(2 zeta sqrt(1 - zeta^2)); |D| = 2 zeta at the peak is
    # known to eps, so the computed peak is accurate to about eps / zeta
    g = dobkit.tf([1.0], [1.0, 2 * zeta, 1.0])
    assert g.is_stable()
    got, omega = dobkit.peak_gain(g)
    want = 1 / (2 * zeta * math.sqrt(1 - zeta**2))
    assert abs(got - want) <= 16 * np.finfo(float).eps / zeta * want
    assert abs(omega - 1.0) <= 1e-6
    assert dobkit.hinf_norm(g)[0] == got
    # discrete: a pole pair at radius 1 - 1e-8 .. 1 - 1e-10
    r = 1 - zeta
    gz = dobkit.tf([1.0 - r], [1.0, -2 * r * math.cos(0.3), r * r], dt=1.0)
    assert gz.is_stable()
    got, _ = dobkit.peak_gain(gz)
    want, _ = mp_sup(gz.num, gz.den, 1.0, points=4000)
    assert abs(got - want) <= 1e-6 * want


def test_a_pole_on_the_axis_is_unstable():
    with pytest.raises(dobkit.UnstableError):
        dobkit.peak_gain(([1.0], [1.0, 0.0, 4.0]))
    with pytest.raises(dobkit.UnstableError):
        dobkit.peak_gain(dobkit.tf([1.0], [1.0, 1.0], dt=0.1))  # z = -1


def test_frequency_response_at_the_edges_of_the_float_range():
    g = dobkit.tf([1.0], [2.0, 0.0, 0.0])  # 1/(2 s^2): -1/(2 w^2)
    v = g.frequency_response([1e-81, 1e-100, 0.0])
    np.testing.assert_allclose(v[:2].real, [-1 / (2 * 1e-81**2), -1 / (2 * 1e-100**2)], rtol=4e-16)
    assert v[2] == -np.inf and v[2].imag == 0.0
    assert np.all(v.imag == 0.0)
    S = g.to_ss()
    np.testing.assert_allclose(S.frequency_response([1e-100]), [-5e199], rtol=1e-14)
    h = dobkit.tf([1.0], [1e-300, 1.0])  # 1/(1e-300 s + 1) at 1e300 = 1/(1 + j)
    np.testing.assert_allclose(h.frequency_response([1e300]), [0.5 - 0.5j], rtol=1e-15)
