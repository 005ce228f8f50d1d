"""Exact cancellation where python-control's root matching fails (docs/numerics.md)."""

import control as ct
import numpy as np
import pytest
from numpy.polynomial import polynomial as P

import dobkit

TAUS = [1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1.0, 10.0, 1e2]


def tau_binomial(tau: float, n: int) -> np.ndarray:
    asc = np.array([1.0])
    for _ in range(n):
        asc = P.polymul(asc, [1.0, tau])
    return asc[::-1]


@pytest.mark.parametrize("k", range(1, 9))
def test_repeated_factor_cancels(k):
    s = dobkit.tf("s")
    G = (s + 1) ** k / (s + 1) ** (k + 1)
    M = G.minreal()
    assert M.num.size == 1 and M.den.size == 2
    assert M.coefficient_error(dobkit.tf([1.0], [1.0, 1.0])) <= 1e-12


@pytest.mark.parametrize("k", [3, 5, 8])
def test_minreal_cancels_repeated_factor_built_by_python_control(k):
    # (s + 1)^k / (s + 1)^(k+1) built with python-control's arithmetic; python-control's own
    # minreal leaves it uncancelled (bench/bench_third_party.py measures that).
    s = ct.tf("s")
    G = (s + 1) ** k / (s + 1) ** (k + 1)
    ours = dobkit.tf(G).minreal()
    assert ours.den.size - 1 == 1
    assert ours.coefficient_error(dobkit.tf([1.0], [1.0, 1.0])) <= 1e-12


@pytest.mark.parametrize("tau", TAUS)
@pytest.mark.parametrize("k", [1, 2, 4, 8])
def test_scaled_repeated_factor_and_powers_of_s_cancel(tau, k):
    # s^k (tau s + 1)^k / (s^(k+1) (tau s + 1)^(k+1)) = 1 / (s (tau s + 1))
    num = np.concatenate([tau_binomial(tau, k), np.zeros(k)])
    den = np.concatenate([tau_binomial(tau, k + 1), np.zeros(k + 1)])
    M = dobkit.tf(num, den).minreal()
    want = dobkit.tf([1.0], [tau, 1.0, 0.0])
    assert M.den.size - 1 == 2
    assert M.den[-1] == 0.0  # the integrator survives exactly
    assert M.coefficient_error(want) <= 1e-10


@pytest.mark.parametrize("tau", TAUS)
def test_one_minus_q_has_exact_zeros_at_dc(tau):
    # Eq. (19): 1 - Q of eq. (29) has n_i = 2 exact zeros at s = 0, at every scale.
    s = dobkit.tf("s")
    ts = tau * s
    Q = (2 * ts + 1) / (ts**3 + 2 * ts**2 + 2 * ts + 1)
    S = 1 - Q
    assert list(S.num[-2:]) == [0.0, 0.0]
    assert S.num[-3] != 0.0
    assert S.dcgain() == 0.0
    assert Q.dcgain() == 1.0


def test_tiny_coefficients_are_kept():
    # python-control's tf -> ss drops numerators below eps; dobkit keeps (tau s)^4 exactly.
    tau = 1e-4
    num = np.array([tau**4, 0, 0, 0, 0])
    G = dobkit.tf(num, tau_binomial(tau, 4))
    assert G.num.size == 5 and G.num[0] == tau**4
    np.testing.assert_allclose(abs(G.frequency_response([1 / tau])[0]), 0.25, rtol=1e-14)
