"""Frequency response of a 6th-order transfer function on 1e5 frequencies.

dobkit.TransferFunction.frequency_response against control.frequency_response (python-control)
and numpy.polyval on the same system and grid, in one run. Prints a Markdown table of the best
time out of several repeats and the ratios, for BENCHMARKS.md.

    python bench/bench_freqresp.py
"""

from __future__ import annotations

import argparse
import platform
import timeit

import control as ct
import numpy as np

import dobkit


def best(fn, repeat: int, number: int) -> float:
    return min(timeit.repeat(fn, repeat=repeat, number=number)) / number


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--points", type=int, default=100_000)
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()

    # 6th-order DOB-like system: binomial Q-type denominator, 4 zeros, tau = 1e-3
    tau = 1e-3
    den = np.poly([-1 / tau] * 2 + [-2 / tau, -0.5 / tau, -1 / tau + 1j / tau, -1 / tau - 1j / tau])
    den = np.real(den)
    num = np.real(np.poly([-3 / tau, -0.2 / tau, 1 / tau, -5 / tau])) * 1e-3
    w = np.logspace(0, 6, args.points)

    G = dobkit.tf(num, den)
    C = ct.tf(num, den)
    jw = 1j * w

    def run_dobkit():
        return G.frequency_response(w)

    def run_control():
        return ct.frequency_response(C, w)

    def run_polyval():
        return np.polyval(num, jw) / np.polyval(den, jw)

    ref = np.polyval(num, jw) / np.polyval(den, jw)
    err = np.max(np.abs(run_dobkit() - ref) / np.abs(ref))
    resp = run_control()
    ctl = np.asarray(resp.complex).ravel()
    err_ct = np.max(np.abs(ctl - ref) / np.abs(ref))

    t_d = best(run_dobkit, args.repeat, 5)
    t_c = best(run_control, args.repeat, 5)
    t_p = best(run_polyval, args.repeat, 5)

    print(
        f"frequency_response, 6th-order SISO, {args.points} frequencies "
        f"({platform.processor() or platform.machine()}, python-control {ct.__version__}, "
        f"numpy {np.__version__})\n"
    )
    print("| method | time per call | ratio to dobkit | max rel. deviation from polyval |")
    print("| --- | --- | --- | --- |")
    print(f"| dobkit `frequency_response` | {t_d * 1e3:.3f} ms | 1.0 | {err:.1e} |")
    print(
        f"| `control.frequency_response` | {t_c * 1e3:.3f} ms | {t_c / t_d:.1f}x slower "
        f"| {err_ct:.1e} |"
    )
    print(f"| `numpy.polyval` ratio | {t_p * 1e3:.3f} ms | {t_p / t_d:.1f}x slower | 0 |")


if __name__ == "__main__":
    main()
