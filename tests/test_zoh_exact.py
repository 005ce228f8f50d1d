"""The ZOH image of ``c2d`` against mpmath's exact ZOH: every coefficient and every sampling
zero to 1e-10 relative, relative degrees 1-8, ``Ts |p|`` from 1e-7 to 1 (issue: trust round 3).
"""

from __future__ import annotations

import math

import mpmath as mp
import numpy as np
import pytest
from mp_reference import mp_zoh_w

import dobkit


def monic_delta_reference(num, den, ts):
    """The exact ZOH (mpmath) in delta, descending, monic denominator: ``(num, den, zeros_w)``."""
    order = len(den) - 1
    # the digits the cancellation in Phi - I and in the determinant lemma costs: the
    # observer form's entries are of the poles' size, or 1 for integrators
    poles = np.roots(den) if order else np.array([0.0])
    rho = min(1.0, ts * max(1.0, float(np.max(np.abs(poles)))))
    dps = 40 + int(order * max(0.0, -math.log10(rho)))
    num_w, den_w = mp_zoh_w(num, den, ts, dps)
    with mp.workdps(dps):
        t = mp.mpf(ts)
        n = len(den_w) - 1
        # c(w) = sum c_k w^k with w = Ts delta; descending index i is power n - i
        to_delta = lambda c: [c[i] * t ** (n - i) / t**n for i in range(n + 1)]  # noqa: E731
        nd, dd = to_delta(num_w), to_delta(den_w)
        lead = next(i for i, c in enumerate(num_w) if c != 0)
        zeros = mp.polyroots(num_w[lead:], maxsteps=400, extraprec=4 * dps) if lead < n else []
        return [float(c) for c in nd], [float(c) for c in dd], [complex(z) for z in zeros]


def assert_exact_zoh(num, den, ts):
    g = dobkit.c2d(dobkit.tf(num, den), ts)
    want_num, want_den, want_zeros = monic_delta_reference(num, den, ts)
    lead = g.delta_den[0]
    got_den = np.asarray(g.delta_den) / lead
    got_num = np.asarray(g.delta_num) / lead
    got_num = np.concatenate([np.zeros(len(want_num) - len(got_num)), got_num])
    for got, want, name in ((got_num, want_num, "num"), (got_den, want_den, "den")):
        # an exact zero (an integrator's pole at w = 0) is mpmath's rounding at 1e-40 or so
        floor = 1e-30 * max(abs(b) for b in want)
        for k, (a, b) in enumerate(zip(got, want, strict=True)):
            if abs(b) <= floor:
                assert abs(a) <= floor, (name, k, a)
            else:
                assert abs(a - b) <= 1e-10 * abs(b), (name, k, a, b, (a - b) / b)
    # every zero (the sampling zeros among them) in w = z - 1 = Ts delta, from dobkit's roots
    # of its delta numerator
    got_zeros = ts * np.asarray(dobkit.tf(g.delta_num, [1.0]).zeros())
    assert len(got_zeros) == len(want_zeros), (got_zeros, want_zeros)
    for a in want_zeros:
        best = np.min(np.abs(got_zeros - a))
        assert best <= 1e-10 * abs(a), (a, got_zeros)


TS_RHO = [1e-7, 1e-5, 1e-3, 1e-1, 1.0]


@pytest.mark.parametrize("r", range(1, 9))
@pytest.mark.parametrize("ts", [1e-7, 1e-3, 1.0])
def test_pure_integrators(r, ts):
    """``1/s^r``: the Eulerian-number sampling zeros at every Ts (there ``Ts |p| = 0``)."""
    assert_exact_zoh([1.0], [1.0] + [0.0] * r, ts)


@pytest.mark.parametrize("r", range(1, 9))
@pytest.mark.parametrize("rho", TS_RHO)
def test_repeated_real_poles(r, rho):
    """``1/(s + 1)^r`` at ``Ts = rho``: the issue's 8e-4, 3.0 and 41 coefficient errors."""
    den = np.poly(-np.ones(r))
    assert_exact_zoh([1.0], list(den), rho)


@pytest.mark.parametrize("seed", range(24))
def test_random_plants_with_zeros(seed):
    """Random plants: 1-8 poles (integrators among them), fewer zeros, every scale of
    ``Ts |p|`` from 1e-7 to 1 (the fastest pole sets it).
    """
    rng = np.random.default_rng(seed)
    order = int(rng.integers(1, 9))
    integrators = int(rng.integers(0, min(order, 3) + 1))
    poles = list(-(10.0 ** rng.uniform(-1, 0, order - integrators)))
    # a lightly damped pair now and then
    if order - integrators >= 2 and rng.random() < 0.5:
        w, z = 10.0 ** rng.uniform(-0.5, 0), rng.uniform(0.01, 0.3)
        poles[:2] = [
            complex(-z * w, w * math.sqrt(1 - z * z)),
            complex(-z * w, -w * math.sqrt(1 - z * z)),
        ]
    den = np.real(np.poly(poles + [0.0] * integrators))
    zeros = -(10.0 ** rng.uniform(-1.5, 0.5, int(rng.integers(0, order))))
    num = np.real(np.poly(zeros)) if len(zeros) else np.array([1.0])
    ts = 10.0 ** rng.uniform(-7, 0) / max(1e-300, max(abs(p) for p in poles) if poles else 1.0)
    assert_exact_zoh(list(num), list(den), ts)


def test_flexible_servo_keeps_its_sampling_zero_inside():
    """The issue's mass with a 300 rad/s mode at 10 us: the sampling zero at |z| = 0.999976 (it
    came out at 1.00072), so design_q keeps n_u = 1 and order 2, as mpmath's exact image says.
    """
    num, den = [1.0], [2.2222222222222223e-05, 0.0002666666666666667, 2.0, 0.0, 0.0]
    ts = 1e-5
    assert_exact_zoh(num, den, ts)
    _, _, zeros_w = monic_delta_reference(num, den, ts)
    outside = [z for z in zeros_w if abs(1 + z) >= 1]  # |z| >= 1, z = 1 + w
    assert len(outside) == 1
    pd = dobkit.c2d(dobkit.tf(num, den), ts)
    q = dobkit.design_q(pd, cutoff=100.0, integrators=1)
    assert (q.n_u, q.order) == (1, 2)


def test_fifth_order_lag_keeps_its_numerator_degree():
    """``1/(s + 1)^5`` at 1e-4: the numerator degree (4) was lost, and with it the design."""
    num, den = [1.0], list(np.poly(-np.ones(5)))
    assert_exact_zoh(num, den, 1e-4)
    g = dobkit.c2d(dobkit.tf(num, den), 1e-4)
    assert len(g.delta_num) == 5
