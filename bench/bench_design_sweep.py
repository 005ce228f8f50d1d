"""10,000 DEF designs with both peaks, dobkit against python-control, in one run.

Grid: 125 cutoffs (1e-1 .. 1e5 rad/s, log) x plants 1/s^rho_p (rho_p = 1..4) x integrators
n_i = 1..5 x prototypes (binomial, Butterworth) x rho_q in {rho_p, rho_p + 1} = 10,000 designs.
For each design: Q (eq. 18), 1 - Q, and ||Q||inf, ||1 - Q||inf.

dobkit: `design_q` + `one_minus` + `peak_gain` (x2). python-control: the same Q built with
`control.tf` arithmetic from the prototype polynomial (numpy), 1 - Q by `1 - Q`, and
`control.linfnorm` (slycot ab13dd) for both peaks. A python-control peak is counted wrong when it
differs from dobkit's by more than 1e-6 relative (dobkit's peaks agree with 50-digit mpmath to
1e-12 on the sweep of tests/test_peak_gain.py; here a sample of 100 designs is re-checked
against the 50-digit mpmath reference of that test, for both tools).

    python -m pip install ".[bench]"
    python bench/bench_design_sweep.py
"""

from __future__ import annotations

import itertools
import sys
import time
import warnings
from pathlib import Path

import control as ct
import numpy as np

import dobkit

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from test_peak_gain import mp_peak


def design(rho_p, n_i, proto, rho_q, w):
    """The Q of one sweep case, on the plant 1/s^rho_p."""
    plant = ([1.0], [1.0] + [0.0] * rho_p)
    return dobkit.design_q(plant, cutoff=w, integrators=n_i, relative_degree=rho_q, prototype=proto)


def designs(n_total: int = 10_000):
    cutoffs = np.logspace(-1, 5, 125)
    combos = []
    for rho_p, n_i, proto, extra in itertools.product(
        range(1, 5), range(1, 6), ("binomial", "butterworth"), (0, 1)
    ):
        combos.append((rho_p, n_i, proto, rho_p + extra))
    for (rho_p, n_i, proto, rho_q), w in itertools.product(combos, cutoffs):
        yield rho_p, n_i, proto, rho_q, w
        n_total -= 1
        if n_total == 0:
            return


def control_q(rho_p: int, n_i: int, proto: str, rho_q: int, w: float):
    n_q = n_i + rho_q - 1
    if proto == "binomial":
        poles = [-w] * n_q
    else:
        k = np.arange(1, n_q + 1)
        poles = w * np.exp(1j * np.pi * (2 * k + n_q - 1) / (2 * n_q))
    den = np.real(np.poly(poles))
    den = den / den[-1]  # constant term 1
    num = den[-(n_q - rho_q + 1) :]  # eq. (18): the lowest n_q - rho_q + 1 terms
    Q = ct.tf(num, den)
    return Q, 1 - Q


def main() -> None:
    cases = list(designs())
    t0 = time.perf_counter()
    ours = []
    for rho_p, n_i, proto, rho_q, w in cases:
        Q = design(rho_p, n_i, proto, rho_q, w)
        ours.append((dobkit.peak_gain(Q)[0], dobkit.peak_gain(Q.one_minus_q())[0]))
    t_ours = time.perf_counter() - t0

    t0 = time.perf_counter()
    theirs = []
    failed = 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for rho_p, n_i, proto, rho_q, w in cases:
            Q, S = control_q(rho_p, n_i, proto, rho_q, w)
            try:
                theirs.append((float(ct.linfnorm(Q)[0]), float(ct.linfnorm(S)[0])))
            except Exception:
                theirs.append((np.nan, np.nan))
                failed += 1
    t_theirs = time.perf_counter() - t0

    ours_a, theirs_a = np.array(ours), np.array(theirs)
    wrong = np.abs(theirs_a - ours_a) > 1e-6 * ours_a
    wrong |= ~np.isfinite(theirs_a)
    n = len(cases)
    print(f"{n} designs, both peaks each (python-control {ct.__version__})\n")
    print("| method | total time | per design | wrong ||Q|| | wrong ||1-Q|| | raised |")
    print("| --- | --- | --- | --- | --- | --- |")
    print(
        f"| dobkit design_q + peak_gain | {t_ours:.2f} s | {t_ours / n * 1e6:.0f} us "
        f"| 0 (reference) | 0 (reference) | 0 |"
    )
    print(
        f"| python-control tf algebra + linfnorm | {t_theirs:.2f} s "
        f"| {t_theirs / n * 1e6:.0f} us | {int(wrong[:, 0].sum())} | {int(wrong[:, 1].sum())} "
        f"| {failed} |"
    )
    print(f"\nspeed ratio: {t_theirs / t_ours:.1f}x")
    # mpmath re-check on a sample: every 100th design, both peaks
    wrong_d = wrong_c = 0
    sample = range(0, n, 100)
    for i in sample:
        rho_p, n_i, proto, rho_q, w = cases[i]
        Q = design(rho_p, n_i, proto, rho_q, w)
        for k, G in enumerate((Q, Q.one_minus_q())):
            want = float(mp_peak(G.num, G.den)[0])
            wrong_d += abs(ours_a[i, k] - want) > 1e-9 * want
            wrong_c += not abs(theirs_a[i, k] - want) <= 1e-6 * want
    print(
        f"mpmath sample of {2 * len(sample)} peaks: dobkit wrong (> 1e-9) {wrong_d}, "
        f"python-control wrong (> 1e-6) {wrong_c}"
    )


if __name__ == "__main__":
    main()
