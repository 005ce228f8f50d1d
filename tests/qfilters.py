"""Q filters of the paper's eq. (18) built independently of dobkit's (future) design code."""

from __future__ import annotations

from math import comb

import numpy as np


def binomial_den(tau: float, n: int) -> np.ndarray:
    """Ascending f of eq. (18) with all poles at -1/tau: f_m = C(n, m) tau^m (f_0 = 1)."""
    return np.array([comb(n, m) * tau**m for m in range(n + 1)])


def butterworth_den(tau: float, n: int) -> np.ndarray:
    """Ascending coefficients of the Butterworth polynomial with cutoff 1/tau, constant 1."""
    k = np.arange(1, n + 1)
    poles = np.exp(1j * np.pi * (2 * k + n - 1) / (2 * n))  # unit circle, left half plane
    asc = np.real(np.poly(poles))[::-1]  # monic in s'; constant term 1 for unit radius
    asc = asc / asc[0]
    return asc * tau ** np.arange(n + 1)


def eq18(den_asc: np.ndarray, rel_degree: int) -> tuple[np.ndarray, np.ndarray]:
    """(num, den) descending of eq. (18): numerator = the lowest n_q - rho_q + 1 terms of den."""
    n = den_asc.size - 1
    num_asc = den_asc[: n - rel_degree + 1]
    return num_asc[::-1].copy(), den_asc[::-1].copy()


def one_minus(num: np.ndarray, den: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """1 - num/den with the exact zeros of eq. (19) (coefficients subtracted as given)."""
    pad = np.concatenate([np.zeros(den.size - num.size), num])
    return den - pad, den
