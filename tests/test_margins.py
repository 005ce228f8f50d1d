"""Stability margins of the DOB loop (section 2.4), exact: closed forms and python-control."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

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
