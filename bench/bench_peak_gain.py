"""peak_gain against control.linfnorm (slycot ab13dd) on binomial and Butterworth Q and 1 - Q.

Sweep: orders 1-8, every relative degree 1..n, tau in {1e-5, 1e-3, 1e-1, 1, 1e2}, prototypes
binomial and Butterworth, Q of eq. (18) and 1 - Q. For each: time per call (best of repeats) and
whether the answer is wrong (relative error > 1e-6 against a 50-digit mpmath reference computed
by golden-section refinement of a log grid, the method of tests/test_peak_gain.py). One run.

    python -m pip install slycot   # bench-only; python-control's linfnorm needs it
    python bench/bench_peak_gain.py
"""

from __future__ import annotations

import sys
import timeit
import warnings
from pathlib import Path

import control as ct
import numpy as np

import dobkit

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from mp_reference import coefficients, mp_gain, mp_peak, mp_sup
from qfilters import binomial_den, butterworth_den, designed_images, eq18, one_minus


def best_time(fn, number: int = 20, repeat: int = 3) -> float:
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def main() -> None:
    rows = []
    for tau in (1e-5, 1e-3, 1e-1, 1.0, 1e2):
        for order in range(1, 9):
            for rel in range(1, order + 1):
                for den_asc in (binomial_den(tau, order), butterworth_den(tau, order)):
                    num, den = eq18(den_asc, rel)
                    for n_, d_ in ((num, den), one_minus(num, den)):
                        rows.append((n_, d_))
    t_d, t_c, wrong_d, wrong_c, fail_c = [], [], 0, 0, 0
    for n_, d_ in rows:
        want = float(mp_peak(n_, d_)[0])
        G = dobkit.tf(n_, d_)
        C = ct.tf(n_, d_)
        ours = dobkit.peak_gain(G)[0]
        wrong_d += abs(ours - want) > 1e-6 * want
        t_d.append(best_time(lambda G=G: dobkit.peak_gain(G)))
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                theirs = float(ct.linfnorm(C)[0])
            wrong_c += abs(theirs - want) > 1e-6 * want
            t_c.append(best_time(lambda C=C: ct.linfnorm(C), number=5))
        except Exception:
            fail_c += 1
    n = len(rows)
    t_d, t_c = np.array(t_d), np.array(t_c)
    print(
        f"peak gain over {n} systems (Q and 1 - Q of eq. 18, binomial and Butterworth, orders "
        f"1-8, all relative degrees, tau 1e-5..1e2); python-control {ct.__version__}\n"
    )
    table(
        "wrong (> 1e-6 rel.)",
        [
            ("`dobkit.peak_gain`", t_d, wrong_d, 0),
            ("`control.linfnorm` (slycot ab13dd)", t_c, wrong_c, fail_c),
        ],
        n,
    )
    discrete()


def table(wrong: str, rows: list, n: int) -> None:
    """One Markdown table of (method, times, wrong, raised) rows and the speed ratio of the
    second method to the first (rows without times are left out).
    """
    print(f"| method | median time per call | max time per call | {wrong} | raised |")
    print("| --- | --- | --- | --- | --- |")
    for name, t, bad, raised in rows:
        if t.size:
            print(
                f"| {name} | {np.median(t) * 1e6:.1f} us | {t.max() * 1e6:.1f} us "
                f"| {bad} / {n} | {raised} |"
            )
    (_, t_d, _, _), (_, t_c, _, _) = rows
    if t_c.size:
        print(f"\nmedian speed ratio: {np.median(t_c) / np.median(t_d):.1f}x")


def discrete() -> None:
    """The 540 ZOH / Tustin images of tests/test_peak_exact.py: dobkit against linfnorm, both
    judged against mpmath (a value below the reference's, or one that is not |G| at the
    frequency it names, is wrong; a pole exactly on the circle must be refused).
    """
    t_d, t_c, wrong_d, wrong_c, fail_c, skipped = [], [], 0, 0, 0, 0
    images = designed_images()
    for _, g in images:
        num, den, delta = coefficients(g)
        want, _ = mp_sup(num, den, g.dt, delta=delta)
        if not np.isfinite(want):
            skipped += 1
            continue
        got, omega = dobkit.peak_gain(g)
        at = mp_gain(num, den, omega, g.dt, delta=delta)
        wrong_d += not (got >= want * (1 - 1e-9) and abs(got - at) <= 1e-9 * at)
        t_d.append(best_time(lambda g=g: dobkit.peak_gain(g)))
        C = ct.tf(list(g.num), list(g.den), g.dt)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                theirs, _w_c = (float(v) for v in ct.linfnorm(C))
            wrong_c += not (theirs >= want * (1 - 1e-6))
            t_c.append(best_time(lambda C=C: ct.linfnorm(C), number=5))
        except Exception:
            fail_c += 1
    n = len(images) - skipped
    t_d, t_c = np.array(t_d), np.array(t_c)
    print(
        f"\ndiscrete: {n} ZOH/Tustin images of designed Q and 1 - Q (orders 1-8, Ts*cutoff "
        f"1e-4..2; {skipped} with a pole exactly on the unit circle left out)\n"
    )
    table(
        "wrong",
        [("`dobkit.peak_gain`", t_d, wrong_d, 0), ("`control.linfnorm`", t_c, wrong_c, fail_c)],
        n,
    )


if __name__ == "__main__":
    main()
