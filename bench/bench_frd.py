"""FRD analysis of the DOB loop: 1e4 frequency points x 100 measurements, against numpy.

The data: a two-mass stage sampled on a non-uniform grid with 1 % / 0.5 degree noise, 100
measurements. The DOB loop: binomial Q (n_i = 2) on the rigid nominal, a PD controller.

- the analysis of section 2.4 on the data: per measurement the peaks of |S| and |T| with
  their frequencies, the robust check max |Delta T_n| (Delta = P / P_n - 1), and the
  uncertainty envelope max_k |Delta_k| at each frequency (what a weight must bound).
  dobkit: `frd_analysis` (models evaluated once, one pass over the data, nothing per point
  stored). numpy: the same formulas as a user writes them, `np.polyval` of the model
  polynomials at `j w` and array arithmetic.
- the full arrays S, T, L and |Delta| (`frd_loop` + `multiplicative_uncertainty`) against the
  same numpy code, for plots.

Both in one run, best of 5, garbage collector off during the timed loops.

    python -m pip install ".[bench]"
    python bench/bench_frd.py
"""

from __future__ import annotations

import gc
import time

import numpy as np

import dobkit


def best(f, reps: int = 5) -> float:
    gc.disable()
    t = []
    for _ in range(reps):
        t0 = time.perf_counter()
        f()
        t.append(time.perf_counter() - t0)
    gc.enable()
    return min(t)


def main(n_omega: int = 10_000, n_meas: int = 100) -> None:
    rng = np.random.default_rng(0)
    s = dobkit.tf("s")
    m1, m2, k, c = 0.8, 0.3, 4e4, 2.0
    P = (m2 * s**2 + c * s + k) / (s**2 * (m1 * m2 * s**2 + (m1 + m2) * (c * s + k)))
    Pn = 1 / (1.1 * s**2)
    C = (400 + 40 * s) / (0.002 * s + 1)
    q = dobkit.design_q(Pn, cutoff=60.0, integrators=2)
    w = np.sort(10 ** rng.uniform(-1, 3.5, n_omega))
    h0 = P.frequency_response(w)
    H = h0[None, :] * (1 + 0.01 * rng.standard_normal((n_meas, n_omega)))
    H = H * np.exp(1j * np.deg2rad(0.5) * rng.standard_normal((n_meas, n_omega)))
    data = dobkit.FrequencyData(w, H)
    K = q.QPn_inv(Pn)

    jw = 1j * w

    def models():
        qv = np.polyval(q.num, jw) / np.polyval(q.den, jw)
        kv = np.polyval(K.num, jw) / np.polyval(K.den, jw)
        cv = np.polyval(C.num, jw) / np.polyval(C.den, jw)
        pn = np.polyval(Pn.num, jw) / np.polyval(Pn.den, jw)
        return qv, kv, cv, pn

    def analysis_dobkit():
        a = dobkit.frd_analysis(data, q, C)
        return a.S_peak[:, 0], a.T_peak[:, 0], a.robust[:, 0], a.envelope

    def analysis_numpy():
        qv, kv, cv, pn = models()
        omq = 1 - qv
        pk = H * (kv + cv)
        den = omq + pk
        s_, t_ = np.abs(omq / den), np.abs(pk / den)
        tn = np.abs(pn * (kv + cv) / (omq + pn * (kv + cv)))
        delta = np.abs(H / pn - 1)
        return s_.max(axis=1), t_.max(axis=1), (delta * tn).max(axis=1), delta.max(axis=0)

    def arrays_dobkit():
        loop = dobkit.frd_loop(data, q, C)
        return loop.S, loop.T, loop.L, dobkit.multiplicative_uncertainty(data, Pn)

    def arrays_numpy():
        qv, kv, cv, pn = models()
        omq = 1 - qv
        pk = H * (kv + cv)
        den = omq + pk
        return omq / den, pk / den, pk / omq, np.abs(H / pn - 1)

    for label, fd, fn in (
        ("analysis (peaks, robust check, envelope)", analysis_dobkit, analysis_numpy),
        ("full arrays (S, T, L, |Delta|)", arrays_dobkit, arrays_numpy),
    ):
        a, b = fd(), fn()
        pairs = zip(a, b, strict=True)
        agree = max(float(np.max(np.abs(x - y) / (np.abs(y) + 1e-300))) for x, y in pairs)
        td, tn = best(fd), best(fn)
        print(
            f"{label}, {n_omega} frequencies x {n_meas} measurements: dobkit "
            f"{1e3 * td:.1f} ms, numpy {1e3 * tn:.1f} ms, ratio {tn / td:.1f}x; largest "
            f"relative difference {agree:.1e}"
        )


if __name__ == "__main__":
    main()
