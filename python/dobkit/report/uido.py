"""Report section: Johnson's UIDO and its equivalence with the DEF (section 3)."""

from __future__ import annotations

from pathlib import Path

import dobkit
from dobkit.report._common import (
    MASS,
    Section,
)


def uido_section(out_dir: Path) -> Section:
    """Section 3: the UIDO of 1/(m s^2) and its exact equivalence with a DEF (eqs. 59-61)."""
    m = MASS
    plant = dobkit.tf([1.0], [m, 0.0, 0.0])
    rows = []
    worst_eq, worst_def, worst_l = 0.0, 0.0, 0.0
    for k in (1, 2, 3):
        for w in (1.0, 1e2, 1e4, 1e5):
            U = dobkit.Uido(plant, integrators=k, cutoff=w)
            Qb = dobkit.design_q(plant, cutoff=w, integrators=k, relative_degree=3)
            e_eq = U.Q.coefficient_error(Qb)
            e_def = U.to_def().coefficient_error(U.Q)
            worst_eq, worst_def = max(worst_eq, e_eq), max(worst_def, e_def)
            if k == 1:  # L = [3 w^2, 3 w, m w^3] (eq. 51 by hand)
                want = [3 * w * w, 3 * w, m * w**3]
                worst_l = max(
                    worst_l, max(abs(a - b) / b for a, b in zip(U.L.ravel(), want, strict=True))
                )
            rows.append(
                f"| {k} | {w:g} | {U.Q.relative_degree} | {Qb.order} | {e_eq:.1e} | {e_def:.1e} |"
            )
    w0 = 3.0
    Us = dobkit.Uido(plant, generator=[1.0, 0.0, w0**2], cutoff=20.0)
    sin_err = abs(Us.one_minus_q()(1j * w0))
    ok = max(worst_eq, worst_def, worst_l) <= 1e-12 and sin_err <= 1e-12
    header = "| k | bandwidth [rad/s] | rel. degree of Q_UIDO | n_q | vs binomial eq. 18 | to_def |"
    body = f"""\
Johnson's observer for P_n = 1/(m s^2) with generators 1/s^k, all n_p + k observer poles at
-bandwidth. L solves the Bezout form of eq. (51); Q_UIDO = -H_ud (eq. 59) is compared with the
binomial Q of eq. (18) with n_q = n_p + k and rho_q = rho_p + 1 (section 3.3), and `to_def()`
(eqs. 60-61) with Q_UIDO. For k = 1 the gain has the closed form L = [3 w^2, 3 w, m w^3]:
worst relative error {worst_l:.1e}. A sinusoidal generator s^2 + w0^2 (eq. 62) gives
|1 - Q(j w0)| = {sin_err:.1e} at w0 = {w0:g} rad/s.

{header}
| --- | --- | --- | --- | --- | --- |
{chr(10).join(rows)}

Worst coefficient error {max(worst_eq, worst_def):.1e} (limit 1e-12):
**{"pass" if ok else "FAIL"}**.
"""
    summary = [
        f"UIDO = DEF (eqs. 59-61), k = 1..3, bandwidth 1 .. 1e5: worst "
        f"{max(worst_eq, worst_def, worst_l):.1e} ({'pass' if ok else 'FAIL'})"
    ]
    return Section("UIDO and its equivalence with the DEF (section 3)", body, [], summary, ok)
