"""The generated C step of a 4th-order discrete DOB: ns per sample, against scipy.signal.lfilter.

The DOB: 1/(0.5 s^2) sampled by ZOH at Ts = 1e-4 (its sampling zero at z = -1 in N_u), Q with
n_i = 3 at 200 Hz (order 4), from `dobkit.design_q` on the discrete nominal. The C code from
`dobkit.codegen.to_c` is compiled with `cc -std=c99 -O2` and timed in a C loop over 1e7 samples
(the drive's situation: one call per sample). scipy's `lfilter` runs the same two blocks as z
polynomials over the same samples in one vectorised call (its best case), and per sample is
its time divided by the count.

    python -m pip install ".[bench]"
    python bench/bench_codegen.py
"""

from __future__ import annotations

import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy.signal as sig

import dobkit

N = 10_000_000

MAIN = """
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <time.h>
#include "dob.h"
int main(void)
{
    dob_state s;
    long k;
    double acc = 0.0, best = 1e30;
    int rep;
    for (rep = 0; rep < 5; ++rep) {
        struct timespec a, b;
        dob_init(&s);
        clock_gettime(CLOCK_MONOTONIC, &a);
        for (k = 0; k < %(n)d; ++k) acc += dob_step(&s, 1e-6 * (double)(k & 1023), (double)(k & 7));
        clock_gettime(CLOCK_MONOTONIC, &b);
        double ns = ((b.tv_sec - a.tv_sec) * 1e9 + (b.tv_nsec - a.tv_nsec)) / %(n)d.0;
        if (ns < best) best = ns;
    }
    printf("%%.3f %%g\\n", best, acc);
    return 0;
}
"""


def main() -> None:
    ts = 1e-4
    plant = dobkit.c2d(dobkit.tf([1.0], [0.5, 0.0, 0.0]), ts)
    q = dobkit.design_q(plant, cutoff=2 * np.pi * 200, integrators=3)
    with tempfile.TemporaryDirectory() as d:
        dobkit.codegen.to_c(q).write(d)
        (Path(d) / "main.c").write_text(MAIN % {"n": N})
        exe = Path(d) / "bench"
        subprocess.run(
            ["cc", "-std=c99", "-O2", "-o", str(exe), f"{d}/dob.c", f"{d}/main.c"], check=True
        )
        c_ns = float(
            subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split()[0]
        )
    gy = q.QPn_inv(plant)
    gu = -(q * dobkit.tf([1.0, 0.0], [1.0], ts))
    y = 1e-6 * (np.arange(N) & 1023).astype(float)
    u = (np.arange(N) & 7).astype(float)
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        sig.lfilter(gy.num, gy.den, y)
        sig.lfilter(gu.num, gu.den, u)
        best = min(best, time.perf_counter() - t0)
    lf_ns = best / N * 1e9
    print(f"order {q.order} DOB, states {sum(len(b.den) - 1 for b in (gy, gu))}")
    print("| method | ns per sample | ratio to dobkit C |")
    print("| --- | --- | --- |")
    print(f"| dobkit C (`cc -O2`, delta form) | {c_ns:.2f} | 1.0 |")
    print(
        f"| `scipy.signal.lfilter`, vectorised, z polynomials | {lf_ns:.2f} | {lf_ns / c_ns:.1f}x |"
    )


if __name__ == "__main__":
    main()
