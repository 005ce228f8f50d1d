"""Q filters of the paper's eq. (18) built independently of dobkit's (future) design code."""

from __future__ import annotations

import math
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


def eq18(den_asc: np.ndarray, relative_degree: int) -> tuple[np.ndarray, np.ndarray]:
    """(num, den) descending of eq. (18): numerator = the lowest n_q - rho_q + 1 terms of den."""
    n = den_asc.size - 1
    num_asc = den_asc[: n - relative_degree + 1]
    return num_asc[::-1].copy(), den_asc[::-1].copy()


def one_minus(num: np.ndarray, den: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """1 - num/den with the exact zeros of eq. (19) (coefficients subtracted as given)."""
    pad = np.concatenate([np.zeros(den.size - num.size), num])
    return den - pad, den


def designed_images():
    """540 random Q / 1 - Q of eq. (18), orders 1-8, discretised by ZOH and Tustin at
    Ts * cutoff from 1e-4 to 2, as ``(label, discrete TransferFunction)``: about half in
    delta form (what ``c2d`` returns), half converted to z coefficients.

    Built with dobkit's ``design_q`` and ``c2d``: these are inputs of the peak-gain tests and
    benchmark, not references (the references are in mp_reference.py).
    """
    import dobkit

    rng = np.random.default_rng(20261215)
    plants = [dobkit.tf([1.0], [2.0, 0.0]), dobkit.tf([1.0], [2.0, 0.0, 0.0])]
    out = []
    while len(out) < 540:
        plant = plants[rng.integers(2)]
        rho_p = plant.relative_degree
        n_i = int(rng.integers(1, 4))
        rho = int(rng.integers(rho_p, 6))
        proto = ("binomial", "butterworth")[rng.integers(2)]
        cutoff = 10.0 ** rng.uniform(-1, 4)
        try:
            q = dobkit.design_q(
                plant, cutoff=cutoff, integrators=n_i, relative_degree=rho, prototype=proto
            )
        except dobkit.DobkitError:
            continue
        order = q.den.size - 1
        if not 1 <= order <= 8:
            continue
        ts = 10.0 ** rng.uniform(-4, math.log10(2.0)) / cutoff
        method = ("zoh", "tustin")[rng.integers(2)]
        kind = ("Q", "1-Q (c2d first)", "1-Q (c2d of 1-Q)")[rng.integers(3)]
        form = ("delta", "z")[rng.integers(2)]
        qz = dobkit.c2d(dobkit.tf(q), ts, method)
        if kind == "Q":
            g = qz
        elif kind == "1-Q (c2d first)":
            g = 1 - qz
        else:
            g = dobkit.c2d(1 - dobkit.tf(q), ts, method)
        if form == "z":  # the same image as z coefficients, what a user's tf(num, den, dt) holds
            g = g.to_z()
        label = (
            f"{kind} {method} {form} n={order} ni={n_i} rho={rho} {proto} Ts*wc={ts * cutoff:.2e}"
        )
        out.append((label, g))
    return out
