"""Robust verdict for an interval family with 6 uncertain coefficients on a 4th-order DOB loop.

The loop: nominal `P_n = (s + 2)/((s + 1)^3 (s + 3))`, binomial Q of order 4 (`n_i = 2`, cutoff
`w`), a PI controller `C = (2 s + 1)/s`. The true plants: every coefficient of `P_n` except the
leading denominator one in +-15 % (6 intervals).

- dobkit: `robust_stability` (edge theorem: a proof, with the margin), timed over repeats.
- the grid a user would write: 11 points per coefficient (11^6 = 1.77e6 plants), each loop's
  poles from python-control (`control.feedback(L, 1).poles()` with
  `L = P (C + Q P_n^-1) / (1 - Q)`). That grid is timed on a random subsample of its points and
  extrapolated linearly to all of them. Its verdict is the subsample's; a full grid would not
  be a proof either.

    python -m pip install ".[bench]"
    python bench/bench_robust.py [subsample]
"""

from __future__ import annotations

import gc
import sys
import time

import control as ct
import numpy as np

import dobkit

NUM = [1.0, 2.0]
DEN = [1.0, 6.0, 12.0, 10.0, 3.0]


def family() -> dobkit.PlantFamily:
    num = [(0.85 * c, 1.15 * c) for c in NUM]
    den = [DEN[0]] + [(0.85 * c, 1.15 * c) for c in DEN[1:]]
    return dobkit.PlantFamily.interval(num=num, den=den)


def main(subsample: int = 2000) -> None:
    pn = dobkit.tf(NUM, DEN)
    c = dobkit.tf([2.0, 1.0], [1.0, 0.0])
    fam = family()
    bounds = list(fam.bounds.values())
    axes = [np.linspace(lo, hi, 11) for lo, hi in bounds]
    n_grid = 11 ** len(axes)
    rng = np.random.default_rng(0)
    points = [[rng.choice(ax) for ax in axes] for _ in range(subsample)]
    ctc = ct.tf(c.num, c.den)
    print(
        f"{'cutoff':>7} | {'dobkit verdict':>14} | {'margin':>7} | {'dobkit [ms]':>11} | "
        f"{'grid verdict':>12} | {'grid [s], extrapolated':>22} | ratio"
    )
    for cutoff in (0.3, 2.0, 10.0):
        q = dobkit.design_q(pn, cutoff=cutoff, integrators=2)
        assert q.order == 4
        gc.disable()
        reps = 20
        t0 = time.perf_counter()
        for _ in range(reps):
            v = dobkit.robust_stability(fam, q, c)
        t_dob = (time.perf_counter() - t0) / reps
        gc.enable()
        Qc = ct.tf(q.num, q.den)
        K = ct.tf(q.QPn_inv(pn).num, q.QPn_inv(pn).den)
        one_minus = 1 - Qc
        stable = True
        gc.disable()
        t0 = time.perf_counter()
        for th in points:
            P = ct.tf(th[:2], [DEN[0], *th[2:]])
            L = P * (ctc + K) / one_minus
            if np.max(ct.feedback(L, 1).poles().real) >= 0:
                stable = False
        t_grid = (time.perf_counter() - t0) / subsample * n_grid
        gc.enable()
        print(
            f"{cutoff:7.1f} | {'stable' if v.stable else 'unstable':>14} | {v.margin:7.4f} | "
            f"{1e3 * t_dob:11.2f} | {'stable' if stable else 'unstable':>12} | "
            f"{t_grid:22.0f} | {t_grid / t_dob:.0f}x"
        )
    # the proof against the full corner set (2^6 vertices) and the subsample, by numpy roots
    print(f"grid: {n_grid} plants, {subsample} timed; dobkit checks {v.details['edges']} box edges")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 2000)
