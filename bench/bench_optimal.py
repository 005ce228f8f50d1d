"""Optimal Q (order 4, 200 grid frequencies): dobkit.optimal_q against what a user would write.

The problem: the mass `1/(2 s^2)`, `n_i = 3` (an order-4 Q), minimise `max(||Q||, ||1 - Q||)`
with `|1 - Q(j 40)|` and `|Q(j 4000)|` at most the binomial's at 400 rad/s.

- dobkit: `optimal_q(..., grid=200)`, timed over repeats, with its exact certificate.
- scipy, the alternatives a user would write over the same 200 log-spaced frequencies
  (1.33 to 1.2e5 rad/s, dobkit's span), starting from the binomial at 400 rad/s:
  - Nelder-Mead over the log denominator coefficients on the gridded peak objective, with a
    penalty for the two bounds and for instability;
  - SLSQP on the epigraph: minimise `t` subject to `t >= |Q|, |1 - Q|` at every grid
    frequency and the two bounds (402 smooth constraints).

Each result is judged by its exact peaks (`dobkit.peak_gain`) and whether it meets the bounds
exactly.

    python -m pip install ".[bench]"
    python bench/bench_optimal.py [repeats]
"""

from __future__ import annotations

import sys
import time

import numpy as np
import scipy.optimize as so

import dobkit

S = dobkit.tf("s")
P = 1 / (2 * S**2)
N_I = 3


def exact(num_asc: np.ndarray, den_asc: np.ndarray, rej: float, ro: float) -> tuple[float, float]:
    """Exact objective and the larger of |1 - Q(j40)|/rej and |Q(j4000)|/ro (<= 1: holds)."""
    q = dobkit.tf(num_asc[::-1], den_asc[::-1])
    stable = bool(np.all(np.roots(den_asc[::-1]).real < 0))
    if not stable:
        return float("inf"), float("inf")
    obj = max(dobkit.peak_gain(q)[0], dobkit.peak_gain(1 - q)[0])
    return obj, max(abs((1 - q)(40j)) / rej, abs(q(4000j)) / ro)


def main(repeats: int = 20) -> None:
    qb = dobkit.design_q(P, cutoff=400.0, integrators=N_I)
    rej, ro = abs(qb.one_minus_q()(40j)), abs(qb(4000j))
    kw = {"integrators": N_I, "rejection": (40.0, rej), "roll_off": (4000.0, ro), "grid": 200}
    q, report = dobkit.optimal_q(P, **kw)
    assert q.order == 4 and report.certified
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        dobkit.optimal_q(P, **kw)
        times.append(time.perf_counter() - t0)
    t_dobkit = float(np.median(times))

    w = np.logspace(np.log10(40.0 / 30), np.log10(4000.0 * 30), 200)
    jw = 1j * w
    x0 = np.log(np.asarray(qb.den[::-1][1:], dtype=float))  # f_1..f_4 of the binomial

    def qf(x):
        den = np.concatenate([[1.0], np.exp(x)])
        return den[:N_I], den  # eq. (18): numerator = F mod s^n_i

    def values(x):
        num, den = qf(x)
        qv = np.polyval(num[::-1], jw) / np.polyval(den[::-1], jw)
        r = abs(1 - np.polyval(num[::-1], 40j) / np.polyval(den[::-1], 40j))
        o = abs(np.polyval(num[::-1], 4000j) / np.polyval(den[::-1], 4000j))
        return qv, r, o

    def penalised(x):
        _, den = qf(x)
        if np.any(np.roots(den[::-1]).real >= 0):
            return 1e6
        qv, r, o = values(x)
        pen = 1e3 * (max(0.0, r / rej - 1) + max(0.0, o / ro - 1))
        return max(np.abs(qv).max(), np.abs(1 - qv).max()) + pen

    results = []
    t0 = time.perf_counter()
    nm = so.minimize(
        penalised,
        x0,
        method="Nelder-Mead",
        options={"maxiter": 20000, "xatol": 1e-10, "fatol": 1e-12},
    )
    t_nm = time.perf_counter() - t0
    results.append(("scipy Nelder-Mead (penalty)", t_nm, *exact(*qf(nm.x), rej, ro), nm.nfev))

    def cons(z):
        x, t = z[:-1], z[-1]
        qv, r, o = values(x)
        return np.concatenate([t - np.abs(qv), t - np.abs(1 - qv), [rej - r, ro - o]])

    z0 = np.concatenate([x0, [max(np.abs(values(x0)[0]).max(), 1.7)]])
    t0 = time.perf_counter()
    sq = so.minimize(
        lambda z: z[-1],
        z0,
        method="SLSQP",
        constraints=[{"type": "ineq", "fun": cons}],
        options={"maxiter": 500, "ftol": 1e-10},
    )
    t_sq = time.perf_counter() - t0
    results.append(("scipy SLSQP (epigraph)", t_sq, *exact(*qf(sq.x[:-1]), rej, ro), sq.nfev))

    peaks = max(dobkit.peak_gain(qb)[0], dobkit.peak_gain(qb.one_minus_q())[0])
    print(f"binomial at 400 rad/s: peaks {peaks:.6f}")
    worst = max(c.value / c.bound for c in report.checks)
    head = f"{'method':30s} | {'time [ms]':>9} | {'time / dobkit':>13} | {'exact objective':>15}"
    print(f"{head} | max value / bound - 1 (exact)")
    print(
        f"{'dobkit.optimal_q':30s} | {t_dobkit * 1e3:9.1f} | {1:13.2f} | "
        f"{report.objective:15.6f} | {worst - 1:+.1e} (certified: {report.certified})"
    )
    for name, t, obj, ratio, nfev in results:
        print(
            f"{name:30s} | {t * 1e3:9.1f} | {t / t_dobkit:13.2f} | {obj:15.6f} | "
            f"{ratio - 1:+.1e} ({nfev} evaluations)"
        )


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 20)
