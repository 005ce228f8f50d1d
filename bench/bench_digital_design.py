"""10,000 discrete Q designs: dobkit's discrete design + exact peaks against python-control's route.

Plants 1/s^k (k = 1..3), n_i = 1..4, binomial Q, cutoff 10^U(0, 4) rad/s, Ts * cutoff = 10^U(-4, 0).

- dobkit: the ZOH nominal `c2d(P, Ts)` (exact, delta form), `design_q` on it (eqs. 18-22 in delta),
  `peak_gain` of Q and 1 - Q.
- python-control: the same continuous Q (dobkit's `design_q` coefficients, so both routes start
  from the same filter), `control.c2d(Q, Ts, "zoh")`, `1 - Q_d` by tf algebra, and
  `control.linfnorm` of both.

A design is counted **wrong** when `1 - Q` lost integrators (its low-frequency slope, measured
between `1e-4` and `1e-3` of the cutoff, is more than 0.1 below `n_i`) or when `|Q(1) - 1| > 1e-9`
(Q evaluated at z = 1 from the route's own representation). Both routes are timed over all
designs, in one run, with the garbage collector off during the timed loops (as `timeit` does).

    python -m pip install ".[bench]"
    python bench/bench_digital_design.py [n]
"""

from __future__ import annotations

import gc
import sys
import time
import warnings

import control as ct
import numpy as np

import dobkit


def cases(n: int, seed: int = 20261215):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        k, n_i = int(rng.integers(1, 4)), int(rng.integers(1, 5))
        wc = 10.0 ** rng.uniform(0, 4)
        ts = 10.0 ** rng.uniform(-4, 0) / wc
        yield k, n_i, wc, ts


def wrong(q, one_minus, n_i: int, wc: float, ts: float, at_one: complex) -> bool:
    w = np.array([1e-4, 1e-3]) * wc
    mag = np.abs([complex(one_minus(np.exp(1j * x * ts))) for x in w])
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = float(np.log10(mag[1] / mag[0]))
    return not (slope > n_i - 0.1) or not (abs(at_one - 1) <= 1e-9)


def main(n: int = 10_000) -> None:
    designs = list(cases(n))
    plants = {k: dobkit.tf([1.0], [1.0] + [0.0] * k) for k in (1, 2, 3)}
    continuous = [
        dobkit.design_q(plants[k], cutoff=wc, integrators=n_i) for k, n_i, wc, _ in designs
    ]

    gc.disable()  # as timeit does: the results kept for the checks would make GC passes grow
    t0 = time.perf_counter()
    ours = []
    for k, n_i, wc, ts in designs:
        q = dobkit.design_q(dobkit.c2d(plants[k], ts), cutoff=wc, integrators=n_i)
        s = q.one_minus_q()
        ours.append((q, s, dobkit.peak_gain(q)[0], dobkit.peak_gain(s)[0]))
    t_dobkit = time.perf_counter() - t0

    t0 = time.perf_counter()
    theirs = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for qc, (_, _, _, ts) in zip(continuous, designs, strict=True):
            qd = ct.c2d(ct.tf(qc.num, qc.den), ts, "zoh")
            s = 1 - qd
            try:
                peaks = (ct.linfnorm(qd)[0], ct.linfnorm(s)[0])
            except Exception:
                peaks = (np.nan, np.nan)
            theirs.append((qd, s, *peaks))
    t_control = time.perf_counter() - t0
    gc.enable()

    bad_ours = sum(
        wrong(q, s, n_i, wc, ts, complex(q(1.0)))
        for (q, s, _, _), (_, n_i, wc, ts) in zip(ours, designs, strict=True)
    )
    bad_theirs = sum(
        wrong(q, s, n_i, wc, ts, complex(q(1.0)))
        for (q, s, _, _), (_, n_i, wc, ts) in zip(theirs, designs, strict=True)
    )
    print(f"{n} discrete designs (1/s^k, k = 1..3, n_i = 1..4, Ts * cutoff 1e-4 .. 1)")
    print("| route | total | per design | ratio | wrong (integrators lost or |Q(1) - 1| > 1e-9) |")
    print("| --- | --- | --- | --- | --- |")
    print(
        f"| dobkit: design_q on c2d(P) + 2 peak_gain | {t_dobkit:.2f} s | "
        f"{1e6 * t_dobkit / n:.0f} us | 1.0 | {bad_ours} |"
    )
    print(
        f"| python-control: c2d(Q) + tf algebra + 2 linfnorm | {t_control:.2f} s | "
        f"{1e6 * t_control / n:.0f} us | {t_control / t_dobkit:.0f}x slower | {bad_theirs} |"
    )


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 10_000)
