"""Building the UIDO and its Q for 10,000 bandwidths (1 .. 1e5 rad/s), dobkit vs python-control.

Plant 1/(m s^2), generator 1/s^2 (k = 2, four observer states), all poles at -bandwidth.
dobkit: `Uido(...)` (L from eq. 51, Q from eq. 59). python-control: `control.acker` on the
augmented pair for L, then `control.ss2tf` of (A - L C, B, K) for H_ud and Q = -H_ud (slycot's
tb04ad when installed, as in the `bench` extra). Reference: the binomial Q of eq. (18) with
n_q = n_p + k, rho_q = rho_p + 1 (section 3.3), which tests/test_uido.py checks against sympy.
A python-control result is counted wrong when its denominator has lost order, or when it misses
the reference by more than 1e-6 in normalised coefficients (frequency-scaled, monic, numerators
padded: a rounding-level extra numerator coefficient, which ss2tf produces routinely and which
puts a spurious zero near 1e18, is not counted). dobkit is counted against the same reference.

    python -m pip install ".[bench]"
    python bench/bench_uido.py
"""

from __future__ import annotations

import time
import warnings

import control as ct
import numpy as np

import dobkit


def normalised_error(num, den, rnum, rden, w) -> float:
    """Max coefficient difference in s = w s' with monic denominators, numerators padded to a
    common length (so a rounding-level extra leading coefficient is not counted as wrong).
    """

    def norm(nu, de):
        nu, de = np.asarray(nu, float)[::-1], np.asarray(de, float)[::-1]  # ascending
        nu, de = nu * w ** np.arange(nu.size), de * w ** np.arange(de.size)
        lead = de[-1]
        return nu / lead, de / lead

    a, b = norm(num, den), norm(rnum, rden)
    size = max(a[0].size, b[0].size)
    na, nb = (np.pad(x, (0, size - x.size)) for x in (a[0], b[0]))
    scale = max(np.abs(nb).max(), np.abs(b[1]).max())
    return max(np.abs(na - nb).max(), np.abs(a[1] - b[1]).max()) / scale


def main(n: int = 10_000) -> None:
    m, k = 2.0, 2
    P = dobkit.tf([1.0], [m, 0.0, 0.0])
    bandwidths = np.logspace(0, 5, n)
    refs = [dobkit.design_q(P, cutoff=w, integrators=k, relative_degree=3) for w in bandwidths]

    t0 = time.perf_counter()
    ours = [dobkit.Uido(P, integrators=k, cutoff=w).Q for w in bandwidths]
    t_ours = time.perf_counter() - t0
    wrong_ours = sum(
        q.den.size != 5 or q.coefficient_error(r) > 1e-6 for q, r in zip(ours, refs, strict=True)
    )

    U = dobkit.Uido(P, integrators=k, cutoff=1.0)  # the matrices do not depend on w
    A, B, C, K = U.A, U.B, U.C, U.K
    t0 = time.perf_counter()
    theirs = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for w in bandwidths:
            try:
                L = np.asarray(ct.acker(A.T, C.T, [-w] * 4)).reshape(-1, 1)
                h = ct.ss2tf(ct.ss(A - L @ C, B, K, 0.0))
                theirs.append((-np.asarray(h.num[0][0]), np.asarray(h.den[0][0])))
            except Exception:
                theirs.append(None)
    t_theirs = time.perf_counter() - t0
    lost = raised = missed = 0
    for res, r, w in zip(theirs, refs, bandwidths, strict=True):
        if res is None:
            raised += 1
            continue
        num, den = res
        if den.size != 5:
            lost += 1
            continue
        if normalised_error(num, den, r.num, r.den, w) > 1e-6:
            missed += 1
    print(
        f"UIDO of 1/(m s^2) with 1/s^2, {n} bandwidths from 1 to 1e5 rad/s "
        f"(python-control {ct.__version__})\n"
    )
    print("| method | total time | per design | lost order | misses closed form > 1e-6 | raised |")
    print("| --- | --- | --- | --- | --- | --- |")
    print(
        f"| dobkit `Uido(...).Q` | {t_ours:.2f} s | {t_ours / n * 1e6:.0f} us | 0 "
        f"| {wrong_ours} | 0 |"
    )
    print(
        f"| python-control acker + ss2tf | {t_theirs:.2f} s | {t_theirs / n * 1e6:.0f} us "
        f"| {lost} | {missed} | {raised} |"
    )
    print(f"\nspeed ratio: {t_theirs / t_ours:.1f}x")


if __name__ == "__main__":
    main()
